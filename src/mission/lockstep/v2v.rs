//! The vehicle-to-vehicle broadcast of the UAVs' traffic signals (`sim.v2v`).
//!
//! * **Ideal**: every UAV hears every other's signal one tick old, outside the radio and its
//!   faults (what the mission had before; its bits are unchanged).
//! * **Radio**: each signal goes to each other UAV over its own link, one per ordered pair
//!   (sender, receiver): the worse of the two UAVs' `comms` profiles (the larger latency,
//!   jitter and loss; the outages of either), and the radio faults of either UAV's radio (a
//!   fault's `up` direction is what its UAV sends, `down` what it hears; a silent UAV neither
//!   sends nor hears; a latency fault on either side sets the larger latency; a duplicate
//!   changes nothing, since a receiver keeps only the newest signal). Each pair draws from its
//!   own seeded stream, so the coordinator's radio draws do not move. A signal leaves at the
//!   end of its tick and is heard at the first tick start at or after its arrival step (the
//!   traffic rules run there). Each receiver keeps the newest signal per sender (by
//!   `time_s`); a sender never heard is known to stand at its home at t = 0 (the mission's
//!   data). With the delay check the receiver trusts a signal of time `s` until
//!   `s + tick + Δ` ([`TrafficSignal::promised_until_s`]).

use std::collections::BTreeMap;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::fault::{FaultKind, Window};
use crate::mission::link::LinkProfile;
use crate::mission::protocol::Phase;
use crate::mission::setup::{MissionSetup, V2v};
use crate::mission::traffic::TrafficSignal;

/// Stream of pair `(i, j)`'s draws: `V2V_STREAM + i · 2¹⁶ + j`, apart from the radio's (1),
/// the planner's (1000 + …, 100 000 + …) and the faults' (2³² + …).
const V2V_STREAM: u64 = 3 << 40;

/// What the vehicle-to-vehicle radio did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct V2vStats {
    /// Signals handed to a pair's link (one per sender, receiver and tick).
    pub sent: u64,
    /// Signals that reached their receiver.
    pub delivered: u64,
    /// Dropped by loss (the links' own, or a loss fault).
    pub lost: u64,
    /// Dropped by an outage, a blackout or a silent UAV.
    pub blacked_out: u64,
    /// Delivered later than the delay-check window `Δ` after leaving (a latency or reorder
    /// fault beyond the profile's).
    pub late: u64,
    /// Delivered after a newer signal of the same sender (dropped by the receiver).
    pub overtaken: u64,
}

/// One ordered pair's link.
#[derive(Debug, Clone)]
struct PairLink {
    profile: LinkProfile,
    rng: ChaCha8Rng,
    /// Gilbert–Elliott: the channel is bad, per fault.
    bad: Vec<bool>,
}

/// A radio fault as the vehicle-to-vehicle links apply it.
#[derive(Debug, Clone)]
struct V2vFault {
    window: Window,
    link: Option<usize>,
    kind: FaultKind,
}

impl V2vFault {
    /// It acts on a signal from `from` to `to` leaving at `t_s`: on the sender's radio in its
    /// `up` direction, or on the receiver's in its `down` direction.
    fn acts_on(&self, from: usize, to: usize, t_s: f64) -> bool {
        let direction = self.kind.direction();
        let on = |uav: usize| self.link.is_none_or(|l| l == uav);
        self.window.contains(t_s)
            && (on(from) && direction.covers(true) || on(to) && direction.covers(false))
    }
}

/// The traffic signals' broadcast: ideal, or one radio link per ordered pair.
#[derive(Debug, Clone)]
pub struct V2vNet {
    mode: V2v,
    n: usize,
    tick_s: f64,
    steps_per_tick: u64,
    /// The delay-check window `Δ` [s], `None` without the check.
    window_s: Option<f64>,
    /// Every UAV's own broadcast of the last tick, by UAV.
    last: Vec<TrafficSignal>,
    /// Radio: link `i · n + j` carries `i`'s signals to `j`.
    pairs: Vec<PairLink>,
    faults: Vec<V2vFault>,
    /// Radio: signals on their way, keyed by `(arrival step, seq)`: (receiver, signal).
    queue: BTreeMap<(u64, u64), (usize, TrafficSignal)>,
    next_seq: u64,
    /// Radio: what receiver `j` knows of sender `i`, `heard[j][i]` (at first: home at t = 0).
    heard: Vec<Vec<TrafficSignal>>,
    /// Pairs `(sender, receiver)` held by a test ([`V2vNet::hold`]), and what they keep.
    holds: Vec<(usize, usize)>,
    held: Vec<((u64, u64), (usize, TrafficSignal))>,
    stats: V2vStats,
}

impl V2vNet {
    /// The broadcast of `setup`'s UAVs on a tick of `tick_s` seconds of `steps_per_tick`
    /// physics steps; `max_speed_m_s` is each UAV's fastest planned speed.
    pub fn new(
        setup: &MissionSetup,
        tick_s: f64,
        steps_per_tick: u64,
        max_speed_m_s: &[f64],
    ) -> V2vNet {
        let n = setup.uavs.len();
        let radio = setup.v2v == V2v::Radio;
        let faults: Vec<V2vFault> = setup
            .faults
            .iter()
            .filter_map(|f| {
                f.kind.radio_link().map(|link| V2vFault {
                    window: f.window,
                    link,
                    kind: f.kind.clone(),
                })
            })
            .collect();
        let profile = |i: usize| setup.links.get(i).cloned().unwrap_or_default();
        let pairs = if radio {
            (0..n * n)
                .map(|p| {
                    let (i, j) = (p / n, p % n);
                    let (a, b) = (profile(i), profile(j));
                    let mut rng = ChaCha8Rng::seed_from_u64(setup.seed);
                    rng.set_stream(V2V_STREAM + ((i as u64) << 16) + j as u64);
                    PairLink {
                        profile: LinkProfile {
                            latency_s: a.latency_s.max(b.latency_s),
                            jitter_s: a.jitter_s.max(b.jitter_s),
                            loss: a.loss.max(b.loss),
                            outages_s: a.outages_s.iter().chain(&b.outages_s).copied().collect(),
                        },
                        rng,
                        bad: vec![false; faults.len()],
                    }
                })
                .collect()
        } else {
            Vec::new()
        };
        let steps =
            (setup.mover_horizon_s / crate::mission::traffic::INTENT_STEP_S).ceil() as usize;
        let home = |i: usize| TrafficSignal {
            uav: i,
            phase: Phase::Idle,
            carrying: false,
            giving_way_to: None,
            time_s: 0.0,
            intent_ned: vec![setup.uavs[i].home_ned; steps + 1],
            promised_until_s: if setup.v2v_delay_check {
                0.0
            } else {
                f64::INFINITY
            },
            max_speed_m_s: max_speed_m_s.get(i).copied().unwrap_or(0.0),
        };
        let heard = if radio {
            (0..n).map(|_| (0..n).map(home).collect()).collect()
        } else {
            Vec::new()
        };
        V2vNet {
            mode: setup.v2v,
            n,
            tick_s,
            steps_per_tick,
            window_s: setup.v2v_check_window_s(),
            last: Vec::with_capacity(n),
            pairs,
            faults,
            queue: BTreeMap::new(),
            next_seq: 0,
            heard,
            holds: Vec::new(),
            held: Vec::new(),
            stats: V2vStats::default(),
        }
    }

    /// What the vehicle-to-vehicle radio did so far (all zero over the ideal broadcast).
    pub fn stats(&self) -> V2vStats {
        self.stats
    }

    /// The signals each UAV hears at the start of tick `k`, by receiver: over the ideal
    /// broadcast everyone's of the last tick; over the radio its own of the last tick and
    /// the newest it heard of every other UAV, by UAV.
    pub fn signals_for(&mut self, k: u64) -> Vec<Vec<TrafficSignal>> {
        if self.mode == V2v::Ideal {
            return vec![self.last.clone(); self.n];
        }
        let start = k * self.steps_per_tick;
        let later = self.queue.split_off(&(start + 1, 0));
        for (key, (to, signal)) in std::mem::replace(&mut self.queue, later) {
            if self.holds.contains(&(signal.uav, to)) {
                self.held.push((key, (to, signal)));
                continue;
            }
            self.stats.delivered += 1;
            let known = &mut self.heard[to][signal.uav];
            if signal.time_s > known.time_s {
                *known = signal;
            } else {
                self.stats.overtaken += 1;
            }
        }
        (0..self.n)
            .map(|j| {
                (0..self.n)
                    .filter_map(|i| match self.last.get(i) {
                        _ if i != j => Some(self.heard[j][i].clone()),
                        Some(own) => Some(own.clone()),
                        None => None,
                    })
                    .collect()
            })
            .collect()
    }

    /// Holds the signals from `from` to `to` over the radio (a test's: a committed trajectory
    /// delayed as long as the test likes); nothing is lost. No random draw moves.
    pub fn hold(&mut self, from: usize, to: usize) {
        if !self.holds.contains(&(from, to)) {
            self.holds.push((from, to));
        }
    }

    /// Releases a hold of [`V2vNet::hold`]: what it kept arrives at the next tick start
    /// (physics step `from_step`). Returns how many signals.
    pub fn release(&mut self, from: usize, to: usize, from_step: u64) -> usize {
        self.holds.retain(|h| *h != (from, to));
        let (free, still): (Vec<_>, Vec<_>) = std::mem::take(&mut self.held)
            .into_iter()
            .partition(|(_, (j, sig))| (sig.uav, *j) == (from, to));
        self.held = still;
        let n = free.len();
        for ((due, seq), m) in free {
            self.queue.insert((due.max(from_step), seq), m);
        }
        n
    }

    /// The UAVs' broadcasts at the end of tick `k`, by UAV: kept as the last tick's, and over
    /// the radio sent to every other UAV.
    pub fn broadcast(&mut self, k: u64, signals: impl Iterator<Item = TrafficSignal>) {
        self.last.clear();
        self.last.extend(signals);
        if self.mode == V2v::Ideal {
            return;
        }
        let leaves = (k + 1) * self.steps_per_tick;
        let sent_s = (k + 1) as f64 * self.tick_s;
        for i in 0..self.last.len() {
            for j in (0..self.n).filter(|&j| j != i) {
                let Some(delay_s) = self.draw(i, j, sent_s) else {
                    continue;
                };
                let mut signal = self.last[i].clone();
                signal.promised_until_s = match self.window_s {
                    Some(w) => signal.time_s + self.tick_s + w,
                    None => f64::INFINITY,
                };
                if self.window_s.is_some_and(|w| delay_s > w + 1e-9) {
                    self.stats.late += 1;
                }
                let step_s = self.tick_s / self.steps_per_tick as f64;
                let at = leaves + (delay_s / step_s).round() as u64;
                let seq = self.next_seq;
                self.next_seq += 1;
                self.queue.insert((at, seq), (j, signal));
            }
        }
    }

    /// One signal from `i` to `j` leaving at `sent_s`: its delay [s], or `None` if dropped.
    /// Draws two numbers from the pair's stream whatever happens (loss, jitter), then each
    /// acting fault's.
    fn draw(&mut self, i: usize, j: usize, sent_s: f64) -> Option<f64> {
        self.stats.sent += 1;
        let link = &mut self.pairs[i * self.n + j];
        let loss_draw: f64 = link.rng.random();
        let jitter_draw: f64 = link.rng.random();
        let p = &link.profile;
        if p.outages_s.iter().any(|&(a, b)| sent_s >= a && sent_s < b) {
            self.stats.blacked_out += 1;
            return None;
        }
        let (mut latency_s, mut jitter_s, mut extra_s) = (p.latency_s, p.jitter_s, 0.0);
        for (f_index, f) in self.faults.iter().enumerate() {
            if !f.acts_on(i, j, sent_s) {
                continue;
            }
            match f.kind {
                FaultKind::Blackout { .. } | FaultKind::Silent { .. } => {
                    self.stats.blacked_out += 1;
                    return None;
                }
                FaultKind::Loss { loss: model, .. } => {
                    let p = model.next_probability(&mut link.bad[f_index], &mut link.rng);
                    if link.rng.random::<f64>() < p {
                        self.stats.lost += 1;
                        return None;
                    }
                }
                FaultKind::Latency {
                    latency_s: from,
                    end_latency_s: to,
                    jitter_s: jit,
                    ..
                } => {
                    latency_s = latency_s.max(from + (to - from) * f.window.progress(sent_s));
                    jitter_s = jitter_s.max(jit);
                }
                FaultKind::Reorder {
                    probability,
                    extra_delay_s,
                    ..
                } => {
                    let (hit, u): (f64, f64) = (link.rng.random(), link.rng.random());
                    if hit < probability {
                        extra_s += u * extra_delay_s;
                    }
                }
                _ => {}
            }
        }
        if loss_draw < link.profile.loss {
            self.stats.lost += 1;
            return None;
        }
        Some((latency_s + jitter_s * (2.0 * jitter_draw - 1.0)).max(0.0) + extra_s)
    }
}
