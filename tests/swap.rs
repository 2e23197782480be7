//! The swap benchmark's failures (issue 33 items 2 and 4), each pinned where it was found:
//! UAVs on a circle flying to the antipodes, every pair's paths crossing at the centre, so
//! the traffic rules' holds and replans do all the work.

use glam::DVec3;
use skyrelay::mission::{
    Leg, LegId, MissionPlanner, MissionSetup, OutcomeKind, ReplanRequest, TrafficRules, run_plain,
};
use skyrelay::spacetime::{Committed, TimedPath};

fn swap_4(overrides: &[(&str, &str)]) -> MissionSetup {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/swap-4.toml");
    skyrelay::scenario::load_with_overrides(path, overrides).expect("swap-4 loads")
}

/// swap-4 over the radio with the delay check, seed 8 (found 2026-12-24): uav2 stood 2.9 m in
/// front of uav4, on its chord, each giving way to the other (uav2 has the right of way;
/// uav4 stands still). uav4's replans failed six candidates a time: each was planned around
/// a box as wide as uav2's sphere, so 0.6 m past its centre, which the check in time (0.6 m)
/// refused at the rounded corners, and the traffic rules (0.9 m) would have held anyway. The
/// replan now passes a UAV at the traffic rules' separation: at every physics step of the new
/// leg uav4 keeps more than it from where uav2 stands.
#[test]
fn a_replan_around_a_uav_standing_on_the_chord_keeps_the_traffic_separation() {
    let setup = swap_4(&[("seed", "8"), ("sim.v2v", "radio")]);
    let planner = MissionPlanner::new(&setup).expect("plans");
    // Where the two stood at 9.1 s (the failed replan's message), world NED [m].
    let uav4_ned = DVec3::new(2.0, 10.02, -5.0);
    let uav2_ned = DVec3::new(4.82, 9.98, -5.61);
    let standing = Committed {
        uav: 1,
        radius_m: setup.uav_radius_m,
        path: TimedPath::Samples {
            start_s: 9.1,
            step_s: 0.25,
            points_ned: vec![uav2_ned; 13],
        },
    };
    let request = ReplanRequest {
        leg: LegId {
            uav: 3,
            leg: Leg::Transit,
        },
        from_ned: uav4_ned,
        time_s: 9.1,
        attempt: 0,
        depart_s: 9.2,
        others: vec![standing],
        average_speed_m_s: 16.0 / 11.67,
    };
    let leg = planner.replan(&request).expect("a path around uav2");
    let separation = TrafficRules::for_setup(&setup).separation_m;
    let traj = &leg.trajectory;
    let steps = (traj.duration_s() / 1e-3).ceil() as usize;
    let closest = (0..=steps)
        .map(|k| {
            let t = traj.start_time_s() + k as f64 * 1e-3;
            traj.at(t).position_ned.distance(uav2_ned)
        })
        .fold(f64::INFINITY, f64::min);
    assert!(
        closest > separation,
        "the new leg passes {closest:.3} m from uav2's centre, inside the {separation} m separation"
    );
}

/// The three failures of swap-4 over a perfect radio with the delay check (47 of 50 seeds
/// before the replan passed a standing UAV at the traffic separation): seed 1 a contact
/// (uav2 and uav4, 16.1 cm deep), seeds 8 and 19 two UAVs holding for each other to the time
/// limit. Each now completes with every pair of centres farther apart than both spheres.
#[test]
fn swap_4_over_the_radio_with_the_delay_check_completes_on_its_failed_seeds() {
    for seed in ["1", "8", "19"] {
        let setup = swap_4(&[("seed", seed), ("sim.v2v", "radio")]);
        let touching = 2.0 * setup.uav_radius_m;
        let s = run_plain(&setup).expect("runs");
        assert_eq!(
            s.outcome,
            OutcomeKind::Completed,
            "seed {seed}: {}",
            s.reason
        );
        let closest = s.safety.min_separation_m.expect("several UAVs");
        assert!(closest > touching, "seed {seed}: closest {closest:.3} m");
    }
}

/// swap-4 over a radio of 200 ms latency with the delay check (the sweep's first run, before
/// the fixes: a contact on every seed). Two causes, both fixed: uav4 gave way to uav2 by
/// backing up, and uav2 flew on into where the back-up ended (0.40 m between centres: the
/// traffic rules now give way to a UAV that gives way and comes to rest); and uav2, replanned
/// to its goal beside uav4, started its new leg and held again a tick later at every replan,
/// creeping into contact (28.9 cm deep: a replanned leg now starts only if the check of the
/// way lets it leave the hold). It completes with every pair farther apart than the traffic
/// rules' passing distance.
#[test]
fn swap_4_over_a_200_ms_radio_with_the_delay_check_completes_without_contact() {
    let setup = swap_4(&[
        ("seed", "1"),
        ("sim.v2v", "radio"),
        ("comms.latency_s", "0.2"),
    ]);
    let s = run_plain(&setup).expect("runs");
    assert_eq!(s.outcome, OutcomeKind::Completed, "{}", s.reason);
    let passing = TrafficRules::for_setup(&setup).passing_m;
    let closest = s.safety.min_separation_m.expect("several UAVs");
    assert!(closest > passing, "closest {closest:.3} m");
}
