//! The event log and what it marks: text-log rows (`events/<source>` for the story,
//! `details/<source>` for debug and trace), event markers on each UAV's plots, the attach and
//! release times behind the per-pickup and per-handover tabs, and which tab the recording opens
//! on.

use std::collections::BTreeMap;

use rerun::{RecordingStream, Scalars, TextLog};
use skyrelay::DVec3;

use super::blueprint::EventTab;
use super::buffers::{TimedRows, send_static};
use super::error::RecorderError;
use super::layout::{self, Layout};
use super::options::OpenOn;
use super::records::{EventKind, EventLevel, EventRecord, PointKind, SceneRecord};
use super::style::{mark_style, text_log_level};

/// The text log and the event markers, from one flush to the next, and the attach and
/// release times behind the event tabs.
#[derive(Debug)]
pub(super) struct EventLog {
    /// Text-log rows per entity path.
    events: BTreeMap<String, EventBuffer>,
    /// Markers per entity path.
    marks: BTreeMap<String, MarkBuffer>,
    /// Attach and release times of each UAV [s], for the event tabs.
    attaches: Vec<Vec<f64>>,
    releases: Vec<Vec<f64>>,
    /// Where the UAV was at each attach and release, world NED [m] (what the tabs frame).
    attached_at_ned: Vec<Vec<DVec3>>,
    released_at_ned: Vec<Vec<DVec3>>,
}

/// What an event's UAV shows when the event is recorded.
#[derive(Debug, Clone, Copy)]
pub(super) struct UavAtEvent {
    /// What its marked plots show (z up [m], e_p z [m], estimated mass [kg], u_T [N]).
    pub(super) marks: [f64; 4],
    /// Where it is, world NED [m].
    pub(super) position_ned: DVec3,
}

/// The text-log rows of one entity.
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

impl EventLog {
    /// Empty, for `uavs` UAVs.
    pub(super) fn new(uavs: usize) -> Self {
        Self {
            events: BTreeMap::new(),
            marks: BTreeMap::new(),
            attaches: vec![Vec::new(); uavs],
            releases: vec![Vec::new(); uavs],
            attached_at_ned: vec![Vec::new(); uavs],
            released_at_ned: vec![Vec::new(); uavs],
        }
    }

    /// Release times of each UAV [s].
    pub(super) fn releases(&self) -> &[Vec<f64>] {
        &self.releases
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

    /// Buffers `event`'s text-log row and, for an event of a UAV with a marker, its markers
    /// where that UAV's plots are now (`uav`; `None`: no such UAV).
    pub(super) fn record(
        &mut self,
        event: &EventRecord,
        layout: &Layout,
        uav_now: Option<UavAtEvent>,
    ) {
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
        let Some(now) = uav_now else {
            return;
        };
        match event.kind {
            EventKind::Attach => {
                self.attaches[uav].push(event.time_s);
                self.attached_at_ned[uav].push(now.position_ned);
            }
            EventKind::Release => {
                self.releases[uav].push(event.time_s);
                self.released_at_ned[uav].push(now.position_ned);
            }
            _ => {}
        }
        for (plot, value) in layout::MARK_PLOTS.iter().zip(now.marks) {
            let path = format!("{}/{name}", layout.marks(uav, plot));
            let buf = self.marks.entry(path).or_default();
            buf.kind = event.kind;
            buf.rows.push(event.step, event.time_s, value);
        }
    }

    /// Sends the buffered markers (their style with the first batch) and text-log rows as
    /// columns; the end of every flush.
    pub(super) fn send(&mut self, rec: &RecordingStream) -> Result<(), RecorderError> {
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
        Ok(())
    }

    /// One tab per pickup (the first UAV's attaches) and per handover (UAV i's release and
    /// UAV i+1's attach), zoomed from 3 s before the first of its events to 10 s after the
    /// last (the pickup sag, the convergence, a shared hold).
    pub(super) fn tabs(&self, scene: &SceneRecord) -> Vec<EventTab> {
        let mut tabs = Vec::new();
        let name = |i: usize| scene.uavs[i].name.as_str();
        let attached_at = |i: usize, j: usize| self.attached_at_ned[i].get(j).copied();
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
                focus_ned: scene
                    .points
                    .iter()
                    .find(|p| p.kind == PointKind::Pickup)
                    .map(|p| p.position_ned),
                frame_ned: attached_at(0, j).into_iter().collect(),
                opens: false,
            });
        }
        for giver in 0..scene.uavs.len().saturating_sub(1) {
            let receiver = giver + 1;
            let Some(&attach) = self.attaches[receiver].first() else {
                continue;
            };
            // The giver's release nearest the receiver's attach.
            let nearest = self.releases[giver]
                .iter()
                .copied()
                .enumerate()
                .min_by(|(_, a), (_, b)| (a - attach).abs().total_cmp(&(b - attach).abs()));
            let release = nearest.map(|(_, r)| r);
            let zone = scene.handover_zones.get(giver);
            // The zone's edge along each axis, the giver at its release, the receiver at its
            // attach.
            let frame_ned = zone
                .into_iter()
                .flat_map(|z| {
                    [DVec3::X, DVec3::Y, DVec3::Z]
                        .into_iter()
                        .flat_map(move |a| {
                            [z.center_ned + z.radius_m * a, z.center_ned - z.radius_m * a]
                        })
                })
                .chain(nearest.and_then(|(k, _)| self.released_at_ned[giver].get(k).copied()))
                .chain(attached_at(receiver, 0))
                .collect();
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
                focus_ned: zone.map(|z| z.center_ned),
                frame_ned,
                opens: false,
            });
        }
        tabs
    }
}

/// `tabs` with the one `open_on` names ([`RecorderOptions::open_on`](super::RecorderOptions::open_on))
/// first (the viewer opens on the first tab), marked to get the camera.
pub(super) fn opened_on(open_on: OpenOn, mut tabs: Vec<EventTab>) -> Vec<EventTab> {
    let wanted = match open_on {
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
        tracing::warn!(open_on = ?open_on, "no such event in this run: the recording opens on the overview");
    }
    tabs
}
