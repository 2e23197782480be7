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
//!   seed give the same recording content. The recording id is `<scenario>-seed<seed>`.
//! * **Columns, not rows**: everything temporal goes through `send_columns`, which ignores
//!   Rerun's per-thread time (see `tech-facts` §5.3) and costs one chunk per entity per batch
//!   instead of one `log` call per scalar per frame.
//! * **Display frame**: ENU (x east, y north, z up), as the scenario files and the report's
//!   figures; positions, velocities and their errors are plotted in ENU too (`x` = east). Attitude
//!   angles and torques stay as the core computes them (roll-pitch-yaw of the NED/FRD model,
//!   torques about body FRD axes). UAV bodies are drawn [`RecorderOptions::uav_draw_scale`]
//!   times their true size so that they can be seen in a 20 m scene.
//! * **Derived data**: the distance between every pair of UAVs is computed here from the frame
//!   positions; phase changes in [`UavSample::phase`] become `INFO` events from that UAV.
//!
//! The entity tree is documented in [`layout`].

mod blueprint;
mod display;
pub mod layout;
pub mod records;
mod sink;
pub mod synthetic;

use std::collections::BTreeMap;

use rerun::{
    AsComponents, Boxes3D, Color, Cylinders3D, Ellipsoids3D, FillMode, LineStrips3D, Points3D,
    RecordingStream, Scalars, SeriesLines, TextLog, TimeColumn, Transform3D,
};
use skyrelay::frames::ned_to_enu;

pub use blueprint::{
    default_blueprint, default_blueprint_and_plots, send_default_blueprint, whole_run,
};
pub use layout::Layout;
pub use records::{
    EventLevel, EventRecord, FrameRecord, HandoverZoneRecord, LinkInfo, LinkSample,
    MovingObstacleRecord, NamedPoint, ObstacleRecord, PayloadSample, PlanRecord, PointKind,
    SceneRecord, ShapeRecord, UavInfo, UavSample,
};
pub use sink::{
    APPLICATION_ID, DEFAULT_CONNECT_URL, RERUN_VERSION, RecordSink, RecorderError,
    VIEWER_INSTALL_COMMAND, recording_id,
};

use display::{attitude_quaternion, enu, enu_f64, half_extents, yaw_quaternion};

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
}

impl Default for RecorderOptions {
    fn default() -> Self {
        Self {
            record_tree: false,
            flush_every_frames: 1000,
            trail_sample_period_s: 0.2,
            trail_segment_points: 25,
            uav_draw_scale: 3.0,
        }
    }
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
        let Some(rec) = sink::open_stream(sink, &scene.scenario, scene.seed)? else {
            return Ok(Self::disabled());
        };
        let layout = Layout::new(scene);
        send_default_blueprint(scene, &rec)?;
        let active = Active::new(rec, scene, layout, options)?;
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
    pub fn record_event(&mut self, event: &EventRecord) -> Result<(), RecorderError> {
        match self.active.as_mut() {
            Some(active) => {
                active.push_event(
                    &Layout::events(event.source.as_deref()),
                    event.step,
                    event.time_s,
                    event.level,
                    event.text.clone(),
                );
                Ok(())
            }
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

    /// Sends what is left, closes the trails and waits until the sink has written everything.
    pub fn finish(mut self) -> Result<(), RecorderError> {
        match self.active.take() {
            Some(mut active) => {
                active.close_trails();
                active.flush()?;
                active.rec.flush_blocking()?;
                Ok(())
            }
            None => Ok(()),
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

// ---------------------------------------------------------------------------------------------
// Buffers.

/// One entity of `width` scalars per frame; rows share the batch's time columns.
#[derive(Debug)]
struct Series {
    path: String,
    width: usize,
    values: Vec<f64>,
}

impl Series {
    fn new(path: String, width: usize) -> Self {
        Self {
            path,
            width,
            values: Vec::new(),
        }
    }

    fn push(&mut self, row: &[f64]) {
        debug_assert_eq!(row.len(), self.width);
        self.values.extend_from_slice(row);
    }

    /// Logs the static `SeriesLines` style (names, colours, widths).
    fn style(
        &self,
        rec: &RecordingStream,
        names: &[String],
        colors: &[Color],
        widths: &[f32],
    ) -> Result<(), RecorderError> {
        debug_assert_eq!(names.len(), self.width);
        rec.log_static(
            self.path.as_str(),
            &SeriesLines::new()
                .with_names(names.iter().map(String::as_str))
                .with_colors(colors.iter().copied())
                .with_widths(widths.iter().copied()),
        )?;
        Ok(())
    }

    fn send(
        &mut self,
        rec: &RecordingStream,
        times: &[TimeColumn; 2],
        rows: usize,
    ) -> Result<(), RecorderError> {
        if rows == 0 {
            return Ok(());
        }
        debug_assert_eq!(self.values.len(), rows * self.width);
        let columns =
            Scalars::new(self.values.drain(..)).columns(std::iter::repeat_n(self.width, rows))?;
        rec.send_columns(self.path.as_str(), times.clone(), columns)?;
        Ok(())
    }
}

/// Rows at their own times (events, labels, trail pieces), sent as one chunk per batch.
#[derive(Debug, Default)]
struct TimedRows<T> {
    steps: Vec<i64>,
    times: Vec<f64>,
    values: Vec<T>,
}

impl<T> TimedRows<T> {
    fn push(&mut self, step: u64, time_s: f64, value: T) {
        self.steps.push(step_i64(step));
        self.times.push(time_s);
        self.values.push(value);
    }

    fn take(&mut self) -> Option<([TimeColumn; 2], Vec<T>)> {
        if self.values.is_empty() {
            return None;
        }
        let times = time_columns(&self.steps, &self.times);
        self.steps.clear();
        self.times.clear();
        Some((times, std::mem::take(&mut self.values)))
    }
}

fn step_i64(step: u64) -> i64 {
    i64::try_from(step).unwrap_or(i64::MAX)
}

fn time_columns(steps: &[i64], times_s: &[f64]) -> [TimeColumn; 2] {
    [
        TimeColumn::new_sequence(STEP, steps.iter().copied()),
        TimeColumn::new_duration_secs(SIM_TIME, times_s.iter().copied()),
    ]
}

/// Sends one archetype as a single row at `(step, time_s)` without touching per-thread time.
fn send_row(
    rec: &RecordingStream,
    path: &str,
    step: u64,
    time_s: f64,
    archetype: &dyn AsComponents,
) -> Result<(), RecorderError> {
    let columns = archetype
        .as_serialized_batches()
        .into_iter()
        .map(|batch| {
            let n = batch.array.len();
            batch.partitioned([n])
        })
        .collect::<Result<Vec<_>, _>>()?;
    rec.send_columns(path, time_columns(&[step_i64(step)], &[time_s]), columns)?;
    Ok(())
}

/// A UAV's trail: closed segments (one entity each) and the open one (`live`).
#[derive(Debug)]
struct Trail {
    root: String,
    color: Color,
    open: Vec<[f32; 3]>,
    next_sample_s: f64,
    closed_count: usize,
    closed: Vec<(String, u64, f64, Vec<[f32; 3]>)>,
    live: TimedRows<Vec<[f32; 3]>>,
    last: Option<(u64, f64)>,
}

impl Trail {
    fn new(root: String, color: Color) -> Self {
        Self {
            root,
            color,
            open: Vec::new(),
            next_sample_s: f64::NEG_INFINITY,
            closed_count: 0,
            closed: Vec::new(),
            live: TimedRows::default(),
            last: None,
        }
    }

    fn sample(&mut self, step: u64, time_s: f64, p: [f32; 3], options: &RecorderOptions) {
        self.last = Some((step, time_s));
        if time_s < self.next_sample_s {
            return;
        }
        self.next_sample_s = time_s + options.trail_sample_period_s;
        self.open.push(p);
        if self.open.len() >= options.trail_segment_points {
            self.close_segment(step, time_s);
        } else if self.open.len() >= 2 {
            self.live.push(step, time_s, self.open.clone());
        }
    }

    /// Turns the open piece into a closed segment; the next piece starts at its last point.
    fn close_segment(&mut self, step: u64, time_s: f64) {
        if self.open.len() < 2 {
            return;
        }
        let last = self.open[self.open.len() - 1];
        let points = std::mem::replace(&mut self.open, vec![last]);
        let path = format!("{}/{:04}", self.root, self.closed_count);
        self.closed_count += 1;
        self.closed.push((path, step, time_s, points));
        // The open piece is now a single point: clear the live strip.
        self.live.push(step, time_s, Vec::new());
    }

    fn close(&mut self) {
        if let Some((step, time_s)) = self.last {
            self.close_segment(step, time_s);
        }
    }

    fn send(&mut self, rec: &RecordingStream) -> Result<(), RecorderError> {
        for (path, step, time_s, points) in self.closed.drain(..) {
            send_row(
                rec,
                &path,
                step,
                time_s,
                &LineStrips3D::new([points])
                    .with_colors([self.color])
                    .with_radii([rerun::Radius::new_ui_points(1.5)]),
            )?;
        }
        if let Some((times, strips)) = self.live.take() {
            let n = strips.len();
            let columns = LineStrips3D::new(strips).columns(std::iter::repeat_n(1, n))?;
            rec.send_columns(format!("{}/live", self.root), times, columns)?;
        }
        Ok(())
    }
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
    trail: Trail,
    phase: Option<String>,
    holds_payload: Option<bool>,
    labels: TimedRows<String>,
}

/// The payload's buffers.
#[derive(Debug)]
struct PayloadChannels {
    translations: Vec<[f32; 3]>,
    holder: Option<Option<usize>>,
    labels: TimedRows<String>,
}

#[derive(Debug)]
struct EventBuffer {
    rows: TimedRows<(rerun::TextLogLevel, String)>,
}

/// The recorder's state while recording.
#[derive(Debug)]
struct Active {
    rec: RecordingStream,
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
    /// Index of the first frame's UAV count check failure reported already.
    frames: u64,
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
                trail: Trail::new(layout.trail(i), uav_color(i)),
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
            let latency = Series::new(layout.link_plot("latency"), n);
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
            holder: None,
            labels: TimedRows::default(),
        });

        Ok(Self {
            rec,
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
        let color = uav_color(plan.uav);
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
                    .with_colors([light])
                    .with_radii([rerun::Radius::new_ui_points(1.0)]),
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
                &LineStrips3D::new([pts])
                    .with_colors([color])
                    .with_radii([rerun::Radius::new_ui_points(1.5)])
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
                let path = Layout::events(Some(&self.layout.uavs[i]));
                self.push_event(&path, step, t, EventLevel::Info, text);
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
            for l in &frame.links {
                latency.values.push(l.latency_s * 1e3);
                dropped.values.push(l.dropped_total as f64);
            }
        }
        if let (Some(ch), Some(p)) = (self.payload.as_mut(), frame.payload) {
            ch.translations.push(enu(p.position_ned));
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
    }

    /// Sends every buffer as columns.
    fn flush(&mut self) -> Result<(), RecorderError> {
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
        names.push(format!("{n} {axis} desired"));
        colors.push(rgb(AXIS_LIGHT[k]));
        widths.push(3.0);
        names.push(format!("{n} {axis}"));
        colors.push(rgb(AXIS[k]));
        widths.push(1.5);
    }
    ch.position.style(rec, &names, &colors, &widths)?;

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

/// Logs everything that never changes, once, as static data.
fn log_static_scene(
    rec: &RecordingStream,
    scene: &SceneRecord,
    layout: &Layout,
    options: &RecorderOptions,
) -> Result<(), RecorderError> {
    use self::layout::WORLD;
    rec.log_static(WORLD, &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;

    if let Some((min_ned, max_ned)) = scene.bounds_ned {
        let (a, b) = (ned_to_enu(min_ned), ned_to_enu(max_ned));
        let center = ((a + b) * 0.5).as_vec3().to_array();
        let half = ((b - a).abs() * 0.5).as_vec3().to_array();
        rec.log_static(
            format!("{WORLD}/bounds"),
            &Boxes3D::from_centers_and_half_sizes([center], [half])
                .with_colors([Color::from_unmultiplied_rgba(160, 160, 160, 120)])
                .with_radii([rerun::Radius::new_ui_points(0.75)]),
        )?;
    }

    let solid = Color::from_rgb(150, 140, 130);
    for (o, part) in scene.obstacles.iter().zip(&layout.obstacles) {
        let path = format!("{WORLD}/obstacles/{part}");
        log_shape(rec, &path, &o.shape, enu(o.center_ned), o.yaw_rad, solid)?;
    }
    let mover_color = Color::from_unmultiplied_rgba(230, 80, 60, 200);
    for (i, m) in scene.moving_obstacles.iter().enumerate() {
        let path = format!("{}/shape", layout.mover(i));
        log_shape(rec, &path, &m.shape, [0.0; 3], 0.0, mover_color)?;
    }

    for (p, part) in scene.points.iter().zip(&layout.points) {
        rec.log_static(
            format!("{WORLD}/points/{part}"),
            &Points3D::new([enu(p.position_ned)])
                .with_colors([point_color(p.kind)])
                .with_radii([0.3_f32])
                .with_labels([p.name.as_str()])
                .with_show_labels(true),
        )?;
    }
    for (z, part) in scene.handover_zones.iter().zip(&layout.zones) {
        rec.log_static(
            format!("{WORLD}/handover_zones/{part}"),
            &Ellipsoids3D::from_centers_and_radii([enu(z.center_ned)], [z.radius_m as f32])
                .with_colors([Color::from_unmultiplied_rgba(210, 40, 200, 90)])
                .with_line_radii([rerun::Radius::new_ui_points(0.5)])
                .with_fill_mode(FillMode::MajorWireframe),
        )?;
    }

    for (i, uav) in scene.uavs.iter().enumerate() {
        let root = layout.uav(i);
        let arm = (uav.arm_length_m * options.uav_draw_scale) as f32;
        let color = uav_color(i);
        // X-frame: two crossed arms, four rotor discs and a heading arrow (body FLU axes).
        let diag = std::f32::consts::FRAC_1_SQRT_2;
        let quarter = rerun::Quaternion::from_xyzw([0.0, 0.0, 0.382_683_43, 0.923_879_5]);
        let minus_quarter = rerun::Quaternion::from_xyzw([0.0, 0.0, -0.382_683_43, 0.923_879_5]);
        rec.log_static(
            format!("{root}/body"),
            &Boxes3D::from_half_sizes([[arm, 0.06 * arm, 0.04 * arm]; 2])
                .with_quaternions([quarter, minus_quarter])
                .with_colors([color])
                .with_fill_mode(FillMode::Solid),
        )?;
        let rotor_centers = [[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]]
            .map(|[sx, sy]| [sx * arm * diag, sy * arm * diag, 0.05 * arm]);
        rec.log_static(
            format!("{root}/rotors"),
            &Cylinders3D::from_lengths_and_radii([0.04 * arm], [0.45 * arm])
                .with_centers(rotor_centers)
                .with_colors([Color::from_unmultiplied_rgba(40, 40, 40, 160)])
                .with_fill_mode(FillMode::Solid),
        )?;
        rec.log_static(
            format!("{root}/heading"),
            &rerun::Arrows3D::from_vectors([[1.3 * arm, 0.0, 0.0]])
                .with_colors([color])
                .with_radii([0.04 * arm]),
        )?;
        rec.log_static(
            format!("{root}/label"),
            &Points3D::new([[0.0_f32, 0.0, 0.6 * arm]])
                .with_radii([0.0_f32])
                .with_colors([color])
                .with_show_labels(true),
        )?;
    }

    if let Some(h) = scene.payload_half_extents_m {
        rec.log_static(
            format!("{WORLD}/payload/shape"),
            &Boxes3D::from_half_sizes([half_extents(h)])
                .with_colors([Color::from_rgb(240, 150, 30)])
                .with_fill_mode(FillMode::Solid)
                .with_show_labels(true),
        )?;
    }
    Ok(())
}

fn log_shape(
    rec: &RecordingStream,
    path: &str,
    shape: &ShapeRecord,
    center: [f32; 3],
    yaw_rad: f64,
    color: Color,
) -> Result<(), RecorderError> {
    match *shape {
        ShapeRecord::Cuboid { half_extents_m } => rec.log_static(
            path,
            &Boxes3D::from_centers_and_half_sizes([center], [half_extents(half_extents_m)])
                .with_quaternions([yaw_quaternion(yaw_rad)])
                .with_colors([color])
                .with_fill_mode(FillMode::Solid),
        )?,
        ShapeRecord::Cylinder {
            radius_m,
            half_height_m,
        } => rec.log_static(
            path,
            &Cylinders3D::from_lengths_and_radii([2.0 * half_height_m as f32], [radius_m as f32])
                .with_centers([center])
                .with_colors([color])
                .with_fill_mode(FillMode::Solid),
        )?,
    }
    Ok(())
}
