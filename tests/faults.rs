//! The handover protocol under lost messages: every message the mission depends on gets
//! through in the end (commands are resent until their effect is seen; a UAV's events are
//! repeated in every telemetry message's `progress`), so a loss may delay a handover, never
//! stall it. And the scenario's `[[faults]]`: each fault acts where it should, by as much
//! as a closed form says, and a failed run names the faults. Through the plain loop; run
//! with `--release`.

use skyrelay::fault::FaultEvent;
use skyrelay::mission::{
    CoordinatorEvent, Endpoint, HeardVia, LinkEvent, MissionSummary, OutcomeKind, Phase, RadioBody,
    UavEvent, run_plain,
};

mod common;
use common::{assembled, run_with_events, scenario};

/// When the giver (UAV 0) released in a clean run of `name`, on board [s].
fn release_time_s(name: &str) -> f64 {
    let run = run_with_events(name, &[]);
    run.coordinator
        .iter()
        .find_map(|(_, e)| match e {
            CoordinatorEvent::Heard {
                uav: 0,
                event: UavEvent::Released { time_s, .. },
                ..
            } => Some(*time_s),
            _ => None,
        })
        .expect("the giver releases")
}

/// The issue's stall: the giver's `released` event leaves in a 0.1 s outage of its link.
/// Before telemetry carried the UAV's progress, the receiver was never cleared to pick up and
/// the run hit the 400 s time limit.
#[test]
fn a_lost_release_event_is_learnt_from_telemetry_and_the_relay_completes() {
    let t = release_time_s("paper-test1");
    let outage = format!(r#"[{{ uav = "uav1", from_s = {t}, to_s = {} }}]"#, t + 0.1);
    let run = run_with_events("paper-test1", &[("comms.outage", &outage)]);
    assert_eq!(
        run.summary.outcome,
        OutcomeKind::Completed,
        "{}",
        run.summary.reason
    );
    let heard: Vec<HeardVia> = run
        .coordinator
        .iter()
        .filter_map(|(_, e)| match e {
            CoordinatorEvent::Heard {
                uav: 0,
                event: UavEvent::Released { time_s, .. },
                via,
            } => {
                assert_eq!(*time_s, t, "the on-board time survives the loss");
                Some(*via)
            }
            _ => None,
        })
        .collect();
    // Heard once, and from the first telemetry after the outage.
    assert_eq!(heard, vec![HeardVia::Telemetry]);
    // Without the outage the event itself tells it.
    let clean = run_with_events("paper-test1", &[]);
    assert!(clean.coordinator.iter().any(|(_, e)| matches!(
        e,
        CoordinatorEvent::Heard {
            uav: 0,
            event: UavEvent::Released { .. },
            via: HeardVia::Event
        }
    )));
}

/// `InheritMass` is resent until the receiver's telemetry carries its estimator's receipt,
/// not until the receiver attaches: on a clean link one send is confirmed within a round
/// trip (it used to be resent every 0.5 s until the attach, a minute later), and a lost one
/// is sent again.
#[test]
fn inherit_mass_is_resent_until_the_receivers_estimator_holds_it() {
    let confirmed_sends = |overrides: &[(&str, &str)]| {
        let run = run_with_events("paper-test1", overrides);
        assert_eq!(run.summary.outcome, OutcomeKind::Completed);
        let sends = run
            .coordinator
            .iter()
            .find_map(|(_, e)| match e {
                CoordinatorEvent::Confirmed {
                    to: Endpoint::Estimator(1),
                    body: RadioBody::InheritMass { .. },
                    sends,
                } => Some(*sends),
                _ => None,
            })
            .expect("the inheritance is confirmed");
        (sends, run.summary.handovers[0].inherited_mass_kg)
    };
    let (clean_sends, clean_kg) = confirmed_sends(&[]);
    assert_eq!(clean_sends, 1);
    // The coordinator sends it with PickupClear, just after it hears the release: black out
    // the receiver's link for the next second.
    let t = release_time_s("paper-test1");
    let outage = format!(r#"[{{ uav = "uav2", from_s = {t}, to_s = {} }}]"#, t + 1.0);
    let (lossy_sends, lossy_kg) = confirmed_sends(&[("comms.outage", &outage)]);
    assert!(lossy_sends >= 2, "{lossy_sends}");
    assert_eq!(lossy_kg, clean_kg, "the same estimate arrives, only later");
}

/// A mid-air two-phase handover whose link fails while both UAVs hold the payload: the giver
/// keeps it (no `Release` gets through), the pair holds, and the handover finishes once the
/// link is back. The payload never falls.
#[test]
fn a_link_lost_during_the_mid_air_shared_hold_delays_the_handover_and_drops_nothing() {
    let clean = run_plain(&scenario("mid-air", &[])).expect("runs");
    let hold = clean.handovers[0].shared_hold_s.expect("a shared hold");
    let run = run_with_events("mid-air", &[]);
    let attach_s = run
        .coordinator
        .iter()
        .find_map(|(_, e)| match e {
            CoordinatorEvent::Heard {
                uav: 1,
                event: UavEvent::Attached { time_s, .. },
                ..
            } => Some(*time_s),
            _ => None,
        })
        .expect("the receiver attaches");
    // Both links silent for 5 s from the receiver's grip.
    let outage = format!(
        r#"[{{ uav = "uav1", from_s = {attach_s}, to_s = {e} }}, {{ uav = "uav2", from_s = {attach_s}, to_s = {e} }}]"#,
        e = attach_s + 5.0
    );
    let lossy = run_plain(&scenario("mid-air", &[("comms.outage", &outage)])).expect("runs");
    assert_eq!(lossy.outcome, OutcomeKind::Completed, "{}", lossy.reason);
    assert!(!lossy.payload.dropped);
    let lossy_hold = lossy.handovers[0].shared_hold_s.expect("a shared hold");
    assert!(
        lossy_hold > hold + 4.0,
        "the pair held through the outage: {hold} s clean, {lossy_hold} s with it"
    );
}

/// What a mid-air run did with its shared holds, tick by tick.
struct SharedHolds {
    summary: MissionSummary,
    /// Every `HandoverAborted`: (when, attempt, shared time) [s].
    aborts: Vec<(f64, u32, f64)>,
    /// The longest run of consecutive tick ends with the payload shared [s].
    longest_shared_s: f64,
    /// A tick end with nobody holding the payload after the first pickup.
    fell_free: bool,
    /// The giver's estimate at the last tick end before the last shared hold began [kg].
    giver_estimate_before_last_hold_kg: Option<f64>,
}

fn shared_holds(overrides: &[(&str, &str)]) -> SharedHolds {
    use skyrelay::mission::PayloadPhase;
    let (mut p, report) = assembled("mid-air", overrides);
    let tick_s = p.schedule.clock().tick_s;
    let (mut aborts, mut run, mut longest, mut held, mut fell) =
        (Vec::new(), 0u64, 0u64, false, false);
    let (mut giver_kg, mut before_last_hold) = (None, None);
    p.run_to_end(&mut |tick| {
        for r in tick.reports {
            for e in &r.events {
                if let UavEvent::HandoverAborted {
                    time_s,
                    attempt,
                    shared_s,
                    ..
                } = *e
                {
                    assert_eq!(r.uav, 1, "only the receiver lets go of a shared hold");
                    aborts.push((time_s, attempt, shared_s));
                }
            }
        }
        match tick.end.payload.state {
            PayloadPhase::Shared(..) => {
                if run == 0 {
                    before_last_hold = giver_kg;
                }
                run += 1;
            }
            PayloadPhase::HeldBy(_) => {
                held = true;
                run = 0;
            }
            PayloadPhase::Falling => fell = true,
            PayloadPhase::Resting => run = 0,
        }
        longest = longest.max(run);
        giver_kg = Some(tick.reports[0].payload_estimate_kg);
    });
    SharedHolds {
        summary: p.schedule.summary(&report),
        aborts,
        longest_shared_s: longest as f64 * tick_s,
        fell_free: fell && held,
        giver_estimate_before_last_hold_kg: before_last_hold,
    }
}

/// A mid-air two-phase handover whose giver's link is lost for a minute from just before
/// the receiver's grip: no `Release` reaches the giver, so after the shared-hold timeout
/// (9 s here: 5 s plus twice the slower link's 2 s round trip) the receiver lets go, the
/// giver keeping the payload, and grips again 2 s later; once the link is back, the next
/// attempt completes. With the receiver's link lost instead (its `Attached` never heard) the
/// same. No shared hold outlasts the timeout, and the payload never falls.
#[test]
fn a_link_lost_through_a_mid_air_handover_aborts_its_holds_and_a_retry_completes() {
    let clean = shared_holds(&[]);
    assert_eq!(clean.summary.outcome, OutcomeKind::Completed);
    assert!(clean.aborts.is_empty());
    assert_eq!(clean.summary.handovers[0].aborted_holds, 0);
    let timeout = 5.0 + 2.0 * 2.0;
    for uav in ["uav1", "uav2"] {
        let faults =
            format!(r#"[{{ kind = "blackout", uav = "{uav}", at_s = 110, duration_s = 60 }}]"#);
        let run = shared_holds(&[("faults", &faults)]);
        let s = &run.summary;
        assert_eq!(s.outcome, OutcomeKind::Completed, "{uav}: {}", s.reason);
        assert!(!s.payload.dropped && !run.fell_free, "{uav}");
        let h = &s.handovers[0];
        assert!(h.completed);
        // 110.85 s grip, then every 11 s (9 s held, 2 s apart) until the link returns at 170 s.
        assert_eq!(h.aborted_holds, 5, "{uav}");
        assert_eq!(run.aborts.len(), 5, "{uav}");
        for (i, &(t, attempt, shared_s)) in run.aborts.iter().enumerate() {
            assert_eq!(attempt, i as u32 + 1);
            assert!((shared_s - timeout).abs() < 1e-6, "{uav}: {shared_s}");
            assert!((110.0..170.0).contains(&t), "{uav}: aborted at {t} s");
        }
        // The receiver opens at the tick start the timeout ends; the referee sees it at that
        // tick's end.
        assert!(
            run.longest_shared_s <= timeout + 0.05 + 1e-6,
            "{uav}: shared for {} s",
            run.longest_shared_s
        );
        // The attempt after the link is back: the giver already holds the Release, so it lets
        // go at the first decision of the hold.
        assert!(h.shared_hold_s.expect("a final hold") < 0.2, "{uav}: {h:?}");
        // The figures are the last attempt's: its grip came a minute after the giver arrived,
        // and the giver's estimate is the one it carried into that hold (after each abort it
        // carried alone again).
        assert!(h.sync_time_s.expect("a sync time") > 50.0, "{uav}: {h:?}");
        assert_eq!(
            s.uavs[0].mass_estimate_kg, run.giver_estimate_before_last_hold_kg,
            "{uav}"
        );
    }
    // A Release that reached the giver between two attempts (here at 171.5 s) is lost if its
    // mission software crashes (172 s) before the next hold (a command latch, not its flight log): the
    // giver then lets go only when the coordinator's next resend arrives (173.5 s), 0.45 s
    // into the retried hold (173.1 s: the giver sags under the whole weight after an abort,
    // and the receiver reaches it only then), instead of at once.
    let latch_lost = shared_holds(&[(
        "faults",
        r#"[{ kind = "blackout", uav = "uav1", at_s = 110, duration_s = 60 }, { kind = "crash", actor = "uav", uav = "uav1", at_s = 172, reboot_s = 0.1 }]"#,
    )]);
    assert_eq!(latch_lost.summary.outcome, OutcomeKind::Completed);
    let hold = latch_lost.summary.handovers[0]
        .shared_hold_s
        .expect("a hold");
    assert!((0.3..1.0).contains(&hold), "{hold}");
    // Without the abort the pair would have held through the whole minute.
    let long = shared_holds(&[
        (
            "faults",
            r#"[{ kind = "blackout", uav = "uav1", at_s = 110, duration_s = 60 }]"#,
        ),
        ("handover.shared_hold_timeout_s", "100"),
    ]);
    assert_eq!(long.summary.outcome, OutcomeKind::Completed);
    assert_eq!(long.summary.handovers[0].aborted_holds, 0);
    assert!(long.longest_shared_s > 59.0, "{}", long.longest_shared_s);
}

/// A giver's link that never comes back: the receiver lets go every 9 s and grips again,
/// the payload stays with the giver, and the run fails at the time limit with a reason that
/// names the aborted handover and the blackout.
#[test]
fn a_mid_air_handover_whose_link_never_returns_fails_with_its_aborts_named() {
    let run = shared_holds(&[(
        "faults",
        r#"[{ kind = "blackout", uav = "uav1", at_s = 110 }]"#,
    )]);
    let s = &run.summary;
    assert_eq!(s.outcome, OutcomeKind::Failed);
    assert!(!s.payload.dropped && !run.fell_free);
    let h = &s.handovers[0];
    assert!(!h.completed, "{h:?}");
    assert!(h.aborted_holds >= 20, "{h:?}");
    for want in [
        "uav1 never released the payload at the handover point",
        &format!("the handover to uav2 was aborted {} times", h.aborted_holds),
        "9.0 s shared-hold timeout",
        "blackout of uav1's link",
    ] {
        assert!(s.reason.contains(want), "{want:?} not in {}", s.reason);
    }
}

/// The one race an abort opens: a `Release` that reaches the giver just as the receiver
/// lets go. The giver obeys only more than a tick before the receiver's deadline (both know
/// it: they felt the shared hold from the same tick), so the two never open in one tick.
/// Here the first `Release` is delayed so that it arrives at every 10 ms around the
/// deadline (119.85 s: the hold began at 110.85 s) and its resends are lost: before the
/// giver's window closes (119.80 s) it lets go at once; after, the receiver lets go, grips
/// again 2 s later and the giver lets go then. Without the window, a `Release` arriving in
/// the tick the receiver let go dropped the payload.
#[test]
fn a_release_arriving_as_the_receiver_lets_go_never_drops_the_payload() {
    let mut aborted_at = Vec::new();
    for i in 0..=20 {
        // The Release leaves at 111.95 s; it arrives 0.1 s early to 0.1 s late.
        let latency = 7.80 + 0.01 * f64::from(i);
        let faults = format!(
            r#"[{{ kind = "latency", uav = "uav1", direction = "downlink", at_s = 111.9, duration_s = 0.1, latency_s = {latency} }}, {{ kind = "loss", uav = "uav1", direction = "downlink", probability = 1.0, at_s = 112.0, duration_s = 13 }}]"#
        );
        let run = shared_holds(&[("faults", &faults)]);
        let s = &run.summary;
        assert_eq!(s.outcome, OutcomeKind::Completed, "{latency}: {}", s.reason);
        assert!(!s.payload.dropped && !run.fell_free, "{latency}");
        aborted_at.push((latency, s.handovers[0].aborted_holds));
    }
    // Arriving before 119.80 s it is obeyed, later it waits for the next hold (the arrival
    // at 119.80 s itself, a physics step either side, is left out).
    for &(latency, aborted) in &aborted_at {
        let arrival_s = 111.95 + latency;
        if (arrival_s - 119.80).abs() > 0.005 {
            let want = u32::from(arrival_s > 119.80);
            assert_eq!(aborted, want, "latency {latency} s: {aborted_at:?}");
        }
    }
}

/// One UAV's tick ends in a run with its mission software crashed: what it sent, its true
/// motion, its reference, its events.
struct DownTick {
    time_s: f64,
    /// The send tick of the newest telemetry of this UAV the coordinator has heard.
    heard_sent_tick: Option<u64>,
    unheard: usize,
    speed_m_s: f64,
    reference_speed_m_s: f64,
    position_ned: skyrelay::DVec3,
    events: Vec<UavEvent>,
}

fn down_ticks(
    name: &str,
    uav: usize,
    overrides: &[(&str, &str)],
) -> (MissionSummary, Vec<DownTick>) {
    let (mut p, report) = assembled(name, overrides);
    let mut ticks = Vec::new();
    while let Some(tick) = p.step() {
        let r = &tick.reports[uav];
        ticks.push(DownTick {
            time_s: r.time_s,
            heard_sent_tick: p.coordinator.view().uavs[uav].telemetry_sent_tick,
            unheard: r.unheard,
            speed_m_s: r.state.velocity_ned.length(),
            reference_speed_m_s: r.reference.velocity_ned.length(),
            position_ned: r.state.position_ned,
            events: r.events.clone(),
        });
    }
    (p.schedule.summary(&report), ticks)
}

/// UAV1's mission software crashes at 100 s, mid-transport at speed, and reboots in 5 s.
/// Its autopilot and the plant fly on: the UAV moves on while down and its reference comes to
/// rest (the leg clock ramps to a stop), it sends nothing and hears nothing, and once back it
/// resumes from its flight log and the mission completes. Not restarted, it never sends
/// again and the run fails with the crash named.
#[test]
fn a_crashed_uav_mission_software_reboots_while_its_plant_flies_on() {
    let (clean, clean_ticks) = down_ticks("mid-air", 0, &[]);
    // The crash where UAV1 flies its transport leg fastest (each segment is rest to rest).
    let fastest = clean_ticks
        .iter()
        .filter(|d| (85.0..100.0).contains(&d.time_s))
        .max_by(|a, b| a.reference_speed_m_s.total_cmp(&b.reference_speed_m_s))
        .expect("ticks");
    let (t_c, back) = (fastest.time_s, fastest.time_s + 5.0);
    let crash = format!(
        r#"[{{ kind = "crash", actor = "uav", uav = "uav1", at_s = {t_c}, reboot_s = 5 }}]"#
    );
    let (s, ticks) = down_ticks("mid-air", 0, &[("faults", &crash)]);
    assert_eq!(s.outcome, OutcomeKind::Completed, "{}", s.reason);
    assert!(s.sim_time_s > clean.sim_time_s, "the reboot costs time");
    let at = |t: f64| {
        ticks
            .iter()
            .find(|d| (d.time_s - t).abs() < 1e-6)
            .expect("a tick ends then")
    };
    // Up to the crash the run is the clean one.
    assert_eq!(at(t_c).position_ned, fastest.position_ned);
    assert!(
        at(t_c).reference_speed_m_s > 0.5,
        "it was flying its leg at speed"
    );
    // Down from the tick that starts at the crash to the one that starts 5 s later.
    let down: Vec<&DownTick> = ticks
        .iter()
        .filter(|d| d.time_s > t_c + 1e-6 && d.time_s < back + 1e-6)
        .collect();
    assert_eq!(down.len(), 100);
    // Nothing sent while down: the coordinator's newest telemetry of it is from before the
    // crash (mid-air's uav1 link: 0.1 s latency, two ticks).
    let last_heard = at(t_c + 0.15).heard_sent_tick;
    assert!(down.iter().skip(3).all(|d| d.heard_sent_tick == last_heard));
    assert!(
        down.iter().all(|d| d.events.is_empty()),
        "no decision while down"
    );
    let moved = at(back).position_ned.distance(at(t_c).position_ned);
    assert!(moved > 0.3, "the plant flew on while down: {moved} m");
    assert!(
        at(back).reference_speed_m_s < 1e-9,
        "the reference came to rest"
    );
    assert!(
        at(back).speed_m_s < 0.1,
        "and so did the UAV: {}",
        at(back).speed_m_s
    );
    let up = at(back + 0.05);
    assert!(
        at(back + 0.2).heard_sent_tick > last_heard,
        "back: telemetry again"
    );
    assert!(up.events.iter().any(|e| matches!(
        e,
        UavEvent::SoftwareRestarted { time_s, down_s } if (*time_s - back).abs() < 1e-9 && (*down_s - 5.0).abs() < 1e-9
    )));
    assert!(
        s.faults[0]
            .what
            .contains("uav1's mission software crashes and reboots in 5.00 s")
    );

    let gone = r#"[{ kind = "crash", actor = "uav", uav = "uav1", at_s = 100, restart = false }]"#;
    let (s, ticks) = down_ticks("mid-air", 0, &[("faults", gone)]);
    assert_eq!(s.outcome, OutcomeKind::Failed);
    assert!(!s.payload.dropped, "its autopilot holds on to the payload");
    let last_heard = ticks
        .iter()
        .find(|d| (d.time_s - 100.15).abs() < 1e-6)
        .expect("tick")
        .heard_sent_tick;
    assert!(
        ticks
            .iter()
            .filter(|d| d.time_s > 100.15)
            .all(|d| d.heard_sent_tick == last_heard)
    );
    assert!(
        s.reason
            .contains("uav1's mission software crashes and is not restarted at 100.00 s"),
        "{}",
        s.reason
    );
}

/// The giver's mission software crashes as the mid-air shared hold begins and is down for
/// 12 s: it cannot let go, so the receiver aborts the hold at the 9 s timeout, the giver
/// keeping the payload; the `Release`s that arrive while the giver is down go unheard (and
/// are counted); the coordinator's resend after the reboot is obeyed at the retried hold.
#[test]
fn a_giver_whose_software_crashes_in_the_shared_hold_keeps_the_payload_and_the_retry_completes() {
    let crash =
        r#"[{ kind = "crash", actor = "uav", uav = "uav1", at_s = 110.85, reboot_s = 12 }]"#;
    let (s, ticks) = down_ticks("mid-air", 0, &[("faults", crash)]);
    assert_eq!(s.outcome, OutcomeKind::Completed, "{}", s.reason);
    assert!(!s.payload.dropped);
    let h = &s.handovers[0];
    assert_eq!(h.aborted_holds, 1, "{h:?}");
    assert!(h.completed);
    let unheard: usize = ticks.iter().map(|d| d.unheard).sum();
    assert!(unheard >= 1, "a Release arrived while it was down");
    assert_eq!(s.faults[0].dropped, Some(unheard as u64));
}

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
    assert_eq!(fed.outcome, OutcomeKind::Completed, "{}", fed.reason);
    assert!(fed.safety.contacts.is_empty(), "{:?}", fed.safety.contacts);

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
