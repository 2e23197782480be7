//! Rerun recordings of a run: the 3D scene, the report's time series and the event log.
//!
//! ```text
//! runtime ──SceneRecord──▶ Recorder::start(sink, scene, options)   static scene + blueprint
//!         ──PlanRecord───▶ record_plan     (one row, at the plan's time)
//!         ──FrameRecord──▶ record_frame    (buffered; sent in columns every N frames)
//!         ──EventRecord──▶ record_event    (buffered; sent with the frames)
//!         ───────────────▶ finish          (sends what is left, flushes the sink)
//! ```
//!
//! * **Nothing recorded, nothing paid**: with [`RecordSink::None`] the recorder holds no stream
//!   and every call returns at once; callers should also skip building a [`FrameRecord`] when
//!   [`Recorder::is_enabled`] is false.
//! * **Timelines**: `sim_time` (a duration) and `step` (a sequence), both taken from the
//!   records. The wall-clock `log_time` timeline is switched off, so two runs with the same
//!   seed give the same recording content. The recording id is
//!   `<scenario>-seed<seed>-<input fingerprint>` ([`recording_id`]): any change of the input
//!   gives a recording of its own in a running viewer. Static data goes out as chunks too
//!   (never as batched rows), so two runs send the same chunks in the same order
//!   (`rerun rrd compare` agrees).
//! * **A viewer that goes away** costs the live view only: its sink stops sending, the run, the
//!   summary and a `--save` file go on, and [`Recorder::finish`] says from when the view lacks
//!   data ([`RecordingReport`]).
//! * **Columns, not rows**: everything temporal goes through `send_columns`, which ignores
//!   Rerun's per-thread time (see `tech-facts` §5.3) and costs one chunk per entity per batch
//!   instead of one `log` call per scalar per frame.
//! * **Display frame**: ENU (x east, y north, z up), as the scenario files and the report's
//!   figures; positions, velocities and their errors are plotted in ENU too (`x` = east). Attitude
//!   angles and torques stay as the core computes them (roll-pitch-yaw of the NED/FRD model,
//!   torques about body FRD axes). UAV bodies are drawn at true size (rotor tips on the
//!   clearance sphere; [`RecorderOptions::uav_draw_scale`] can enlarge them).
//! * **Event tabs**: [`Recorder::finish`] sends the blueprint again with one tab per pickup and
//!   per handover, zoomed on a window around it (a `--save`-only file gets it once, at the end).
//! * **Derived data**: the distance between every pair of UAVs is computed here from the frame
//!   positions; phase changes in [`UavSample::phase`] become `INFO` events from that UAV.
//!
//! The entity tree is documented in [`layout`].

mod blueprint;
mod buffers;
mod display;
pub mod layout;
pub mod records;
mod scene;
mod sink;
pub mod synthetic;

use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use rerun::{
    Boxes3D, Color, LineStrips3D, Points3D, RecordingStream, Scalars, TextLog, Transform3D,
};

pub use blueprint::{
    EventTab, blueprint_plots, default_blueprint, send_blueprint, whole_run, window,
};
pub use layout::Layout;
pub use records::{
    ContactRecord, EventKind, EventLevel, EventRecord, FrameRecord, HandoverZoneRecord, LinkInfo,
    LinkSample, MovingObstacleRecord, NamedPoint, ObstacleRecord, PayloadSample, PlanRecord,
    PointKind, SceneRecord, ShapeRecord, UavInfo, UavSample,
};
pub use sink::{
    APPLICATION_ID, DEFAULT_CONNECT_URL, RERUN_VERSION, RecordSink, RecorderError,
    VIEWER_INSTALL_COMMAND, fnv1a64, recording_id,
};

use buffers::{Series, TimedRows, Trail, send_row, send_static, step_i64, time_columns};
use display::{attitude_quaternion, enu, enu_f64};
use scene::log_static_scene;

/// Name of the simulated-time timeline (a duration).
pub const SIM_TIME: &str = "sim_time";
/// Name of the step-counter timeline (a sequence).
pub const STEP: &str = "step";

/// How the recorder behaves; [`Default`] suits a 20–50 Hz recording.
#[derive(Debug, Clone, PartialEq)]
pub struct RecorderOptions {
    /// Draw the RRT tree edges of each plan (`--record-tree`).
    pub record_tree: bool,
    /// Send the buffered columns every this many frames (and at [`Recorder::finish`]).
    /// Larger batches make fewer, bigger chunks; a live viewer updates once per batch.
    pub flush_every_frames: usize,
    /// Trail sampling period [s] (sim time).
    pub trail_sample_period_s: f64,
    /// Points per closed trail segment; each closed segment is one small entity, so the trail
    /// costs O(length) in the file instead of O(length²) for one growing line.
    pub trail_segment_points: usize,
    /// UAV bodies are drawn this many times their true size [-].
    pub uav_draw_scale: f64,
    /// Which tab the viewer opens on, and where its 3D camera looks (`--open-on`).
    pub open_on: OpenOn,
}

/// The tab a recording opens on (`--open-on overview|pickup|handoverN`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OpenOn {
    /// The overview, the camera on the whole mission.
    #[default]
    Overview,
    /// The first pickup's tab, the camera close to the pickup point.
    Pickup,
    /// Handover `n` (1-based)'s tab, the camera close to its handover point.
    Handover(usize),
}

impl std::str::FromStr for OpenOn {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || format!("expected overview, pickup or handover<N> (N = 1, 2, …), got {s:?}");
        match s {
            "overview" => Ok(Self::Overview),
            "pickup" => Ok(Self::Pickup),
            _ => match s.strip_prefix("handover").map(str::parse::<usize>) {
                Some(Ok(n)) if n >= 1 => Ok(Self::Handover(n)),
                _ => Err(bad()),
            },
        }
    }
}

impl Default for RecorderOptions {
    fn default() -> Self {
        Self {
            record_tree: false,
            flush_every_frames: 1000,
            trail_sample_period_s: 0.2,
            trail_segment_points: 25,
            uav_draw_scale: 1.0,
            open_on: OpenOn::Overview,
        }
    }
}

/// What [`Recorder::finish`] has to report beyond success.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RecordingReport {
    /// The live viewer went away; the live view lacks the data after about this simulated time
    /// [s] (the last frame sent before the loss was noticed). `None`: no live viewer, or it
    /// stayed to the end.
    pub viewer_lost_after_s: Option<f64>,
}

/// Writes a run to Rerun; see the [module docs](self).
#[derive(Debug, Default)]
pub struct Recorder {
    active: Option<Box<Active>>,
}

impl Recorder {
    /// A recorder that records nothing.
    pub fn disabled() -> Self {
        Self { active: None }
    }

    /// Opens `sink`, sends the default blueprint and logs the static scene.
    ///
    /// For [`RecordSink::None`] this returns [`Recorder::disabled`] without touching Rerun.
    pub fn start(
        sink: &RecordSink,
        scene: &SceneRecord,
        options: RecorderOptions,
    ) -> Result<Self, RecorderError> {
        validate_scene(scene, &options)?;
        let id = recording_id(&scene.scenario, scene.seed, scene.input_fingerprint);
        let Some(open) = sink::open_stream(sink, &id)? else {
            return Ok(Self::disabled());
        };
        let layout = Layout::new(scene);
        // The layout from the start (a live viewer, a recording cut short); the event tabs
        // come at the end.
        send_blueprint(scene, &[], &open.rec)?;
        let mut active = Active::new(open.rec, scene, layout, options)?;
        active.viewer_lost = open.viewer_lost;
        Ok(Self {
            active: Some(Box::new(active)),
        })
    }

    /// Whether anything is recorded. Skip building records when this is false.
    pub fn is_enabled(&self) -> bool {
        self.active.is_some()
    }

    /// The underlying stream, if recording (e.g. to log extra entities).
    pub fn stream(&self) -> Option<&RecordingStream> {
        self.active.as_ref().map(|a| &a.rec)
    }

    /// Logs a planned path and its smoothed trajectory, visible from `plan.time_s` on.
    pub fn record_plan(&mut self, plan: &PlanRecord) -> Result<(), RecorderError> {
        match self.active.as_mut() {
            Some(active) => active.record_plan(plan),
            None => Ok(()),
        }
    }

    /// Buffers one frame; every [`RecorderOptions::flush_every_frames`] frames the buffers are
    /// sent as columns.
    pub fn record_frame(&mut self, frame: &FrameRecord) -> Result<(), RecorderError> {
        match self.active.as_mut() {
            Some(active) => active.record_frame(frame),
            None => Ok(()),
        }
    }

    /// Buffers one event for the text log.
    ///
    /// Info and above go to `events/<source>` (the story), debug and trace to
    /// `details/<source>`; the text starts with the source. An event of a UAV with a
    /// [`EventKind`] other than `Other` also puts a marker on that UAV's plots.
    pub fn record_event(&mut self, event: &EventRecord) -> Result<(), RecorderError> {
        match self.active.as_mut() {
            Some(active) => {
                active.record_event(event);
                Ok(())
            }
            None => Ok(()),
        }
    }

    /// Draws a contact marker in the scene and logs the contact as an event (with markers).
    pub fn record_contact(
        &mut self,
        contact: &ContactRecord,
        event: &EventRecord,
    ) -> Result<(), RecorderError> {
        match self.active.as_mut() {
            Some(active) => active.record_contact(contact, event),
            None => Ok(()),
        }
    }

    /// Sends everything buffered so far (a live viewer then shows it).
    pub fn flush(&mut self) -> Result<(), RecorderError> {
        match self.active.as_mut() {
            Some(active) => active.flush(),
            None => Ok(()),
        }
    }

    /// Sends what is left, closes the trails, sends the blueprint with the event tabs and
    /// waits until the sinks have written everything. A live viewer that went away is not an
    /// error: the report says from when its view lacks data.
    pub fn finish(mut self) -> Result<RecordingReport, RecorderError> {
        match self.active.take() {
            Some(mut active) => {
                active.close_trails();
                active.flush()?;
                let tabs = active.opened_on(active.event_tabs());
                send_blueprint(&active.scene, &tabs, &active.rec)?;
                active.rec.flush_blocking()?;
                active.note_viewer_loss();
                Ok(RecordingReport {
                    viewer_lost_after_s: active.viewer_lost_at,
                })
            }
            None => Ok(RecordingReport::default()),
        }
    }
}

impl Drop for Recorder {
    /// A recorder dropped without [`Recorder::finish`] (an early `?` in the runtime) still sends
    /// its buffers, so the recording shows what happened up to the error.
    fn drop(&mut self) {
        if let Some(active) = self.active.as_mut() {
            active.close_trails();
            if let Err(err) = active.flush() {
                tracing::warn!(%err, "recorder dropped; could not send the last frames");
            }
        }
    }
}

fn validate_scene(scene: &SceneRecord, options: &RecorderOptions) -> Result<(), RecorderError> {
    let bad = |field, problem: &str| {
        Err(RecorderError::Input {
            field,
            problem: problem.to_owned(),
        })
    };
    if options.flush_every_frames == 0 {
        return bad("options.flush_every_frames", "must be at least 1");
    }
    if options.trail_segment_points < 2 {
        return bad("options.trail_segment_points", "must be at least 2");
    }
    if !options.trail_sample_period_s.is_finite() || options.trail_sample_period_s <= 0.0 {
        return bad(
            "options.trail_sample_period_s",
            "must be a positive number of seconds",
        );
    }
    if !options.uav_draw_scale.is_finite() || options.uav_draw_scale <= 0.0 {
        return bad("options.uav_draw_scale", "must be positive");
    }
    if let Some(uav) = scene
        .uavs
        .iter()
        .find(|u| !u.arm_length_m.is_finite() || u.arm_length_m <= 0.0)
    {
        return bad(
            "scene.uavs.arm_length_m",
            &format!("{}: must be positive, got {}", uav.name, uav.arm_length_m),
        );
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Colours and styles.

/// UAV colours: uav1 red, uav2 blue (as the report's figure 2 starts them), then more.
const UAV_COLORS: [[u8; 3]; 6] = [
    [220, 50, 47],
    [38, 110, 220],
    [40, 170, 80],
    [230, 140, 20],
    [150, 70, 200],
    [20, 170, 170],
];

fn uav_color(i: usize) -> Color {
    let [r, g, b] = UAV_COLORS[i % UAV_COLORS.len()];
    Color::from_rgb(r, g, b)
}

fn with_alpha(c: Color, alpha: u8) -> Color {
    let [r, g, b, _] = c.to_array();
    Color::from_unmultiplied_rgba(r, g, b, alpha)
}

fn uav_color_light(i: usize) -> Color {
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

fn point_color(kind: PointKind) -> Color {
    match kind {
        PointKind::Home => Color::from_rgb(40, 170, 80),
        PointKind::Pickup => Color::from_rgb(230, 200, 20),
        PointKind::Handover => Color::from_rgb(210, 40, 200),
        PointKind::Drop => Color::from_rgb(38, 110, 220),
        PointKind::Other => Color::from_rgb(200, 200, 200),
    }
}

fn text_log_level(level: EventLevel) -> rerun::TextLogLevel {
    rerun::TextLogLevel::from(match level {
        EventLevel::Trace => rerun::TextLogLevel::TRACE,
        EventLevel::Debug => rerun::TextLogLevel::DEBUG,
        EventLevel::Info => rerun::TextLogLevel::INFO,
        EventLevel::Warn => rerun::TextLogLevel::WARN,
        EventLevel::Error => rerun::TextLogLevel::ERROR,
        EventLevel::Critical => rerun::TextLogLevel::CRITICAL,
    })
}

/// Per-UAV buffers.
#[derive(Debug)]
struct UavChannels {
    name: String,
    pose_path: String,
    translations: Vec<[f32; 3]>,
    rotations: Vec<rerun::Quaternion>,
    /// Desired and actual x, y, z (ENU) [m].
    position: Series,
    /// Position [m], velocity [m/s] (ENU) and attitude [rad] errors.
    errors: Series,
    /// True and estimated total mass [kg].
    mass: Series,
    /// Thrust u_T [N] and body torques τ_b [N m].
    inputs: Series,
    /// Desired and actual velocity (ENU) [m/s].
    velocity: Series,
    /// Desired and actual acceleration and their difference (ENU) [m/s²]; sparse (the actual
    /// acceleration is the backward difference of the velocity between two frames).
    acceleration: Series,
    /// ψ_d, ψ [rad], yaw-rate error [rad/s], yaw-acceleration error [rad/s²]; sparse (ψ̈ is the
    /// backward difference of ψ̇ between two frames).
    yaw: Series,
    /// Time [s], velocity (ENU) [m/s] and yaw rate [rad/s] of the previous frame.
    previous: Option<(f64, [f64; 3], f64)>,
    /// The value each marked plot shows now: z up [m], e_p z [m], estimated mass [kg], u_T [N].
    mark_values: [f64; 4],
    trail: Trail,
    phase: Option<String>,
    holds_payload: Option<bool>,
    labels: TimedRows<String>,
}

/// The payload's buffers.
#[derive(Debug)]
struct PayloadChannels {
    translations: Vec<[f32; 3]>,
    trail: Trail,
    holder: Option<Option<usize>>,
    labels: TimedRows<String>,
}

#[derive(Debug)]
struct EventBuffer {
    rows: TimedRows<(rerun::TextLogLevel, String)>,
}

/// The markers of one kind on one plot of one UAV.
#[derive(Debug, Default)]
struct MarkBuffer {
    styled: bool,
    kind: EventKind,
    rows: TimedRows<f64>,
}

fn mark_style(kind: EventKind) -> (rerun::components::MarkerShape, Color) {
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

/// The recorder's state while recording.
#[derive(Debug)]
struct Active {
    rec: RecordingStream,
    scene: SceneRecord,
    /// Raised by the live viewer's sink when the viewer went away.
    viewer_lost: Option<Arc<AtomicBool>>,
    /// Time of the last frame sent before the loss was noticed [s].
    viewer_lost_at: Option<f64>,
    /// Markers per entity path.
    marks: BTreeMap<String, MarkBuffer>,
    /// Attach and release times of each UAV [s], for the event tabs.
    attaches: Vec<Vec<f64>>,
    releases: Vec<Vec<f64>>,
    contacts: usize,
    options: RecorderOptions,
    layout: Layout,
    steps: Vec<i64>,
    times: Vec<f64>,
    uavs: Vec<UavChannels>,
    movers: Vec<Vec<[f32; 3]>>,
    /// Latency of every link [ms], one series per link.
    latency: Option<Series>,
    /// Dropped messages of every link, one series per link.
    dropped: Option<Series>,
    /// Distance of every UAV pair [m], one series per pair.
    distance: Option<Series>,
    payload: Option<PayloadChannels>,
    events: BTreeMap<String, EventBuffer>,
    /// Frames recorded so far.
    frames: u64,
    /// Time of the newest frame [s].
    last_time_s: f64,
    /// Time of the newest frame sent to the sinks [s].
    flushed_until_s: f64,
}

impl Active {
    fn new(
        rec: RecordingStream,
        scene: &SceneRecord,
        layout: Layout,
        options: RecorderOptions,
    ) -> Result<Self, RecorderError> {
        log_static_scene(&rec, scene, &layout, &options)?;

        let mut uavs = Vec::with_capacity(scene.uavs.len());
        for (i, info) in scene.uavs.iter().enumerate() {
            let ch = UavChannels {
                name: info.name.clone(),
                pose_path: layout.uav(i),
                translations: Vec::new(),
                rotations: Vec::new(),
                position: Series::new(layout.uav_plot(i, "position"), 6),
                errors: Series::new(layout.uav_plot(i, "errors"), 9),
                mass: Series::new(layout.uav_plot(i, "mass"), 2),
                inputs: Series::new(layout.uav_plot(i, "inputs"), 4),
                velocity: Series::new(layout.uav_plot(i, "velocity"), 6),
                acceleration: Series::sparse(layout.uav_plot(i, "acceleration"), 9),
                yaw: Series::sparse(layout.uav_plot(i, "yaw"), 4),
                previous: None,
                mark_values: [0.0; 4],
                trail: Trail::new(layout.trail(i), uav_color(i), 2.5),
                phase: None,
                holds_payload: None,
                labels: TimedRows::default(),
            };
            style_uav_series(&rec, &ch, i)?;
            uavs.push(ch);
        }

        let distance = if layout.pairs.is_empty() {
            None
        } else {
            let series = Series::new(layout.distance(), layout.pairs.len());
            let names: Vec<String> = layout
                .pairs
                .iter()
                .map(|&(a, b)| format!("{}–{} [m]", scene.uavs[a].name, scene.uavs[b].name))
                .collect();
            let colors: Vec<Color> = (0..layout.pairs.len()).map(uav_color).collect();
            series.style(&rec, &names, &colors, &vec![1.5; names.len()])?;
            Some(series)
        };

        let (latency, dropped) = if scene.links.is_empty() {
            (None, None)
        } else {
            let n = scene.links.len();
            let colors: Vec<Color> = (0..n)
                .map(|i| rgb(UAV_COLORS[(i + 2) % UAV_COLORS.len()]))
                .collect();
            let latency = Series::sparse(layout.link_plot("latency"), n);
            let names: Vec<String> = scene
                .links
                .iter()
                .map(|l| format!("{} latency [ms]", l.name))
                .collect();
            latency.style(&rec, &names, &colors, &vec![1.5; n])?;
            let dropped = Series::new(layout.link_plot("dropped"), n);
            let names: Vec<String> = scene
                .links
                .iter()
                .map(|l| format!("{} dropped [-]", l.name))
                .collect();
            dropped.style(&rec, &names, &colors, &vec![1.5; n])?;
            (Some(latency), Some(dropped))
        };

        let payload = scene.payload_half_extents_m.map(|_| PayloadChannels {
            translations: Vec::new(),
            trail: Trail::new(layout.payload_trail(), Color::from_rgb(240, 150, 30), 1.5),
            holder: None,
            labels: TimedRows::default(),
        });

        let n = scene.uavs.len();
        Ok(Self {
            rec,
            scene: scene.clone(),
            viewer_lost: None,
            viewer_lost_at: None,
            marks: BTreeMap::new(),
            attaches: vec![Vec::new(); n],
            releases: vec![Vec::new(); n],
            contacts: 0,
            layout,
            steps: Vec::new(),
            times: Vec::new(),
            uavs,
            movers: vec![Vec::new(); scene.moving_obstacles.len()],
            latency,
            dropped,
            distance,
            payload,
            events: BTreeMap::new(),
            frames: 0,
            last_time_s: 0.0,
            flushed_until_s: 0.0,
            options,
        })
    }

    fn record_plan(&mut self, plan: &PlanRecord) -> Result<(), RecorderError> {
        if plan.uav >= self.uavs.len() {
            return Err(RecorderError::Input {
                field: "plan.uav",
                problem: format!(
                    "UAV index {} out of range (the scene has {} UAVs)",
                    plan.uav,
                    self.uavs.len()
                ),
            });
        }
        let root = self.layout.plan(plan.uav, plan.leg);
        let (step, t) = (plan.step, plan.time_s);
        let light = uav_color_light(plan.uav);
        let label = if plan.label.is_empty() {
            format!("{} leg {}", self.uavs[plan.uav].name, plan.leg)
        } else {
            format!(
                "{} leg {}: {}",
                self.uavs[plan.uav].name, plan.leg, plan.label
            )
        };
        if plan.waypoints_ned.len() >= 2 {
            let pts: Vec<[f32; 3]> = plan.waypoints_ned.iter().map(|&p| enu(p)).collect();
            send_row(
                &self.rec,
                &format!("{root}/path"),
                step,
                t,
                &LineStrips3D::new([pts.clone()])
                    .with_colors([with_alpha(light, 110)])
                    .with_radii([rerun::Radius::new_ui_points(0.75)]),
            )?;
            send_row(
                &self.rec,
                &format!("{root}/waypoints"),
                step,
                t,
                &Points3D::new(pts)
                    .with_colors([light])
                    .with_radii([rerun::Radius::new_ui_points(3.0)]),
            )?;
        }
        if plan.trajectory_ned.len() >= 2 {
            let pts: Vec<[f32; 3]> = plan.trajectory_ned.iter().map(|&p| enu(p)).collect();
            send_row(
                &self.rec,
                &format!("{root}/trajectory"),
                step,
                t,
                // Planned: thin and light; the flown trail is thick and full colour.
                &LineStrips3D::new([pts])
                    .with_colors([with_alpha(light, 200)])
                    .with_radii([rerun::Radius::new_ui_points(1.0)])
                    // Shown on hover, not drawn: several legs would clutter the scene.
                    .with_labels([label])
                    .with_show_labels(false),
            )?;
        }
        if self.options.record_tree && !plan.tree_edges_ned.is_empty() {
            let strips: Vec<Vec<[f32; 3]>> = plan
                .tree_edges_ned
                .iter()
                .map(|&(a, b)| vec![enu(a), enu(b)])
                .collect();
            send_row(
                &self.rec,
                &format!("{root}/tree"),
                step,
                t,
                &LineStrips3D::new(strips)
                    .with_colors([Color::from_unmultiplied_rgba(150, 150, 150, 110)])
                    .with_radii([rerun::Radius::new_ui_points(0.5)]),
            )?;
        }
        Ok(())
    }

    fn check_frame(&self, frame: &FrameRecord) -> Result<(), RecorderError> {
        let mismatch = |field, got: usize, want: usize, what: &str| {
            Err(RecorderError::Input {
                field,
                problem: format!(
                    "step {}: {got} entries, but the scene has {want} {what}",
                    frame.step
                ),
            })
        };
        if frame.uavs.len() != self.uavs.len() {
            return mismatch("frame.uavs", frame.uavs.len(), self.uavs.len(), "UAVs");
        }
        if frame.moving_obstacles_ned.len() != self.movers.len() {
            return mismatch(
                "frame.moving_obstacles_ned",
                frame.moving_obstacles_ned.len(),
                self.movers.len(),
                "moving obstacles",
            );
        }
        let links = self.latency.as_ref().map_or(0, |s| s.width);
        if frame.links.len() != links {
            return mismatch("frame.links", frame.links.len(), links, "links");
        }
        if frame.payload.is_some() != self.payload.is_some() {
            return Err(RecorderError::Input {
                field: "frame.payload",
                problem: format!(
                    "step {}: payload {} but the scene {}",
                    frame.step,
                    if frame.payload.is_some() {
                        "given"
                    } else {
                        "missing"
                    },
                    if self.payload.is_some() {
                        "has one"
                    } else {
                        "has none"
                    },
                ),
            });
        }
        if !frame.time_s.is_finite() {
            return Err(RecorderError::Input {
                field: "frame.time_s",
                problem: format!("step {}: not finite ({})", frame.step, frame.time_s),
            });
        }
        Ok(())
    }

    fn record_frame(&mut self, frame: &FrameRecord) -> Result<(), RecorderError> {
        self.check_frame(frame)?;
        let (step, t) = (frame.step, frame.time_s);
        self.steps.push(step_i64(step));
        self.times.push(t);

        for (ch, s) in self.uavs.iter_mut().zip(&frame.uavs) {
            let p = enu(s.position_ned);
            ch.translations.push(p);
            ch.rotations.push(attitude_quaternion(s.attitude_rpy_rad));
            let [x, y, z] = enu_f64(s.position_ned);
            let [xd, yd, zd] = enu_f64(s.desired_position_ned);
            ch.position.push(&[xd, x, yd, y, zd, z]);
            let [epx, epy, epz] = enu_f64(s.position_error_ned);
            let [evx, evy, evz] = enu_f64(s.velocity_error_ned);
            let [er, ep, ey] = s.attitude_error_rpy_rad.to_array();
            ch.errors.push(&[epx, epy, epz, evx, evy, evz, er, ep, ey]);
            ch.mass.push(&[s.true_mass_kg, s.estimated_mass_kg]);
            let [tx, ty, tz] = s.torque_body_nm.to_array();
            ch.inputs.push(&[s.thrust_n, tx, ty, tz]);
            let v = enu_f64(s.velocity_ned);
            let vd = enu_f64(s.desired_velocity_ned);
            ch.velocity.push(&[vd[0], vd[1], vd[2], v[0], v[1], v[2]]);
            let [psi_d, psi_dot_d, psi_ddot_d] = s.yaw_reference.to_array();
            let [psi, psi_dot] = s.yaw_and_rate;
            if let Some((t_prev, v_prev, psi_dot_prev)) = ch.previous
                && t > t_prev
            {
                let dt = t - t_prev;
                let ad = enu_f64(s.desired_acceleration_ned);
                let a: [f64; 3] = std::array::from_fn(|k| (v[k] - v_prev[k]) / dt);
                let ea: [f64; 3] = std::array::from_fn(|k| ad[k] - a[k]);
                ch.acceleration.push_at(
                    step,
                    t,
                    &[ad[0], ad[1], ad[2], a[0], a[1], a[2], ea[0], ea[1], ea[2]],
                );
                let psi_ddot = (psi_dot - psi_dot_prev) / dt;
                ch.yaw.push_at(
                    step,
                    t,
                    &[psi_d, psi, psi_dot_d - psi_dot, psi_ddot_d - psi_ddot],
                );
            }
            ch.previous = Some((t, v, psi_dot));
            ch.mark_values = [z, epz, s.estimated_mass_kg, s.thrust_n];
            ch.trail.sample(step, t, p, &self.options);

            if ch.holds_payload != Some(s.holds_payload) {
                ch.holds_payload = Some(s.holds_payload);
                let label = if s.holds_payload {
                    format!("{} + payload", ch.name)
                } else {
                    ch.name.clone()
                };
                ch.labels.push(step, t, label);
            }
        }

        // Phase changes become events of that UAV.
        for i in 0..self.uavs.len() {
            let phase = &frame.uavs[i].phase;
            if self.uavs[i].phase.as_deref() != Some(&**phase) {
                let text = match &self.uavs[i].phase {
                    Some(old) => format!("phase {old} -> {phase}"),
                    None => format!("phase {phase}"),
                };
                self.uavs[i].phase = Some(phase.to_string());
                let event = EventRecord {
                    step,
                    time_s: t,
                    level: EventLevel::Info,
                    source: Some(self.uavs[i].name.clone()),
                    text,
                    kind: EventKind::Other,
                    uav: Some(i),
                };
                self.record_event(&event);
            }
        }

        if let Some(series) = self.distance.as_mut() {
            for &(a, b) in &self.layout.pairs {
                let d = frame.uavs[a]
                    .position_ned
                    .distance(frame.uavs[b].position_ned);
                series.values.push(d);
            }
        }
        for (buf, &p) in self.movers.iter_mut().zip(&frame.moving_obstacles_ned) {
            buf.push(enu(p));
        }
        if let (Some(latency), Some(dropped)) = (self.latency.as_mut(), self.dropped.as_mut()) {
            // A latency exists once a link has carried a message; rows start when all have.
            if frame.links.iter().all(|l| l.latency_s.is_finite()) {
                let row: Vec<f64> = frame.links.iter().map(|l| l.latency_s * 1e3).collect();
                latency.push_at(step, t, &row);
            }
            for l in &frame.links {
                dropped.values.push(l.dropped_total as f64);
            }
        }
        if let (Some(ch), Some(p)) = (self.payload.as_mut(), frame.payload) {
            ch.translations.push(enu(p.position_ned));
            ch.trail.sample(step, t, enu(p.position_ned), &self.options);
            if ch.holder != Some(p.holder) {
                ch.holder = Some(p.holder);
                let label = match p.holder {
                    Some(h) => match self.uavs.get(h) {
                        Some(u) => format!("payload (held by {})", u.name),
                        None => format!("payload (held by #{h})"),
                    },
                    None => "payload".to_owned(),
                };
                ch.labels.push(step, t, label);
            }
        }

        self.frames += 1;
        self.last_time_s = t;
        if self.steps.len() >= self.options.flush_every_frames {
            self.flush()?;
        }
        Ok(())
    }

    fn push_event(&mut self, path: &str, step: u64, time_s: f64, level: EventLevel, text: String) {
        self.events
            .entry(path.to_owned())
            .or_insert_with(|| EventBuffer {
                rows: TimedRows::default(),
            })
            .rows
            .push(step, time_s, (text_log_level(level), text));
    }

    fn close_trails(&mut self) {
        for ch in &mut self.uavs {
            ch.trail.close();
        }
        if let Some(ch) = self.payload.as_mut() {
            ch.trail.close();
        }
    }

    fn record_event(&mut self, event: &EventRecord) {
        let source = event.source.as_deref();
        let path = if event.level >= EventLevel::Info {
            Layout::events(source)
        } else {
            Layout::details(source)
        };
        let who = source.unwrap_or(layout::MISSION_SOURCE);
        let text = format!("{who}: {}", event.text);
        self.push_event(&path, event.step, event.time_s, event.level, text);
        let (Some(uav), Some(name)) = (event.uav, event.kind.marker_name()) else {
            return;
        };
        let Some(ch) = self.uavs.get(uav) else {
            return;
        };
        match event.kind {
            EventKind::Attach => self.attaches[uav].push(event.time_s),
            EventKind::Release => self.releases[uav].push(event.time_s),
            _ => {}
        }
        let values = ch.mark_values;
        for (plot, value) in layout::MARK_PLOTS.iter().zip(values) {
            let path = format!("{}/{name}", self.layout.marks(uav, plot));
            let buf = self.marks.entry(path).or_default();
            buf.kind = event.kind;
            buf.rows.push(event.step, event.time_s, value);
        }
    }

    fn record_contact(
        &mut self,
        contact: &ContactRecord,
        event: &EventRecord,
    ) -> Result<(), RecorderError> {
        let path = format!("{}/contacts/{:03}", layout::WORLD, self.contacts);
        self.contacts += 1;
        let label = format!(
            "{}: contact with {}",
            self.uavs.get(contact.uav).map_or("?", |u| u.name.as_str()),
            contact.with
        );
        send_row(
            &self.rec,
            &path,
            contact.step,
            contact.time_s,
            &Points3D::new([enu(contact.position_ned)])
                .with_colors([mark_style(EventKind::Contact).1])
                .with_radii([rerun::Radius::new_ui_points(8.0)])
                .with_labels([label])
                .with_show_labels(true),
        )?;
        self.record_event(event);
        Ok(())
    }

    /// One tab per pickup (the first UAV's attaches) and per handover (UAV i's release and
    /// UAV i+1's attach), zoomed from 3 s before the first of its events to 10 s after the
    /// last (the pickup sag, the convergence, a shared hold).
    fn event_tabs(&self) -> Vec<EventTab> {
        let mut tabs = Vec::new();
        let name = |i: usize| self.uavs[i].name.as_str();
        for (j, &t) in self.attaches.first().into_iter().flatten().enumerate() {
            let suffix = if j == 0 {
                String::new()
            } else {
                format!(" {}", j + 1)
            };
            tabs.push(EventTab {
                name: format!("Pickup{suffix} ({}, {t:.1} s)", name(0)),
                uavs: vec![0],
                start_s: (t - 3.0).max(0.0),
                end_s: t + 10.0,
                focus_ned: self
                    .scene
                    .points
                    .iter()
                    .find(|p| p.kind == PointKind::Pickup)
                    .map(|p| p.position_ned),
                opens: false,
            });
        }
        for giver in 0..self.uavs.len().saturating_sub(1) {
            let receiver = giver + 1;
            let Some(&attach) = self.attaches[receiver].first() else {
                continue;
            };
            // The giver's release nearest the receiver's attach.
            let release = self.releases[giver]
                .iter()
                .copied()
                .min_by(|a, b| (a - attach).abs().total_cmp(&(b - attach).abs()));
            let (first, last) = match release {
                Some(r) => (r.min(attach), r.max(attach)),
                None => (attach, attach),
            };
            tabs.push(EventTab {
                name: format!(
                    "Handover {} ({} -> {}, {first:.1} s)",
                    giver + 1,
                    name(giver),
                    name(receiver)
                ),
                uavs: vec![giver, receiver],
                start_s: (first - 3.0).max(0.0),
                end_s: last + 10.0,
                focus_ned: self.scene.handover_zones.get(giver).map(|z| z.center_ned),
                opens: false,
            });
        }
        tabs
    }

    /// `tabs` with the one [`RecorderOptions::open_on`] names first (the viewer opens on the
    /// first tab), marked to get the camera.
    fn opened_on(&self, mut tabs: Vec<EventTab>) -> Vec<EventTab> {
        let wanted = match self.options.open_on {
            OpenOn::Overview => return tabs,
            OpenOn::Pickup => tabs.iter().position(|t| t.name.starts_with("Pickup")),
            OpenOn::Handover(n) => {
                let prefix = format!("Handover {n} ");
                tabs.iter().position(|t| t.name.starts_with(&prefix))
            }
        };
        if let Some(i) = wanted {
            let mut tab = tabs.remove(i);
            tab.opens = true;
            tabs.insert(0, tab);
        } else {
            tracing::warn!(open_on = ?self.options.open_on, "no such event in this run: the recording opens on the overview");
        }
        tabs
    }

    /// Notes when the live viewer went away (the time of the last frame sent so far).
    fn note_viewer_loss(&mut self) {
        if self.viewer_lost_at.is_none()
            && self
                .viewer_lost
                .as_ref()
                .is_some_and(|l| l.load(Ordering::Relaxed))
        {
            self.viewer_lost_at = Some(self.flushed_until_s);
        }
    }

    /// Sends every buffer as columns.
    fn flush(&mut self) -> Result<(), RecorderError> {
        self.note_viewer_loss();
        let rec = &self.rec;
        let rows = self.steps.len();
        let times = time_columns(&self.steps, &self.times);
        self.steps.clear();
        self.times.clear();

        for ch in &mut self.uavs {
            if rows > 0 {
                let columns = Transform3D::update_fields()
                    .with_many_translation(ch.translations.drain(..))
                    .with_many_quaternion(ch.rotations.drain(..))
                    .columns_of_unit_batches()?;
                rec.send_columns(ch.pose_path.as_str(), times.clone(), columns)?;
            }
            for series in [
                &mut ch.position,
                &mut ch.errors,
                &mut ch.mass,
                &mut ch.inputs,
                &mut ch.velocity,
                &mut ch.acceleration,
                &mut ch.yaw,
            ] {
                series.send(rec, &times, rows)?;
            }
            ch.trail.send(rec)?;
            if let Some((label_times, labels)) = ch.labels.take() {
                let n = labels.len();
                let columns = Points3D::update_fields()
                    .with_labels(labels)
                    .columns(std::iter::repeat_n(1, n))?;
                rec.send_columns(format!("{}/label", ch.pose_path), label_times, columns)?;
            }
        }
        for series in [&mut self.distance, &mut self.latency, &mut self.dropped]
            .into_iter()
            .flatten()
        {
            series.send(rec, &times, rows)?;
        }
        for (i, buf) in self.movers.iter_mut().enumerate() {
            if rows > 0 {
                let columns = Transform3D::update_fields()
                    .with_many_translation(buf.drain(..))
                    .columns_of_unit_batches()?;
                rec.send_columns(self.layout.mover(i), times.clone(), columns)?;
            }
        }
        if let Some(ch) = self.payload.as_mut() {
            ch.trail.send(rec)?;
            if rows > 0 {
                let columns = Transform3D::update_fields()
                    .with_many_translation(ch.translations.drain(..))
                    .columns_of_unit_batches()?;
                rec.send_columns(format!("{}/payload", layout::WORLD), times.clone(), columns)?;
            }
            if let Some((label_times, labels)) = ch.labels.take() {
                let n = labels.len();
                let columns = Boxes3D::update_fields()
                    .with_labels(labels)
                    .columns(std::iter::repeat_n(1, n))?;
                rec.send_columns(
                    format!("{}/payload/shape", layout::WORLD),
                    label_times,
                    columns,
                )?;
            }
        }
        for (path, buf) in &mut self.marks {
            if !buf.styled {
                buf.styled = true;
                let (shape, color) = mark_style(buf.kind);
                send_static(
                    rec,
                    path.as_str(),
                    &rerun::SeriesPoints::new()
                        .with_names([buf.kind.marker_name().unwrap_or("event")])
                        .with_markers([shape])
                        .with_colors([color])
                        .with_marker_sizes([6.0]),
                )?;
            }
            if let Some((times, values)) = buf.rows.take() {
                let n = values.len();
                let columns = Scalars::new(values).columns(std::iter::repeat_n(1, n))?;
                rec.send_columns(path.as_str(), times, columns)?;
            }
        }
        for (path, buf) in &mut self.events {
            if let Some((event_times, rows)) = buf.rows.take() {
                let (levels, texts): (Vec<_>, Vec<_>) = rows.into_iter().unzip();
                let columns = TextLog::update_fields()
                    .with_many_text(texts)
                    .with_many_level(levels)
                    .columns_of_unit_batches()?;
                rec.send_columns(path.as_str(), event_times, columns)?;
            }
        }
        self.flushed_until_s = self.last_time_s;
        Ok(())
    }
}

fn style_uav_series(
    rec: &RecordingStream,
    ch: &UavChannels,
    i: usize,
) -> Result<(), RecorderError> {
    let n = &ch.name;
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
