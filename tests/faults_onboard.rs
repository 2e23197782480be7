//! The scenario's `[[faults]]` on board and in the agents: each fault acts where it should, by
//! as much as a closed form says (wind, a position bias, a thrust loss, a gripper, a silent
//! UAV, an overweight payload), a crashed or hung estimator, coordinator or planner is
//! restarted or named, and the disturbance feed-forward holds a gusted UAV in its bounds.
//! (The handover protocol under lost messages and a UAV's software crash are in
//! `faults.rs`.) Through the plain loop; run with `--release`.

use skyrelay::fault::FaultEvent;
use skyrelay::mission::{LinkEvent, MissionSummary, OutcomeKind, Phase, run_plain};

mod common;
use common::{assembled, release_time_s, run_with_events, scenario};

/// One UAV's state at the end of a tick.
#[derive(Debug, Clone, Copy)]
struct Sample {
    time_s: f64,
    /// True position minus the reference, world NED [m].
    error_ned: skyrelay::DVec3,
    reference_speed_m_s: f64,
    phase: Phase,
    attached: bool,
    payload_estimate_kg: f64,
}

/// A plain run of `name` keeping UAV `uav`'s samples and every fault event with its tick.
/// The payload estimate flown in the tick that ends at `t` [kg].
fn estimate_at(samples: &[Sample], t: f64) -> f64 {
    samples
        .iter()
        .find(|s| (s.time_s - t).abs() < 1e-9)
        .expect("a tick ends there")
        .payload_estimate_kg
}

fn trace(
    name: &str,
    overrides: &[(&str, &str)],
    uav: usize,
) -> (MissionSummary, Vec<Sample>, Vec<(u64, FaultEvent)>) {
    let (mut p, report) = assembled(name, overrides);
    let (mut samples, mut faults) = (Vec::new(), Vec::new());
    p.run_to_end(&mut |tick| {
        let r = &tick.reports[uav];
        samples.push(Sample {
            time_s: r.time_s,
            error_ned: r.state.position_ned - r.reference.position_ned,
            reference_speed_m_s: r.reference.velocity_ned.length(),
            phase: r.phase,
            attached: r.attached,
            payload_estimate_kg: r.payload_estimate_kg,
        });
        faults.extend(tick.end.fault_events.iter().cloned().map(|e| (tick.k, e)));
    });
    (p.schedule.summary(&report), samples, faults)
}

/// UAV 0 holding still with the payload at the pickup (the take pause): its last second.
fn pickup_pause(samples: &[Sample]) -> Vec<Sample> {
    let pause: Vec<Sample> = samples
        .iter()
        .copied()
        .filter(|s| s.phase == Phase::Pickup && s.attached && s.reference_speed_m_s < 1e-9)
        .collect();
    let end = pause.last().expect("a take pause").time_s;
    pause.into_iter().filter(|s| s.time_s > end - 1.0).collect()
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    sum / n as f64
}

/// A steady 6 m/s wind from the south (ENU +y, NED +x) on a UAV holding still: the drag
/// `c_D v² = 0.005 · 36 = 0.18 N` against the position loop's stiffness `m̂ · kp_x`
/// (`m̂` the mass the controller believes, kp_x = 5) displaces it downwind by
/// `0.18 / (m̂ · 5)` ≈ 9 cm. A wrong drag law, gain or sign fails the 5 % bound.
#[test]
fn steady_wind_displaces_a_holding_uav_by_the_drag_over_the_position_stiffness() {
    let wind = [("faults", r#"[{ kind = "wind", velocity = [0, 6, 0] }]"#)];
    let (calm_summary, calm, _) = trace("paper-test1", &[], 0);
    let (windy_summary, windy, _) = trace("paper-test1", &wind, 0);
    assert_eq!(windy_summary.outcome, OutcomeKind::Completed);
    assert_eq!(calm_summary.outcome, OutcomeKind::Completed);
    let (calm, windy) = (pickup_pause(&calm), pickup_pause(&windy));
    let shift =
        mean(windy.iter().map(|s| s.error_ned.x)) - mean(calm.iter().map(|s| s.error_ned.x));
    let believed_kg = 0.3 + mean(windy.iter().map(|s| s.payload_estimate_kg));
    let expected = 0.005 * 36.0 / (believed_kg * 5.0);
    assert!(
        (shift - expected).abs() < 0.05 * expected,
        "shift {shift:.4} m, closed form {expected:.4} m"
    );
    // Crosswind axes barely move.
    let sideways =
        mean(windy.iter().map(|s| s.error_ned.y)) - mean(calm.iter().map(|s| s.error_ned.y));
    assert!(sideways.abs() < 0.01, "{sideways}");
}

/// The controller reads the sensors: a 5 cm south position bias makes it hold the true
/// position 5 cm north of the reference (south would take UAV 1's corner pad out of bounds).
#[test]
fn a_position_bias_moves_the_true_position_by_minus_the_bias() {
    let bias = [(
        "faults",
        r#"[{ kind = "sensor", uav = "uav1", position_bias = [0, -0.05, 0] }]"#,
    )];
    let (calm_summary, calm, _) = trace("paper-test1", &[], 0);
    let (summary, biased, _) = trace("paper-test1", &bias, 0);
    assert_eq!(
        summary.outcome,
        OutcomeKind::Completed,
        "{}",
        summary.reason
    );
    assert_eq!(calm_summary.outcome, OutcomeKind::Completed);
    let shift = mean(pickup_pause(&biased).iter().map(|s| s.error_ned.x))
        - mean(pickup_pause(&calm).iter().map(|s| s.error_ned.x));
    assert!((shift - 0.05).abs() < 0.002, "true x moved {shift:.4} m");
}

/// 65 % of the thrust gone while carrying: the rotors give at most 3.5 N against the
/// 3.92 N weight, UAV 1 cannot hold its altitude and the run fails, and the reason names the
/// fault. 5 % gone is flown through: the estimator takes the deficit for payload.
#[test]
fn a_thrust_loss_fails_the_run_with_the_fault_named_and_a_small_one_is_flown_through() {
    let loss = |fraction: f64| {
        format!(
            r#"[{{ kind = "thrust-loss", uav = "uav1", fraction = {fraction}, at_s = 80, duration_s = 20 }}]"#
        )
    };
    let (big, ..) = trace("paper-test1", &[("faults", &loss(0.65))], 0);
    assert_eq!(big.outcome, OutcomeKind::Failed);
    assert!(
        big.reason
            .contains("faults[0]: uav1's rotors lose 65 % of their thrust, 80.00–100.00 s"),
        "{}",
        big.reason
    );
    let (small, samples, _) = trace("paper-test1", &[("faults", &loss(0.05))], 0);
    assert_eq!(small.outcome, OutcomeKind::Completed, "{}", small.reason);
    // The flight software does not know of the loss: the estimator reads the commanded
    // thrust, `1 / (1 − f)` times what the rotors give, so it reads the deficit as payload:
    // the total it believes is the unfaulted run's over `1 − f`, at the same instants
    // (both runs fly the same transport leg there, so its accelerations cancel).
    let window = |samples: &[Sample]| {
        mean(
            samples
                .iter()
                .filter(|s| (97.0..100.0).contains(&s.time_s))
                .map(|s| s.payload_estimate_kg),
        )
    };
    let (_, clean, _) = trace("paper-test1", &[], 0);
    let late = window(&samples);
    let expected = (0.3 + window(&clean)) / 0.95 - 0.3;
    assert!(
        (late - expected).abs() < 0.03 * expected,
        "estimate {late:.4} kg, closed form {expected:.4}"
    );
    assert_eq!(small.faults[0].kind, "thrust-loss");
    assert!(small.faults[0].acted && small.faults[0].dropped.is_none());
}

/// A gripper that will not close until 90 s: UAV 1 attaches only once it works again, and
/// the fault's start and end are told at the ticks that hold them.
#[test]
fn a_gripper_that_fails_to_close_delays_the_pickup_to_the_end_of_its_window() {
    let fault = [(
        "faults",
        r#"[{ kind = "gripper", uav = "uav1", fails = "close", at_s = 60, duration_s = 30 }]"#,
    )];
    let (summary, samples, events) = trace("paper-test1", &fault, 0);
    assert_eq!(
        summary.outcome,
        OutcomeKind::Completed,
        "{}",
        summary.reason
    );
    let attach = samples
        .iter()
        .find(|s| s.attached)
        .expect("attaches")
        .time_s;
    let (_, calm, _) = trace("paper-test1", &[], 0);
    let calm_attach = calm.iter().find(|s| s.attached).expect("attaches").time_s;
    assert!(
        calm_attach < 90.0 && (90.0..90.5).contains(&attach),
        "{calm_attach} → {attach}"
    );
    // 60 s is the end of tick 1199 (50 ms ticks), 90 s of tick 1799.
    let told: Vec<(u64, bool)> = events
        .iter()
        .map(|(k, e)| (*k, matches!(e, FaultEvent::Started { .. })))
        .collect();
    assert_eq!(told, vec![(1199, true), (1799, false)]);
}

/// A silent receiver: the radio drops everything on its link while it is silent (counted in
/// the fault's figures), it decides nothing, and the relay finishes after it wakes up.
#[test]
fn a_silent_receiver_delays_the_relay_and_its_links_drops_are_counted() {
    let t = release_time_s("paper-test1");
    let silent = format!(
        r#"[{{ kind = "silent", uav = "uav2", at_s = {}, duration_s = 20 }}]"#,
        t - 5.0
    );
    let run = run_with_events("paper-test1", &[("faults", &silent)]);
    assert_eq!(
        run.summary.outcome,
        OutcomeKind::Completed,
        "{}",
        run.summary.reason
    );
    let clean = run_with_events("paper-test1", &[]);
    assert!(run.summary.sim_time_s > clean.summary.sim_time_s + 10.0);
    let dropped = run
        .link
        .iter()
        .filter(|(_, e)| {
            matches!(
                e,
                LinkEvent::BlackedOut {
                    link: 1,
                    fault: Some(0),
                    ..
                }
            )
        })
        .count() as u64;
    // 20 s of uav2's telemetry at 20 Hz at least, and the fault's own figure says the same.
    assert!(dropped >= 400, "{dropped}");
    assert_eq!(run.summary.faults[0].dropped, Some(dropped));
}

/// A payload the rotors cannot hold up fails the run, and the reason says so (not only where
/// the UAV was stuck): (0.3 + 1.0) kg · 9.81 m/s² = 12.75 N against 10 N.
#[test]
fn a_payload_heavier_than_the_rotors_can_lift_is_named_in_the_reason() {
    let heavy = run_plain(&scenario("paper-test1", &[("payload.mass_kg", "1.0")])).expect("runs");
    assert_eq!(heavy.outcome, OutcomeKind::Failed);
    assert!(
        heavy.reason.contains(
            "the 1.000 kg payload is heavier than uav1 can lift: carrying it takes 12.75 N, \
             its rotors give at most 10.00 N"
        ),
        "{}",
        heavy.reason
    );
    let light = run_plain(&scenario("paper-test1", &[("payload.mass_kg", "0.6")])).expect("runs");
    assert_eq!(light.outcome, OutcomeKind::Completed, "{}", light.reason);
    assert!(!light.reason.contains("heavier"));
}

/// A crashed estimator restarted resumes from the last estimate its UAV got (no jump), and
/// one that is not restarted leaves its UAV's controller on the last estimate for good.
#[test]
fn a_crashed_estimator_resumes_from_the_last_estimate_or_its_uav_keeps_it() {
    let crash = |restart: bool| {
        format!(
            r#"[{{ kind = "crash", actor = "estimator", uav = "uav1", at_s = 80, restart = {restart} }}]"#
        )
    };
    let (restarted, samples, _) = trace("paper-test1", &[("faults", &crash(true))], 0);
    assert_eq!(
        restarted.outcome,
        OutcomeKind::Completed,
        "{}",
        restarted.reason
    );
    let at = estimate_at;
    // The crash is before the estimators step at the end of the tick ending at 80 s; the
    // UAV's tick ending at 80.05 s flies on the restarted estimator's first answer.
    assert_eq!(at(&samples, 80.05), at(&samples, 80.0));
    let (_, clean, _) = trace("paper-test1", &[], 0);
    assert!(
        samples
            .iter()
            .zip(&clean)
            .any(|(a, b)| a.payload_estimate_kg != b.payload_estimate_kg),
        "the restart loses the observer's state"
    );
    let (gone, samples, _) = trace("paper-test1", &[("faults", &crash(false))], 0);
    let last = at(&samples, 80.0);
    assert!(
        samples
            .iter()
            .filter(|s| s.time_s > 80.0)
            .all(|s| s.payload_estimate_kg == last),
        "the fallback is the last estimate"
    );
    assert!(
        gone.faults[0]
            .what
            .contains("uav1's estimator crashes and is not restarted")
    );
}

/// The receiver's estimator crashes while it holds the giver's mass but has not applied it
/// yet (it applies it when its UAV grips the payload). Restarted, it still holds it: at the
/// grip the estimate is the inherited mass, as in the run without the crash.
#[test]
fn a_restarted_receiver_estimator_keeps_an_inherited_mass_it_has_not_applied_yet() {
    // paper-test1: uav2's estimator gets the mass at about 103 s, uav2 grips at about 167 s.
    let crash = r#"[{ kind = "crash", actor = "estimator", uav = "uav2", at_s = 120 }]"#;
    let (restarted, samples, _) = trace("paper-test1", &[("faults", crash)], 1);
    assert_eq!(
        restarted.outcome,
        OutcomeKind::Completed,
        "{}",
        restarted.reason
    );
    let (_, clean, _) = trace("paper-test1", &[], 1);
    // The tick after the grip's: the UAV flies on the estimate its estimator made at the grip.
    let at_grip = |samples: &[Sample]| {
        samples
            .iter()
            .filter(|s| s.attached)
            .nth(1)
            .map(|s| (s.time_s, s.payload_estimate_kg))
            .expect("uav2 grips the payload")
    };
    let (t_clean, inherited) = at_grip(&clean);
    let (t, kg) = at_grip(&samples);
    assert!((t - t_clean).abs() < 1e-9, "{t} vs {t_clean}");
    assert!(
        inherited > 0.05,
        "the clean run's estimate at the grip: {inherited}"
    );
    assert_eq!(kg, inherited, "the estimate at the grip");
}

/// The coordinator crashes just after the giver's release, with the receiver's clearance
/// not yet sent. Restarted, it learns the release again from the giver's telemetry and the
/// relay completes; not restarted, the receiver is never cleared and the reason names the
/// crash.
#[test]
fn a_restarted_coordinator_recovers_from_telemetry_and_a_dead_one_is_named() {
    let t = release_time_s("paper-test1");
    let crash = |restart: bool| {
        format!(
            r#"[{{ kind = "crash", actor = "coordinator", at_s = {}, restart = {restart} }}]"#,
            t + 0.02
        )
    };
    let back = run_plain(&scenario("paper-test1", &[("faults", &crash(true))])).expect("runs");
    assert_eq!(back.outcome, OutcomeKind::Completed, "{}", back.reason);
    let gone = run_plain(&scenario("paper-test1", &[("faults", &crash(false))])).expect("runs");
    assert_eq!(gone.outcome, OutcomeKind::Failed);
    assert!(
        gone.reason
            .contains("the coordinator crashes and is not restarted"),
        "{}",
        gone.reason
    );
}

/// A hung estimator misses its deadline (the end of each tick) for the whole window: its UAV
/// flies on the last estimate it got (the fallback), every missed answer is counted, and
/// then it answers again from the state it hung in.
#[test]
fn a_hung_estimator_leaves_its_uav_on_the_last_estimate_until_it_resumes() {
    let hang =
        r#"[{ kind = "hang", actor = "estimator", uav = "uav1", at_s = 80, duration_s = 5 }]"#;
    let (summary, samples, faults) = trace("paper-test1", &[("faults", hang)], 0);
    assert_eq!(
        summary.outcome,
        OutcomeKind::Completed,
        "{}",
        summary.reason
    );
    let at = estimate_at;
    // The answers due at 80.00 .. 84.95 s are missed: the ticks ending 80.05 .. 85.00 s fly
    // on the one due at 79.95 s, which the tick ending at 80.00 s flew with.
    let held = at(&samples, 80.0);
    let window = |s: &&Sample| s.time_s > 80.0 + 1e-9 && s.time_s < 85.0 + 1e-9;
    assert!(
        samples
            .iter()
            .filter(window)
            .all(|s| s.payload_estimate_kg == held)
    );
    assert_eq!(samples.iter().filter(window).count(), 100);
    assert_eq!(
        summary.faults[0].missed,
        Some(100),
        "one missed answer per tick"
    );
    assert!(summary.faults[0].what.contains("uav1's estimator hangs"));
    // In the clean run the estimate moves over the same window: the hold is the hang's.
    let (_, clean, _) = trace("paper-test1", &[], 0);
    assert!(
        clean
            .iter()
            .filter(window)
            .any(|s| s.payload_estimate_kg != at(&clean, 80.0))
    );
    // It answers again at the end of the tick ending at 85 s.
    assert_ne!(at(&samples, 85.05), held);
    assert_eq!(faults.len(), 2, "started and ended: {faults:?}");
}

/// A coordinator that hangs just after the giver's release decides nothing for 3 s: the
/// receiver's clearance waits for it, the relay completes about 3 s later, and a coordinator
/// that never resumes is named in the reason.
#[test]
fn a_hung_coordinator_delays_the_handover_by_its_hang_and_a_stuck_one_is_named() {
    let t = release_time_s("paper-test1");
    let hang = |duration: &str| {
        format!(
            r#"[{{ kind = "hang", actor = "coordinator", at_s = {}{duration} }}]"#,
            t + 0.02
        )
    };
    let clean = run_plain(&scenario("paper-test1", &[])).expect("runs");
    let late = run_plain(&scenario(
        "paper-test1",
        &[("faults", &hang(", duration_s = 3"))],
    ))
    .expect("runs");
    assert_eq!(late.outcome, OutcomeKind::Completed, "{}", late.reason);
    let grip = |s: &MissionSummary| s.handovers[0].sync_time_s.expect("synchronised");
    let delay = grip(&late) - grip(&clean);
    assert!(
        (2.9..3.3).contains(&delay),
        "the handover is {delay:.2} s later"
    );
    assert_eq!(late.faults[0].missed, Some(60));
    let stuck = run_plain(&scenario("paper-test1", &[("faults", &hang(""))])).expect("runs");
    assert_eq!(stuck.outcome, OutcomeKind::Failed);
    assert!(
        stuck.reason.contains("the coordinator hangs") && stuck.reason.contains("answers missed"),
        "{}",
        stuck.reason
    );
}

/// The planner serves the UAVs' replans during the run. On mid-air seed 27 the two UAVs stand
/// in each other's way after the transfer and get out of it by replanning (uav1 asks at
/// 109.65 s). Restarted after a crash the planner is the one that was built (it keeps nothing
/// between replans), so the run is the run without the crash. Hung over the requests it
/// answers none of them: the UAVs hold on, ask again, and replan once it resumes, later than
/// without the hang by about the hang's remainder. Gone for good, it leaves them holding to
/// the time limit, and the reason names the planner's crash.
#[test]
fn a_planner_crash_or_hang_leaves_replans_unanswered_and_the_reason_names_it() {
    let run = |faults: &str| {
        run_plain(&scenario("mid-air", &[("seed", "27"), ("faults", faults)])).expect("runs")
    };
    let clean = run("[]");
    assert_eq!(clean.outcome, OutcomeKind::Completed, "{}", clean.reason);
    assert!(clean.uavs[0].replans >= 1, "uav1 did not replan");

    let restarted = run(r#"[{ kind = "crash", actor = "planner", at_s = 100 }]"#);
    assert_eq!(restarted.outcome, OutcomeKind::Completed);
    assert_eq!(restarted.sim_time_s, clean.sim_time_s);
    assert_eq!(restarted.uavs[0].replans, clean.uavs[0].replans);

    let hung = run(r#"[{ kind = "hang", actor = "planner", at_s = 110, duration_s = 20 }]"#);
    assert_eq!(hung.outcome, OutcomeKind::Completed, "{}", hung.reason);
    // Every request made in 110–130 s went unanswered: uav1 at 115.95, uav2 at 120.95, uav1
    // at 121.05 (its second request), then both again at 126.05 and 126.15 s; the next pair,
    // at 131.15 and 131.25 s, is answered.
    assert_eq!(hung.faults[0].missed, Some(5));
    // Less than twice the hang: a request left unanswered is asked again after
    // `sim.replan_after_s`, and the other UAV holds for the first one meanwhile (36.1 s).
    let late = hung.sim_time_s - clean.sim_time_s;
    assert!((5.0..40.0).contains(&late), "the hang cost {late:.2} s");

    let gone = run(r#"[{ kind = "crash", actor = "planner", at_s = 1, restart = false }]"#);
    assert_eq!(gone.outcome, OutcomeKind::Failed);
    assert!(
        gone.reason.contains(
            "its replans went unanswered: the planner crashed at 1.00 s and was not restarted"
        ),
        "{}",
        gone.reason
    );
    assert!(
        gone.safety.contacts.is_empty(),
        "{:?}",
        gone.safety.contacts
    );
    assert_eq!(gone.uavs[0].replans + gone.uavs[1].replans, 0);
}

/// Gusts of 4.5 m/s (period 4 s) and 2 cm position noise, weather-campaign run 27: with the
/// report's PD, UAV 1 sways out of the bounds over its home pad on the bounds' corner while
/// landing; feeding the momentum observer's disturbance force forward
/// (`control.disturbance_feedforward`) holds it inside, and the run completes. With the
/// EKF, which estimates no force, the flag changes nothing: the same end and the same reason.
/// And in calm air the feed-forward costs nothing: paper-test1 (report filter) and
/// paper-test2 (third-order observer, 20 rad/s filter) still complete. Both failed when the
/// estimate was fed forward without its 3 rad/s lag (`control.disturbance_lowpass_rad_s`):
/// the first left the bounds by 0.1 cm at its corner pad, the second diverged.
#[test]
fn disturbance_feedforward_keeps_a_gusted_uav_inside_the_bounds_over_its_corner_pad() {
    let weather = r#"[{ kind = "wind", gust = [-4.052262955732554, -2.000427737755272, 0], gust_period_s = 4 }, { kind = "sensor", position_m = 0.02 }]"#;
    let run = |feedforward: &str, estimator: &str| {
        run_plain(&scenario(
            "paper-test1",
            &[
                ("seed", "28"),
                ("control.filter_natural_freq_rad_s", "20"),
                ("control.disturbance_feedforward", feedforward),
                ("estimator.kind", estimator),
                ("faults", weather),
            ],
        ))
        .expect("runs")
    };
    let pd = run("false", "momentum");
    assert_eq!(pd.outcome, OutcomeKind::Failed);
    assert!(pd.reason.contains("uav1 left the bounds"), "{}", pd.reason);

    let fed = run("true", "momentum");
    common::assert_completed_safely(&fed);

    let ekf_pd = run("false", "ekf");
    let ekf_fed = run("true", "ekf");
    assert_eq!(ekf_fed.sim_time_s, ekf_pd.sim_time_s);
    assert_eq!(ekf_fed.reason, ekf_pd.reason);

    for (name, extra) in [
        ("paper-test1", None),
        (
            "paper-test2",
            Some(("control.filter_natural_freq_rad_s", "20")),
        ),
    ] {
        let mut overrides = vec![("control.disturbance_feedforward", "true")];
        overrides.extend(extra);
        let calm = run_plain(&scenario(name, &overrides)).expect("runs");
        assert_eq!(
            calm.outcome,
            OutcomeKind::Completed,
            "{name}: {}",
            calm.reason
        );
    }
}
