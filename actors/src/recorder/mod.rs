//! The recorder: the run's record in one room, the event log and the Rerun recording (the 3D
//! scene, the report's time series, the text log). The driver enters it at one place for each
//! moment of a run, fed by the schedule as the plain loop's observer is (`TickView`):
//!
//! ```text
//! driver ─ MissionRecorder::start(setup, plan, spec) ─────────── once, before the first tick
//!            from_mission: scene, plans, start events ─▶ Recorder::start (writer.rs)
//!            spawns the RecorderActor (actor.rs): event log, the Recorder if any
//!        ─ MissionRecorder::observe(schedule, &TickView) ──────── every tick, after its radio
//!            the environment's story in the tracing log (radio, faults, outcome)
//!            one RecordTick (tell) ─▶ RecorderActor: from_mission turns it into records in
//!            a fixed order (events, faults, link events, frames, outcome) ─▶ Recorder
//!        ─ MissionRecorder::finish(summary) ───────────────────── once, at the end
//!            RecordSummary (contacts, the table), FinishRecording ─▶ RecorderLog
//! ```
//!
//! The Rerun writer, [`Recorder`], takes plain records and draws them:
//!
//! ```text
//! SceneRecord──▶ Recorder::start(sink, scene, options)   static scene + blueprint
//! PlanRecord───▶ record_plan     (one row, at the plan's time)
//! FrameRecord──▶ record_frame    (buffered; sent in columns every N frames)
//! EventRecord──▶ record_event    (buffered; sent with the frames)
//! ─────────────▶ finish          (sends what is left, the layout if not yet sent, flushes)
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
//!
//! The entity tree is documented in [`layout`].
//!
//! # Where each part lives
//!
//! This file declares the parts and re-exports the public API. The mission's side:
//!
//! ```text
//! observer.rs   MissionRecorder, the one entry: start, observe (every tick), finish
//! actor.rs      RecorderActor (the sink off the tick's critical path), RecorderLog
//! from_mission/ the core's types as plain records: setup.rs (scene, plans, start events),
//!               tick.rs (frames, events), end.rs (contacts, the summary table)
//! ```
//!
//! The Rerun writer, by what it draws:
//!
//! ```text
//! writer.rs     Recorder, the writer's API: start, record_plan/frame/event/contact, finish
//! columns.rs    the per-frame time series: UAV poses, plots, trails and labels, the payload,
//!               the movers, pair distances, link latency and drops; batching (flush)
//! cable.rs      a payload on a cable: the cable as a line per frame, its tension and swing plots
//! scene.rs      the 3D scene: the static scene (once), plans and contact markers (at their time)
//! events.rs     the text log (events/, details/), event markers on the plots, the event tabs
//! style.rs      colours, series styles, text-log levels, marker shapes
//! active.rs     the state while recording: hands each record to the rooms that own the
//!               buffers (Frames in columns.rs, EventLog in events.rs) and fixes the send order
//! blueprint.rs  the viewer layout: overview, one tab per pickup and handover, a cable tab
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
mod actor;
mod blueprint;
mod blueprint_messages;
mod buffers;
mod cable;
mod camera;
mod columns;
mod display;
mod error;
mod events;
mod from_mission;
pub mod layout;
mod observer;
mod options;
pub mod records;
mod scene;
mod sink;
mod style;
pub mod synthetic;
mod writer;

pub use actor::{FrameSample, LoggedCoordinatorEvent, LoggedEvent, RecorderLog};
pub use blueprint::{EventTab, blueprint_plots, default_blueprint, whole_run, window};
pub use blueprint_messages::send_blueprint;
pub use error::{DEFAULT_CONNECT_URL, RERUN_VERSION, RecorderError, VIEWER_INSTALL_COMMAND};
pub use from_mission::{PAYLOAD_DRAW_HALF_EXTENT_M, input_fingerprint, link_name};
pub use layout::Layout;
pub use observer::{MissionRecorder, RecordingSpec};
pub use options::{FLUSH_EVERY_FRAMES, OpenOn, RecorderOptions, SIM_TIME, STEP};
pub use records::{
    CableSample, ContactRecord, EventKind, EventLevel, EventRecord, FrameRecord,
    HandoverZoneRecord, LinkInfo, LinkSample, MovingObstacleRecord, NamedPoint, ObstacleRecord,
    PayloadSample, PlanRecord, PointKind, SceneRecord, ShapeRecord, UavInfo, UavSample,
};
pub use sink::{APPLICATION_ID, RecordSink, fnv1a64, recording_id};
pub use writer::{Recorder, RecordingReport};
