//! The Rerun writer: [`Recorder`] takes the plain records ([`records`](super::records)) and
//! sends them to a sink, each room of the recorder drawing its part (see the
//! [module docs](super)). [`MissionRecorder`](super::MissionRecorder) is the mission's way in;
//! the synthetic mission and the tests use the writer directly.

use rerun::RecordingStream;

use super::active::Active;
use super::blueprint_messages::{LayoutBuild, send_blueprint};
use super::error::RecorderError;
use super::layout::Layout;
use super::options::RecorderOptions;
use super::records::{ContactRecord, EventKind, EventRecord, FrameRecord, PlanRecord, SceneRecord};
use super::sink::{self, RecordSink, recording_id};

/// What [`Recorder::finish`] has to report beyond success.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RecordingReport {
    /// The live viewer went away; the live view lacks the data after about this simulated time
    /// [s] (the last frame sent before the loss was noticed). `None`: no live viewer, or it
    /// stayed to the end.
    pub viewer_lost_after_s: Option<f64>,
}

/// Writes a run to Rerun; see the [module docs](super).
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
