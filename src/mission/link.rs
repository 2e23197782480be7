//! The radio: per-UAV latency, jitter, loss and outages, at physics-step resolution.
//!
//! A message handed over at the end of tick `k` (simulated time `(k + 1)·tick`, physics step
//! `(k + 1)·P`) travels for `max(0, latency + jitter)` seconds, jitter uniform in
//! `[−jitter_s, +jitter_s]`, and arrives at physics step `(k + 1)·P + round(delay / dt)`
//! ([`Delivery::at_step`]): inside whichever tick holds that step, where a UAV applies it at
//! that step (a 130 ms link delivers at 130 ms, not at the next tick's 150 ms). Every message
//! is sent at a tick's end and arrives no earlier, so no agent ever receives a message for a
//! step it has already run: the conservative lookahead of parallel discrete-event simulation
//! holds for any latency ≥ 0 and any tick. The coordinator and the estimators step at tick
//! ends, so they act on a message at the end of the tick it arrives in. Loss and outages drop
//! it. The queue is a `BTreeMap` keyed by `(due_step, seq)` and `seq` grows with every send,
//! so delivery order is canonical and never depends on who ran first. Random draws come
//! from one seeded `ChaCha8Rng`, two per message (loss, jitter) in send order, drawn even when
//! loss and jitter are zero so that changing one link's settings does not shift the others'.
//!
//! For the logs and the recording, [`RadioLink::send`] returns what happened to a message
//! that did not simply arrive on time ([`LinkEvent`]: lost, blacked out, or delayed beyond
//! its link's nominal latency), and [`RadioLink::outage_events`] tells when a scheduled
//! outage (a fault of `[[comms.outage]]`) starts and ends. Nothing in the mission reads them.

use std::collections::BTreeMap;

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::protocol::RadioMessage;
use crate::fault::{Direction, Fault, FaultKind, LossModel, Window, fault_rng};

/// The radio characteristics of one UAV's link (both directions, and its estimator's).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LinkProfile {
    /// One-way latency [s].
    pub latency_s: f64,
    /// Half-width of the uniform jitter added to the latency [s].
    pub jitter_s: f64,
    /// Probability that a message is lost, in `[0, 1]`.
    pub loss: f64,
    /// Intervals `[start_s, end_s)` during which nothing sent on this link arrives.
    pub outages_s: Vec<(f64, f64)>,
}

/// Counters of what the radio did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct LinkStats {
    /// Messages handed to the link.
    pub sent: u64,
    /// Messages delivered so far.
    pub delivered: u64,
    /// Messages dropped by random loss.
    pub lost: u64,
    /// Messages dropped because their link was in an outage.
    pub blacked_out: u64,
    /// Extra copies delivered (duplicate faults).
    pub duplicated: u64,
    /// Messages that arrive later than their link's latency by a physics step or more
    /// (jitter, latency and reorder faults).
    pub delayed: u64,
}

/// What each radio fault did, by fault (its index in the scenario's `[[faults]]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct RadioFaultStats {
    /// Messages it dropped (blackout, silence, loss).
    pub dropped: u64,
    /// Messages it delayed beyond the link's latency (latency, reorder).
    pub delayed: u64,
    /// Extra copies it made (duplicate).
    pub duplicated: u64,
}

/// One radio fault as the radio applies it.
#[derive(Debug, Clone)]
struct ActiveFault {
    /// Index in `[[faults]]`.
    index: usize,
    window: Window,
    link: Option<usize>,
    kind: FaultKind,
    rng: ChaCha8Rng,
    /// Gilbert–Elliott: each link's channel is bad.
    bad: Vec<bool>,
    stats: RadioFaultStats,
}

impl ActiveFault {
    fn acts_on(&self, link: usize, uplink: bool, t_s: f64) -> bool {
        let direction = match self.kind {
            FaultKind::Latency { direction, .. }
            | FaultKind::Loss { direction, .. }
            | FaultKind::Duplicate { direction, .. }
            | FaultKind::Reorder { direction, .. } => direction,
            _ => Direction::Both,
        };
        self.link.is_none_or(|l| l == link) && direction.covers(uplink) && self.window.contains(t_s)
    }
}

/// What happened to a radio message that did not arrive on time, or a fault of a link.
/// Times are on the tick grid: a message sent at the end of tick `k` leaves at `(k + 1)·tick`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum LinkEvent {
    /// Dropped by random loss (`loss`), or addressed to a UAV without a link.
    Lost {
        /// The UAV whose link carried it (`usize::MAX` if it names no UAV with a link).
        link: usize,
        /// The message.
        message: RadioMessage,
        /// The loss fault that dropped it (index in `[[faults]]`; `None`: the link's own
        /// loss).
        fault: Option<usize>,
    },
    /// Dropped because its link was in an outage.
    BlackedOut {
        /// The UAV whose link carried it.
        link: usize,
        /// The message.
        message: RadioMessage,
        /// The blackout or silence fault (index in `[[faults]]`; `None`: a
        /// `[[comms.outage]]`).
        fault: Option<usize>,
    },
    /// Delivered twice: a duplicate fault made a second copy.
    Duplicated {
        /// The UAV whose link carries it.
        link: usize,
        /// The message.
        message: RadioMessage,
        /// The fault (index in `[[faults]]`).
        fault: usize,
    },
    /// Will arrive later than its link's nominal latency (jitter), by at least one physics
    /// step.
    Delayed {
        /// The UAV whose link carries it.
        link: usize,
        /// The message.
        message: RadioMessage,
        /// Its delay, from leaving to delivery, on the physics-step grid [s].
        delay_s: f64,
        /// The link's latency on the physics-step grid [s].
        nominal_s: f64,
    },
    /// A scheduled outage starts: messages leaving in `[start_s, end_s)` are dropped.
    OutageStarted {
        /// The UAV whose link fails.
        link: usize,
        /// Start [s].
        start_s: f64,
        /// End, exclusive [s].
        end_s: f64,
    },
    /// A scheduled outage is over: messages leaving from `end_s` on get through again.
    OutageEnded {
        /// The UAV whose link recovers.
        link: usize,
        /// End [s].
        end_s: f64,
    },
}

/// A message and the physics step at which it arrives.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Delivery {
    /// Physics step of the mission (from 0 at t = 0) at which it arrives: a UAV applies it
    /// before integrating that step.
    pub at_step: u64,
    /// The message.
    pub message: RadioMessage,
}

/// The radio between the ground coordinator and every UAV (and its estimator).
#[derive(Debug, Clone)]
pub struct RadioLink {
    tick_s: f64,
    steps_per_tick: u64,
    profiles: Vec<LinkProfile>,
    rng: ChaCha8Rng,
    next_seq: u64,
    queue: BTreeMap<(u64, u64), RadioMessage>,
    stats: LinkStats,
    faults: Vec<ActiveFault>,
}

impl RadioLink {
    /// A link with one profile per UAV (index = relay order), ticking every `tick_s` seconds
    /// of `steps_per_tick` physics steps each.
    pub fn new(
        tick_s: f64,
        steps_per_tick: u64,
        profiles: Vec<LinkProfile>,
        rng: ChaCha8Rng,
    ) -> Self {
        debug_assert!(tick_s > 0.0 && steps_per_tick > 0);
        Self {
            tick_s,
            steps_per_tick,
            profiles,
            rng,
            next_seq: 0,
            queue: BTreeMap::new(),
            stats: LinkStats::default(),
            faults: Vec::new(),
        }
    }

    /// The radio faults of `faults` (the others are ignored), each drawing from its own
    /// stream of `seed`, so the link's own draws stay as they are without faults.
    pub fn with_faults(mut self, faults: &[Fault], seed: u64) -> Self {
        let n = self.profiles.len();
        self.faults = faults
            .iter()
            .enumerate()
            .filter_map(|(index, f)| {
                let link = f.kind.radio_link()?;
                Some(ActiveFault {
                    index,
                    window: f.window,
                    link,
                    kind: f.kind.clone(),
                    rng: fault_rng(seed, index, 0),
                    bad: vec![false; n],
                    stats: RadioFaultStats::default(),
                })
            })
            .collect();
        self
    }

    /// What each radio fault did so far: (index in `[[faults]]`, figures).
    pub fn fault_stats(&self) -> Vec<(usize, RadioFaultStats)> {
        self.faults.iter().map(|f| (f.index, f.stats)).collect()
    }

    /// Hands `message`, sent at the end of tick `k`, to the radio. Returns what happened to it
    /// if it will not arrive on time (for logs; the mission ignores it).
    pub fn send(&mut self, k: u64, message: RadioMessage) -> Option<LinkEvent> {
        // Always draw both numbers, in send order (see the module docs).
        let loss_draw: f64 = self.rng.random::<f64>();
        let jitter_draw: f64 = self.rng.random::<f64>();
        self.stats.sent += 1;
        let seq = self.next_seq;
        self.next_seq += 1;
        let link = message.to.uav_index().or(message.from.uav_index());
        debug_assert!(link.is_some(), "the coordinator does not radio itself");
        let Some((i, profile)) = link.and_then(|i| self.profiles.get(i).map(|p| (i, p))) else {
            // A message for a UAV that does not exist cannot be delivered.
            self.stats.lost += 1;
            return Some(LinkEvent::Lost {
                link: link.unwrap_or(usize::MAX),
                message,
                fault: None,
            });
        };
        let sent_time_s = (k + 1) as f64 * self.tick_s;
        if profile
            .outages_s
            .iter()
            .any(|&(a, b)| sent_time_s >= a && sent_time_s < b)
        {
            self.stats.blacked_out += 1;
            return Some(LinkEvent::BlackedOut {
                link: i,
                message,
                fault: None,
            });
        }
        let (mut latency_s, mut jitter_s, loss) =
            (profile.latency_s, profile.jitter_s, profile.loss);
        let nominal_latency_s = latency_s;
        let uplink = message.from.uav_index().is_some();
        // Faults that drop, in scenario order; the first to drop tells.
        for f in self.faults.iter_mut() {
            if !f.acts_on(i, uplink, sent_time_s) {
                continue;
            }
            let dropped = match f.kind {
                FaultKind::Blackout { .. } | FaultKind::Silent { .. } => {
                    Some(LinkEvent::BlackedOut {
                        link: i,
                        message: message.clone(),
                        fault: Some(f.index),
                    })
                }
                FaultKind::Loss { loss: model, .. } => {
                    let p = match model {
                        LossModel::Independent { probability } => probability,
                        LossModel::GilbertElliott {
                            p_good_to_bad,
                            p_bad_to_good,
                            loss_good,
                            loss_bad,
                        } => {
                            let flip = f.rng.random::<f64>();
                            let bad = &mut f.bad[i];
                            *bad = if *bad {
                                flip >= p_bad_to_good
                            } else {
                                flip < p_good_to_bad
                            };
                            if *bad { loss_bad } else { loss_good }
                        }
                    };
                    (f.rng.random::<f64>() < p).then(|| LinkEvent::Lost {
                        link: i,
                        message: message.clone(),
                        fault: Some(f.index),
                    })
                }
                FaultKind::Latency {
                    latency_s: from,
                    end_latency_s: to,
                    jitter_s: j,
                    ..
                } => {
                    latency_s = from + (to - from) * f.window.progress(sent_time_s);
                    jitter_s = j;
                    None
                }
                _ => None,
            };
            if let Some(e) = dropped {
                f.stats.dropped += 1;
                match e {
                    LinkEvent::BlackedOut { .. } => self.stats.blacked_out += 1,
                    _ => self.stats.lost += 1,
                }
                return Some(e);
            }
        }
        if loss_draw < loss {
            self.stats.lost += 1;
            return Some(LinkEvent::Lost {
                link: i,
                message,
                fault: None,
            });
        }
        let jitter = jitter_s * (2.0 * jitter_draw - 1.0);
        let mut delay_s = (latency_s + jitter).max(0.0);
        let step_s = self.tick_s / self.steps_per_tick as f64;
        let leaves = (k + 1) * self.steps_per_tick;
        let to_steps = |d: f64| (d / step_s).round() as u64;
        let nominal_steps = to_steps(nominal_latency_s);
        // Faults that delay or copy.
        let mut copies = Vec::new();
        let mut event = None;
        for f in self.faults.iter_mut() {
            if !f.acts_on(i, uplink, sent_time_s) {
                continue;
            }
            match f.kind {
                FaultKind::Latency { .. } if to_steps(delay_s) > nominal_steps => {
                    f.stats.delayed += 1;
                }
                FaultKind::Reorder {
                    probability,
                    extra_delay_s,
                    ..
                } => {
                    let (hit, u) = (f.rng.random::<f64>(), f.rng.random::<f64>());
                    if hit < probability {
                        delay_s += u * extra_delay_s;
                        f.stats.delayed += 1;
                    }
                }
                FaultKind::Duplicate {
                    probability,
                    extra_delay_s,
                    ..
                } => {
                    let (hit, u) = (f.rng.random::<f64>(), f.rng.random::<f64>());
                    if hit < probability {
                        f.stats.duplicated += 1;
                        copies.push((to_steps(delay_s + u * extra_delay_s), f.index));
                    }
                }
                _ => {}
            }
        }
        let delay_steps = to_steps(delay_s);
        if delay_steps > nominal_steps {
            self.stats.delayed += 1;
            event = Some(LinkEvent::Delayed {
                link: i,
                message: message.clone(),
                delay_s: delay_steps as f64 * step_s,
                nominal_s: nominal_steps as f64 * step_s,
            });
        }
        for (copy_steps, fault) in copies {
            self.stats.duplicated += 1;
            let seq = self.next_seq;
            self.next_seq += 1;
            self.queue
                .insert((leaves + copy_steps, seq), message.clone());
            // A copy is news worth more than a delay.
            event = Some(LinkEvent::Duplicated {
                link: i,
                message: message.clone(),
                fault,
            });
        }
        self.queue.insert((leaves + delay_steps, seq), message);
        event
    }

    /// The scheduled outages that start or end for messages sent at the end of tick `k`
    /// (leaving at `(k + 1)·tick`), in link order. Pure: ask once per tick.
    pub fn outage_events(&self, k: u64) -> Vec<LinkEvent> {
        // Messages leaving at t = (k + 1)·tick are the first affected by a boundary b when
        // k·tick < b <= (k + 1)·tick (or b <= tick for k = 0).
        let (before, now) = (k as f64 * self.tick_s, (k + 1) as f64 * self.tick_s);
        let crosses = |b: f64| b <= now && (k == 0 || b > before);
        let mut events = Vec::new();
        for (link, profile) in self.profiles.iter().enumerate() {
            for &(start_s, end_s) in &profile.outages_s {
                if crosses(start_s) {
                    events.push(LinkEvent::OutageStarted {
                        link,
                        start_s,
                        end_s,
                    });
                }
                if crosses(end_s) {
                    events.push(LinkEvent::OutageEnded { link, end_s });
                }
            }
        }
        events
    }

    /// Removes and returns every message that arrives at or before the last physics step of
    /// tick `k`, sorted by `(due_step, seq)`.
    pub fn deliver(&mut self, k: u64) -> Vec<Delivery> {
        let later = self.queue.split_off(&((k + 1) * self.steps_per_tick, 0));
        let due = std::mem::replace(&mut self.queue, later);
        self.stats.delivered += due.len() as u64;
        due.into_iter()
            .map(|((at_step, _), message)| Delivery { at_step, message })
            .collect()
    }

    /// Messages still travelling.
    pub fn in_flight(&self) -> usize {
        self.queue.len()
    }

    /// What the radio has done so far.
    pub fn stats(&self) -> LinkStats {
        self.stats
    }
}

#[cfg(test)]
mod tests {
    use super::*;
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
}
