//! The handover protocol under lost messages: every message the mission depends on gets
//! through in the end (commands are resent until their effect is seen; a UAV's events are
//! repeated in every telemetry message's `progress`), so a loss may delay a handover, never
//! stall it. And the scenario's `[[faults]]`: each fault acts where it should, by as much
//! as a closed form says, and a failed run names the faults. Through the plain loop; run
//! with `--release`.

use skyrelay::mission::{
    CoordinatorEvent, Endpoint, HeardVia, MissionSummary, OutcomeKind, RadioBody, UavEvent,
    run_plain,
};

mod common;
use common::{assembled, release_time_s, run_with_events, scenario};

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
    // The coordinator sends it with PickupClear, once it sees the giver out of the way after
    // its release: black out the receiver's link for the second after that first send.
    let first_send_tick = run_with_events("paper-test1", &[])
        .coordinator
        .iter()
        .find_map(|(k, e)| match e {
            CoordinatorEvent::Issued {
                to: Endpoint::Estimator(1),
                body: RadioBody::InheritMass { .. },
            } => Some(*k),
            _ => None,
        })
        .expect("the inheritance is sent");
    let clock = scenario("paper-test1", &[]).tick_clock().expect("clock");
    let t = clock.time_s(first_send_tick + 1) - 1e-6;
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
