//! The MPC position loop (issue 32) on the bundled missions with every other key at its
//! default: the report's 800 rad/s attitude filter, which the jerk-planning MPC could not fly
//! (paper-test1 failed). Run with `--release`: each mission simulates minutes at 1 kHz.

use skyrelay::control::PositionFigures;
use skyrelay::mission::{MissionSummary, OutcomeKind, run_plain};

mod common;
use common::scenario;

fn run(name: &str, overrides: &[(&str, &str)]) -> MissionSummary {
    run_plain(&scenario(name, overrides)).expect("mission runs")
}

/// The largest pickup sag over the UAVs [m].
fn sag(s: &MissionSummary) -> f64 {
    s.uavs
        .iter()
        .filter_map(|u| u.peak_z_sag_after_pickup_m)
        .fold(0.0, f64::max)
}

#[test]
fn a_mission_with_only_the_mpc_set_completes_inside_the_limits_and_sags_less_than_the_pd() {
    for name in ["paper-test1", "mid-air"] {
        let mpc = run(name, &[("control.position", "mpc")]);
        assert_eq!(
            mpc.outcome,
            OutcomeKind::Completed,
            "{name}: {}",
            mpc.reason
        );
        for u in &mpc.uavs {
            let f = u.control.loop_figures;
            assert_eq!(u.control.beyond_limits, 0, "{name} {}: {f:?}", u.id);
            assert!(
                f.solves > 1000 && f.fallbacks == 0,
                "{name} {}: {f:?}",
                u.id
            );
        }
        // Seed 1, measured: paper-test1 0.186 m against the PD's 0.389 m; mid-air 0.170 m
        // against 0.394 m (the target: at least 30 % lower).
        let pd = run(name, &[]);
        assert!(
            sag(&mpc) < 0.7 * sag(&pd),
            "{name}: {} against {}",
            sag(&mpc),
            sag(&pd)
        );
        let rms = |s: &MissionSummary| {
            s.uavs.iter().map(|u| u.rms_position_error_m).sum::<f64>() / s.uavs.len() as f64
        };
        assert!(
            rms(&mpc) < rms(&pd),
            "{name}: {} against {}",
            rms(&mpc),
            rms(&pd)
        );
    }
}

#[path = "../examples/mpc_fault_sweep/draw.rs"]
mod draw;

#[test]
fn under_drawn_faults_no_mpc_command_leaves_the_limits_and_no_figure_is_nan() {
    // The first 40 runs of `examples/mpc_fault_sweep` (its draw: gusts, sensor noise, a
    // thrust loss, radio latency, loss and a blackout); the README's figures are its 1000.
    let (mut solves, mut fallbacks) = (0, 0);
    for i in 0..40 {
        let set = draw::overrides(i);
        let pairs: Vec<(&str, &str)> = set.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
        let s = run(draw::SCENARIO, &pairs);
        for u in &s.uavs {
            let f = u.control.loop_figures;
            assert_eq!(
                u.control.position,
                Some(skyrelay::control::PositionKind::Mpc)
            );
            assert_eq!(u.control.beyond_limits, 0, "run {i} {}: {f:?}", u.id);
            assert!(
                u.rms_position_error_m.is_finite() && u.max_position_error_m.is_finite(),
                "run {i} {}",
                u.id
            );
            // Every UAV of a completed run, and the first carrier of any run, flew on the
            // MPC; a later UAV of a run that ended before its departure solved nothing (run
            // 34 did so before the offset-free fix of its thrust model: uav1 hung low under
            // a 22 % thrust loss, touched block 8 and dropped the payload at 106 s).
            let flew = s.outcome == OutcomeKind::Completed || u.id == "uav1";
            assert!(
                (!flew || f.solves > 1000) && f.fallbacks <= f.solves,
                "run {i} {}: {f:?}",
                u.id
            );
            solves += f.solves;
            fallbacks += f.fallbacks;
        }
    }
    // Fallbacks are counted, and rare (measured: 12 of 286 115 solves; 35 of the 40 runs
    // complete, the 5 others leave the bounds by 0.7-3.6 cm at a corner-pad landing).
    assert!(fallbacks * 1000 < solves, "{fallbacks} of {solves}");
}

/// A clock that moves 1 µs at each reading (a test's own, so the times are exact).
fn ticking_clock_s() -> f64 {
    thread_local!(static T: std::cell::Cell<f64> = const { std::cell::Cell::new(0.0) });
    T.with(|t| {
        t.set(t.get() + 1e-6);
        t.get()
    })
}

#[test]
fn an_mpc_summary_counts_its_solves_and_constraints_and_a_pd_summary_has_none() {
    let mpc = run("paper-test1", &[("control.position", "mpc")]);
    let json = serde_json::to_value(&mpc).expect("serializes");
    for (i, u) in mpc.uavs.iter().enumerate() {
        let f = u.control.loop_figures;
        let j = &json["uavs"][i]["control"]["loop_figures"];
        assert_eq!(j["solves"], f.solves, "{j}");
        // Measured, seed 1: 1.96 and 1.95 iterations per solve.
        let mean = j["mean_iterations"].as_f64().expect("mean iterations");
        assert!(mean > 1.0 && mean < 3.0, "{j}");
        assert_eq!(mean, f.iterations as f64 / f.solves as f64);
        for key in [
            "at_thrust",
            "at_tilt",
            "at_dive",
            "at_speed",
            "at_jerk",
            "at_snap",
        ] {
            assert!(j[key].is_u64(), "{key} in {j}");
        }
    }
    // Untimed (the plain loop without a clock): no solve time anywhere.
    assert!(json["wall"].get("mpc_solves").is_none(), "{}", json["wall"]);

    let pd = run("paper-test1", &[]);
    let json = serde_json::to_value(&pd).expect("serializes");
    for (i, u) in pd.uavs.iter().enumerate() {
        assert_eq!(u.control.loop_figures, Default::default());
        assert!(
            json["uavs"][i].get("control").is_none(),
            "{}",
            json["uavs"][i]
        );
    }
}

#[test]
fn a_tighter_speed_limit_raises_the_solves_at_speed_and_a_one_iteration_cap_the_fallbacks() {
    let total = |s: &MissionSummary, f: fn(&skyrelay::control::PositionFigures) -> u64| {
        s.uavs
            .iter()
            .map(|u| f(&u.control.loop_figures))
            .sum::<u64>()
    };
    let free = run("paper-test1", &[("control.position", "mpc")]);
    let slow = run(
        "paper-test1",
        &[
            ("control.position", "mpc"),
            ("control.mpc.max_speed_m_s", "1.0"),
        ],
    );
    let capped = run(
        "paper-test1",
        &[
            ("control.position", "mpc"),
            ("control.mpc.max_iterations", "1"),
        ],
    );
    let (at_speed, fallbacks) = (
        |f: &PositionFigures| f.at_speed,
        |f: &PositionFigures| f.fallbacks,
    );
    assert_eq!(total(&free, at_speed), 0);
    assert_eq!(total(&free, fallbacks), 0);
    // Measured, seed 1: 810 + 611 solves at a 1 m/s limit (and 1828 fallbacks); with one
    // iteration 6531 of 7106 solves fall back.
    assert!(total(&slow, at_speed) > 1000, "{}", total(&slow, at_speed));
    assert!(
        total(&capped, fallbacks) * 10 > total(&capped, |f| f.solves) * 8,
        "{} of {}",
        total(&capped, fallbacks),
        total(&capped, |f| f.solves)
    );
}

#[test]
fn a_lent_clock_times_every_mpc_solve_in_the_wall_section_and_changes_no_other_figure() {
    let setup = scenario("paper-test1", &[("control.position", "mpc")]);
    let timed = skyrelay::mission::run_plain_clocked(&setup, ticking_clock_s).expect("runs");
    let untimed = run_plain(&setup).expect("runs");
    assert!(timed.deterministic_eq(&untimed));
    assert_eq!(timed.wall.mpc_solves.len(), timed.uavs.len());
    for (t, u) in timed.wall.mpc_solves.iter().zip(&timed.uavs) {
        assert_eq!(t.uav, u.id);
        assert_eq!(t.solves as u64, u.control.loop_figures.solves);
        // Each solve reads the clock twice: exactly 1 µs apart.
        for us in [t.median_us, t.p99_us, t.max_us] {
            assert!((us - 1.0).abs() < 1e-3, "{t:?}");
        }
    }
    let json = serde_json::to_value(&timed).expect("serializes");
    assert_eq!(json["wall"]["mpc_solves"][0]["uav"], "uav1");

    let pd = skyrelay::mission::run_plain_clocked(&scenario("paper-test1", &[]), ticking_clock_s)
        .expect("runs");
    assert!(pd.wall.mpc_solves.is_empty());
}
