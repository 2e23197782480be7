//! The position loops' table of `skyrelay run` (issue 32: the MPC's figures).

use std::io::{self, Write};

use skyrelay::mission::MissionSummary;

use super::{Table, opt};

/// The position loops' figures, when a UAV flew another loop than the PD (a PD run's output
/// is what it always was): solves, iterations, fallbacks, solves with the next command on
/// each constraint, commands clamped between solves and beyond the limits, and the solve
/// time (wall clock, `-` when untimed).
pub(super) fn print(out: &mut dyn Write, s: &MissionSummary) -> io::Result<()> {
    if s.uavs.iter().all(|u| u.control.is_pd()) {
        return Ok(());
    }
    writeln!(out)?;
    let mut t = Table::new([
        "uav",
        "loop",
        "solves",
        "mean iter",
        "max iter",
        "fallbacks",
        "at thrust",
        "at tilt",
        "at dive",
        "at speed",
        "at jerk",
        "at snap",
        "clamped",
        "beyond limits",
        "solve p50 [µs]",
        "solve p99 [µs]",
    ]);
    for u in &s.uavs {
        let c = &u.control;
        let f = c.loop_figures;
        let timed = s.wall.mpc_solves.iter().find(|m| m.uav == u.id);
        t.row([
            u.id.clone(),
            c.position.map_or("custom", |p| p.name()).to_owned(),
            f.solves.to_string(),
            format!("{:.2}", f.mean_iterations()),
            f.max_iterations.to_string(),
            f.fallbacks.to_string(),
            f.at_thrust.to_string(),
            f.at_tilt.to_string(),
            f.at_dive.to_string(),
            f.at_speed.to_string(),
            f.at_jerk.to_string(),
            f.at_snap.to_string(),
            f.clamped.to_string(),
            c.beyond_limits.to_string(),
            opt(timed.map(|m| m.median_us), 1),
            opt(timed.map(|m| m.p99_us), 1),
        ]);
    }
    t.write(out)
}
