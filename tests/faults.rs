//! The handover protocol under lost messages: every message the mission depends on gets
//! through in the end (commands are resent until their effect is seen; a UAV's events are
//! repeated in every telemetry message's `progress`), so a loss may delay a handover, never
//! stall it. Through the plain loop; run with `--release`.

use skyrelay::mission::{
    CoordinatorEvent, Endpoint, HeardVia, OutcomeKind, RadioBody, UavEvent, run_plain,
};

mod common;
use common::{run_with_events, scenario};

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
