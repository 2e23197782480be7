//! The scaling picture (plotters, SVG): time per leg and time per iteration against the number
//! of obstacles, skyrelay and OMPL, one line per planner and side, both axes logarithmic; a
//! dashed line through skyrelay's RRT-Connect point at 100 obstacles shows what linear growth
//! would be. Drawn from the bench's own measured rows.

use plotters::prelude::*;

/// One measured point: a planner on one side at one obstacle count.
#[derive(Debug, Clone)]
pub struct Point {
    /// Obstacles in the scene.
    pub obstacles: usize,
    /// "skyrelay RRT-Connect", "OMPL RRT", ...
    pub series: String,
    /// Median over seeds of the time over the scene's legs divided by the legs [ms].
    pub ms_per_leg: f64,
    /// Median over seeds of the time over the legs divided by the iterations [µs].
    pub us_per_iteration: f64,
}

const COLOURS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
];

type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// The picture as SVG text; `title` goes on top.
pub fn render(points: &[Point], title: &str) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1200, 480)).into_drawing_area();
        draw(&root, points, title).map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

fn draw(
    root: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    points: &[Point],
    title: &str,
) -> DrawResult {
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 18))?;
    let (left, right) = root.split_horizontally(600);
    let mut names: Vec<String> = points.iter().map(|p| p.series.clone()).collect();
    names.sort();
    names.dedup();
    let n_lo = points.iter().map(|p| p.obstacles).min().unwrap_or(10) as f64;
    let n_hi = points.iter().map(|p| p.obstacles).max().unwrap_or(1000) as f64;
    type Pick = fn(&Point) -> f64;
    let panels: [(&DrawingArea<_, _>, &str, Pick); 2] = [
        (&left, "time per leg [ms]", |p| p.ms_per_leg),
        (&right, "time per iteration [µs]", |p| p.us_per_iteration),
    ];
    for (area, label, pick) in panels {
        let values: Vec<f64> = points.iter().map(pick).filter(|v| *v > 0.0).collect();
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min) * 0.7;
        let hi = values.iter().copied().fold(0.0, f64::max) * 1.5;
        let mut chart = ChartBuilder::on(area)
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d((n_lo * 0.8..n_hi * 1.25).log_scale(), (lo..hi).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("obstacles")
            .y_desc(label)
            .draw()?;
        for (k, name) in names.iter().enumerate() {
            let colour = COLOURS[k % COLOURS.len()];
            let mut line: Vec<(f64, f64)> = points
                .iter()
                .filter(|p| &p.series == name && pick(p) > 0.0)
                .map(|p| (p.obstacles as f64, pick(p)))
                .collect();
            line.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart
                .draw_series(LineSeries::new(line.clone(), colour.stroke_width(2)))?
                .label(name.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
            chart.draw_series(
                line.iter()
                    .map(|&(x, y)| Circle::new((x, y), 3, colour.filled())),
            )?;
        }
        // Linear growth through skyrelay RRT-Connect's point at 100 obstacles (if measured).
        if let Some(p) = points
            .iter()
            .find(|p| p.obstacles == 100 && p.series == "skyrelay RRT-Connect")
        {
            let v = pick(p);
            let guide: Vec<(f64, f64)> = [100.0, n_hi]
                .into_iter()
                .map(|n| (n, v * n / 100.0))
                .filter(|&(_, y)| y < hi)
                .collect();
            chart
                .draw_series(DashedLineSeries::new(guide, 6, 4, BLACK.stroke_width(1)))?
                .label("linear growth from 100")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
    }
    Ok(())
}

/// One panel of lines on log-log axes (the query costs of `query_scaling`): `series` as
/// (name, dashed, points (x, y)).
pub fn render_lines(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[(String, bool, Vec<(f64, f64)>)],
) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 480)).into_drawing_area();
        draw_lines(&root, title, x_label, y_label, series).map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

fn draw_lines(
    root: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[(String, bool, Vec<(f64, f64)>)],
) -> DrawResult {
    root.fill(&WHITE)?;
    let all = series.iter().flat_map(|s| s.2.iter().copied());
    let (x_lo, x_hi, y_lo, y_hi) = all.fold(
        (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64),
        |(a, b, c, d), (x, y)| (a.min(x), b.max(x), c.min(y), d.max(y)),
    );
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 16))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(
            (x_lo * 0.8..x_hi * 1.25).log_scale(),
            (y_lo * 0.7..y_hi * 1.5).log_scale(),
        )?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .draw()?;
    for (k, (name, dashed, points)) in series.iter().enumerate() {
        // A solid line and its dashed reference share a colour; the growth guide is black.
        let colour = if name.starts_with("linear") {
            BLACK
        } else {
            COLOURS[(k / 2) % COLOURS.len()]
        };
        if *dashed {
            chart
                .draw_series(DashedLineSeries::new(
                    points.clone(),
                    6,
                    4,
                    colour.stroke_width(2),
                ))?
                .label(name.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
        } else {
            chart
                .draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))?
                .label(name.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
        }
        chart.draw_series(
            points
                .iter()
                .map(|&(x, y)| Circle::new((x, y), 3, colour.filled())),
        )?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}
