//! The summary table's line per transit UAV: its goal, its arrival and its window.

use std::io::{self, Write};

use skyrelay::mission::MissionSummary;

/// One `transit:` line per UAV that flies a transit (none for a relay).
pub(super) fn write_transits(s: &MissionSummary, out: &mut dyn Write) -> io::Result<()> {
    for u in &s.uavs {
        let Some(t) = &u.transit else { continue };
        let window = match t.arrive_by_s {
            Some(by) => format!(
                " (by {by:.2} s: {})",
                if t.window_met { "met" } else { "missed" }
            ),
            None => String::new(),
        };
        writeln!(
            out,
            "transit:  {} to ENU [{:.2}, {:.2}, {:.2}] m: {}{window}",
            u.id,
            t.goal[0],
            t.goal[1],
            t.goal[2],
            match (t.arrived_s, t.goal_error_m) {
                (Some(a), Some(e)) => format!("arrived at {a:.2} s, {e:.3} m off"),
                _ => "never arrived".to_owned(),
            }
        )?;
    }
    Ok(())
}
