//! The event log and what it marks: text-log rows (`events/<source>` for the story,
//! `details/<source>` for debug and trace), event markers on each UAV's plots, the attach and
//! release times behind the per-pickup and per-handover tabs, and which tab the recording opens
//! on.

use rerun::{Scalars, TextLog};

use super::OpenOn;
use super::RecorderError;
use super::active::Active;
use super::blueprint::EventTab;
use super::buffers::{TimedRows, send_static};
use super::layout::{self, Layout};
use super::records::{EventKind, EventLevel, EventRecord, PointKind};
use super::style::{mark_style, text_log_level};

/// The text-log rows of one entity.
#[derive(Debug)]
pub(super) struct EventBuffer {
    rows: TimedRows<(rerun::TextLogLevel, String)>,
}

/// The markers of one kind on one plot of one UAV.
#[derive(Debug, Default)]
pub(super) struct MarkBuffer {
    styled: bool,
    kind: EventKind,
    rows: TimedRows<f64>,
}

impl Active {
    fn push_event(&mut self, path: &str, step: u64, time_s: f64, level: EventLevel, text: String) {
        self.events
            .entry(path.to_owned())
            .or_insert_with(|| EventBuffer {
                rows: TimedRows::default(),
            })
            .rows
            .push(step, time_s, (text_log_level(level), text));
    }

    pub(super) fn record_event(&mut self, event: &EventRecord) {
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

    /// Sends the buffered markers (their style with the first batch) and text-log rows as
    /// columns; the end of [`Active::flush`].
    pub(super) fn flush_events(&mut self) -> Result<(), RecorderError> {
        let rec = &self.rec;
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
    pub(super) fn event_tabs(&self) -> Vec<EventTab> {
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

    /// `tabs` with the one [`RecorderOptions::open_on`](super::RecorderOptions::open_on) names
    /// first (the viewer opens on the first tab), marked to get the camera.
    pub(super) fn opened_on(&self, mut tabs: Vec<EventTab>) -> Vec<EventTab> {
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
}
