//! The headline figures move when the thing they name moves, and safety decides the outcome.
//!
//! Each test injects a known cause (an offset in the receiver's approach, a delay on its
//! radio, a slower observer, the report's instantaneous mass switch) and checks that the
//! figure follows it by the amount the cause explains. Run with `--release`.

mod common;

use glam::DVec3;
use skyrelay::mission::{
    MissionParts, MissionPlanner, MissionSetup, MissionSummary, OutcomeKind, run_plain,
};

fn setup(name: &str, overrides: &[(&str, &str)]) -> MissionSetup {
    let path = format!("{}/scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    skyrelay::scenario::load_with_overrides(&path, overrides).expect("scenario loads")
}

fn run(name: &str, overrides: &[(&str, &str)]) -> MissionSummary {
    let s = run_plain(&setup(name, overrides)).expect("mission runs");
    eprintln!("{name} {overrides:?}: {}", s.reason);
    s
}

/// Runs `setup` with the receiver's (UAV 1's) first leg planned to end `offset_ned` away
/// from the handover point, everything else as planned.
fn run_with_receiver_offset(setup: &MissionSetup, offset_ned: DVec3) -> MissionSummary {
    let mut plan = MissionPlanner::new(setup)
        .expect("planner")
        .plan_all()
        .expect("plan");
    let mut shifted = setup.clone();
    shifted.handover.points_ned[0] += offset_ned;
    let biased = MissionPlanner::new(&shifted)
        .expect("planner")
        .plan_all()
        .expect("plan");
    plan.legs[1][0] = biased.legs[1][0].clone();
    let mut parts = MissionParts::new(setup, plan).expect("parts");
    parts.run_to_end(&mut |_| {});
    parts.schedule.summary(&Default::default())
}

#[test]
fn the_grip_error_follows_a_bias_in_the_receivers_approach() {
    let s = setup("relay", &[]);
    let unbiased = run_with_receiver_offset(&s, DVec3::ZERO);
    let base = unbiased.handovers[0].grip_error_m.expect("gripped");
    assert!(base < 0.05, "unbiased grip error {base} m");
    for offset in [0.1, 0.2] {
        // Sideways (east), where the receiver's standoff is not.
        let biased = run_with_receiver_offset(&s, DVec3::new(0.0, offset, 0.0));
        let h = &biased.handovers[0];
        let err = h
            .grip_error_m
            .expect("still within the attach radius: gripped");
        assert!(
            (err - offset).abs() < base + 0.02,
            "offset {offset} m: grip error {err} m (unbiased {base} m)"
        );
        // The giver's put-down does not move: its figure stays.
        let put = h.put_error_m.expect("relay put-down");
        assert!(put < 0.02, "put error {put} m");
    }
}

#[test]
fn the_sync_time_grows_by_a_delay_added_to_the_receivers_radio() {
    let fast = run("relay", &[]);
    let sync_fast = fast.handovers[0].sync_time_s.expect("handover");
    assert!(sync_fast < 3.0, "relay sync {sync_fast} s");
    // The receiver's clearance to move in now arrives 0.5 s later.
    let slow = run(
        "relay",
        &[("comms.link", r#"[{uav="uav2",latency_s=0.55}]"#)],
    );
    let sync_slow = slow.handovers[0].sync_time_s.expect("handover");
    let grown = sync_slow - sync_fast;
    // Resolved to the 50 ms lockstep: within one tick either way.
    assert!(
        (grown - 0.5).abs() <= 0.05 + 1e-9,
        "sync {sync_fast} s -> {sync_slow} s: grew by {grown} s, not 0.5 s"
    );
}

/// Time for the cascade of the observer (pole `k` [1/s]) and the read-out's low-pass (pole
/// `a` [1/s]) to bring a step's estimate within 5 % of its final value [s]: the first-order
/// cascade's step response is `1 − (k e^{−a t} − a e^{−k t}) / (k − a)`.
fn cascade_time_to_band(k: f64, a: f64) -> f64 {
    let response = |t: f64| 1.0 - (k * (-a * t).exp() - a * (-k * t).exp()) / (k - a);
    let (mut lo, mut hi) = (0.0, 100.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if response(mid) < 0.95 {
            lo = mid
        } else {
            hi = mid
        }
    }
    lo
}

#[test]
fn the_mass_convergence_time_follows_the_observer_and_its_low_pass() {
    let base = run("relay", &[]);
    let slow_observer = run("relay", &[("estimator.momentum.k1_order1", "3")]);
    let slow_lowpass = run("relay", &[("estimator.lowpass_rad_s", "0.5")]);
    let c = |s: &MissionSummary| s.uavs[0].mass_convergence_s.expect("converges");
    let (c0, c_obs, c_lp) = (c(&base), c(&slow_observer), c(&slow_lowpass));
    assert!(c0 < 5.0, "K1 = 15, 1 rad/s: converged after {c0} s");
    // The lift-off is close to a step in the payload's weight, so the figure moves as the
    // closed-form cascade says, to within the lift's own duration and the 50 ms tick.
    let expected_obs = cascade_time_to_band(3.0, 1.0) - cascade_time_to_band(15.0, 1.0);
    let expected_lp = cascade_time_to_band(15.0, 0.5) - cascade_time_to_band(15.0, 1.0);
    assert!(
        (c_obs - c0 - expected_obs).abs() < 0.15,
        "K1 = 3: {c_obs} s against {c0} s, expected {expected_obs:.2} s more"
    );
    assert!(
        (c_lp - c0 - expected_lp).abs() < 0.4,
        "low-pass 0.5 rad/s: {c_lp} s against {c0} s, expected {expected_lp:.2} s more"
    );
}

#[test]
fn the_reports_instantaneous_mass_switch_sags_uav1_into_its_platform_and_fails() {
    // lift_m = 0: the whole weight at the grip, as the report's mass switch does; UAV1 then
    // sags about 0.39 m at a take point 0.5 m above block 7, and its 0.2 m sphere touches it.
    let s = run("relay", &[("payload.lift_m", "0")]);
    assert_eq!(s.outcome, OutcomeKind::Failed, "{}", s.reason);
    let c = &s.safety.contacts[0];
    assert_eq!(
        (c.uav.as_str(), c.kind, c.with.as_str()),
        ("uav1", "obstacle", "block7")
    );
    assert!(c.max_depth_m > 0.03 && c.max_depth_m < 0.2, "{c:?}");
    assert!(
        s.reason.starts_with("uav1 touched obstacle block7 at t = "),
        "{}",
        s.reason
    );
    // With the platform carrying the weight until the lift-off (the default), no contact,
    // and the pickup transient is still there and measured.
    let ok = run("relay", &[]);
    common::assert_completed_safely(&ok);
    let peak = ok.uavs[0].peak_error_after_pickup_m.expect("picked up");
    assert!(peak > 0.2, "pickup transient {peak} m");
}

#[test]
fn a_completed_mission_has_no_contact_and_a_contact_fails_a_delivered_one() {
    let s = run("relay", &[]);
    common::assert_completed_safely(&s);
    // Seed 113 without deconfliction: UAV2's path meets UAV1's in the air, and the mission
    // that delivers the payload fails with that contact as its reason (with deconfliction
    // the same seed completes: tests/traffic.rs).
    let crossing = run("relay", &[("seed", "113"), ("sim.deconflict", "false")]);
    assert_eq!(crossing.outcome, OutcomeKind::Failed, "{}", crossing.reason);
    assert!(
        crossing.reason.starts_with("uav1 came too close to uav2")
            && crossing.reason.contains("otherwise the payload delivered"),
        "{}",
        crossing.reason
    );
    assert!(
        crossing.safety.contacts.iter().any(|c| c.kind == "uav"),
        "{:?}",
        crossing.safety.contacts
    );
    // The cause as data: the completed run's is `delivered`, the crossing's a UAV contact
    // whose `otherwise` is that delivery.
    let kind = |s: &MissionSummary| serde_json::to_value(&s.cause).expect("json")["kind"].clone();
    assert_eq!(kind(&s), "delivered");
    let cause = serde_json::to_value(&crossing.cause).expect("json");
    assert_eq!(cause["kind"], "contact", "{cause}");
    assert_eq!(cause["first"]["kind"], "uav", "{cause}");
    assert_eq!(cause["otherwise"]["kind"], "delivered", "{cause}");
}

#[test]
fn the_jerk_at_the_software_calls_follows_the_mass_estimate() {
    // The controller gets the mass estimate once a tick, so a moving estimate steps the
    // thrust at each tick's first physics step: with the momentum observer that is most of
    // the receiver's ∫‖jerk‖²; with no estimator (the estimate held) it is almost none, and
    // the whole figure is an order of magnitude lower. The MPC flies both (the PD without an
    // estimate sags too far to complete).
    let jerk = |estimator: &str| {
        let s = run(
            "paper-test1",
            &[("control.position", "mpc"), ("estimator.kind", estimator)],
        );
        assert_eq!(s.outcome, OutcomeKind::Completed, "{}", s.reason);
        let receiver = &s.uavs[1];
        (
            receiver.jerk_sq_integral_m2_s5,
            receiver.jerk_sq_at_software_calls_m2_s5,
        )
    };
    let (observed, observed_at_calls) = jerk("momentum");
    let (held, held_at_calls) = jerk("none");
    assert!(
        observed_at_calls > 0.9 * observed,
        "{observed_at_calls} of {observed}"
    );
    assert!(held_at_calls < 0.05 * held, "{held_at_calls} of {held}");
    assert!(observed > 10.0 * held, "{observed} against {held}");
    assert!(held > 0.0);
}
