//! The MPC position loop (issue 32) on the bundled missions with every other key at its
//! default: the report's 800 rad/s attitude filter, which the jerk-planning MPC could not fly
//! (paper-test1 failed). Run with `--release`: each mission simulates minutes at 1 kHz.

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
            // MPC; a later UAV of a run that ended before its departure (run 34: uav1 touches
            // block 8 under a 22 % thrust loss and drops the payload at 106 s) solved nothing.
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
    // Fallbacks are counted, and rare (measured: 25 of 287 679 solves).
    assert!(fallbacks * 1000 < solves, "{fallbacks} of {solves}");
}
