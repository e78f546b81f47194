//! SVG plots of a campaign after the paper's Figs. 3-6: the flown paths, the inputs, the
//! weighted state error e_w (Eq. (24)) over flights and the reference handed to the last
//! aircraft (Eq. (19)); with a Monte Carlo run, the band of e_w over campaigns.
//!
//! Every figure is rendered into a string first and written only when all of them rendered,
//! through [`crate::output::write_new_file`], so a failure leaves no half-written file. Text
//! is laid out with the embedded DejaVu Sans (registered once as plotters' `sans-serif`), so
//! the plots need no system fonts.

use super::run::{CampaignResult, FlightRecord, Trajectory};
use super::stats::MonteCarlo;
use crate::output;
use anyhow::{Result, bail};
use ilc_dynamics::vertical::{CL, H, NX, THRUST, X};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The colours of the e_w curves of one panel, the first for its main curve (matplotlib's
/// first three: blue, orange, green).
const PALETTE: [RGBColor; 3] =
    [RGBColor(31, 119, 180), RGBColor(255, 127, 14), RGBColor(44, 160, 44)];
/// The stream's figure ([`stream_error`]).
pub const STREAM_FIGURE: &str = "fig_stream_error.svg";
/// The transfer learner's atmosphere against the truth's, in a stream's output directory.
pub const TRANSFER_FIGURE: &str = "fig_transfer_atmosphere.svg";

/// Title of Fig. 3.
const FIG3_TITLE: &str = "Fig. 3: flown path over flights (altitude over along-track distance)";
/// Title of Fig. 4.
const FIG4_TITLE: &str = "Fig. 4: inputs over flights";
/// Title of Fig. 5.
const FIG5_TITLE: &str = "Fig. 5: weighted state error e_w over flights";
/// Start of the title of Fig. 6 (the rest names the aircraft).
const FIG6_TITLE: &str = "Fig. 6: reference path handed to the last aircraft";
/// Start of the title of the Monte Carlo band plot (the rest gives the number of campaigns).
const BANDS_TITLE: &str = "Weighted state error e_w over flights: mean and 10-90 % band";
/// Legend text of the noise floor.
const NOISE_FLOOR: &str = "noise floor";
/// The legend's name of the achievable floor.
const ACHIEVABLE_FLOOR: &str = "achievable floor";

/// Font family the plots use; [`register_font`] binds it to DejaVu Sans.
pub(crate) const FONT: &str = "sans-serif";
/// Canvas of a one-panel figure, px.
const SIZE_ONE_PANEL: (u32, u32) = (1100, 700);
/// Canvas of a two-panel figure, px.
const SIZE_TWO_PANELS: (u32, u32) = (1100, 950);
/// Up to this many flights each get a legend entry; of more, only [`LABELLED_OF_MANY`] do
/// (the others are drawn in the same gradient).
const MAX_LABELLED_FLIGHTS: usize = 10;
/// How many flights of a long campaign get a legend entry.
const LABELLED_OF_MANY: usize = 7;
/// Dash and gap of dashed lines, px.
pub(crate) const DASH_PX: (u32, u32) = (9, 6);

pub(crate) type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// The figures of every campaign.
pub const FIGURES: [&str; 4] =
    ["fig3_path.svg", "fig4_inputs.svg", "fig5_error.svg", "fig6_next_reference.svg"];
/// The figure of a Monte Carlo run.
pub const BANDS_FIGURE: &str = "fig5_error_bands.svg";

/// The flights (0-based indices) whose paths and inputs Figs. 3 and 4 draw: all of up to
/// [`MAX_LABELLED_FLIGHTS`], else the [`LABELLED_OF_MANY`] labelled ones, so that a campaign
/// of many flights keeps a bounded number of trajectories for its plots.
pub fn plotted_flights(flights: usize) -> Vec<usize> {
    labelled_flights(flights)
}

/// Writes the campaign's SVG plots into `dir` (which exists): fig3_path.svg, fig4_inputs.svg,
/// fig5_error.svg, fig6_next_reference.svg, and with `monte_carlo` also fig5_error_bands.svg.
/// Each file is written through [`crate::output::write_new_file`], so nothing half-written is
/// left and existing files are replaced only with `force`; returns the paths written.
pub fn write(
    dir: &Path,
    result: &CampaignResult,
    monte_carlo: Option<&MonteCarlo>,
    force: bool,
) -> Result<Vec<PathBuf>> {
    register_font()?;
    let mut figures = vec![
        (FIGURES[0], fig3_path(result)?),
        (FIGURES[1], fig4_inputs(result)?),
        (FIGURES[2], fig5_error(result)?),
        (FIGURES[3], fig6_next_reference(result)?),
    ];
    if let Some(monte_carlo) = monte_carlo {
        figures.push((BANDS_FIGURE, fig5_error_bands(monte_carlo)?));
    }
    // Refuse before writing anything, so that a refusal leaves the old set of plots whole.
    if !force && let Some((name, _)) = figures.iter().find(|(name, _)| dir.join(name).exists()) {
        bail!("{} exists; pass --force to replace it", dir.join(name).display());
    }
    let mut written = Vec::with_capacity(figures.len());
    for (name, svg) in figures {
        let path = dir.join(name);
        output::write_new_file(&path, svg.as_bytes(), force)?;
        written.push(path);
    }
    Ok(written)
}

/// Registers DejaVu Sans as the `sans-serif` family once per process; without a registered
/// font plotters' ab_glyph text layout fails.
pub(crate) fn register_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let registered = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok()
    });
    if !registered {
        bail!("the embedded DejaVu Sans font could not be registered for the plots");
    }
    Ok(())
}

/// Renders one figure of `size` px into an SVG string.
pub(crate) fn render(
    size: (u32, u32),
    draw: impl FnOnce(&Area<'_>) -> Result<()>,
) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
    }
    Ok(svg)
}

/// A figure title above the panels; returns the area below it.
pub(crate) fn titled<'a>(root: &Area<'a>, title: &str) -> Result<Area<'a>> {
    Ok(root.titled(title, (FONT, 26))?)
}

/// How a curve is stroked.
#[derive(Clone, Copy, PartialEq)]
enum Stroke {
    Solid,
    Dashed,
}

/// One curve of a line panel.
struct Curve {
    points: Vec<(f64, f64)>,
    colour: RGBColor,
    stroke: Stroke,
    width: u32,
    label: Option<String>,
}

impl Curve {
    /// The desired (planned) trajectory: dashed black, drawn over the flights.
    fn desired(points: Vec<(f64, f64)>, label: &str) -> Self {
        Self { points, colour: BLACK, stroke: Stroke::Dashed, width: 2, label: Some(label.into()) }
    }
}

/// The colour of flight `index` (from 0) of `count`: a viridis-like gradient from dark purple
/// (first flight) to green (last), stopping before viridis' yellow, which is hard to see on
/// white.
pub(crate) fn flight_colour(index: usize, count: usize) -> RGBColor {
    const ANCHORS: [(f64, f64, f64); 4] =
        [(68.0, 1.0, 84.0), (59.0, 82.0, 139.0), (33.0, 145.0, 140.0), (94.0, 201.0, 98.0)];
    let s = if count > 1 { index as f64 / (count - 1) as f64 } else { 0.0 };
    let position = s.clamp(0.0, 1.0) * (ANCHORS.len() - 1) as f64;
    let low = (position.floor() as usize).min(ANCHORS.len() - 2);
    let t = position - low as f64;
    let (a, b) = (ANCHORS[low], ANCHORS[low + 1]);
    let mix = |p: f64, q: f64| (p + t * (q - p)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The flights (indices from 0 of `count`) that get a legend entry: all of a few, else the
/// first, the last and evenly spaced ones between.
pub(crate) fn labelled_flights(count: usize) -> Vec<usize> {
    if count <= MAX_LABELLED_FLIGHTS {
        return (0..count).collect();
    }
    let slots = LABELLED_OF_MANY - 1;
    let mut indices: Vec<usize> =
        (0..=slots).map(|i| ((i * (count - 1)) as f64 / slots as f64).round() as usize).collect();
    indices.dedup();
    indices
}

/// One curve per flight in the gradient, from `points` of each flight; the legend names a
/// subset of the flights when there are many.
fn flight_curves(
    flights: &[FlightRecord],
    points: impl Fn(&Trajectory) -> Vec<(f64, f64)>,
) -> Vec<Curve> {
    let labelled = labelled_flights(flights.len());
    let plotted = plotted_flights(flights.len());
    // The flights of `plotted_flights`, of those whose trajectory was read.
    flights
        .iter()
        .enumerate()
        .filter(|(i, _)| plotted.contains(i))
        .filter_map(|(i, flight)| {
            let trajectory = flight.trajectory.as_ref().filter(|t| !t.true_states.is_empty())?;
            Some(Curve {
                points: points(trajectory),
                colour: flight_colour(i, flights.len()),
                stroke: Stroke::Solid,
                width: 2,
                label: labelled.contains(&i).then(|| format!("flight {}", flight.summary.j)),
            })
        })
        .collect()
}

/// Points with both coordinates finite (a stopped flight may end in non-finite values).
fn finite_points(points: impl IntoIterator<Item = (f64, f64)>) -> Vec<(f64, f64)> {
    points.into_iter().filter(|(x, y)| x.is_finite() && y.is_finite()).collect()
}

/// The x-h path of `states`: along-track distance in km, altitude in m.
fn path_km_m(states: &[[f64; NX]]) -> Vec<(f64, f64)> {
    finite_points(states.iter().map(|s| (s[X] / 1e3, s[H])))
}

/// The range of the finite `values` widened by 4 % each side; a single value gets a range
/// around it, no value the range 0..1.
pub(crate) fn padded_range(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    let (low, high) = values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(v), h.max(v)));
    if low > high {
        return (0.0, 1.0);
    }
    let span = high - low;
    let pad = if span > 0.0 { 0.04 * span } else { 0.05 * low.abs().max(1.0) };
    (low - pad, high + pad)
}

/// Axis tick labels with about three significant digits and no float noise.
pub(crate) fn tick_label(value: f64) -> String {
    let magnitude = value.abs();
    if value == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&magnitude) {
        format!("{value:.1e}")
    } else {
        let decimals = (2 - magnitude.log10().floor() as i32).max(0) as usize;
        let text = format!("{value:.decimals$}");
        if text.contains('.') {
            text.trim_end_matches('0').trim_end_matches('.').into()
        } else {
            text
        }
    }
}

/// Flight-number ticks: integers only (the fractional key points plotters may pick stay
/// blank).
fn flight_tick_label(value: f64) -> String {
    if (value - value.round()).abs() < 1e-6 { format!("{value:.0}") } else { String::new() }
}

/// The corner of the plot holding the fewest of `points` (in axis units, a log axis as log10),
/// for the legend; ties go to the upper right, then lower right, upper left, lower left.
pub(crate) fn emptiest_corner(
    points: impl IntoIterator<Item = (f64, f64)>,
    x_span: (f64, f64),
    y_span: (f64, f64),
) -> SeriesLabelPosition {
    emptiest_corner_and_count(points, x_span, y_span).0
}

/// About the size of a legend box of a few entries, as fractions of the axes.
const LEGEND_BOX: (f64, f64) = (0.35, 0.4);

/// [`emptiest_corner`] and how many of the points lie in that corner's box.
fn emptiest_corner_and_count(
    points: impl IntoIterator<Item = (f64, f64)>,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> (SeriesLabelPosition, usize) {
    let (width, height) = LEGEND_BOX;
    let mut counts = [0_usize; 4];
    for (x, y) in points {
        let (u, v) = ((x - x0) / (x1 - x0), (y - y0) / (y1 - y0));
        let (right, left, top, bottom) = (u > 1.0 - width, u < width, v > 1.0 - height, v < height);
        for (count, inside) in
            counts.iter_mut().zip([right && top, right && bottom, left && top, left && bottom])
        {
            *count += usize::from(inside);
        }
    }
    let corners = [
        SeriesLabelPosition::UpperRight,
        SeriesLabelPosition::LowerRight,
        SeriesLabelPosition::UpperLeft,
        SeriesLabelPosition::LowerLeft,
    ];
    let best = (0..4).min_by_key(|&i| counts[i]).unwrap_or(0);
    (corners[best].clone(), counts[best])
}

/// Key points of a log axis over `low..high`: the sparsest of 1, 1-2-5 and 1-9 per decade
/// that gives at least four ticks (plotters' own log ticks can leave a decade unlabelled).
fn log_ticks(low: f64, high: f64) -> Vec<f64> {
    let (first, last) = (low.log10().floor() as i32, high.log10().ceil() as i32);
    let sets: [&[f64]; 3] =
        [&[1.0], &[1.0, 2.0, 5.0], &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]];
    let ticks = |mantissas: &[f64]| -> Vec<f64> {
        (first..=last)
            .flat_map(|d| mantissas.iter().map(move |m| m * 10_f64.powi(d)))
            .filter(|v| (low..=high).contains(v))
            .collect()
    };
    let mut chosen = Vec::new();
    for set in sets {
        chosen = ticks(set);
        if chosen.len() >= 4 {
            break;
        }
    }
    chosen
}

/// Draws the legend of a chart in the style of all the figures.
macro_rules! draw_legend {
    ($chart:expr, $position:expr) => {
        $chart
            .configure_series_labels()
            .position($position)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font((FONT, 15))
            .draw()?
    };
}
pub(crate) use draw_legend;

/// A chart on linear axes of the figures' own canvas.
pub(crate) type LinearChart<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The mesh of a chart on linear axes in the style of all the figures: the axis
/// descriptions, tick labels without float noise, and faint grid lines.
pub(crate) fn draw_linear_mesh(
    chart: &mut LinearChart<'_, '_>,
    x_desc: &str,
    y_desc: &str,
) -> Result<()> {
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .axis_desc_style((FONT, 17))
        .label_style((FONT, 14))
        .x_label_formatter(&|v| tick_label(*v))
        .y_label_formatter(&|v| tick_label(*v))
        .light_line_style(WHITE)
        .bold_line_style(BLACK.mix(0.1))
        .draw()?;
    Ok(())
}

/// A panel of curves over linear axes, with a caption, axis descriptions and a legend.
fn line_panel(
    area: &Area<'_>,
    caption: &str,
    (x_desc, y_desc): (&str, &str),
    curves: &[Curve],
) -> Result<()> {
    let (x0, x1) = padded_range(curves.iter().flat_map(|c| c.points.iter().map(|p| p.0)));
    let (y0, y1) = padded_range(curves.iter().flat_map(|c| c.points.iter().map(|p| p.1)));
    let legend =
        emptiest_corner(curves.iter().flat_map(|c| c.points.iter().copied()), (x0, x1), (y0, y1));
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, 20))
        .margin(14)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    draw_linear_mesh(&mut chart, x_desc, y_desc)?;
    let mut any_label = false;
    for curve in curves.iter().filter(|c| !c.points.is_empty()) {
        let style = curve.colour.stroke_width(curve.width);
        let points = curve.points.iter().copied();
        let series = match curve.stroke {
            Stroke::Solid => chart.draw_series(LineSeries::new(points, style))?,
            Stroke::Dashed => {
                chart.draw_series(DashedLineSeries::new(points, DASH_PX.0, DASH_PX.1, style))?
            }
        };
        if let Some(label) = &curve.label {
            any_label = true;
            series.label(label.as_str());
            match curve.stroke {
                Stroke::Solid => {
                    series.legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style))
                }
                Stroke::Dashed => series.legend(move |(x, y)| {
                    DashedPathElement::new(vec![(x, y), (x + 24, y)], 7, 4, style)
                }),
            };
        }
    }
    if any_label {
        draw_legend!(chart, legend);
    }
    Ok(())
}

/// Fig. 3: the x-h path of each flight, and the desired path dashed black.
fn fig3_path(result: &CampaignResult) -> Result<String> {
    let mut curves = flight_curves(&result.flights, |f| path_km_m(&f.true_states));
    curves.push(Curve::desired(path_km_m(&result.reference.states), "desired path"));
    render(SIZE_ONE_PANEL, |root| {
        let area = titled(root, FIG3_TITLE)?;
        line_panel(
            &area,
            "true path of each aircraft; the desired path dashed",
            ("along-track distance x, km", "altitude h, m"),
            &curves,
        )
    })
}

/// Fig. 4: the lift coefficient and the thrust of each flight over time, the reference inputs
/// dashed.
fn fig4_inputs(result: &CampaignResult) -> Result<String> {
    let dt_s = result.reference.dt_s;
    let input_curves = |index: usize, scale: f64| {
        let mut curves = flight_curves(&result.flights, |f| {
            finite_points(
                f.applied_inputs
                    .iter()
                    .enumerate()
                    .map(|(k, u)| (k as f64 * dt_s, u[index] * scale)),
            )
        });
        let planned = result.reference.inputs.iter().enumerate();
        curves.push(Curve::desired(
            finite_points(planned.map(|(k, u)| (k as f64 * dt_s, u[index] * scale))),
            "reference input",
        ));
        curves
    };
    let lift = input_curves(CL, 1.0);
    let thrust = input_curves(THRUST, 1e-3);
    render(SIZE_TWO_PANELS, |root| {
        let area = titled(root, FIG4_TITLE)?;
        let (top, bottom) = area.split_vertically(area.dim_in_pixel().1 / 2);
        line_panel(&top, "lift coefficient C_L", ("time t, s", "lift coefficient C_L, -"), &lift)?;
        line_panel(&bottom, "thrust T", ("time t, s", "thrust T, kN"), &thrust)
    })
}

/// Fig. 6: the x-h path of the reference handed at its gate to the last aircraft whose
/// update succeeded (Eq. (19) in feedforward, `x* + r~` in reference mode; see
/// [`Trajectory::handed_reference`]), against the desired path; below, its deviation from the
/// desired trajectory over time, which is too small to see in the path.
fn fig6_next_reference(result: &CampaignResult) -> Result<String> {
    let reference = &result.reference;
    let last = result.flights.iter().rev().find_map(|f| {
        let next = f.trajectory.as_ref()?.handed_reference.as_ref()?;
        Some((f.summary.j, next))
    });
    let title = match last {
        Some((j, _)) => format!("{FIG6_TITLE}: aircraft {j} (at its gate)"),
        None => format!("{FIG6_TITLE}: none (no update succeeded)"),
    };
    let mut path = Vec::new();
    let mut deviations = Vec::new();
    if let Some((j, full)) = last {
        path.push(Curve {
            points: path_km_m(full),
            colour: RGBColor(200, 30, 30),
            stroke: Stroke::Solid,
            width: 2,
            label: Some(format!("reference handed to aircraft {j}")),
        });
        for (index, name, colour) in
            [(X, "along-track x", RGBColor(31, 119, 180)), (H, "altitude h", RGBColor(200, 30, 30))]
        {
            let points =
                full.iter().zip(&reference.states).enumerate().map(|(k, (next, desired))| {
                    (k as f64 * reference.dt_s, next[index] - desired[index])
                });
            deviations.push(Curve {
                points: finite_points(points),
                colour,
                stroke: Stroke::Solid,
                width: 2,
                label: Some(name.into()),
            });
        }
    }
    path.push(Curve::desired(path_km_m(&reference.states), "desired path"));
    render(SIZE_TWO_PANELS, |root| {
        let area = titled(root, &title)?;
        let (top, bottom) = area.split_vertically(area.dim_in_pixel().1 * 3 / 5);
        line_panel(
            &top,
            "reference path against the desired path (dashed)",
            ("along-track distance x, km", "altitude h, m"),
            &path,
        )?;
        line_panel(
            &bottom,
            "reference minus desired trajectory",
            ("time t, s", "deviation, m"),
            &deviations,
        )
    })
}

/// A curve as a panel draws it: its legend text, its points on the axis, its colour.
type Drawn<'a> = (&'a str, Vec<(f64, f64)>, RGBColor);

/// The data of an e_w-over-flights panel.
struct ErrorSeries {
    /// The e_w curve (flight j, e_w); non-finite values are left out.
    points: Vec<(f64, f64)>,
    /// Its legend text.
    label: String,
    /// More e_w curves (legend text, points), each in a colour of its own ([`PALETTE`]).
    others: Vec<(String, Vec<(f64, f64)>)>,
    /// The 10-90 % band (j, p10, p90), if any.
    band: Vec<(f64, f64, f64)>,
    /// The floor lines (noise floor, achievable floor); the non-finite ones are not drawn.
    floors: Vec<FloorLine>,
    /// Number of flights (the x axis spans 1..=flights).
    flights: usize,
}

/// A floor drawn across an e_w panel: one value (a horizontal line), or one per flight (a
/// line through them, held to the axis ends).
struct FloorLine {
    /// The floor, or the floor of each flight `1..`.
    values: Vec<f64>,
    /// Its legend text.
    label: String,
    /// Its colour.
    colour: RGBColor,
    /// Its dash: (dash, gap) in pixels.
    dash: (u32, u32),
}

impl FloorLine {
    /// The noise floor `value` (dashed black).
    fn noise(value: f64, label: String) -> Self {
        Self { values: vec![value], label, colour: BLACK, dash: DASH_PX }
    }

    /// The achievable floor `values` (dotted red).
    fn achievable(values: Vec<f64>, label: String) -> Self {
        Self { values, label, colour: RGBColor(214, 39, 40), dash: (3, 4) }
    }

    /// The line's points across `x_range`, if every value is finite (and positive on a log
    /// axis).
    fn points(&self, x_range: &std::ops::Range<f64>, log: bool) -> Option<Vec<(f64, f64)>> {
        let usable = |v: &f64| v.is_finite() && (!log || *v > 0.0);
        let (first, last) = (self.values.first()?, self.values.last()?);
        if !self.values.iter().all(usable) {
            return None;
        }
        let inner = (self.values.len() > 1)
            .then(|| self.values.iter().enumerate().map(|(i, &v)| ((i + 1) as f64, v)))
            .into_iter()
            .flatten();
        Some(
            std::iter::once((x_range.start, *first))
                .chain(inner)
                .chain(std::iter::once((x_range.end, *last)))
                .collect(),
        )
    }
}

/// Runs of consecutive band entries whose quantiles are both finite (and positive on a log
/// axis): each is shaded as one polygon.
fn band_runs(band: &[(f64, f64, f64)], log: bool) -> Vec<Vec<(f64, f64, f64)>> {
    let usable = |&(_, p10, p90): &(f64, f64, f64)| {
        p10.is_finite() && p90.is_finite() && (!log || (p10 > 0.0 && p90 > 0.0))
    };
    let mut runs: Vec<Vec<(f64, f64, f64)>> = Vec::new();
    let mut previous_usable = false;
    for entry in band {
        let ok = usable(entry);
        if ok {
            if !previous_usable {
                runs.push(Vec::new());
            }
            if let Some(run) = runs.last_mut() {
                run.push(*entry);
            }
        }
        previous_usable = ok;
    }
    runs
}

/// A panel of e_w over flights: markers and line, the band shaded, the noise floor dashed.
/// The y axis is logarithmic when the values span more than a decade, else linear from 0.
fn error_panel(area: &Area<'_>, caption: &str, series: &ErrorSeries) -> Result<()> {
    let colour = PALETTE[0];
    let values: Vec<f64> = series
        .points
        .iter()
        .chain(series.others.iter().flat_map(|(_, points)| points))
        .map(|p| p.1)
        .chain(series.band.iter().flat_map(|b| [b.1, b.2]))
        .chain(series.floors.iter().flat_map(|f| f.values.iter().copied()))
        .filter(|v| v.is_finite())
        .collect();
    let (low, high) =
        values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| (l.min(v), h.max(v)));
    let log = low > 0.0 && high / low > 10.0;
    let x_range = 0.5..series.flights.max(1) as f64 + 0.5;
    let floors: Vec<(&FloorLine, Vec<(f64, f64)>)> =
        series.floors.iter().filter_map(|f| Some((f, f.points(&x_range, log)?))).collect();
    let runs = band_runs(&series.band, log);
    let drawable = |points: &[(f64, f64)]| -> Vec<(f64, f64)> {
        points.iter().copied().filter(|p| p.1.is_finite() && (!log || p.1 > 0.0)).collect()
    };
    let points = drawable(&series.points);
    let others: Vec<Drawn<'_>> = series
        .others
        .iter()
        .enumerate()
        .map(|(i, (label, points))| {
            (label.as_str(), drawable(points), PALETTE[(i + 1) % PALETTE.len()])
        })
        .collect();

    // The body is the same for both axis types, whose chart types differ.
    macro_rules! draw_chart {
        ($y_range:expr, $legend:expr) => {{
            let mut chart = ChartBuilder::on(area)
                .caption(caption, (FONT, 20))
                .margin(14)
                .x_label_area_size(50)
                .y_label_area_size(80)
                .build_cartesian_2d(x_range.clone(), $y_range)?;
            chart
                .configure_mesh()
                .x_desc("flight j")
                .y_desc(if log {
                    "weighted state error e_w, - (log scale)"
                } else {
                    "weighted state error e_w, -"
                })
                .axis_desc_style((FONT, 17))
                .label_style((FONT, 14))
                .x_labels(series.flights.clamp(2, 16))
                .x_label_formatter(&|v| flight_tick_label(*v))
                .y_label_formatter(&|v| tick_label(*v))
                .light_line_style(WHITE)
                .bold_line_style(BLACK.mix(0.1))
                .draw()?;
            let fill = colour.mix(0.22).filled();
            for (i, run) in runs.iter().enumerate() {
                let outline: Vec<(f64, f64)> = run
                    .iter()
                    .map(|b| (b.0, b.1))
                    .chain(run.iter().rev().map(|b| (b.0, b.2)))
                    .collect();
                let drawn = chart.draw_series(std::iter::once(Polygon::new(outline, fill)))?;
                if i == 0 {
                    drawn
                        .label("10-90 % band")
                        .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 24, y + 6)], fill));
                }
            }
            let line = colour.stroke_width(2);
            chart
                .draw_series(LineSeries::new(points.iter().copied(), line))?
                .label(series.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], line));
            chart.draw_series(points.iter().map(|&p| Circle::new(p, 4, colour.filled())))?;
            for (label, points, colour) in &others {
                let line = colour.stroke_width(2);
                chart
                    .draw_series(LineSeries::new(points.iter().copied(), line))?
                    .label(*label)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], line));
                chart.draw_series(points.iter().map(|&p| Circle::new(p, 4, colour.filled())))?;
            }
            for (floor, line) in &floors {
                let style = floor.colour.stroke_width(2);
                let (dash, gap) = floor.dash;
                chart
                    .draw_series(DashedLineSeries::new(line.iter().copied(), dash, gap, style))?
                    .label(floor.label.as_str())
                    .legend(move |(x, y)| {
                        DashedPathElement::new(vec![(x, y), (x + 24, y)], dash, gap, style)
                    });
            }
            draw_legend!(chart, $legend);
        }};
    }

    // The legend goes where the curve, the band and the noise floor are not.
    let x_span = (x_range.start, x_range.end);
    // Each floor line, sampled along the axis so that the legend avoids it too.
    let floor_points = floors.iter().flat_map(|(_, line)| {
        line.windows(2).flat_map(|w| {
            (0..10).map(move |i| {
                let t = f64::from(i) / 10.0;
                (w[0].0 + t * (w[1].0 - w[0].0), w[0].1 + t * (w[1].1 - w[0].1))
            })
        })
    });
    let occupied: Vec<(f64, f64)> = points
        .iter()
        .chain(others.iter().flat_map(|(_, points, _)| points))
        .copied()
        .chain(runs.iter().flatten().flat_map(|b| [(b.0, b.1), (b.0, b.2)]))
        .chain(floor_points)
        .collect();
    if log {
        let (y0, y1) = (low / 1.4, high * 1.4);
        let log_points = occupied.iter().map(|p| (p.0, p.1.log10()));
        let legend = emptiest_corner(log_points, x_span, (y0.log10(), y1.log10()));
        draw_chart!((y0..y1).log_scale().with_key_points(log_ticks(y0, y1)), legend);
    } else {
        let mut top = if high.is_finite() && high > 0.0 { high * 1.1 } else { 1.0 };
        let (mut legend, covered) = emptiest_corner_and_count(occupied, x_span, (0.0, top));
        if covered > 0 {
            // Every corner holds a point: the axis rises until the top strip of a legend's
            // height is free of them.
            top = high / (1.0 - LEGEND_BOX.1) * 1.02;
            legend = SeriesLabelPosition::UpperRight;
        }
        draw_chart!(0.0..top, legend);
    }
    Ok(())
}

/// The achievable floor's line: one value when every flight has the same floor (no drift),
/// else one per flight.
fn achievable_values(per_flight: &[f64]) -> Vec<f64> {
    match per_flight.first() {
        Some(first) if per_flight.iter().all(|v| v.to_bits() == first.to_bits()) => vec![*first],
        _ => per_flight.to_vec(),
    }
}

/// Fig. 5: e_w of each flight (Eq. (24)) and the noise floor; flights without e_w (stopped
/// early) are left out.
fn fig5_error(result: &CampaignResult) -> Result<String> {
    let series = ErrorSeries {
        points: finite_points(
            result.flights.iter().map(|f| (f.summary.j as f64, f.summary.weighted_error)),
        ),
        label: "e_w of the flight".into(),
        others: Vec::new(),
        band: Vec::new(),
        floors: vec![
            FloorLine::noise(
                result.noise_floor,
                format!("{NOISE_FLOOR} (reference flown by the nominal aircraft)"),
            ),
            FloorLine::achievable(
                achievable_values(&result.achievable_floor.per_flight),
                format!("{ACHIEVABLE_FLOOR} (best input for the true aircraft)"),
            ),
        ],
        flights: result.flights.len(),
    };
    render(SIZE_ONE_PANEL, |root| {
        let area = titled(root, FIG5_TITLE)?;
        error_panel(&area, "e_w of the measured deviations from the desired trajectory", &series)
    })
}

/// The Monte Carlo band plot: the mean e_w per flight with its 10-90 % band over campaigns,
/// and the mean noise floor.
fn fig5_error_bands(monte_carlo: &MonteCarlo) -> Result<String> {
    let flights = &monte_carlo.flights;
    let series = ErrorSeries {
        points: finite_points(flights.iter().map(|f| (f.j as f64, f.weighted_error.mean))),
        label: "mean e_w".into(),
        others: Vec::new(),
        band: flights
            .iter()
            .map(|f| (f.j as f64, f.weighted_error.p10, f.weighted_error.p90))
            .collect(),
        floors: vec![
            FloorLine::noise(monte_carlo.noise_floor.mean, format!("{NOISE_FLOOR} (mean)")),
            FloorLine::achievable(
                achievable_values(
                    &flights.iter().map(|f| f.achievable_floor.mean).collect::<Vec<_>>(),
                ),
                format!("{ACHIEVABLE_FLOOR} (mean)"),
            ),
        ],
        flights: flights.len(),
    };
    let title = format!("{BANDS_TITLE} over {} campaigns", monte_carlo.seeds);
    render(SIZE_ONE_PANEL, |root| {
        let area = titled(root, &title)?;
        error_panel(&area, "campaigns with independent noise", &series)
    })
}

/// The stream's figure: e_w of each aircraft under each learner (`curves`: the learner's
/// name and its e_w per aircraft, the Monte Carlo mean over `seeds` campaigns) against each
/// aircraft's own achievable floor (its mean).
pub fn stream_error(curves: &[(String, Vec<f64>)], floor: &[f64], seeds: usize) -> Result<String> {
    let points = |values: &[f64]| {
        finite_points(values.iter().enumerate().map(|(k, v)| ((k + 1) as f64, *v)))
    };
    register_font()?;
    let Some(((label, first), rest)) = curves.split_first() else {
        bail!("a stream's figure needs a learner");
    };
    let what =
        if seeds > 1 { format!("mean over {seeds} campaigns") } else { "one campaign".into() };
    let series = ErrorSeries {
        points: points(first),
        label: label.clone(),
        others: rest.iter().map(|(label, values)| (label.clone(), points(values))).collect(),
        band: Vec::new(),
        floors: vec![FloorLine::achievable(
            floor.to_vec(),
            format!("{ACHIEVABLE_FLOOR} of each aircraft (best input for it)"),
        )],
        flights: floor.len(),
    };
    render(SIZE_ONE_PANEL, |root| {
        let area = titled(root, "Weighted state error e_w over the aircraft of a stream")?;
        let caption = format!("each flight a new aircraft of its own mass and plan; {what}");
        error_panel(&area, &caption, &series)
    })
}

/// The transfer learner's estimate of the atmosphere after aircraft `aircraft` against the
/// truth's repetitive one at that aircraft's departure (`profiles`: altitude, estimate,
/// truth): the north and east wind and the temperature deviation over altitude.
pub fn transferred_atmosphere(
    profiles: &[(f64, [f64; 3], [f64; 3])],
    aircraft: usize,
) -> Result<String> {
    register_font()?;
    let panel = |c: usize| -> Vec<Curve> {
        let points = |truth: bool| -> Vec<(f64, f64)> {
            finite_points(
                profiles.iter().map(|(h, e, t)| (if truth { t[c] } else { e[c] }, h / 1e3)),
            )
        };
        vec![
            Curve {
                points: points(false),
                colour: PALETTE[0],
                stroke: Stroke::Solid,
                width: 2,
                label: Some(format!("estimate after aircraft {aircraft}")),
            },
            Curve::desired(points(true), "truth (repetitive, its departure)"),
        ]
    };
    let names = [
        ("north wind", "wind towards north, m/s"),
        ("east wind", "wind towards east, m/s"),
        ("temperature", "deviation from ISA, K"),
    ];
    render(SIZE_ONE_PANEL, |root| {
        let area = titled(root, "The transfer learner's atmosphere along the route")?;
        let panels = area.split_evenly((1, 3));
        for (c, (panel_area, (caption, x_desc))) in panels.iter().zip(names).enumerate() {
            line_panel(panel_area, caption, (x_desc, "altitude h, km"), &panel(c))?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::run::AchievableFloor;
    use crate::campaign::run::FlightSummary;
    use crate::testing::scratch;
    use ilc_dynamics::vertical::{GAMMA, M, NU, V};
    use ilc_planner::Reference;

    const SAMPLES: usize = 20;

    /// A climb of `SAMPLES` samples at 10 s: 150 m/s, 8 m/s up, thrust falling with altitude.
    fn reference() -> Reference {
        let dt_s = 10.0;
        let states = (0..=SAMPLES)
            .map(|k| {
                let t = k as f64 * dt_s;
                let mut s = [0.0; NX];
                (s[V], s[GAMMA], s[X], s[H], s[M]) =
                    (150.0, 0.05, 150.0 * t, 500.0 + 8.0 * t, 60_000.0 - 0.8 * t);
                s
            })
            .collect();
        let inputs = (0..SAMPLES)
            .map(|k| {
                let mut u = [0.0; NU];
                (u[THRUST], u[CL]) = (120_000.0 - 200.0 * k as f64, 0.5 + 0.001 * k as f64);
                u
            })
            .collect();
        Reference { dt_s, states, inputs }
    }

    /// Flight `j`: the reference offset by an error shrinking with j, e_w = 1 / j^2.
    fn flight(reference: &Reference, j: usize) -> FlightRecord {
        let error = 50.0 / (j * j) as f64;
        let true_states: Vec<[f64; NX]> = reference
            .states
            .iter()
            .map(|s| {
                let mut t = *s;
                t[H] -= error;
                t
            })
            .collect();
        let applied_inputs =
            reference.inputs.iter().map(|u| [u[THRUST] * (1.0 + error / 500.0), u[CL]]).collect();
        let summary = FlightSummary {
            j,
            weighted_error: 1.0 / (j * j) as f64,
            rms: [0.0; NX],
            max_abs: [0.0; NX],
            final_alt_error_m: -error,
            fuel_kg: 1000.0,
            input_variation: [100e3, 0.5],
            waypoint_time_errors_s: Vec::new(),
            update_status: "solved".into(),
            update_iterations: 10,
            update_ms: 1.0,
            envelope_events: Vec::new(),
            stopped: None,
            failed: false,
            has_handed_reference: true,
            thrust_effectiveness: None,
        };
        let trajectory = Trajectory {
            measured: true_states.clone(),
            handed_reference: Some(
                reference
                    .states
                    .iter()
                    .map(|s| {
                        let mut r = *s;
                        r[H] += error;
                        r
                    })
                    .collect(),
            ),
            true_states,
            applied_inputs,
            isa_dev_k: vec![0.0; reference.states.len()],
            measured_temperature_k: vec![f64::NAN; reference.states.len()],
        };
        FlightRecord { summary, trajectory: Some(trajectory) }
    }

    /// Three flights; with `stopped`, the third stopped early (fewer rows, NaN e_w, no handed
    /// reference).
    fn campaign(stopped: bool) -> CampaignResult {
        let reference = reference();
        let mut flights: Vec<FlightRecord> = (1..=3).map(|j| flight(&reference, j)).collect();
        if stopped {
            let third = &mut flights[2];
            let (summary, trajectory) =
                (&mut third.summary, third.trajectory.as_mut().expect("flight() gives one"));
            summary.weighted_error = f64::NAN;
            summary.stopped = Some("non-finite state".into());
            trajectory.true_states.truncate(12);
            trajectory.true_states.push([f64::NAN; NX]);
            trajectory.applied_inputs.truncate(12);
            trajectory.handed_reference = None;
            summary.failed = true;
            summary.has_handed_reference = false;
        }
        CampaignResult {
            flights,
            noise_floor: 0.02,
            noise_floor_flights: vec![0.02; 3],
            achievable_floor: AchievableFloor::constant(0.03, 3),
            reference,
            waypoints: Vec::new(),
        }
    }

    /// Checks that `file` in `dir` is an SVG holding each of `texts`, and no NaN coordinate.
    fn check_svg(dir: &Path, file: &str, texts: &[&str]) -> Result<()> {
        let svg = std::fs::read_to_string(dir.join(file))?;
        assert!(svg.starts_with("<svg"), "{file} does not start with <svg");
        for text in texts {
            assert!(svg.contains(text), "{file} lacks {text:?}");
        }
        assert!(!svg.contains("NaN"), "{file} holds a NaN");
        Ok(())
    }

    #[test]
    fn writes_every_figure_and_replaces_only_with_force() -> Result<()> {
        let dir = scratch("plots-all");
        let runs = [campaign(false), campaign(false)];
        let monte_carlo = MonteCarlo::of(&runs);
        let written = write(&dir, &runs[0], Some(&monte_carlo), false)?;
        let names: Vec<_> = written.iter().filter_map(|p| p.file_name()?.to_str()).collect();
        assert_eq!(
            names,
            [
                "fig3_path.svg",
                "fig4_inputs.svg",
                "fig5_error.svg",
                "fig6_next_reference.svg",
                "fig5_error_bands.svg"
            ]
        );
        assert!(written.iter().all(|p| p.exists()));
        check_svg(&dir, "fig3_path.svg", &[FIG3_TITLE, "flight 1", "flight 3", "desired path"])?;
        check_svg(&dir, "fig4_inputs.svg", &[FIG4_TITLE, "lift coefficient C_L", "thrust T, kN"])?;
        check_svg(&dir, "fig5_error.svg", &[FIG5_TITLE, NOISE_FLOOR, ACHIEVABLE_FLOOR])?;
        check_svg(&dir, "fig6_next_reference.svg", &[FIG6_TITLE, "aircraft 3 (at its gate)"])?;
        let bands = [BANDS_TITLE, "10-90 % band", NOISE_FLOOR, ACHIEVABLE_FLOOR];
        check_svg(&dir, "fig5_error_bands.svg", &bands)?;
        // e_w spans 1 to 0.02: more than a decade, so Fig. 5 is on a log axis.
        assert!(std::fs::read_to_string(dir.join("fig5_error.svg"))?.contains("log scale"));

        let before = std::fs::read_to_string(dir.join("fig3_path.svg"))?;
        let refused = write(&dir, &runs[0], None, false);
        assert!(refused.is_err_and(|e| e.to_string().contains("--force")));
        assert_eq!(std::fs::read_to_string(dir.join("fig3_path.svg"))?, before);
        assert_eq!(write(&dir, &runs[1], None, true)?.len(), 4);
        std::fs::remove_dir_all(&dir)?;
        Ok(())
    }

    #[test]
    fn a_stopped_flight_is_left_out_without_error() -> Result<()> {
        let dir = scratch("plots-stopped");
        write(&dir, &campaign(true), None, false)?;
        // The NaN e_w and the NaN state row are skipped (check_svg rejects NaN); the handed
        // reference comes from flight 2, the last with one.
        check_svg(&dir, "fig3_path.svg", &[FIG3_TITLE, "flight 3"])?;
        check_svg(&dir, "fig5_error.svg", &[FIG5_TITLE, NOISE_FLOOR])?;
        check_svg(
            &dir,
            "fig6_next_reference.svg",
            &["aircraft 2 (at its gate)", "reference handed to aircraft 2"],
        )?;
        assert!(!dir.join("fig5_error_bands.svg").exists());
        std::fs::remove_dir_all(&dir)?;
        Ok(())
    }

    #[test]
    fn empty_monte_carlo_and_missing_data_do_not_panic() -> Result<()> {
        let dir = scratch("plots-empty");
        let monte_carlo = MonteCarlo::of(&[]);
        assert_eq!(monte_carlo.seeds, 0);
        let mut result = campaign(false);
        result.noise_floor = f64::NAN;
        result.achievable_floor = AchievableFloor::constant(f64::NAN, 3);
        for trajectory in result.flights.iter_mut().filter_map(|f| f.trajectory.as_mut()) {
            trajectory.handed_reference = None;
        }
        write(&dir, &result, Some(&monte_carlo), false)?;
        check_svg(&dir, "fig5_error_bands.svg", &[BANDS_TITLE, "over 0 campaigns"])?;
        check_svg(&dir, "fig6_next_reference.svg", &["no update succeeded", "desired path"])?;
        // Without floors there is no line to name.
        let fig5 = std::fs::read_to_string(dir.join("fig5_error.svg"))?;
        assert!(!fig5.contains(NOISE_FLOOR) && !fig5.contains(ACHIEVABLE_FLOOR));
        result.flights.clear();
        write(&dir, &result, None, true)?;
        std::fs::remove_dir_all(&dir)?;
        Ok(())
    }

    #[test]
    fn many_flights_get_a_legend_subset_and_a_gradient() {
        assert_eq!(labelled_flights(3), [0, 1, 2]);
        assert_eq!(labelled_flights(10).len(), 10);
        let labelled = labelled_flights(20);
        assert_eq!(labelled.len(), LABELLED_OF_MANY);
        assert_eq!((labelled[0], labelled[LABELLED_OF_MANY - 1]), (0, 19));
        assert_eq!(flight_colour(0, 5), RGBColor(68, 1, 84));
        assert_eq!(flight_colour(4, 5), RGBColor(94, 201, 98));
        assert_eq!(flight_colour(0, 1), flight_colour(0, 5));
    }

    #[test]
    fn log_ticks_label_every_decade() {
        // Tolerance: the ticks are products of powers of ten, exact to a few ulp.
        let close = |a: &[f64], b: &[f64]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-12 * y)
        };
        assert!(close(&log_ticks(0.005, 2000.0), &[0.01, 0.1, 1.0, 10.0, 100.0, 1000.0]));
        // Two decades give only two powers of ten: 1-2-5.
        assert!(close(&log_ticks(0.014, 1.4), &[0.02, 0.05, 0.1, 0.2, 0.5, 1.0]));
    }

    #[test]
    fn the_legend_goes_to_an_empty_corner() {
        // A climb from lower left to upper right leaves the lower right free.
        let climb = (0..=10).map(|i| (f64::from(i), f64::from(i)));
        let corner = emptiest_corner(climb, (0.0, 10.0), (0.0, 10.0));
        assert!(matches!(corner, SeriesLabelPosition::LowerRight));
        let falling = (0..=10).map(|i| (f64::from(i), 10.0 - f64::from(i)));
        let corner = emptiest_corner(falling, (0.0, 10.0), (0.0, 10.0));
        assert!(matches!(corner, SeriesLabelPosition::UpperRight));
    }

    #[test]
    fn tick_labels_have_no_float_noise() {
        assert_eq!(tick_label(0.30000000000000004), "0.3");
        assert_eq!(tick_label(1500.0), "1500");
        assert_eq!(tick_label(0.0125), "0.0125");
        assert_eq!(tick_label(0.0), "0");
        assert_eq!(flight_tick_label(3.0), "3");
        assert_eq!(flight_tick_label(2.5), "");
    }
}
