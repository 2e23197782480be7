//! What the mission's end becomes: the safety contacts (markers and events) and the summary
//! table as the text log's last event.

use skyrelay::DVec3;
use skyrelay::mission::MissionSummary;

use crate::recorder::records::{ContactRecord, EventKind, EventLevel, EventRecord};
use crate::story::{fmt_enu, name_of};

/// where its UAV was at the deepest point of the episode (the referee's physics-step check).
pub fn contact_records(
    summary: &MissionSummary,
    names: &[String],
    tick_s: f64,
) -> Vec<ContactRecord> {
    summary
        .safety
        .contacts
        .iter()
        .filter_map(|c| {
            let uav = names.iter().position(|n| *n == c.uav)?;
            let position_ned = skyrelay::frames::enu_to_ned(DVec3::from_array(c.at_enu));
            let step = if tick_s > 0.0 {
                (c.start_s / tick_s).floor().max(0.0) as u64
            } else {
                0
            };
            let what = match c.kind {
                "moving-obstacle" => format!("moving obstacle {}", c.with),
                "uav" => format!("{} (closer than allowed)", c.with),
                _ => c.with.clone(),
            };
            Some(ContactRecord {
                step,
                time_s: c.start_s,
                uav,
                with: format!(
                    "{what}, {:.1} cm deep for {:.3} s",
                    c.max_depth_m * 100.0,
                    c.duration_s
                ),
                position_ned,
            })
        })
        .collect()
}

/// The event of a contact: a warning of its UAV, `contact with <what> at ENU (…) m`.
pub fn contact_event_record(names: &[String], c: &ContactRecord) -> EventRecord {
    EventRecord {
        step: c.step,
        time_s: c.time_s,
        level: EventLevel::Warn,
        source: Some(name_of(names, c.uav).to_owned()),
        text: format!("contact with {} at {}", c.with, fmt_enu(c.position_ned)),
        kind: EventKind::Contact,
        uav: Some(c.uav),
    }
}

/// The summary table at the end of the log (the text `skyrelay run` prints, without the wall
/// times, which differ between runs of one seed), one event of the mission at the outcome's
/// time.
pub fn summary_event_record(k: u64, summary: &MissionSummary) -> EventRecord {
    let summary = summary.without_wall_times();
    let mut table = Vec::new();
    let text = match crate::report::print_summary(&mut table, &summary) {
        Ok(()) => String::from_utf8_lossy(&table).trim_end().to_owned(),
        Err(e) => format!("(summary table unavailable: {e})"),
    };
    EventRecord {
        step: k,
        time_s: summary.sim_time_s,
        level: EventLevel::Info,
        source: None,
        text: format!("summary\n{text}"),
        kind: EventKind::Other,
        uav: None,
    }
}
