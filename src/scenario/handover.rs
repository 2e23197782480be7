//! `[handover]`: the carrying order ([`roles`]), the handover points (one per consecutive
//! pair of carriers, each free for a UAV centre), the transfer distance, the mid-air geometry and timings, and the defaults derived
//! from other keys ([`derived_defaults`], the only place they are computed).

use serde::Deserialize;

use super::checks::{MAX_TIME_S, Result, TIME_WHY, check_free, field, open_lo, point, positive};
use super::sim::RawSim;
use crate::mission::setup::{meet_offset_problem, worst_round_trip_s};
use crate::mission::{
    HandoverMode, HandoverProtocol, HandoverSetup, LinkProfile, Roles, SyncRule, Transit,
};
use crate::world::World;

/// `[handover]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(crate) struct RawHandover {
    pub points: Option<Vec<[f64; 3]>>,
    /// The UAVs' names in the order they carry the payload (`None`: the `[[uav]]` order).
    pub order: Option<Vec<String>>,
    pub mode: HandoverMode,
    pub protocol: HandoverProtocol,
    pub dsync_m: f64,
    pub sync: SyncRule,
    pub inherit_mass: bool,
    pub meet_offset_m: Option<f64>,
    pub min_separation_m: f64,
    pub shared_hold_timeout_s: Option<f64>,
    pub regrip_after_s: f64,
}

impl Default for RawHandover {
    fn default() -> Self {
        Self {
            points: None,
            order: None,
            mode: HandoverMode::default(),
            protocol: HandoverProtocol::default(),
            dsync_m: 0.5,
            sync: SyncRule::default(),
            inherit_mass: true,
            meet_offset_m: None,
            min_separation_m: 0.3,
            shared_hold_timeout_s: None,
            regrip_after_s: 2.0,
        }
    }
}

impl RawHandover {
    /// `points` (ENU), or the report's one handover point; `true` when it is the default.
    pub fn points_or_default(&self) -> (Vec<[f64; 3]>, bool) {
        match &self.points {
            Some(points) => (points.clone(), false),
            None => (vec![[10.0, 15.0, 16.5]], true),
        }
    }
}

/// Who carries the payload in which order: `handover.order` (the carriers' names, each
/// once), or the `[[uav]]` order of the UAVs that carry; the others fly their `transits`
/// (by `[[uav]]` index). Handover point `h` is between the `h`-th and `(h + 1)`-th carrier.
pub(super) fn roles(
    h: &RawHandover,
    names: &[String],
    transits: &[Option<Transit>],
) -> Result<Roles> {
    let flying: Vec<(usize, Transit)> = transits
        .iter()
        .enumerate()
        .filter_map(|(u, t)| t.map(|t| (u, t)))
        .collect();
    let carriers: Vec<usize> = (0..names.len())
        .filter(|&u| transits[u].is_none())
        .collect();
    if carriers.len() == 1 {
        return field(
            "uav",
            "a relay needs at least 2 carriers (UAVs with task = \"carry\"), got 1: give the payload to two or more, or make every UAV a transit for a mission without payload",
        );
    }
    let Some(order) = &h.order else {
        return Roles::with_transits(names.len(), carriers, flying)
            .or_else(|e| field("uav", e.to_string()));
    };
    let mut chain = Vec::with_capacity(order.len());
    for (i, name) in order.iter().enumerate() {
        let path = format!("handover.order[{i}]");
        let Some(uav) = names.iter().position(|n| n == name) else {
            return field(
                path,
                format!("no UAV is named {name:?} (the UAVs: {})", names.join(", ")),
            );
        };
        if transits[uav].is_some() {
            return field(
                path,
                format!("{name:?} flies a transit (task = \"transit\"): it carries nothing"),
            );
        }
        if chain.contains(&uav) {
            return field(
                path,
                format!("{name:?} is named twice: each UAV carries once"),
            );
        }
        chain.push(uav);
    }
    if chain.len() != carriers.len() {
        let missing: Vec<&str> = carriers
            .iter()
            .filter(|u| !chain.contains(u))
            .map(|&u| names[u].as_str())
            .collect();
        let every = if flying.is_empty() { "UAV" } else { "carrier" };
        return field(
            "handover.order",
            format!(
                "must name every {every} once; missing: {}",
                missing.join(", ")
            ),
        );
    }
    Roles::with_transits(names.len(), chain, flying)
        .or_else(|e| field("handover.order", e.to_string()))
}

/// Base of the default shared-hold timeout, to which twice the slowest link's round trip is
/// added [s].
pub const SHARED_HOLD_TIMEOUT_BASE_S: f64 = 5.0;

/// The values of `[handover]` that default to a function of other keys, as
/// `(meet_offset_m, shared_hold_timeout_s)`: the file's own where given, else the meeting
/// offset halfway between touching (`2 · sim.uav_radius_m`) and `dsync_m` [m], and the hold's
/// timeout [`SHARED_HOLD_TIMEOUT_BASE_S`] plus twice the slowest link's round trip [s].
pub(super) fn derived_defaults(h: &RawHandover, sim: &RawSim, links: &[LinkProfile]) -> (f64, f64) {
    let meet_offset_m = h
        .meet_offset_m
        .unwrap_or(0.5 * (2.0 * sim.uav_radius_m + h.dsync_m));
    let shared_hold_timeout_s = h
        .shared_hold_timeout_s
        .unwrap_or_else(|| SHARED_HOLD_TIMEOUT_BASE_S + 2.0 * worst_round_trip_s(links));
    (meet_offset_m, shared_hold_timeout_s)
}

/// `[handover]` for `n_carriers` carriers among `n_uavs` UAVs in `world` (`clearance_m`:
/// `planner.clearance_m`), the derived defaults resolved against `sim` and the UAVs' `links`.
/// Without carriers there is no handover: the default is no point.
pub(super) fn handover(
    h: &RawHandover,
    n_carriers: usize,
    n_uavs: usize,
    sim: &RawSim,
    links: &[LinkProfile],
    world: &World,
    clearance_m: f64,
) -> Result<HandoverSetup> {
    let (raw_points, default_points) = match (&h.points, n_carriers) {
        (None, 0) => (Vec::new(), true),
        _ => h.points_or_default(),
    };
    if raw_points.len() + 1 != n_carriers.max(1) {
        let who = if n_carriers == n_uavs {
            "UAVs"
        } else {
            "carriers"
        };
        return field(
            "handover.points",
            format!(
                "{n_carriers} {who} need {} handover points (one per consecutive pair), got {}{}",
                n_carriers.saturating_sub(1),
                raw_points.len(),
                if default_points { " (the default)" } else { "" }
            ),
        );
    }
    let points_ned = raw_points
        .iter()
        .enumerate()
        .map(|(i, q)| {
            let path = format!("handover.points[{i}]");
            let p = point(&path, *q)?;
            check_free(world, &path, p, clearance_m)?;
            Ok(p)
        })
        .collect::<Result<Vec<_>>>()?;
    positive("handover.dsync_m", h.dsync_m)?;
    positive("handover.min_separation_m", h.min_separation_m)?;
    let touch = 2.0 * sim.uav_radius_m;
    if !(h.dsync_m > touch && h.dsync_m <= 10.0) {
        return field(
            "handover.dsync_m",
            format!(
                "must be > 2 × sim.uav_radius_m = {touch} m (closer than that the UAVs touch before the transfer triggers) and <= 10 m, got {}",
                h.dsync_m
            ),
        );
    }
    // Refused in any mode (a relay does not use it, but a value given is a value meant).
    if let Some(problem) = h
        .meet_offset_m
        .and_then(|offset| meet_offset_problem(offset, h.dsync_m, sim.uav_radius_m))
    {
        return field("handover.meet_offset_m", problem);
    }
    if let Some(timeout) = h.shared_hold_timeout_s {
        open_lo(
            "handover.shared_hold_timeout_s",
            timeout,
            0.0,
            MAX_TIME_S,
            " s",
            TIME_WHY,
        )?;
    }
    open_lo(
        "handover.regrip_after_s",
        h.regrip_after_s,
        0.0,
        60.0,
        " s",
        "a minute's wait after an aborted hold is the handover given up",
    )?;
    let (meet_offset_m, shared_hold_timeout_s) = derived_defaults(h, sim, links);
    Ok(HandoverSetup {
        points_ned,
        mode: h.mode,
        protocol: h.protocol,
        dsync_m: h.dsync_m,
        sync: h.sync,
        inherit_mass: h.inherit_mass,
        meet_offset_m,
        min_separation_m: h.min_separation_m,
        shared_hold_timeout_s,
        regrip_after_s: h.regrip_after_s,
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn derived_defaults_are_computed_from_the_keys_they_follow() {
        // Meeting offset halfway between touching (2 × 0.2 m) and dsync.
        let s = super::super::from_toml_str("[handover]\ndsync_m = 0.8\n", "t").expect("valid");
        assert!((s.handover.meet_offset_m - 0.6).abs() < 1e-12);
        // Hold timeout: 5 s plus twice the slowest round trip, 2 (0.3 + 0.1) s.
        let s = super::super::from_toml_str(
            "[comms]\nlatency_s = 0.1\n[[comms.link]]\nuav = \"uav2\"\nlatency_s = 0.2\njitter_s = 0.1\n",
            "t",
        )
        .expect("valid");
        assert!((s.handover.shared_hold_timeout_s - 6.2).abs() < 1e-12);
        // Given values are kept.
        let s = super::super::from_toml_str(
            "[handover]\nmeet_offset_m = 0.42\nshared_hold_timeout_s = 9\n",
            "t",
        )
        .expect("valid");
        assert_eq!(s.handover.meet_offset_m, 0.42);
        assert_eq!(s.handover.shared_hold_timeout_s, 9.0);
    }
}
