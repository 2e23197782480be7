//! Tests of [`super`].

use super::*;
use crate::fault::LossModel;
use crate::mission::protocol::{Command, Endpoint, RadioBody};
use rand::SeedableRng;

fn release_to(uav: usize, k: u64) -> RadioMessage {
    RadioMessage {
        from: Endpoint::Coordinator,
        to: Endpoint::Uav(uav),
        sent_tick: k,
        body: RadioBody::Command(Command::Release),
    }
}

/// 10 ms ticks of ten 1 ms steps.
fn link(profiles: Vec<LinkProfile>) -> RadioLink {
    RadioLink::new(0.01, 10, profiles, ChaCha8Rng::seed_from_u64(7))
}

/// Link 0 loses everything; link 1 is out from 0.5 s to 1.0 s.
fn lossy_and_blacked_out() -> RadioLink {
    link(vec![
        LinkProfile {
            loss: 1.0,
            ..Default::default()
        },
        LinkProfile {
            outages_s: vec![(0.5, 1.0)],
            ..Default::default()
        },
    ])
}

#[test]
fn a_message_arrives_after_its_latency_and_never_in_the_sending_tick() {
    let mut l = link(vec![
        LinkProfile {
            latency_s: 0.0,
            ..Default::default()
        },
        LinkProfile {
            latency_s: 1.0,
            ..Default::default()
        },
    ]);
    l.send(5, release_to(0, 5));
    l.send(5, release_to(1, 5));
    assert!(l.deliver(5).is_empty());
    assert_eq!(l.deliver(6).len(), 1);
    assert!(l.deliver(105).is_empty());
    let late = l.deliver(106);
    assert_eq!(late.len(), 1);
    assert_eq!(late[0].message.to, Endpoint::Uav(1));
    assert_eq!(l.in_flight(), 0);
}

/// A latency that is not a whole number of ticks arrives at its physics step: 13 ms after
/// leaving at the end of tick 5 (step 60) is step 73, inside tick 7.
#[test]
fn a_message_arrives_at_the_physics_step_of_its_latency() {
    let mut l = link(vec![LinkProfile {
        latency_s: 0.013,
        ..Default::default()
    }]);
    assert_eq!(l.send(5, release_to(0, 5)), None);
    assert!(l.deliver(6).is_empty());
    let got = l.deliver(7);
    assert_eq!(got.len(), 1);
    assert_eq!(got[0].at_step, 73);
}

#[test]
fn messages_due_together_keep_their_send_order() {
    let mut l = link(vec![
        LinkProfile {
            latency_s: 0.05,
            ..Default::default()
        };
        3
    ]);
    for u in [2, 0, 1] {
        l.send(0, release_to(u, 0));
    }
    let got: Vec<_> = l.deliver(100).into_iter().map(|d| d.message.to).collect();
    assert_eq!(
        got,
        vec![Endpoint::Uav(2), Endpoint::Uav(0), Endpoint::Uav(1)]
    );
}

#[test]
fn loss_one_drops_everything_and_an_outage_drops_its_interval() {
    let mut l = lossy_and_blacked_out();
    for k in 0..200 {
        l.send(k, release_to(0, k));
        l.send(k, release_to(1, k));
    }
    let got = l.deliver(1000);
    assert!(got.iter().all(|d| d.message.to == Endpoint::Uav(1)));
    // Sends at (k+1)·0.01 s in [0.5, 1.0): k = 49..=98, 50 messages.
    assert_eq!(got.len(), 150);
    assert_eq!(l.stats().lost, 200);
    assert_eq!(l.stats().blacked_out, 50);
}

#[test]
fn a_dropped_message_is_reported_as_lost_or_blacked_out_with_its_link() {
    let mut l = lossy_and_blacked_out();
    assert_eq!(
        l.send(3, release_to(0, 3)),
        Some(LinkEvent::Lost {
            link: 0,
            message: release_to(0, 3),
            fault: None,
        })
    );
    // Leaves at 0.50 s: inside the outage.
    assert_eq!(
        l.send(49, release_to(1, 49)),
        Some(LinkEvent::BlackedOut {
            link: 1,
            message: release_to(1, 49),
            fault: None,
        })
    );
    // Leaves at 0.49 s and at 1.00 s: on time.
    assert_eq!(l.send(48, release_to(1, 48)), None);
    assert_eq!(l.send(99, release_to(1, 99)), None);
}

#[test]
fn an_outage_starts_and_ends_at_the_ticks_whose_messages_it_first_and_last_drops() {
    let l = link(vec![
        LinkProfile::default(),
        LinkProfile {
            outages_s: vec![(0.5, 1.0)],
            ..Default::default()
        },
    ]);
    let events: Vec<(u64, LinkEvent)> = (0..200)
        .flat_map(|k| l.outage_events(k).into_iter().map(move |e| (k, e)))
        .collect();
    assert_eq!(
        events,
        vec![
            (
                49,
                LinkEvent::OutageStarted {
                    link: 1,
                    start_s: 0.5,
                    end_s: 1.0
                }
            ),
            (
                99,
                LinkEvent::OutageEnded {
                    link: 1,
                    end_s: 1.0
                }
            ),
        ]
    );
    // The first dropped and the first delivered message agree with those ticks.
    let mut l = l;
    assert!(matches!(
        l.send(49, release_to(1, 49)),
        Some(LinkEvent::BlackedOut { .. })
    ));
    assert!(matches!(
        l.send(98, release_to(1, 98)),
        Some(LinkEvent::BlackedOut { .. })
    ));
    assert_eq!(l.send(99, release_to(1, 99)), None);
}

#[test]
fn a_message_is_reported_delayed_exactly_when_it_arrives_after_the_nominal_latency() {
    let mut l = link(vec![LinkProfile {
        latency_s: 0.2,
        jitter_s: 0.1,
        ..Default::default()
    }]);
    let mut delayed = 0;
    for k in 0..300 {
        match l.send(k, release_to(0, k)) {
            Some(LinkEvent::Delayed {
                link,
                delay_s,
                nominal_s,
                message,
            }) => {
                assert_eq!((link, message.sent_tick), (0, k));
                assert!(delay_s > nominal_s && delay_s <= 0.3 + 1e-9, "{delay_s}");
                assert!((nominal_s - 0.2).abs() < 1e-9);
                delayed += 1;
            }
            None => {}
            other => panic!("unexpected {other:?}"),
        }
    }
    // Every delivery later than 0.2 s (200 steps) after leaving was reported, and no other.
    let mut late = 0;
    for k in 0..400 {
        late += l
            .deliver(k)
            .iter()
            .filter(|d| d.at_step > (d.message.sent_tick + 1) * 10 + 200)
            .count();
    }
    assert_eq!(delayed, late);
    assert!(delayed > 100 && delayed < 200, "{delayed}");
}

#[test]
fn the_same_seed_gives_the_same_jittered_schedule() {
    let profile = LinkProfile {
        latency_s: 0.2,
        jitter_s: 0.1,
        loss: 0.3,
        ..Default::default()
    };
    let run = || {
        let mut l = link(vec![profile.clone()]);
        let mut out = Vec::new();
        for k in 0..300 {
            l.send(k, release_to(0, k));
            out.extend(
                l.deliver(k)
                    .into_iter()
                    .map(|d| (k, d.at_step, d.message.sent_tick)),
            );
        }
        out
    };
    let a = run();
    assert_eq!(a, run());
    // Delivered in its arrival step's tick, 0.1–0.3 s (100–300 steps) after leaving.
    assert!(a.iter().all(|&(k, at, sent)| {
        let delay = at - (sent + 1) * 10;
        at / 10 == k && (100..=300).contains(&delay)
    }));
    assert!(a.len() > 150 && a.len() < 260);
}

fn fault(kind: FaultKind, start_s: f64, end_s: f64) -> Fault {
    Fault {
        window: Window { start_s, end_s },
        kind,
    }
}

fn telemetry_like_from(uav: usize, k: u64) -> RadioMessage {
    RadioMessage {
        from: Endpoint::Uav(uav),
        to: Endpoint::Coordinator,
        sent_tick: k,
        body: RadioBody::Command(Command::Release),
    }
}

/// Delivery steps of 1000 messages (one per tick) on link 0, and what the faults did.
fn schedule(faults: &[Fault], profiles: Vec<LinkProfile>) -> (Vec<(u64, u64)>, RadioLink) {
    let mut l = link(profiles).with_faults(faults, 5);
    let mut out = Vec::new();
    // Sends for 1000 ticks, then delivers what is still travelling.
    for k in 0..1200 {
        if k < 1000 {
            l.send(k, telemetry_like_from(0, k));
            if l.profiles.len() > 1 {
                l.send(k, release_to(1, k));
            }
        }
        out.extend(
            l.deliver(k)
                .into_iter()
                .filter(|d| d.message.to == Endpoint::Coordinator)
                .map(|d| (d.message.sent_tick, d.at_step)),
        );
    }
    (out, l)
}

#[test]
fn a_blackout_fault_drops_its_window_on_its_link_and_direction_only() {
    let faults = [
        fault(FaultKind::Blackout { link: Some(0) }, 1.0, 2.0),
        fault(
            FaultKind::Loss {
                link: Some(1),
                direction: Direction::Uplink,
                loss: LossModel::Independent { probability: 1.0 },
            },
            0.0,
            f64::INFINITY,
        ),
    ];
    let (got, l) = schedule(&faults, vec![LinkProfile::default(); 2]);
    // Leaving at (k+1)·0.01 s in [1, 2): k = 99..=198.
    assert_eq!(got.len(), 900);
    assert!(got.iter().all(|&(k, _)| !(99..=198).contains(&k)));
    let stats = l.fault_stats();
    assert_eq!(
        stats[0],
        (
            0,
            RadioFaultStats {
                dropped: 100,
                ..Default::default()
            }
        )
    );
    // The uplink loss on link 1 never touches the downlink releases sent to uav 1.
    assert_eq!(stats[1].1.dropped, 0);
    assert_eq!(l.stats().blacked_out, 100);
}

/// Faults draw from their own streams: a fault on link 1 leaves link 0's jittered
/// schedule exactly as it was.
#[test]
fn a_fault_on_one_link_does_not_move_the_others_draws() {
    let profile = LinkProfile {
        latency_s: 0.2,
        jitter_s: 0.1,
        loss: 0.2,
        ..Default::default()
    };
    let lossy = [fault(
        FaultKind::Duplicate {
            link: Some(1),
            direction: Direction::Both,
            probability: 0.5,
            extra_delay_s: 0.3,
        },
        0.0,
        f64::INFINITY,
    )];
    let (clean, _) = schedule(&[], vec![profile.clone(); 2]);
    let (with_fault, l) = schedule(&lossy, vec![profile; 2]);
    assert_eq!(clean, with_fault);
    assert!(l.fault_stats()[0].1.duplicated > 400);
}

/// Gilbert–Elliott: mean burst length 1 / p_bad_to_good and loss rate
/// p_gb / (p_gb + p_bg) with loss_bad = 1, loss_good = 0.
#[test]
fn gilbert_elliott_loss_comes_in_bursts_of_the_expected_length() {
    let ge = [fault(
        FaultKind::Loss {
            link: None,
            direction: Direction::Both,
            loss: LossModel::GilbertElliott {
                p_good_to_bad: 0.02,
                p_bad_to_good: 0.2,
                loss_good: 0.0,
                loss_bad: 1.0,
            },
        },
        0.0,
        f64::INFINITY,
    )];
    let mut l = link(vec![LinkProfile::default()]).with_faults(&ge, 11);
    let n = 200_000u64;
    let mut lost = Vec::with_capacity(n as usize);
    for k in 0..n {
        lost.push(l.send(k, telemetry_like_from(0, k)).is_some());
        l.deliver(k);
    }
    let rate = lost.iter().filter(|&&x| x).count() as f64 / n as f64;
    let bursts = lost.windows(2).filter(|w| !w[0] && w[1]).count() as f64;
    let mean_burst = lost.iter().filter(|&&x| x).count() as f64 / bursts;
    assert!((rate - 0.02 / 0.22).abs() < 0.005, "rate {rate}");
    assert!((mean_burst - 5.0).abs() < 0.25, "burst {mean_burst}");
}

#[test]
fn reorder_lets_later_messages_overtake_and_latency_ramps_over_its_window() {
    let reorder = [fault(
        FaultKind::Reorder {
            link: None,
            direction: Direction::Both,
            probability: 0.3,
            extra_delay_s: 0.1,
        },
        0.0,
        f64::INFINITY,
    )];
    let (got, l) = schedule(&reorder, vec![LinkProfile::default()]);
    assert_eq!(got.len(), 1000);
    let overtaken = got.windows(2).filter(|w| w[1].0 < w[0].0).count();
    assert!(overtaken > 100, "{overtaken}");
    assert!(l.fault_stats()[0].1.delayed > 250);

    // 0 → 1 s over [0, 10) s: a message leaving at 5 s takes 0.5 s.
    let ramp = [fault(
        FaultKind::Latency {
            link: None,
            direction: Direction::Both,
            latency_s: 0.0,
            end_latency_s: 1.0,
            jitter_s: 0.0,
        },
        0.0,
        10.0,
    )];
    let (got, _) = schedule(&ramp, vec![LinkProfile::default()]);
    let (k, at) = got.iter().copied().find(|&(k, _)| k == 499).unwrap();
    assert_eq!(at - (k + 1) * 10, 500);
}

/// An injected message arrives at its step whatever the link does, and draws nothing: the
/// link's own messages meet the same fate as without it.
#[test]
fn an_injected_message_arrives_at_its_step_and_moves_no_draw() {
    let fates = |inject: bool| {
        let mut l = link(vec![LinkProfile {
            latency_s: 0.02,
            jitter_s: 0.01,
            loss: 0.5,
            ..Default::default()
        }]);
        if inject {
            l.inject(57, release_to(0, 0));
        }
        let mut arrived = Vec::new();
        for k in 0..40 {
            l.send(k, release_to(0, k));
            arrived.extend(
                l.deliver(k)
                    .into_iter()
                    .map(|d| (d.at_step, d.message.sent_tick)),
            );
        }
        (arrived, l.stats())
    };
    let (plain, plain_stats) = fates(false);
    let (with, with_stats) = fates(true);
    let injected: Vec<_> = with.iter().filter(|a| !plain.contains(a)).collect();
    assert_eq!(injected, vec![&(57, 0)], "arrives at step 57, in tick 5");
    assert_eq!(with.len(), plain.len() + 1);
    assert_eq!(
        (with_stats.injected, with_stats.lost),
        (1, plain_stats.lost)
    );
}

/// A hold keeps what is due on the held link and direction, in order; other links and the
/// other direction flow; a release delivers what it kept in the next delivery, from the
/// release step on, and nothing is lost.
#[test]
fn a_hold_keeps_messages_in_order_until_released() {
    let mut l = link(vec![LinkProfile::default(), LinkProfile::default()]);
    l.hold(0, Direction::Downlink);
    for k in 0..5 {
        l.send(k, release_to(0, k));
        l.send(k, release_to(1, k));
        l.send(
            k,
            RadioMessage {
                from: Endpoint::Uav(0),
                to: Endpoint::Coordinator,
                sent_tick: k,
                body: RadioBody::Command(Command::Grip),
            },
        );
    }
    let through: Vec<_> = (0..6).flat_map(|k| l.deliver(k)).collect();
    assert_eq!(through.len(), 10, "link 1 and uav0's uplink flow");
    assert!(through.iter().all(|d| d.message.to != Endpoint::Uav(0)));
    assert_eq!((l.held(), l.in_flight()), (5, 5));
    // Releasing another direction keeps them.
    assert_eq!(l.release(0, Direction::Uplink, 60), 0);
    assert_eq!(l.release(0, Direction::Downlink, 60), 5);
    let released = l.deliver(6);
    let ticks: Vec<u64> = released.iter().map(|d| d.message.sent_tick).collect();
    assert_eq!(ticks, vec![0, 1, 2, 3, 4], "in their order");
    assert!(
        released.iter().all(|d| d.at_step == 60),
        "from the release step"
    );
    let stats = l.stats();
    assert_eq!((stats.sent, stats.delivered, stats.lost), (15, 15, 0));
}
