//! `sweep.svg`: how near each point's learner gets to its achievable floor. The figure shows
//! the last flight's mean e_w over that flight's achievable floor: a heat map over the two
//! keys of a two-key sweep (each cell also gives the first flight within 1.2 times the
//! floor), else one panel per key over its values, the other keys at their first values.

use super::output::{CONVERGED_RATIO, PointResult, cell};
use super::shard::Header;
use crate::campaign::plots::{Area, FONT, register_font, render, tick_label, titled};
use anyhow::Result;
use plotters::prelude::*;

/// The figure's file name.
pub const FIGURE: &str = "sweep.svg";
/// Canvas of the heat map, px.
const SIZE_HEAT_MAP: (u32, u32) = (1100, 800);
/// Width of the figure of panels, px, and the height of each panel.
const PANEL_SIZE: (u32, u32) = (1100, 420);
/// The ratio at which the heat map's colour is darkest: the scale runs linearly from the
/// floor (1) through the convergence criterion (1.2) to here.
const DARKEST_RATIO: f64 = 1.5;

/// The last flight's mean e_w over its achievable floor, at point `p`.
fn ratio(p: &PointResult) -> f64 {
    p.monte_carlo
        .flights
        .last()
        .map_or(f64::NAN, |f| f.weighted_error.mean / f.achievable_floor.mean)
}

/// Where `ratio` lies on the heat map's scale, from 0 (at or below the floor) to 1 (at
/// [`DARKEST_RATIO`] and above).
fn shade(ratio: f64) -> f64 {
    ((ratio - 1.0) / (DARKEST_RATIO - 1.0)).clamp(0.0, 1.0)
}

/// The heat map's colour of `ratio`: white at 1 (the floor) to dark red at
/// [`DARKEST_RATIO`] and above; grey where there is no number.
fn heat(ratio: f64) -> RGBColor {
    if !ratio.is_finite() {
        return RGBColor(200, 200, 200);
    }
    let t = shade(ratio);
    let mix = |a: f64, b: f64| (a + t * (b - a)).round() as u8;
    RGBColor(mix(255.0, 165.0), mix(255.0, 15.0), mix(255.0, 21.0))
}

/// The figure's title.
fn title(header: &Header) -> String {
    format!(
        "Sweep {}: last flight's mean e_w / achievable floor ({} seeds per point)",
        header.name, header.seeds
    )
}

/// Renders `sweep.svg`.
pub fn figure(header: &Header, points: &[PointResult]) -> Result<String> {
    register_font()?;
    if header.keys.len() == 2 {
        render(SIZE_HEAT_MAP, |root| heat_map(&titled(root, &title(header))?, header, points))
    } else {
        let size = (PANEL_SIZE.0, 60 + PANEL_SIZE.1 * header.keys.len() as u32);
        render(size, |root| {
            let area = titled(root, &title(header))?;
            for (k, panel) in area.split_evenly((header.keys.len(), 1)).iter().enumerate() {
                key_panel(panel, header, points, k)?;
            }
            Ok(())
        })
    }
}

/// The heat map of a two-key sweep: the first key across, the second up.
fn heat_map(area: &Area<'_>, header: &Header, points: &[PointResult]) -> Result<()> {
    let (kx, ky) = (&header.keys[0], &header.keys[1]);
    let (nx, ny) = (kx.values.len() as i32, ky.values.len() as i32);
    let mut chart = ChartBuilder::on(area)
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(110)
        // A segmented range holds its end too: `0..n - 1` is n cells.
        .build_cartesian_2d((0..nx - 1).into_segmented(), (0..ny - 1).into_segmented())?;
    let label = |values: &[serde_json::Value], v: &SegmentValue<i32>| match v {
        SegmentValue::CenterOf(i) => {
            usize::try_from(*i).ok().and_then(|i| values.get(i)).map(cell).unwrap_or_default()
        }
        _ => String::new(),
    };
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(kx.key.as_str())
        .y_desc(ky.key.as_str())
        .x_labels(kx.values.len() + 1)
        .y_labels(ky.values.len() + 1)
        .x_label_formatter(&|v| label(&kx.values, v))
        .y_label_formatter(&|v| label(&ky.values, v))
        .axis_desc_style((FONT, 18))
        .label_style((FONT, 16))
        .draw()?;
    for p in points {
        let (i, j) = (p.indices[0] as i32, p.indices[1] as i32);
        let r = ratio(p);
        chart.draw_series(std::iter::once(Rectangle::new(
            [
                (SegmentValue::Exact(i), SegmentValue::Exact(j)),
                (SegmentValue::Exact(i + 1), SegmentValue::Exact(j + 1)),
            ],
            heat(r).filled(),
        )))?;
        let from =
            p.converged_from_flight.map_or("never".to_string(), |j| format!("from flight {j}"));
        let colour = if r.is_finite() && shade(r) > 0.6 { WHITE } else { BLACK };
        let centre = (SegmentValue::CenterOf(i), SegmentValue::CenterOf(j));
        let style = |size| {
            TextStyle::from((FONT, size).into_font()).color(&colour).pos(
                plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Center,
                    plotters::style::text_anchor::VPos::Center,
                ),
            )
        };
        chart.draw_series([Text::new(format!("{}x", tick_label(r)), centre.clone(), style(22))])?;
        chart.draw_series([EmptyElement::at(centre)
            + Text::new(format!("within {CONVERGED_RATIO}x {from}"), (0, 24), style(14))])?;
    }
    Ok(())
}

/// One key's panel: the ratio at each of its values, the other keys at their first values.
fn key_panel(area: &Area<'_>, header: &Header, points: &[PointResult], k: usize) -> Result<()> {
    let key = &header.keys[k];
    let on_line: Vec<&PointResult> = points
        .iter()
        .filter(|p| p.indices.iter().enumerate().all(|(i, &v)| i == k || v == 0))
        .collect();
    let ratios: Vec<(i32, f64)> = on_line.iter().map(|p| (p.indices[k] as i32, ratio(p))).collect();
    let high = ratios.iter().map(|r| r.1).filter(|r| r.is_finite()).fold(1.3, f64::max) * 1.1;
    let n = key.values.len() as i32;
    let others: Vec<String> = header
        .keys
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != k)
        .map(|(_, o)| format!("{} = {}", o.key, cell(&o.values[0])))
        .collect();
    let caption = if others.is_empty() {
        key.key.clone()
    } else {
        format!("{} ({})", key.key, others.join(", "))
    };
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, 18))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d((0..n - 1).into_segmented(), 0.0..high)?;
    chart
        .configure_mesh()
        .x_labels(key.values.len() + 1)
        .x_label_formatter(&|v| match v {
            SegmentValue::CenterOf(i) => usize::try_from(*i)
                .ok()
                .and_then(|i| key.values.get(i))
                .map(cell)
                .unwrap_or_default(),
            _ => String::new(),
        })
        .y_label_formatter(&|v| tick_label(*v))
        .y_desc("e_w / achievable floor")
        .axis_desc_style((FONT, 16))
        .label_style((FONT, 14))
        .draw()?;
    let at = |i: i32| SegmentValue::CenterOf(i);
    chart.draw_series(LineSeries::new(
        [(at(0), CONVERGED_RATIO), (at(n - 1), CONVERGED_RATIO)],
        RED.stroke_width(1),
    ))?;
    chart.draw_series(LineSeries::new(
        ratios.iter().filter(|r| r.1.is_finite()).map(|&(i, r)| (at(i), r)),
        BLUE.stroke_width(2),
    ))?;
    chart.draw_series(
        ratios
            .iter()
            .filter(|r| r.1.is_finite())
            .map(|&(i, r)| Circle::new((at(i), r), 5, BLUE.filled())),
    )?;
    Ok(())
}
