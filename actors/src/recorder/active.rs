//! The recorder's state while recording ([`Active`]): the stream, the scene and the buffers
//! the rooms fill and send ([`columns`](super::columns): the frames; [`events`](super::events):
//! the text log, plot markers and event tabs; [`scene`](super::scene): plans and contacts).
//! Building it logs the static scene and the series styles; it also notes when a live viewer
//! went away.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use rerun::RecordingStream;

use super::blueprint::{EventTab, LayoutBuild};
use super::buffers::Series;
use super::columns::{PayloadChannels, UavChannels, link_series, pair_distance_series};
use super::events::{EventBuffer, MarkBuffer};
use super::layout::Layout;
use super::records::SceneRecord;
use super::scene::log_static_scene;
use super::style::{style_distance, style_links, style_uav_series};
use super::{RecorderError, RecorderOptions};

/// The recorder's state while recording.
#[derive(Debug)]
pub(super) struct Active {
    pub(super) rec: RecordingStream,
    pub(super) scene: SceneRecord,
    /// Raised by the live viewer's sink when the viewer went away.
    pub(super) viewer_lost: Option<Arc<AtomicBool>>,
    /// The default layout went out at the start (a live viewer is among the sinks).
    pub(super) layout_sent: bool,
    /// The layout with the event tabs, being built since the payload was put down for good.
    pub(super) layout_build: Option<LayoutBuild>,
    /// The event tabs of the layout sent so far, if it had any.
    pub(super) tabs_sent: Option<Vec<EventTab>>,
    /// Time of the last frame sent before the loss was noticed [s].
    pub(super) viewer_lost_at: Option<f64>,
    /// Markers per entity path.
    pub(super) marks: BTreeMap<String, MarkBuffer>,
    /// Attach and release times of each UAV [s], for the event tabs.
    pub(super) attaches: Vec<Vec<f64>>,
    pub(super) releases: Vec<Vec<f64>>,
    pub(super) contacts: usize,
    pub(super) options: RecorderOptions,
    pub(super) layout: Layout,
    pub(super) steps: Vec<i64>,
    pub(super) times: Vec<f64>,
    pub(super) uavs: Vec<UavChannels>,
    pub(super) movers: Vec<Vec<[f32; 3]>>,
    /// Latency of every link [ms], one series per link.
    pub(super) latency: Option<Series>,
    /// Dropped messages of every link, one series per link.
    pub(super) dropped: Option<Series>,
    /// Distance of every UAV pair [m], one series per pair.
    pub(super) distance: Option<Series>,
    pub(super) payload: Option<PayloadChannels>,
    pub(super) events: BTreeMap<String, EventBuffer>,
    /// Frames recorded so far.
    pub(super) frames: u64,
    /// Time of the newest frame [s].
    pub(super) last_time_s: f64,
    /// Time of the newest frame sent to the sinks [s].
    pub(super) flushed_until_s: f64,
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

        let mut uavs = Vec::with_capacity(scene.uavs.len());
        for (i, info) in scene.uavs.iter().enumerate() {
            let ch = UavChannels::new(&layout, i, info);
            style_uav_series(&rec, &ch, i)?;
            uavs.push(ch);
        }

        let distance = pair_distance_series(&layout);
        if let Some(series) = &distance {
            style_distance(&rec, series, scene, &layout)?;
        }

        let (latency, dropped) = match link_series(scene, &layout) {
            Some((latency, dropped)) => {
                style_links(&rec, &latency, &dropped, scene)?;
                (Some(latency), Some(dropped))
            }
            None => (None, None),
        };

        let payload = scene
            .payload_half_extents_m
            .map(|_| PayloadChannels::new(&layout));

        let n = scene.uavs.len();
        Ok(Self {
            rec,
            scene: scene.clone(),
            viewer_lost: None,
            layout_sent: false,
            layout_build: None,
            tabs_sent: None,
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
