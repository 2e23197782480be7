//! The sweep's picture (plotters, SVG): for each varied key, the completion rate per bin with
//! its 95 % Wilson interval and the grip error's p50 and p90 per bin; for two or more keys,
//! heat maps of the completion rate and the median grip error over the first two; and the
//! runs by outcome cause. Drawn from the [`SweepTable`] alone, so it shows what the table says.

use std::path::Path;

use anyhow::Context as _;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::report::{Group, HeatMap, SweepTable};

const FONT: &str = "sans-serif";
const ROW_PX: u32 = 340;
const WIDTH_PX: u32 = 1200;
const GREY: RGBColor = RGBColor(225, 225, 225);
const LIGHT: RGBColor = RGBColor(246, 246, 246);
const DARK: RGBColor = RGBColor(40, 40, 40);
const RATE: RGBColor = RGBColor(31, 119, 180);
const P50: RGBColor = RGBColor(44, 160, 44);
const P90: RGBColor = RGBColor(214, 39, 40);

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// Viridis (matplotlib's perceptually uniform map) at `t` in [0, 1], linear between five of
/// its stops: dark purple for low, yellow for high.
fn viridis(t: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |p: f64, q: f64| (p + (q - p) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Writes the picture of `table` to `path`.
pub fn write(table: &SweepTable, path: &Path) -> anyhow::Result<()> {
    let svg = render(table)?;
    std::fs::write(path, svg).with_context(|| format!("writing {}", path.display()))
}

/// The picture of `table`, as SVG text.
pub fn render(table: &SweepTable) -> anyhow::Result<String> {
    let rows = table.by_key.len() + usize::from(table.heat_map.is_some()) + 1;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH_PX, 50 + ROW_PX * rows as u32))
            .into_drawing_area();
        draw(&root, table).map_err(|e| anyhow::anyhow!("drawing the sweep's picture: {e}"))?;
        root.present()
            .map_err(|e| anyhow::anyhow!("drawing the sweep's picture: {e}"))?;
    }
    Ok(svg)
}

type DrawResult = Result<(), Box<dyn std::error::Error>>;

fn draw(root: &Area<'_>, t: &SweepTable) -> DrawResult {
    root.fill(&WHITE)?;
    let overall = match (t.overall.completion_rate, t.overall.completion_ci95) {
        (Some(r), Some([a, b])) => format!(
            "{:.1} % completed (95 % CI {:.1}–{:.1})",
            100.0 * r,
            100.0 * a,
            100.0 * b
        ),
        _ => "no runs".to_owned(),
    };
    let title = format!(
        "sweep {}: {} of {} runs, {overall}",
        t.scenario, t.runs, t.runs_total
    );
    let root = root.titled(&title, (FONT, 22))?;
    let rows = t.by_key.len() + usize::from(t.heat_map.is_some()) + 1;
    let areas = root.split_evenly((rows, 2));
    let mut cells = areas.iter();
    for k in &t.by_key {
        if let (Some(left), Some(right)) = (cells.next(), cells.next()) {
            completion(left, &k.key, &k.bins)?;
            grip_error(right, &k.key, &k.bins)?;
        }
    }
    if let Some(h) = &t.heat_map
        && let (Some(left), Some(right)) = (cells.next(), cells.next())
    {
        heat(
            left,
            h,
            "completion rate",
            |c| c.completion_rate,
            |v| format!("{:.0} %", 100.0 * v),
            (0.0, 1.0),
        )?;
        heat(
            right,
            h,
            "median grip error [m]",
            |c| c.grip_error_p50_m,
            |v| format!("{v:.3}"),
            (0.0, max_grip(h)),
        )?;
    }
    if let Some(left) = cells.next() {
        causes(left, &t.by_cause)?;
    }
    Ok(())
}

/// The discrete axis of `n` categories: plotters' integer ranges include their end, so
/// `0..n - 1` has the `n` segments 0, …, n − 1.
fn segments(n: usize) -> std::ops::Range<usize> {
    0..n.saturating_sub(1)
}

fn label_of(labels: &[String]) -> impl Fn(&SegmentValue<usize>) -> String + '_ {
    move |v| match v {
        SegmentValue::CenterOf(i) => labels.get(*i).cloned().unwrap_or_default(),
        _ => String::new(),
    }
}

fn completion(area: &Area<'_>, key: &str, bins: &[Group]) -> DrawResult {
    let labels: Vec<String> = bins
        .iter()
        .map(|g| format!("{} (n={})", g.label, g.runs))
        .collect();
    let n = labels.len().max(1);
    let mut chart = ChartBuilder::on(area)
        .caption(format!("completion rate by {key}"), (FONT, 16))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(segments(n).into_segmented(), 0.0f64..1.0f64)?;
    let fmt = label_of(&labels);
    chart
        .configure_mesh()
        .disable_x_mesh()
        .light_line_style(LIGHT)
        .x_labels(n)
        .x_label_formatter(&fmt)
        .y_label_formatter(&|v| format!("{:.0} %", 100.0 * v))
        .x_desc(key)
        .y_desc("completed (95 % Wilson CI)")
        .draw()?;
    chart.draw_series(bins.iter().enumerate().filter_map(|(i, g)| {
        let [lo, hi] = g.completion_ci95?;
        Some(ErrorBar::new_vertical(
            SegmentValue::CenterOf(i),
            lo,
            g.completion_rate?,
            hi,
            RATE.stroke_width(2),
            12,
        ))
    }))?;
    chart.draw_series(bins.iter().enumerate().filter_map(|(i, g)| {
        Some(Circle::new(
            (SegmentValue::CenterOf(i), g.completion_rate?),
            5,
            RATE.filled(),
        ))
    }))?;
    Ok(())
}

fn grip_error(area: &Area<'_>, key: &str, bins: &[Group]) -> DrawResult {
    let labels: Vec<String> = bins.iter().map(|g| g.label.clone()).collect();
    let n = labels.len().max(1);
    let top = bins
        .iter()
        .filter_map(|g| g.grip_error_m.p90)
        .fold(0.0f64, f64::max);
    let top = if top > 0.0 { top * 1.15 } else { 1.0 };
    let mut chart = ChartBuilder::on(area)
        .caption(format!("handover (grip) error by {key}"), (FONT, 16))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(segments(n).into_segmented(), 0.0f64..top)?;
    let fmt = label_of(&labels);
    chart
        .configure_mesh()
        .disable_x_mesh()
        .light_line_style(LIGHT)
        .x_labels(n)
        .x_label_formatter(&fmt)
        .x_desc(key)
        .y_desc("grip error [m]")
        .draw()?;
    for (name, colour, pick) in [
        (
            "p50",
            P50,
            (|g: &Group| g.grip_error_m.p50) as fn(&Group) -> Option<f64>,
        ),
        ("p90", P90, |g: &Group| g.grip_error_m.p90),
    ] {
        let points: Vec<(SegmentValue<usize>, f64)> = bins
            .iter()
            .enumerate()
            .filter_map(|(i, g)| Some((SegmentValue::CenterOf(i), pick(g)?)))
            .collect();
        chart
            .draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))?
            .label(name)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
        chart.draw_series(
            points
                .into_iter()
                .map(|p| Circle::new(p, 4, colour.filled())),
        )?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.8))
        .border_style(DARK)
        .draw()?;
    Ok(())
}

/// The largest median grip error of the heat map's cells (the colour scale's top; the scale
/// starts at 0 so that equal errors look equal).
fn max_grip(h: &HeatMap) -> f64 {
    let top = h
        .cells
        .iter()
        .flatten()
        .filter_map(|c| c.grip_error_p50_m)
        .fold(0.0f64, f64::max);
    if top > 0.0 { top } else { 1.0 }
}

fn heat(
    area: &Area<'_>,
    h: &HeatMap,
    what: &str,
    value: impl Fn(&super::report::Cell) -> Option<f64>,
    text: impl Fn(f64) -> String,
    (lo, hi): (f64, f64),
) -> DrawResult {
    let (nx, ny) = (h.x_bins.len().max(1), h.y_bins.len().max(1));
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!(
                "{what}: {} × {} (colour: {} purple to {} yellow)",
                h.x_key,
                h.y_key,
                text(lo),
                text(hi)
            ),
            (FONT, 14),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(100)
        .build_cartesian_2d(segments(nx).into_segmented(), segments(ny).into_segmented())?;
    let fx = label_of(&h.x_bins);
    let fy = label_of(&h.y_bins);
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(nx)
        .y_labels(ny)
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .x_desc(h.x_key.as_str())
        .y_desc(h.y_key.as_str())
        .draw()?;
    for (y, row) in h.cells.iter().enumerate() {
        for (x, cell) in row.iter().enumerate() {
            let v = value(cell);
            let fill = match v {
                Some(v) => viridis((v - lo) / (hi - lo)),
                None => GREY,
            };
            chart.draw_series(std::iter::once(Rectangle::new(
                [
                    (SegmentValue::Exact(x), SegmentValue::Exact(y)),
                    (SegmentValue::Exact(x + 1), SegmentValue::Exact(y + 1)),
                ],
                fill.filled(),
            )))?;
            let label = match v {
                Some(v) => format!("{} (n={})", text(v), cell.runs),
                None => format!("- (n={})", cell.runs),
            };
            // Light text on the dark half of viridis, dark on the light half.
            let light = v.is_some_and(|v| (v - lo) / (hi - lo) < 0.6);
            let colour = if light { WHITE } else { DARK };
            chart.draw_series(std::iter::once(Text::new(
                label,
                (SegmentValue::CenterOf(x), SegmentValue::CenterOf(y)),
                (FONT, 12)
                    .into_font()
                    .color(&colour)
                    .pos(Pos::new(HPos::Center, VPos::Center)),
            )))?;
        }
    }
    Ok(())
}

fn causes(area: &Area<'_>, groups: &[Group]) -> DrawResult {
    let labels: Vec<String> = groups.iter().map(|g| g.label.clone()).collect();
    let n = labels.len().max(1);
    let top = groups.iter().map(|g| g.runs).max().unwrap_or(0).max(1);
    let mut chart = ChartBuilder::on(area)
        .caption("runs by outcome cause", (FONT, 16))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(segments(n).into_segmented(), 0u64..top + top / 10 + 1)?;
    let fmt = label_of(&labels);
    chart
        .configure_mesh()
        .disable_x_mesh()
        .light_line_style(LIGHT)
        .x_labels(n)
        .x_label_formatter(&fmt)
        .y_desc("runs")
        .draw()?;
    chart.draw_series(groups.iter().enumerate().map(|(i, g)| {
        let colour = if g.label == "delivered" { RATE } else { P90 };
        let mut bar = Rectangle::new(
            [
                (SegmentValue::Exact(i), 0),
                (SegmentValue::Exact(i + 1), g.runs),
            ],
            colour.filled(),
        );
        bar.set_margin(0, 0, 12, 12);
        bar
    }))?;
    Ok(())
}
