//! `fig_map.svg`: the campaign on a map. Longitude and latitude of the procedure's route
//! with its fixes by name, the reference and the flown paths coloured by flight (the
//! gradient of the other figures), and arrows of the truth's wind along the flown path.
//!
//! The map is an equirectangular projection about the route's mean latitude: a degree of
//! longitude is drawn `cos(latitude)` times as long as a degree of latitude, so that
//! distances and directions look true over the few tens of kilometres of a SID.

use super::export::Track;
use super::plots::{
    DASH_PX, FONT, draw_legend, draw_linear_mesh, emptiest_corner, flight_colour, labelled_flights,
    padded_range, render, titled,
};
use anyhow::Result;
use ilc_atmosphere::units::KT_M_S;
use ilc_atmosphere::wind::{WindField, WindModel, WindQuery};
use ilc_dynamics::vertical::{H, X};
use ilc_planner::Reference;
use ilc_planner::procedure::Route;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

/// The figure's file name.
pub const FIGURE: &str = "fig_map.svg";
/// The figure's title.
const TITLE: &str = "Map: the route, its fixes and the flown paths";
/// Canvas, px.
const SIZE: (u32, u32) = (1100, 950);
/// About the size of the plotting area on [`SIZE`] once title, caption and axis labels are
/// off (px): the aspect the map's ranges are fitted to.
const PLOT_PX: (f64, f64) = (990.0, 780.0);
/// Wind arrows drawn along the flown path.
const WIND_ARROWS: usize = 10;
/// The longest wind arrow, as a fraction of the map's height.
const LONGEST_ARROW: f64 = 0.09;
/// Points on which the route's legs are drawn (geodesics, which bend a little in the
/// projection).
const ROUTE_POINTS: usize = 400;
/// The route's colour.
const ROUTE_GREY: RGBColor = RGBColor(150, 150, 150);
/// The wind arrows' colour.
const WIND_BLUE: RGBColor = RGBColor(31, 119, 180);

/// What the map draws.
pub struct Map<'a> {
    /// The procedure's route.
    pub route: &'a Route,
    /// The tracks drawn: the reference's and some or all of the flights'.
    pub tracks: &'a [Track],
    /// How many flights the campaign flew (the colour gradient spans them).
    pub flights: usize,
    /// The planned reference, whose altitude the wind is drawn at.
    pub reference: &'a Reference,
    /// The truth's wind (its repetitive part, before any drift).
    pub wind: &'a WindModel,
}

/// One wind arrow: where it starts (lon, lat, deg) and the wind there (east and north
/// components, m/s: it points where the wind blows).
struct Arrow {
    at: (f64, f64),
    east_north_m_s: (f64, f64),
}

impl Map<'_> {
    /// The wind arrows: [`WIND_ARROWS`] points evenly along the reference's along-track span,
    /// each at the reference's altitude there, at flight 1's gate time (the time origin of
    /// a weather file's wind); none in calm air.
    fn arrows(&self) -> Vec<Arrow> {
        let states = &self.reference.states;
        let (Some(first), Some(last)) = (states.first(), states.last()) else { return Vec::new() };
        (0..WIND_ARROWS)
            .filter_map(|i| {
                let x = first[X] + (last[X] - first[X]) * (i as f64 + 0.5) / WIND_ARROWS as f64;
                let alt_m = altitude_at(states, x);
                // On a track of course 0 (north) the along-track component is the north one
                // and the cross-track one (towards the right) the east one.
                let wind = self.wind.wind(&WindQuery {
                    alt_m,
                    along_track_m: x,
                    time_s: 0.0,
                    course_rad: 0.0,
                });
                let (east, north) = (wind.cross_m_s, wind.along_m_s);
                let (position, _) = self.route.position_at(x);
                (east.hypot(north) > 0.0).then_some(Arrow {
                    at: (position.lon_deg, position.lat_deg),
                    east_north_m_s: (east, north),
                })
            })
            .collect()
    }

    /// The route's polyline from the departure end to its last fix, (lon, lat).
    fn route_line(&self) -> Vec<(f64, f64)> {
        let total = self.route.total_m();
        (0..=ROUTE_POINTS)
            .map(|i| {
                let (p, _) = self.route.position_at(total * i as f64 / ROUTE_POINTS as f64);
                (p.lon_deg, p.lat_deg)
            })
            .collect()
    }

    /// Renders the map.
    pub fn render(&self) -> Result<String> {
        let route_line = self.route_line();
        let tracks: Vec<(&Track, Vec<(f64, f64)>)> = self
            .tracks
            .iter()
            .map(|t| {
                // A track holds only samples with a position.
                let points = t.samples.iter().map(|s| (s.lon_deg, s.lat_deg)).collect();
                (t, points)
            })
            .collect();
        let all = || route_line.iter().chain(tracks.iter().flat_map(|(_, p)| p));
        let (lat0, lat1) = padded_range(all().map(|p| p.1));
        let (lon0, lon1) = padded_range(all().map(|p| p.0));
        let cos_lat = (0.5 * (lat0 + lat1)).to_radians().cos();
        // Widen the shorter side so that a km east is as long as a km north.
        let (lon_range, lat_range) =
            equal_scale((lon0, lon1), (lat0, lat1), cos_lat, PLOT_PX.0 / PLOT_PX.1);
        let arrows = self.arrows();
        let fastest = arrows.iter().map(|a| a.east_north_m_s.0.hypot(a.east_north_m_s.1));
        let fastest = fastest.fold(0.0, f64::max);
        // Degrees of latitude per m/s of wind.
        let arrow_scale =
            if fastest > 0.0 { LONGEST_ARROW * (lat_range.1 - lat_range.0) / fastest } else { 0.0 };

        render(SIZE, |root| {
            let area = titled(root, TITLE)?;
            let caption = if arrows.is_empty() {
                "route and fixes grey, reference dashed, true paths by flight; calm air".to_owned()
            } else {
                "route and fixes grey, reference dashed, true paths by flight; arrows: the \
                 truth's wind at the reference's altitude at flight 1's gate time, towards \
                 where it blows"
                    .to_owned()
            };
            let mut chart = ChartBuilder::on(&area)
                .caption(caption, (FONT, 18))
                .margin(14)
                .x_label_area_size(50)
                .y_label_area_size(70)
                .build_cartesian_2d(lon_range.0..lon_range.1, lat_range.0..lat_range.1)?;
            draw_linear_mesh(&mut chart, "longitude, deg E", "latitude, deg N")?;

            let route_style = ROUTE_GREY.stroke_width(3);
            chart
                .draw_series(LineSeries::new(route_line.iter().copied(), route_style))?
                .label("route")
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], route_style));

            // In the colours and with the legend of Figs. 3 and 4: by the flight's place
            // among all the campaign's flights.
            let labelled = labelled_flights(self.flights);
            for (track, points) in &tracks {
                let Some(j) = track.j else { continue };
                let style = flight_colour(j - 1, self.flights).stroke_width(2);
                let series = chart.draw_series(LineSeries::new(points.iter().copied(), style))?;
                if labelled.contains(&(j - 1)) {
                    series
                        .label(format!("flight {j}"))
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
                }
            }
            for (_, points) in tracks.iter().filter(|(t, _)| t.j.is_none()) {
                let style = BLACK.stroke_width(2);
                chart
                    .draw_series(DashedLineSeries::new(
                        points.iter().copied(),
                        DASH_PX.0,
                        DASH_PX.1,
                        style,
                    ))?
                    .label("reference")
                    .legend(move |(x, y)| {
                        DashedPathElement::new(vec![(x, y), (x + 24, y)], 7, 4, style)
                    });
            }

            // The fixes, and the departure end of the runway.
            let end = self.route.departure_end;
            let points = std::iter::once(("DER".to_owned(), end.lon_deg, end.lat_deg))
                .chain(self.route.fixes.iter().map(|f| (f.name.clone(), f.lon_deg, f.lat_deg)));
            let fix_style = RGBColor(90, 90, 90).filled();
            chart.draw_series(points.map(|(name, lon, lat)| {
                EmptyElement::at((lon, lat))
                    + TriangleMarker::new((0, 0), 7, fix_style)
                    + Text::new(name, (8, -18), (FONT, 15))
            }))?;

            // The wind: an arrow from each point towards where the wind blows, with its speed.
            let arrow_style = WIND_BLUE.stroke_width(2);
            for arrow in &arrows {
                let (east, north) = arrow.east_north_m_s;
                let to_degrees = |(e, n): (f64, f64)| (e * arrow_scale / cos_lat, n * arrow_scale);
                let (dx, dy) = to_degrees((east, north));
                let tip = (arrow.at.0 + dx, arrow.at.1 + dy);
                // The head: two strokes a quarter of the arrow long, 25 deg off its line.
                let barb = |side: f64| {
                    let angle = std::f64::consts::PI + side * 25_f64.to_radians();
                    let (s, c) = angle.sin_cos();
                    let (e, n) = (0.25 * (east * c - north * s), 0.25 * (east * s + north * c));
                    let (bx, by) = to_degrees((e, n));
                    (tip.0 + bx, tip.1 + by)
                };
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![arrow.at, tip, barb(1.0), tip, barb(-1.0)],
                    arrow_style,
                )))?;
                let speed_kt = east.hypot(north) / KT_M_S;
                chart.draw_series(std::iter::once(
                    EmptyElement::at(tip)
                        + Text::new(format!("{speed_kt:.0} kt"), (4, 2), (FONT, 13).into_font()),
                ))?;
            }
            let legend = emptiest_corner(all().copied(), lon_range, lat_range);
            draw_legend!(chart, legend);
            Ok(())
        })
    }
}

/// The reference's altitude at along-track distance `x` (linear between its samples, held
/// beyond its ends); `states` advance along the track.
fn altitude_at(states: &[[f64; ilc_dynamics::vertical::NX]], x: f64) -> f64 {
    let after = states.partition_point(|s| s[X] < x);
    match (after.checked_sub(1).and_then(|i| states.get(i)), states.get(after)) {
        (Some(a), Some(b)) if b[X] > a[X] => a[H] + (b[H] - a[H]) * (x - a[X]) / (b[X] - a[X]),
        (_, Some(b)) => b[H],
        (Some(a), None) => a[H],
        (None, None) => 0.0,
    }
}

/// The longitude and latitude ranges widened about their middles so that, with a degree of
/// longitude `cos_lat` times a degree of latitude, the map's width over its height is
/// `aspect`.
fn equal_scale(
    (lon0, lon1): (f64, f64),
    (lat0, lat1): (f64, f64),
    cos_lat: f64,
    aspect: f64,
) -> ((f64, f64), (f64, f64)) {
    let (width, height) = ((lon1 - lon0) * cos_lat, lat1 - lat0);
    let widen = |(a, b): (f64, f64), factor: f64| {
        let (middle, half) = (0.5 * (a + b), 0.5 * (b - a) * factor);
        (middle - half, middle + half)
    };
    if width / height < aspect {
        (widen((lon0, lon1), aspect * height / width), (lat0, lat1))
    } else {
        ((lon0, lon1), widen((lat0, lat1), width / (aspect * height)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_scale_gives_the_aspect_at_the_latitude() {
        let cos_lat = 40.5_f64.to_radians().cos();
        for (lon, lat) in [((-3.6, -3.4), (40.0, 41.0)), ((-4.0, -2.0), (40.4, 40.6))] {
            let (lon, lat) = equal_scale(lon, lat, cos_lat, 1.25);
            let aspect = (lon.1 - lon.0) * cos_lat / (lat.1 - lat.0);
            assert!((aspect - 1.25).abs() < 1e-12, "{aspect}");
        }
    }

    #[test]
    fn altitude_at_interpolates_and_holds_at_the_ends() {
        let state = |x: f64, h: f64| {
            let mut s = [0.0; ilc_dynamics::vertical::NX];
            (s[X], s[H]) = (x, h);
            s
        };
        let states = [state(1000.0, 500.0), state(2000.0, 700.0), state(4000.0, 1100.0)];
        assert_eq!(altitude_at(&states, 1500.0), 600.0);
        assert_eq!(altitude_at(&states, 3000.0), 900.0);
        assert_eq!(altitude_at(&states, 0.0), 500.0);
        assert_eq!(altitude_at(&states, 9000.0), 1100.0);
    }
}
