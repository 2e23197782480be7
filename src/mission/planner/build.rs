//! Trajectory builders for the legs that need more than one law, and the handover
//! geometry: a receiver's meeting point, its standoff and a relay giver's exit.

use super::*;

/// `cfg` with the septic law (stops at every waypoint).
pub(super) fn septic_law(cfg: &TrajectoryConfig) -> TrajectoryConfig {
    TrajectoryConfig {
        law: TimeLaw::Septic,
        ..cfg.clone()
    }
}

/// The configured split's shares of `duration_s` for the last `last` segments of
/// `waypoints` (at most all but one) [s].
pub(super) fn shares_of_last(
    cfg: &TrajectoryConfig,
    waypoints: &[DVec3],
    duration_s: f64,
    last: usize,
) -> Result<Vec<f64>, TrajectoryError> {
    let shares = split_durations(waypoints, duration_s, cfg.split)?;
    let last = last.min(shares.len().saturating_sub(1));
    Ok(shares[shares.len() - last..].to_vec())
}

/// The route with `cfg`, ending at rest, then its last `last_s.len()` segments as septic
/// segments of `last_s` seconds each; `duration_s` in all. A UAV stopped at the end of the
/// route (a receiver at its gate) is then told to stand still where it stands, and the
/// septic segments are the straight lines the planner checked. With no septic segments (or
/// none left for the route) the whole leg is flown with `cfg`.
pub(super) fn route_then_septic(
    cfg: &TrajectoryConfig,
    waypoints: &[DVec3],
    duration_s: f64,
    last_s: &[f64],
    free: &dyn Fn(DVec3, DVec3) -> bool,
) -> Result<Trajectory, TrajectoryError> {
    let n = waypoints.len();
    let k = last_s.len();
    if k == 0 || n < k + 2 {
        return Trajectory::build(cfg, waypoints, duration_s, 0.0, free);
    }
    let fixed_s: f64 = last_s.iter().sum();
    let mut trajectory =
        Trajectory::build(cfg, &waypoints[..n - k], duration_s - fixed_s, 0.0, free)?;
    let septic = septic_law(cfg);
    for (j, &t) in last_s.iter().enumerate() {
        let i = n - k - 1 + j;
        trajectory.append(Trajectory::build(
            &septic,
            &waypoints[i..i + 2],
            t,
            0.0,
            free,
        )?)?;
    }
    Ok(trajectory)
}

/// How far out (level) from its handover point the receiver's planned leg 0 ends, where it
/// waits or from where it moves in (relay: `RELAY_STANDOFF_M`; mid-air: `MEET_STANDOFF_M`) [m].
pub fn standoff_distance_m(mode: HandoverMode) -> f64 {
    match mode {
        HandoverMode::Relay => RELAY_STANDOFF_M,
        HandoverMode::MidAir => MEET_STANDOFF_M,
    }
}

/// The receiver's pickup point (relay: the handover point; mid-air: its meeting point,
/// `meet_offset_m` from the handover point), its standoff on the same level line (relay:
/// `RELAY_STANDOFF_M` out; mid-air: `MEET_STANDOFF_M`), and, relay only, the giver's exit as far
/// out on the opposite side. The line points towards the receiver's home if every point is
/// free, the level moves are free and the planner's vertical approach down to the standoff is
/// free; else the first such of seven more directions 45° apart.
pub(super) fn meeting_point(
    setup: &MissionSetup,
    h: usize,
    point: DVec3,
) -> Result<(DVec3, DVec3, Option<DVec3>), MissionError> {
    let home = setup.uavs[setup.roles.handover(h).receiver].home_ned;
    let towards = DVec3::new(home.x - point.x, home.y - point.y, 0.0);
    let base = if towards.length() > 1e-9 {
        towards.normalize()
    } else {
        DVec3::X
    };
    let clearance = setup.planner.clearance_m;
    let world = &setup.world;
    let relay = setup.handover.mode == HandoverMode::Relay;
    let (offset, standoff) = if relay {
        (0.0, RELAY_STANDOFF_M)
    } else {
        (setup.handover.meet_offset_m, MEET_STANDOFF_M)
    };
    for j in 0..8 {
        let a = j as f64 * std::f64::consts::FRAC_PI_4;
        let dir = DVec3::new(
            base.x * a.cos() - base.y * a.sin(),
            base.x * a.sin() + base.y * a.cos(),
            0.0,
        );
        let m = point + dir * offset;
        let w = point + dir * standoff;
        let exit = relay.then(|| point - dir * RELAY_STANDOFF_M);
        let exit_free = exit.is_none_or(|e| {
            world.is_point_free(e, clearance) && world.is_segment_free(point, e, clearance)
        });
        if world.is_point_free(m, clearance)
            && world.is_point_free(w, clearance)
            && world.is_segment_free(w, m, clearance)
            && world.is_segment_free(w, w - DVec3::Z * setup.planner.approach_height_m, clearance)
            && exit_free
        {
            return Ok((m, w, exit));
        }
    }
    let problem = if relay {
        format!(
            "no free standoff and exit {RELAY_STANDOFF_M} m out on either side (level) of relay handover point {}",
            h + 1
        )
    } else {
        format!(
            "no free meeting point {} m (with a free standoff {MEET_STANDOFF_M} m) around handover point {}",
            setup.handover.meet_offset_m,
            h + 1
        )
    };
    Err(MissionError::InvalidConfig {
        field: if relay {
            "handover.points"
        } else {
            "handover.meet_offset_m"
        },
        problem,
    })
}
