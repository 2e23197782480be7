//! Colours and styles: UAV and axis colours, mission-point colours, text-log levels, event
//! marker shapes, and the static `SeriesLines` styles (names, colours, widths) of every plotted
//! series.

use rerun::{Color, RecordingStream};

use super::RecorderError;
use super::buffers::Series;
use super::columns::UavChannels;
use super::layout::{
    ACCELERATION, ERRORS, INPUTS, Layout, MASS, POSITION, PlotPart, VELOCITY, YAW,
};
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

/// Names, colours and widths of series, in entity order.
#[derive(Default)]
struct Styles {
    names: Vec<String>,
    colors: Vec<Color>,
    widths: Vec<f32>,
}

impl Styles {
    fn push(&mut self, name: String, color: Color, width: f32) {
        self.names.push(name);
        self.colors.push(color);
        self.widths.push(width);
    }

    /// Appends one part, checking that it lands where [`layout`](super::layout) says.
    fn part(&mut self, part: PlotPart, series: impl IntoIterator<Item = (String, Color, f32)>) {
        debug_assert_eq!(self.names.len(), part.start, "{}", part.name);
        for (name, color, width) in series {
            self.push(name, color, width);
        }
        debug_assert_eq!(self.names.len(), part.start + part.width, "{}", part.name);
    }

    fn send(&self, rec: &RecordingStream, series: &Series) -> Result<(), RecorderError> {
        series.style(rec, &self.names, &self.colors, &self.widths)
    }
}

/// Names, colours and widths of one UAV's series.
pub(super) fn style_uav_series(
    rec: &RecordingStream,
    ch: &UavChannels,
    i: usize,
) -> Result<(), RecorderError> {
    let n = &ch.name;
    let light: Vec<Color> = AXIS_LIGHT.iter().map(|&c| rgb(c)).collect();
    let dark: Vec<Color> = AXIS.iter().map(|&c| rgb(c)).collect();
    let xyz = ["x", "y", "z"];
    // Desired thick and light, actual thin and dark, per axis.
    let vector = |what: &str, unit: &str, color: &[Color], width: f32| {
        xyz.iter()
            .zip(color.to_vec())
            .map(move |(a, c)| (format!("{n} {what} {a} [{unit}]"), c, width))
            .collect::<Vec<_>>()
    };

    let mut frame = Styles::default();
    let axes = ["x (east)", "y (north)", "z (up)"];
    frame.part(
        POSITION,
        axes.iter().enumerate().flat_map(|(k, axis)| {
            [
                (format!("{n} {axis} desired [m]"), light[k], 3.0),
                (format!("{n} {axis} [m]"), dark[k], 1.5),
            ]
        }),
    );
    let mut errors = vector("e_p", "m", &dark, 1.5);
    errors.extend(vector("e_v", "m/s", &dark, 1.5));
    errors.extend(
        ["roll", "pitch", "yaw"]
            .iter()
            .zip(dark.clone())
            .map(|(angle, c)| (format!("{n} e_{angle} [rad]"), c, 1.5)),
    );
    frame.part(ERRORS, errors);
    frame.part(
        MASS,
        [
            (format!("{n} true mass [kg]"), uav_color_light(i), 3.0),
            (format!("{n} estimated mass [kg]"), uav_color(i), 1.5),
        ],
    );
    let mut inputs = vec![(format!("{n} u_T [N]"), uav_color(i), 1.5)];
    inputs.extend(vector("τ_b", "N m", &dark, 1.5));
    frame.part(INPUTS, inputs);
    let mut velocity = vector("v_d", "m/s", &light, 3.0);
    velocity.extend(vector("v", "m/s", &dark, 1.5));
    frame.part(VELOCITY, velocity);
    frame.send(rec, &ch.frame)?;

    let mut differenced = Styles::default();
    let mut acceleration = vector("a_d", "m/s²", &light, 3.0);
    acceleration.extend(vector("a", "m/s²", &dark, 1.5));
    acceleration.extend(vector("e_a", "m/s²", &dark, 1.5));
    differenced.part(ACCELERATION, acceleration);
    differenced.part(
        YAW,
        [
            (format!("{n} ψ_d [rad]"), light[2], 3.0),
            (format!("{n} ψ [rad]"), dark[2], 1.5),
            (format!("{n} e_ψ̇ = ψ̇_d − ψ̇ [rad/s]"), uav_color(i), 1.5),
            (format!("{n} e_ψ̈ = ψ̈_d − ψ̈ [rad/s²]"), uav_color(i), 1.5),
        ],
    );
    differenced.send(rec, &ch.differenced)?;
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
