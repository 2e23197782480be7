//! The recorder's state while recording ([`Active`]): the stream, the scene and what the rooms
//! buffer and send ([`columns`](super::columns): the frames; [`events`](super::events): the
//! text log, plot markers and event tabs; [`scene`](super::scene): the static scene, plans and
//! contacts). Each room knows only its own buffers; this file hands every record to the rooms
//! that need it and fixes the order in which they send. Building it logs the static scene and
//! the series styles; it also notes when a live viewer went away.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use rerun::RecordingStream;

use super::blueprint::EventTab;
use super::blueprint_messages::LayoutBuild;
use super::columns::Frames;
use super::error::RecorderError;
use super::events::{EventLog, opened_on};
use super::layout::Layout;
use super::options::RecorderOptions;
use super::records::{ContactRecord, EventRecord, FrameRecord, PlanRecord, SceneRecord};
use super::scene::{draw_contact, log_static_scene, record_plan};

/// The recorder's state while recording.
#[derive(Debug)]
pub(super) struct Active {
    pub(super) rec: RecordingStream,
    pub(super) scene: SceneRecord,
    /// Raised by the live viewer's sink when the viewer went away.
    pub(super) viewer_lost: Option<Arc<AtomicBool>>,
    /// The layout with the event tabs, being built since the payload was put down for good.
    pub(super) layout_build: Option<LayoutBuild>,
    /// The event tabs of the layout sent so far, if it had any.
    pub(super) tabs_sent: Option<Vec<EventTab>>,
    /// Time of the last frame sent before the loss was noticed [s].
    pub(super) viewer_lost_at: Option<f64>,
    options: RecorderOptions,
    layout: Layout,
    frames: Frames,
    log: EventLog,
    /// Contacts drawn so far.
    contacts: usize,
    /// Time of the newest frame [s].
    last_time_s: f64,
    /// Time of the newest frame sent to the sinks [s].
    flushed_until_s: f64,
}

impl Active {
    /// Logs the static scene and the series styles, and starts with empty buffers.
    pub(super) fn new(
        rec: RecordingStream,
        scene: &SceneRecord,
        layout: Layout,
        options: RecorderOptions,
    ) -> Result<Self, RecorderError> {
        log_static_scene(&rec, scene, &layout, &options)?;
        let frames = Frames::new(&rec, scene, &layout)?;
        Ok(Self {
            rec,
            scene: scene.clone(),
            viewer_lost: None,
            layout_build: None,
            tabs_sent: None,
            viewer_lost_at: None,
            log: EventLog::new(scene.uavs.len()),
            frames,
            contacts: 0,
            last_time_s: 0.0,
            flushed_until_s: 0.0,
            layout,
            options,
        })
    }

    /// Buffers one frame; every [`RecorderOptions::flush_every_frames`] frames everything
    /// buffered is sent, and a layout built since the last flush goes out behind its frames.
    pub(super) fn record_frame(&mut self, frame: &FrameRecord) -> Result<(), RecorderError> {
        self.frames
            .push(frame, &self.options, &self.layout, &mut self.log)?;
        self.last_time_s = frame.time_s;
        if self.frames.buffered() >= self.options.flush_every_frames {
            self.flush()?;
            self.send_built_layout()?;
        }
        Ok(())
    }

    /// Buffers one event (text log, markers, the attach and release times of the tabs).
    pub(super) fn record_event(&mut self, event: &EventRecord) {
        let now = event.uav.and_then(|i| self.frames.uav_now(i));
        self.log.record(event, &self.layout, now);
    }

    /// Draws a plan, at its time.
    pub(super) fn record_plan(&mut self, plan: &PlanRecord) -> Result<(), RecorderError> {
        record_plan(&self.rec, &self.scene, &self.layout, &self.options, plan)
    }

    /// Draws a contact marker and logs the contact's event.
    pub(super) fn record_contact(
        &mut self,
        contact: &ContactRecord,
        event: &EventRecord,
    ) -> Result<(), RecorderError> {
        draw_contact(&self.rec, &self.scene, contact, self.contacts)?;
        self.contacts += 1;
        self.record_event(event);
        Ok(())
    }

    /// Sends every buffer: the frames' columns, then the markers and the text log.
    pub(super) fn flush(&mut self) -> Result<(), RecorderError> {
        self.note_viewer_loss();
        self.frames.send(&self.rec, &self.layout)?;
        self.log.send(&self.rec)?;
        self.flushed_until_s = self.last_time_s;
        Ok(())
    }

    /// Release times of each UAV so far [s].
    pub(super) fn releases(&self) -> &[Vec<f64>] {
        self.log.releases()
    }

    /// The event tabs so far, the one the recording opens on first.
    pub(super) fn tabs(&self) -> Vec<EventTab> {
        opened_on(self.options.open_on, self.log.tabs(&self.scene))
    }

    /// Sends the layout being built, once it is (waits for it).
    pub(super) fn send_built_layout(&mut self) -> Result<(), RecorderError> {
        if let Some(build) = self.layout_build.take() {
            let tabs = build.tabs().to_vec();
            build.wait()?.send(&self.rec);
            self.tabs_sent = Some(tabs);
        }
        Ok(())
    }

    /// Notes when the live viewer went away (the time of the last frame sent so far).
    pub(super) fn note_viewer_loss(&mut self) {
        if self.viewer_lost_at.is_none()
            && self
                .viewer_lost
                .as_ref()
                .is_some_and(|l| l.load(Ordering::Relaxed))
        {
            self.viewer_lost_at = Some(self.flushed_until_s);
        }
    }
}
