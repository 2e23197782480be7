//! The layout as messages of the blueprint store, and sending them.
//!
//! The Rust blueprint API of rerun 0.36 builds containers and views but has no setter for a
//! time-series, 3D or text-log view's properties (`TimeAxis`, `PlotLegend`, `EyeControls3D`,
//! `TextLogColumns`; `View::add_property` is crate-private). The viewer reads a view's property
//! `P` from the blueprint entity `view/<view id>/P`, so [`send_blueprint`] captures the
//! blueprint's messages, appends the properties in the same blueprint store, and sends them all
//! before the activation command. Without a `TimeAxis` the 0.36 viewer opens a plot on a window
//! of about 50 s around the time cursor; the event tabs set theirs to a window around the event.

use rerun::blueprint::BlueprintActivation;
use rerun::external::re_log_types::{ArrowMsg, BlueprintActivationCommand};
use rerun::log::LogMsg;
use rerun::time::TimelineName;
use rerun::{RecordingStream, RecordingStreamBuilder, StoreKind};

use super::blueprint::{EventTab, default_blueprint_with_properties};
use super::error::RecorderError;
use super::records::SceneRecord;
use super::sink::APPLICATION_ID;

/// Sends [`default_blueprint`](super::default_blueprint) to `rec` (active and default), with every view's properties
/// (see the module docs for why this goes around the API).
pub fn send_blueprint(
    scene: &SceneRecord,
    tabs: &[EventTab],
    rec: &RecordingStream,
) -> Result<(), RecorderError> {
    LayoutMessages::build(scene, tabs)?.send(rec);
    Ok(())
}

/// A layout ready to send: the blueprint store's messages and the command that activates it.
#[derive(Debug)]
pub(super) struct LayoutMessages {
    messages: Vec<LogMsg>,
    activation: BlueprintActivationCommand,
}

impl LayoutMessages {
    /// [`default_blueprint`](super::default_blueprint) for `scene` and `tabs` as messages, with every view's properties.
    pub(super) fn build(scene: &SceneRecord, tabs: &[EventTab]) -> Result<Self, RecorderError> {
        let (blueprint, properties) = default_blueprint_with_properties(scene, tabs);
        // The blueprint's own messages, through a throw-away in-memory recording.
        let (capture, storage) = RecordingStreamBuilder::new(APPLICATION_ID).memory()?;
        blueprint.send(
            &capture,
            BlueprintActivation {
                make_active: true,
                make_default: true,
            },
        )?;
        let mut messages = Vec::new();
        let mut activation = None;
        for msg in storage.take() {
            match msg {
                LogMsg::BlueprintActivationCommand(cmd) => activation = Some(cmd),
                LogMsg::ArrowMsg(store, arrow) if store.kind() == StoreKind::Blueprint => {
                    messages.push(LogMsg::ArrowMsg(store, without_wall_clock(&arrow)?));
                }
                m if m.store_id().kind() == StoreKind::Blueprint => messages.push(m),
                _ => {} // the capture recording's own store info
            }
        }
        let Some(activation) = activation else {
            return Err(RecorderError::Input {
                field: "blueprint",
                problem: "rerun produced no blueprint activation".to_owned(),
            });
        };
        // The view properties, in the same blueprint store.
        let (props, prop_storage) = RecordingStreamBuilder::new(APPLICATION_ID)
            .recording_id(activation.blueprint_id.recording_id().clone())
            .blueprint()
            .memory()?;
        props.set_time_sequence(BLUEPRINT_TIMELINE, 0);
        props.set_log_time_enabled(false);
        for (path, property) in &properties {
            props.log(path.as_str(), property.as_ref())?;
        }
        messages.extend(
            prop_storage
                .take()
                .into_iter()
                .filter(|m| matches!(m, LogMsg::ArrowMsg(..))),
        );
        Ok(Self {
            messages,
            activation,
        })
    }

    /// Sends the layout to `rec`: the blueprint store, then its activation.
    pub(super) fn send(self, rec: &RecordingStream) {
        rec.send_blueprint(self.messages, self.activation);
    }
}

/// A layout being built on a thread of its own while the run goes on. Building paper-test1's
/// layout took 8–15 ms of the mission thread's wall time, mostly spent waiting: Rerun's
/// blueprint API goes through three throw-away recording streams, each with threads of its
/// own, a row per view and property. The recorder sends the result from its own thread, at a
/// point fixed by the frames (the next batch, or [`super::Recorder::finish`]), so the file's
/// order does not depend on the timing.
#[derive(Debug)]
pub(super) struct LayoutBuild {
    tabs: Vec<EventTab>,
    job: LayoutJob,
}

#[derive(Debug)]
enum LayoutJob {
    Running(std::thread::JoinHandle<Result<LayoutMessages, RecorderError>>),
    /// Built at once (no thread could be started).
    Done(Result<LayoutMessages, RecorderError>),
}

impl LayoutBuild {
    /// Starts building the layout for `scene` and `tabs`.
    pub(super) fn start(scene: &SceneRecord, tabs: Vec<EventTab>) -> Self {
        let (thread_scene, thread_tabs) = (scene.clone(), tabs.clone());
        let job = std::thread::Builder::new()
            .name("skyrelay-layout".to_owned())
            .spawn(move || LayoutMessages::build(&thread_scene, &thread_tabs))
            .map_or_else(
                |_| LayoutJob::Done(LayoutMessages::build(scene, &tabs)),
                LayoutJob::Running,
            );
        Self { tabs, job }
    }

    /// The event tabs the layout is built with.
    pub(super) fn tabs(&self) -> &[EventTab] {
        &self.tabs
    }

    /// Waits for the layout. A panic of the building thread becomes an error (a recording's
    /// trouble is a warning, never the run's end; and this may run in a `Drop`).
    pub(super) fn wait(self) -> Result<LayoutMessages, RecorderError> {
        match self.job {
            LayoutJob::Running(handle) => handle.join().unwrap_or_else(|panic| {
                let what = panic
                    .downcast_ref::<&str>()
                    .map(|s| (*s).to_owned())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_default();
                Err(RecorderError::Input {
                    field: "blueprint",
                    problem: format!("building the layout panicked: {what}"),
                })
            }),
            LayoutJob::Done(result) => result,
        }
    }
}

/// The timeline the viewer reads a blueprint on.
const BLUEPRINT_TIMELINE: &str = "blueprint";

/// A blueprint chunk on the `blueprint` timeline alone. Rerun's blueprint API also stamps each
/// chunk with the wall clock (`log_time`): that made two runs' layouts differ, and doubled the
/// columns of the blueprint's index in the file's footer, which is written after the run. The
/// column is dropped from the chunk's Arrow batch as it is (no decoding).
fn without_wall_clock(arrow: &ArrowMsg) -> Result<ArrowMsg, RecorderError> {
    let schema = arrow.batch.schema();
    let log_time = TimelineName::log_time();
    let keep: Vec<usize> = (0..schema.fields().len())
        .filter(|&i| schema.field(i).name() != log_time.as_str())
        .collect();
    Ok(ArrowMsg {
        chunk_id: arrow.chunk_id,
        batch: arrow.batch.project(&keep)?,
        on_release: None,
    })
}
