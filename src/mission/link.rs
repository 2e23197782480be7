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

pub use super::link_profile::LinkProfile;

use super::clock::tick_holds;
use super::protocol::RadioMessage;
use crate::fault::{Direction, Fault, FaultKind, Window, fault_rng};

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
    /// Messages put on the radio by [`RadioLink::inject`] (a test's), not by an agent.
    pub injected: u64,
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
        self.link.is_none_or(|l| l == link)
            && self.kind.direction().covers(uplink)
            && self.window.contains(t_s)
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
    /// Links held by a test ([`RadioLink::hold`]): link and direction.
    holds: Vec<(usize, Direction)>,
    /// What the holds keep, keyed as in the queue, in order.
    held: Vec<((u64, u64), RadioMessage)>,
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
            holds: Vec::new(),
            held: Vec::new(),
        }
    }

    /// The radio faults of `faults` (the others are ignored), each drawing from its own
    /// stream of `seed`, so the link's own draws stay as they are without faults.
    pub fn with_faults(mut self, faults: &[Fault], seed: u64) -> Self {
        for (index, f) in faults.iter().enumerate() {
            self.add_fault(index, f, seed);
        }
        self
    }

    /// Adds fault `f` (index `index` in the mission's fault list, which keys its random
    /// stream of `seed`) if it is a radio fault; the link's own draws and the other faults'
    /// are unchanged. Returns whether the radio applies it.
    pub fn add_fault(&mut self, index: usize, f: &Fault, seed: u64) -> bool {
        let Some(link) = f.kind.radio_link() else {
            return false;
        };
        self.faults.push(ActiveFault {
            index,
            window: f.window,
            link,
            kind: f.kind.clone(),
            rng: fault_rng(seed, index, 0),
            bad: vec![false; self.profiles.len()],
            stats: RadioFaultStats::default(),
        });
        true
    }

    /// Puts `message` on the radio so that it arrives at physics step `at_step`, whatever the
    /// link's latency, loss or faults (a test's injection: no random draw, so the link's own
    /// draws are unchanged). A message due in a tick already delivered arrives at the next
    /// delivery. Counted in [`LinkStats::injected`].
    pub fn inject(&mut self, at_step: u64, message: RadioMessage) {
        let seq = self.next_seq;
        self.next_seq += 1;
        self.stats.injected += 1;
        self.queue.insert((at_step, seq), message);
    }

    /// Holds what `link` carries in `direction` (uplink: UAV to ground): a message due while
    /// it is held is kept, in order, and arrives when the link is released (the
    /// hold-and-release of network-simulation testing; nothing is lost). Holding a held link
    /// again changes nothing.
    pub fn hold(&mut self, link: usize, direction: Direction) {
        if !self.holds.contains(&(link, direction)) {
            self.holds.push((link, direction));
        }
    }

    /// Releases a hold placed by [`RadioLink::hold`] with the same link and direction: what
    /// it kept arrives at the next delivery, in its original order, at physics step
    /// `from_step` at the earliest. Returns how many messages it had kept.
    pub fn release(&mut self, link: usize, direction: Direction, from_step: u64) -> usize {
        self.holds.retain(|h| *h != (link, direction));
        let (free, still): (Vec<_>, Vec<_>) = std::mem::take(&mut self.held)
            .into_iter()
            .partition(|(_, m)| !self.is_held(m));
        self.held = still;
        let n = free.len();
        for ((due, seq), m) in free {
            self.queue.insert((due.max(from_step), seq), m);
        }
        n
    }

    /// Messages kept by a hold.
    pub fn held(&self) -> usize {
        self.held.len()
    }

    fn is_held(&self, m: &RadioMessage) -> bool {
        let uplink = m.from.uav_index().is_some();
        let Some(link) = m.to.uav_index().or(m.from.uav_index()) else {
            return false;
        };
        self.holds
            .iter()
            .any(|&(l, d)| l == link && d.covers(uplink))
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
                    let p = model.next_probability(&mut f.bad[i], &mut f.rng);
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
        let crosses = |b: f64| tick_holds(self.tick_s, k, b);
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
        let mut out = Vec::with_capacity(due.len());
        for (key, message) in due {
            if !self.holds.is_empty() && self.is_held(&message) {
                self.held.push((key, message));
            } else {
                out.push(Delivery {
                    at_step: key.0,
                    message,
                });
            }
        }
        self.stats.delivered += out.len() as u64;
        out
    }

    /// Messages still travelling (those a hold keeps included).
    pub fn in_flight(&self) -> usize {
        self.queue.len() + self.held.len()
    }

    /// What the radio has done so far.
    pub fn stats(&self) -> LinkStats {
        self.stats
    }
}

#[cfg(test)]
mod tests;
