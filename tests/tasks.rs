//! Tasks (issue 29 step 4): a UAV that carries nothing and flies a transit from its home to a
//! goal, beside the relay (`scenarios/relay-crossing.toml`) or without any payload. The
//! transit is planned, deconflicted, judged and reported like any leg; its window is a figure
//! that follows the window.

use serde_json::Value;
use skyrelay::mission::{MissionSetup, MissionSummary, OutcomeKind, Roles, run_plain};

fn relay_crossing_text() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/relay-crossing.toml");
    std::fs::read_to_string(path).expect("relay-crossing.toml")
}

fn load(text: &str, overrides: &[(&str, &str)]) -> MissionSetup {
    skyrelay::scenario::from_toml_with_overrides(text, "relay-crossing", overrides).expect("valid")
}

fn transit(s: &MissionSummary, uav: usize) -> &skyrelay::mission::summary::TransitSummary {
    s.uavs[uav].transit.as_ref().expect("a transit UAV")
}

fn uav_contacts(s: &MissionSummary) -> Vec<(String, String)> {
    s.safety
        .contacts
        .iter()
        .filter(|c| c.kind == "uav")
        .map(|c| (c.uav.clone(), c.with.clone()))
        .collect()
}

#[test]
fn a_transit_crossing_a_carriers_path_gives_way_and_touches_without_deconfliction() {
    let text = relay_crossing_text();
    let on = run_plain(&load(&text, &[])).expect("runs");
    assert_eq!(on.outcome, OutcomeKind::Completed, "{}", on.reason);
    assert!(uav_contacts(&on).is_empty());
    assert!(on.uavs[2].gave_way >= 1, "uav3 gives way to uav1");
    let t = transit(&on, 2);
    assert!(t.window_met && t.goal_error_m.expect("arrived") < 0.3);
    let off = run_plain(&load(&text, &[("sim.deconflict", "false")])).expect("runs");
    assert_eq!(off.outcome, OutcomeKind::Failed);
    assert_eq!(
        uav_contacts(&off),
        vec![("uav1".to_owned(), "uav3".to_owned())],
        "{}",
        off.reason
    );
    assert!(off.uavs.iter().all(|u| u.gave_way == 0));
}

#[test]
fn a_transit_that_arrives_after_its_window_is_reported_late_by_the_difference() {
    let text = relay_crossing_text();
    let in_time = run_plain(&load(&text, &[])).expect("runs");
    let t = transit(&in_time, 2);
    let arrived = t.arrived_s.expect("arrives");
    assert!(t.window_met, "arrives at {arrived} s, by 60 s");
    assert_eq!(t.late_s, Some(0.0));
    assert_eq!(t.arrive_by_s, Some(60.0));
    // The window moved 5 s before the arrival: the same flight (the window only judges), 5 s
    // late, the window missed; the mission still completes (lateness is a figure).
    let by = format!("{}", arrived - 5.0);
    let late = run_plain(&load(&text, &[("uav.2.arrive_by_s", &by)])).expect("runs");
    let l = transit(&late, 2);
    assert_eq!(l.arrived_s, Some(arrived));
    assert!(!l.window_met);
    assert!(
        (l.late_s.expect("a deadline") - 5.0).abs() < 1e-9,
        "{:?}",
        l.late_s
    );
    assert_eq!(late.outcome, OutcomeKind::Completed);
    // Departing 30 s later, past the carriers' crossing: it arrives after 60 s, late by the
    // difference.
    let later = run_plain(&load(&text, &[("uav.2.depart_after_s", "30")])).expect("runs");
    let d = transit(&later, 2);
    let arrived_later = d.arrived_s.expect("arrives");
    assert!(
        arrived_later > 60.0 && !d.window_met,
        "arrives at {arrived_later} s"
    );
    assert!((d.late_s.expect("a deadline") - (arrived_later - 60.0)).abs() < 1e-9);
}

/// The relay-crossing file written with the transit UAV first and the carriers in the other
/// order, `handover.order` naming the carriers as relay-crossing flies them: the same mission,
/// figure for figure (each UAV's under its own name).
#[test]
fn the_carrying_order_from_the_file_flies_the_same_mission_whatever_the_uav_order() {
    let text = relay_crossing_text();
    let mut parts = text.split("[[uav]]");
    let head = parts
        .next()
        .expect("the head")
        .replace("[handover]\n", "[handover]\norder = [\"uav1\", \"uav2\"]\n");
    let blocks: Vec<&str> = parts.collect();
    let uav = |name: &str| {
        let block = blocks
            .iter()
            .find(|b| b.contains(&format!("name = \"{name}\"")))
            .expect("named");
        format!("[[uav]]{}", block.trim_end())
    };
    let reordered = format!(
        "{head}{}\n\n{}\n\n{}\n",
        uav("uav3"),
        uav("uav2"),
        uav("uav1")
    );
    let first = load(&text, &[]);
    let second = load(&reordered, &[]);
    assert_eq!(second.uavs[0].name, "uav3");
    assert_eq!(second.roles.carrying_order(), &[2, 1]);
    assert_eq!(
        second.roles,
        Roles::with_transits(
            3,
            vec![2, 1],
            vec![(0, *first.roles.transit(2).expect("transit"))]
        )
        .expect("roles")
    );
    let a = serde_json::to_value(run_plain(&first).expect("runs")).expect("json");
    let mut b = serde_json::to_value(run_plain(&second).expect("runs")).expect("json");
    let uavs = b["uavs"].as_array().expect("a list").clone();
    b["uavs"] = Value::Array([2, 1, 0].map(|i| uavs[i].clone()).to_vec());
    assert_eq!(a["outcome"], "completed");
    for key in a.as_object().expect("an object").keys() {
        assert_eq!(a[key], b[key], "`{key}` differs with the UAVs reordered");
    }
}

/// `scenarios/swap-4.toml` (written by `examples/swap_scenes.rs`): four transit UAVs swap to
/// the antipodes of a circle, no payload. Completed when every UAV is at its goal with no
/// contact; their straight paths all cross the centre, so without deconfliction they touch.
#[test]
fn a_mission_without_payload_completes_when_every_transit_is_at_its_goal() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/swap-4.toml");
    let text = std::fs::read_to_string(path).expect("swap-4.toml");
    let setup = skyrelay::scenario::from_toml_str(&text, "swap-4").expect("valid");
    assert!(!setup.roles.carries_payload());
    assert!(setup.handover.points_ned.is_empty());
    let s = run_plain(&setup).expect("runs");
    assert_eq!(s.outcome, OutcomeKind::Completed, "{}", s.reason);
    assert_eq!(s.reason, "all 4 transit UAVs reached their goals");
    assert!(s.handovers.is_empty() && !s.payload.delivered);
    let last = s
        .uavs
        .iter()
        .map(|u| {
            let t = u.transit.as_ref().expect("every UAV flies a transit");
            assert!(
                t.window_met && t.goal_error_m.expect("arrived") < 0.3,
                "{}",
                u.id
            );
            t.arrived_s.expect("arrived")
        })
        .fold(0.0, f64::max);
    // The mission ends at the tick after the last arrival is judged.
    assert!(s.sim_time_s >= last && s.sim_time_s <= last + 0.1 + 1e-9);
    let off = skyrelay::scenario::from_toml_with_overrides(
        &text,
        "swap-4",
        &[("sim.deconflict", "false")],
    )
    .expect("valid");
    let off = run_plain(&off).expect("runs");
    assert_eq!(off.outcome, OutcomeKind::Failed);
    assert!(uav_contacts(&off).len() >= 2, "{}", off.reason);
}

#[test]
fn a_mission_stopped_before_a_transit_arrives_names_that_transit_not_a_landing() {
    // swap-4 cut at 25 s, before its last arrival (seed 1: 33.05 s): the reason names the first
    // transit still on its way. A transit hovers at its goal once there, so "never landed"
    // (the carriers' wording, which it got before) would be wrong.
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/swap-4.toml");
    let text = std::fs::read_to_string(path).expect("swap-4.toml");
    let cut = |limit: &str| {
        let setup = skyrelay::scenario::from_toml_with_overrides(
            &text,
            "swap-4",
            &[("sim.time_limit_s", limit)],
        )
        .expect("valid");
        run_plain(&setup).expect("runs")
    };
    let s = cut("25");
    assert_eq!(s.outcome, OutcomeKind::Failed);
    let waited: Vec<&str> = s
        .uavs
        .iter()
        .filter(|u| u.transit.as_ref().is_some_and(|t| t.arrived_s.is_none()))
        .map(|u| u.id.as_str())
        .collect();
    assert!(
        !waited.is_empty(),
        "every transit arrived by 25 s: {}",
        s.reason
    );
    assert!(
        s.reason.contains(&format!(
            "{} never reached its goal: it was in phase transit",
            waited[0]
        )),
        "{}",
        s.reason
    );
    assert!(!s.reason.contains("never landed"), "{}", s.reason);
}

/// A transit is timed at the trajectory's limits, not by the relay's route time: swap-4's
/// chords (16 m, straight in the empty world) each take the septic law's shortest time,
/// `max(35/16 · L / v_max, sqrt(84√5/25 · L / a_max))` = 35/16 · 16 / 3 s at 3 m/s and 1 m/s².
#[test]
fn a_transit_leg_takes_the_septic_laws_shortest_time_at_the_limits() {
    use skyrelay::mission::MissionPlanner;
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/swap-4.toml");
    let setup = skyrelay::scenario::load(path).expect("valid");
    let plan = MissionPlanner::new(&setup)
        .expect("planner")
        .plan_all()
        .expect("plans");
    let (v, a) = (
        setup.trajectory.max_speed_m_s,
        setup.trajectory.max_acceleration_m_s2,
    );
    for (uav, legs) in plan.legs.iter().enumerate() {
        assert_eq!(legs.len(), 1, "a transit has one leg");
        let w = &legs[0].plan.waypoints_ned;
        assert_eq!(w.len(), 2, "uav {uav}: the straight chord");
        let l = w[0].distance(w[1]);
        assert!((l - 16.0).abs() < 1e-9);
        let shortest = (35.0 / 16.0 * l / v).max((84.0 * 5f64.sqrt() / 25.0 * l / a).sqrt());
        assert!(
            (legs[0].duration_s() - shortest).abs() < 1e-6,
            "uav {uav}: {} s against {shortest} s",
            legs[0].duration_s()
        );
    }
}
