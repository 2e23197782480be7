//! Colours and styles: UAV and axis colours, mission-point colours, text-log levels, event
//! marker shapes, and the static `SeriesLines` styles (names, colours, widths) of every plotted
//! series.

use rerun::{Color, RecordingStream};

use super::buffers::Series;
use super::error::RecorderError;
use super::layout::Layout;
use super::records::{EventKind, EventLevel, PointKind, SceneRecord};

/// UAV colours: uav1 red, uav2 blue (as the report's figure 2 starts them), then more.
const UAV_COLORS: [[u8; 3]; 6] = [
    [220, 50, 47],
    [38, 110, 220],
    [40, 170, 80],
    [230, 140, 20],
    [150, 70, 200],
    [20, 170, 170],
];

pub(super) fn uav_color(i: usize) -> Color {
    let [r, g, b] = UAV_COLORS[i % UAV_COLORS.len()];
    Color::from_rgb(r, g, b)
}

pub(super) fn with_alpha(c: Color, alpha: u8) -> Color {
    let [r, g, b, _] = c.to_array();
    Color::from_unmultiplied_rgba(r, g, b, alpha)
}

pub(super) fn uav_color_light(i: usize) -> Color {
    let [r, g, b] = UAV_COLORS[i % UAV_COLORS.len()];
    let lighten = |c: u8| (u16::from(c) + (255 - u16::from(c)) / 2) as u8;
    Color::from_rgb(lighten(r), lighten(g), lighten(b))
}

/// Axis colours x, y, z and their lighter "desired" versions.
const AXIS: [[u8; 3]; 3] = [[214, 39, 40], [44, 160, 44], [31, 119, 180]];
const AXIS_LIGHT: [[u8; 3]; 3] = [[255, 152, 150], [152, 223, 138], [174, 199, 232]];

fn rgb(c: [u8; 3]) -> Color {
    Color::from_rgb(c[0], c[1], c[2])
}

pub(super) fn point_color(kind: PointKind) -> Color {
    match kind {
        PointKind::Home => Color::from_rgb(40, 170, 80),
        PointKind::Pickup => Color::from_rgb(230, 200, 20),
        PointKind::Handover => Color::from_rgb(210, 40, 200),
        PointKind::Drop => Color::from_rgb(38, 110, 220),
        PointKind::Other => Color::from_rgb(200, 200, 200),
    }
}

pub(super) fn text_log_level(level: EventLevel) -> rerun::TextLogLevel {
    rerun::TextLogLevel::from(match level {
        EventLevel::Trace => rerun::TextLogLevel::TRACE,
        EventLevel::Debug => rerun::TextLogLevel::DEBUG,
        EventLevel::Info => rerun::TextLogLevel::INFO,
        EventLevel::Warn => rerun::TextLogLevel::WARN,
        EventLevel::Error => rerun::TextLogLevel::ERROR,
        EventLevel::Critical => rerun::TextLogLevel::CRITICAL,
    })
}

/// Marker shape and colour of an event kind on the plots.
pub(super) fn mark_style(kind: EventKind) -> (rerun::components::MarkerShape, Color) {
    use rerun::components::MarkerShape;
    match kind {
        EventKind::Attach => (MarkerShape::Up, Color::from_rgb(40, 170, 80)),
        EventKind::Release => (MarkerShape::Down, Color::from_rgb(230, 140, 20)),
        EventKind::Hold => (MarkerShape::Square, Color::from_rgb(120, 120, 120)),
        EventKind::Fault => (MarkerShape::Cross, Color::from_rgb(200, 0, 0)),
        EventKind::Contact => (MarkerShape::Asterisk, Color::from_rgb(255, 0, 160)),
        EventKind::Other => (MarkerShape::Circle, Color::from_rgb(200, 200, 200)),
    }
}

/// One UAV's plotted series, for their styles.
#[derive(Debug, Clone, Copy)]
pub(super) struct UavSeries<'a> {
    pub(super) name: &'a str,
    pub(super) position: &'a Series,
    pub(super) errors: &'a Series,
    pub(super) mass: &'a Series,
    pub(super) inputs: &'a Series,
    pub(super) velocity: &'a Series,
    pub(super) acceleration: &'a Series,
    pub(super) yaw: &'a Series,
}

/// Names, colours and widths of one UAV's series.
pub(super) fn style_uav_series(
    rec: &RecordingStream,
    ch: &UavSeries<'_>,
    i: usize,
) -> Result<(), RecorderError> {
    let n = ch.name;
    let axes = ["x (east)", "y (north)", "z (up)"];
    let mut names = Vec::new();
    let mut colors = Vec::new();
    let mut widths = Vec::new();
    for (k, axis) in axes.iter().enumerate() {
        names.push(format!("{n} {axis} desired [m]"));
        colors.push(rgb(AXIS_LIGHT[k]));
        widths.push(3.0);
        names.push(format!("{n} {axis} [m]"));
        colors.push(rgb(AXIS[k]));
        widths.push(1.5);
    }
    ch.position.style(rec, &names, &colors, &widths)?;

    let light: Vec<Color> = AXIS_LIGHT.iter().map(|&c| rgb(c)).collect();
    let dark: Vec<Color> = AXIS.iter().map(|&c| rgb(c)).collect();
    let xyz = ["x", "y", "z"];
    let named = |what: &str, unit: &str| -> Vec<String> {
        xyz.iter()
            .map(|a| format!("{n} {what} {a} [{unit}]"))
            .collect()
    };
    let mut names = named("v_d", "m/s");
    names.extend(named("v", "m/s"));
    let colors: Vec<Color> = light.iter().chain(&dark).copied().collect();
    ch.velocity
        .style(rec, &names, &colors, &[3.0, 3.0, 3.0, 1.5, 1.5, 1.5])?;
    let mut names = named("a_d", "m/s²");
    names.extend(named("a", "m/s²"));
    names.extend(named("e_a", "m/s²"));
    let colors: Vec<Color> = light.iter().chain(&dark).chain(&dark).copied().collect();
    ch.acceleration.style(
        rec,
        &names,
        &colors,
        &[3.0, 3.0, 3.0, 1.5, 1.5, 1.5, 1.5, 1.5, 1.5],
    )?;
    ch.yaw.style(
        rec,
        &[
            format!("{n} ψ_d [rad]"),
            format!("{n} ψ [rad]"),
            format!("{n} e_ψ̇ = ψ̇_d − ψ̇ [rad/s]"),
            format!("{n} e_ψ̈ = ψ̈_d − ψ̈ [rad/s²]"),
        ],
        &[light[2], dark[2], uav_color(i), uav_color(i)],
        &[3.0, 1.5, 1.5, 1.5],
    )?;

    let mut names = Vec::new();
    for (what, unit) in [("e_p", "m"), ("e_v", "m/s")] {
        for axis in ["x", "y", "z"] {
            names.push(format!("{n} {what} {axis} [{unit}]"));
        }
    }
    for angle in ["roll", "pitch", "yaw"] {
        names.push(format!("{n} e_{angle} [rad]"));
    }
    let axis_colors: Vec<Color> = AXIS.iter().map(|&c| rgb(c)).collect();
    let colors: Vec<Color> = axis_colors.iter().cycle().take(9).copied().collect();
    ch.errors.style(rec, &names, &colors, &[1.5; 9])?;
    ch.mass.style(
        rec,
        &[
            format!("{n} true mass [kg]"),
            format!("{n} estimated mass [kg]"),
        ],
        &[uav_color_light(i), uav_color(i)],
        &[3.0, 1.5],
    )?;
    let mut names = vec![format!("{n} u_T [N]")];
    names.extend(["x", "y", "z"].map(|a| format!("{n} τ_b {a} [N m]")));
    let mut colors = vec![uav_color(i)];
    colors.extend(axis_colors.iter().copied());
    ch.inputs.style(rec, &names, &colors, &[1.5; 4])?;
    Ok(())
}

/// Names and colours of the distance of every UAV pair.
pub(super) fn style_distance(
    rec: &RecordingStream,
    series: &Series,
    scene: &SceneRecord,
    layout: &Layout,
) -> Result<(), RecorderError> {
    let names: Vec<String> = layout
        .pairs
        .iter()
        .map(|&(a, b)| format!("{}–{} [m]", scene.uavs[a].name, scene.uavs[b].name))
        .collect();
    let colors: Vec<Color> = (0..layout.pairs.len()).map(uav_color).collect();
    series.style(rec, &names, &colors, &vec![1.5; names.len()])
}

/// Names and colours of every link's latency and dropped messages.
pub(super) fn style_links(
    rec: &RecordingStream,
    latency: &Series,
    dropped: &Series,
    scene: &SceneRecord,
) -> Result<(), RecorderError> {
    let n = scene.links.len();
    let colors: Vec<Color> = (0..n)
        .map(|i| rgb(UAV_COLORS[(i + 2) % UAV_COLORS.len()]))
        .collect();
    let names: Vec<String> = scene
        .links
        .iter()
        .map(|l| format!("{} latency [ms]", l.name))
        .collect();
    latency.style(rec, &names, &colors, &vec![1.5; n])?;
    let names: Vec<String> = scene
        .links
        .iter()
        .map(|l| format!("{} dropped [-]", l.name))
        .collect();
    dropped.style(rec, &names, &colors, &vec![1.5; n])
}
