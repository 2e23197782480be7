//! Rerun recordings of a run: the 3D scene, the report's time series and the event log.
//!
//! ```text
//! runtime ──SceneRecord──▶ Recorder::start(sink, scene, options)   static scene + blueprint
//!         ──PlanRecord───▶ record_plan     (one row, at the plan's time)
//!         ──FrameRecord──▶ record_frame    (buffered; sent in columns every N frames)
//!         ──EventRecord──▶ record_event    (buffered; sent with the frames)
//!         ───────────────▶ finish          (sends what is left, the layout if not yet sent,
//!                                           flushes the sink)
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
//!   (never as batched rows), so two runs send the same recording chunks in the same order
//!   (`rerun rrd compare` agrees); the blueprint's chunks are the same set, in an order the
//!   SDK chooses.
//! * **A viewer that goes away** costs the live view only: its sink stops sending, the run, the
//!   summary and a `--save` file go on, and [`Recorder::finish`] says from when the view lacks
//!   data ([`RecordingReport`]).
//! * **Columns, not rows**: everything temporal goes out as columns (`send_columns`, or a chunk
//!   built directly when its rows are in time order already), which ignores
//!   Rerun's per-thread time (see `tech-facts` §5.3) and costs one chunk per entity per batch
//!   instead of one `log` call per scalar per frame.
//! * **Display frame**: ENU (x east, y north, z up), as the scenario files and the report's
//!   figures; positions, velocities and their errors are plotted in ENU too (`x` = east). Attitude
//!   angles and torques stay as the core computes them (roll-pitch-yaw of the NED/FRD model,
//!   torques about body FRD axes). UAV bodies are drawn at true size (rotor tips on the
//!   clearance sphere; [`RecorderOptions::uav_draw_scale`] can enlarge them).
//! * **Event tabs**: the blueprint goes out again with one tab per pickup and per handover,
//!   zoomed on a window around it. It is built on a thread of its own once the last UAV has put
//!   the payload down (no pickup or handover can follow) and sent with the next batch of frames,
//!   a point fixed by the frame count, so the file's order does not depend on the timing
//!   ([`Recorder::finish`] sends it if that never happened, or again if the tabs changed after
//!   all). Every recording, a `--save` file too, also gets the default layout at the start, so
//!   a viewer that has not loaded all of a large file shows the layout, not Rerun's automatic
//!   one (a recorder dropped unfinished sends the one being built).
//! * **Batches**: the frames go out every [`RecorderOptions::flush_every_frames`] frames
//!   ([`FLUSH_EVERY_FRAMES`] unpaced; two batches per wall second under `--realtime`). Rows that
//!   are in time order already skip the SDK's sort (`buffers::send_in_time_order`).
//! * **Derived data**: the distance between every pair of UAVs is computed by the recorder
//!   (`columns.rs`) from the frame positions; phase changes in [`UavSample::phase`] become
//!   `INFO` events from that UAV.
//!
//! The entity tree is documented in [`layout`].
//!
//! # Where each part lives
//!
//! This file is the public API: [`Recorder`], [`RecordingReport`] and the re-exports
//! ([`RecorderOptions`], [`OpenOn`], the timeline names). The rest lives by what it draws:
//!
//! ```text
//! columns.rs    the per-frame time series: UAV poses, plots, trails and labels, the payload,
//!               the movers, pair distances, link latency and drops; batching (flush)
//! scene.rs      the 3D scene: the static scene (once), plans and contact markers (at their time)
//! events.rs     the text log (events/, details/), event markers on the plots, the event tabs
//! style.rs      colours, series styles, text-log levels, marker shapes
//! active.rs     the state while recording: hands each record to the rooms that own the
//!               buffers (Frames in columns.rs, EventLog in events.rs) and fixes the send order
//! blueprint.rs  the viewer layout: overview and one tab per pickup and handover
//! blueprint_messages.rs  the layout as blueprint-store messages with the view properties the
//!               API cannot set; built on a thread of its own (LayoutBuild)
//! camera.rs     where the 3D camera starts: the mission, or the opening event framed
//! options.rs    RecorderOptions, OpenOn, the timeline names, the batch size
//! layout.rs     entity paths (the entity tree)
//! records.rs    the plain input records (SceneRecord, FrameRecord, EventRecord, ...)
//! buffers.rs    dense and sparse series, timed rows, trails; send_in_time_order, send_row,
//!               send_static
//! display.rs    NED to ENU, attitude quaternions
//! sink.rs       where a recording goes (file, live viewer, both); recording id
//! error.rs      RecorderError and the viewer it names (version, install command, address)
//! synthetic.rs  a synthetic mission for the tests, the example and screenshots
//! ```

mod active;
mod blueprint;
mod blueprint_messages;
mod buffers;
mod camera;
mod columns;
mod display;
mod error;
mod events;
pub mod layout;
mod options;
pub mod records;
mod scene;
mod sink;
mod style;
pub mod synthetic;

use rerun::RecordingStream;

pub use blueprint::{EventTab, blueprint_plots, default_blueprint, whole_run, window};
pub use blueprint_messages::send_blueprint;
pub use error::{DEFAULT_CONNECT_URL, RERUN_VERSION, RecorderError, VIEWER_INSTALL_COMMAND};
pub use layout::Layout;
pub use options::{FLUSH_EVERY_FRAMES, OpenOn, RecorderOptions, SIM_TIME, STEP};
pub use records::{
    ContactRecord, EventKind, EventLevel, EventRecord, FrameRecord, HandoverZoneRecord, LinkInfo,
    LinkSample, MovingObstacleRecord, NamedPoint, ObstacleRecord, PayloadSample, PlanRecord,
    PointKind, SceneRecord, ShapeRecord, UavInfo, UavSample,
};
pub use sink::{APPLICATION_ID, RecordSink, fnv1a64, recording_id};

use active::Active;
use blueprint_messages::LayoutBuild;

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
        // Every recording gets the layout from the start, a file too: a viewer still loading
        // a large file (three-uav's 17.8 MB under software rendering) shows it, not Rerun's
        // automatic layout. The event tabs come with the layout sent again after the last
        // release (or at the end).
        send_blueprint(scene, &[], &open.rec)?;
        if matches!(sink, RecordSink::Save(_)) {
            // The SDK hands a blueprint to the sink on one channel and chunks on another, so
            // without this the first frames could reach the file before the layout.
            open.rec.flush_blocking()?;
        }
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
                // Once the last UAV has put the payload down no pickup or handover can follow:
                // the layout with the event tabs is built now, on a thread of its own, while
                // the UAVs fly home; it goes out with the next flush of the frames (`finish`
                // sends another only if the tabs changed after all).
                let last = active.releases().len().saturating_sub(1);
                if event.kind == EventKind::Release
                    && event.uav == Some(last)
                    && active.tabs_sent.is_none()
                    && active.layout_build.is_none()
                {
                    let tabs = active.tabs();
                    active.layout_build = Some(LayoutBuild::start(&active.scene, tabs));
                }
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

    /// Sends what is left, sends the blueprint with the event tabs and
    /// waits until the sinks have written everything. A live viewer that went away is not an
    /// error: the report says from when its view lacks data.
    pub fn finish(mut self) -> Result<RecordingReport, RecorderError> {
        match self.active.take() {
            Some(mut active) => {
                active.flush()?;
                active.send_built_layout()?;
                let tabs = active.tabs();
                if active.tabs_sent.as_ref() != Some(&tabs) {
                    send_blueprint(&active.scene, &tabs, &active.rec)?;
                }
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
            if let Err(err) = active.flush() {
                tracing::warn!(%err, "recorder dropped; could not send the last frames");
            }
            if let Err(err) = active.send_built_layout() {
                tracing::warn!(%err, "recorder dropped; could not send the layout");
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
