//! Faults a scenario injects: what goes wrong, to whom, and when.
//!
//! A scenario's `[[faults]]` list ([`crate::scenario`] validates it into [`Fault`]s) names
//! each fault's kind, its target and its window `[at_s, at_s + duration_s)`. The faults act
//! where the thing they break lives:
//! * **radio** ([`Blackout`](FaultKind::Blackout), [`Latency`](FaultKind::Latency),
//!   [`Loss`](FaultKind::Loss), [`Duplicate`](FaultKind::Duplicate),
//!   [`Reorder`](FaultKind::Reorder)): in [`crate::mission::RadioLink`], on the messages that
//!   leave inside the window;
//! * **physical** ([`Wind`](FaultKind::Wind), [`ThrustLoss`](FaultKind::ThrustLoss),
//!   [`Sensor`](FaultKind::Sensor), [`Gripper`](FaultKind::Gripper)): in each UAV's plant,
//!   sensors and gripper ([`OnboardFaults`]);
//! * [`Silent`](FaultKind::Silent): both (the UAV's link is blacked out and its mission logic
//!   stops deciding; its flight controller keeps it on its last reference).
//!
//! Every random draw of a fault comes from its own seeded stream ([`fault_rng`]), so adding a
//! fault never shifts the draws of the radio or of another fault.

mod onboard;
mod wind;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::DVec3;

pub use onboard::OnboardFaults;
pub use wind::{WindModel, WindSpec};

/// When a fault acts: from `start_s` (inclusive) to `end_s` (exclusive) [s].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Window {
    /// Start [s].
    pub start_s: f64,
    /// End, exclusive (`f64::INFINITY`: to the end of the mission) [s].
    pub end_s: f64,
}

impl Window {
    /// Whether `t_s` is inside.
    pub fn contains(&self, t_s: f64) -> bool {
        t_s >= self.start_s && t_s < self.end_s
    }

    /// Fraction of the window elapsed at `t_s`, in `[0, 1]` (0 for an endless window).
    pub fn progress(&self, t_s: f64) -> f64 {
        let span = self.end_s - self.start_s;
        if span.is_finite() && span > 0.0 {
            ((t_s - self.start_s) / span).clamp(0.0, 1.0)
        } else {
            0.0
        }
    }
}

/// Which way a radio fault acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Direction {
    /// Both ways.
    #[default]
    Both,
    /// UAV (or its estimator) → ground.
    Uplink,
    /// Ground → UAV (or its estimator).
    Downlink,
}

impl Direction {
    /// Whether a message going up (`uplink`) or down is affected.
    pub fn covers(self, uplink: bool) -> bool {
        match self {
            Direction::Both => true,
            Direction::Uplink => uplink,
            Direction::Downlink => !uplink,
        }
    }
}

/// How a loss fault drops messages.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "model")]
pub enum LossModel {
    /// Each message is lost with `probability`, independently.
    Independent {
        /// Loss probability in `[0, 1]`.
        probability: f64,
    },
    /// Bursty loss, the Gilbert–Elliott two-state channel: per message, a good channel turns
    /// bad with `p_good_to_bad` and a bad one recovers with `p_bad_to_good`; a message is lost
    /// with `loss_good` or `loss_bad` in each. Mean burst length `1 / p_bad_to_good`
    /// messages. Starts good.
    GilbertElliott {
        /// Good → bad transition probability per message.
        p_good_to_bad: f64,
        /// Bad → good transition probability per message.
        p_bad_to_good: f64,
        /// Loss probability in the good state.
        loss_good: f64,
        /// Loss probability in the bad state.
        loss_bad: f64,
    },
}

impl LossModel {
    /// The loss probability of the next message on a channel whose Gilbert–Elliott state is
    /// `bad` (moved on by one message with a draw from `rng`; the independent model draws
    /// nothing and leaves it).
    pub fn next_probability(&self, bad: &mut bool, rng: &mut impl rand::Rng) -> f64 {
        match *self {
            LossModel::Independent { probability } => probability,
            LossModel::GilbertElliott {
                p_good_to_bad,
                p_bad_to_good,
                loss_good,
                loss_bad,
            } => {
                let flip = rng.random::<f64>();
                *bad = if *bad {
                    flip >= p_bad_to_good
                } else {
                    flip < p_good_to_bad
                };
                if *bad { loss_bad } else { loss_good }
            }
        }
    }
}

/// What a gripper fails to do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GripperFailure {
    /// A commanded close does nothing while the fault lasts.
    Close,
    /// A commanded open does nothing while the fault lasts.
    Open,
}

/// Noise and bias on what a UAV's controller, estimator and telemetry read (the plant keeps
/// the truth). Noise is Gaussian, drawn afresh at every controller update; bias is constant.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct SensorSpec {
    /// Position noise standard deviation, per axis [m].
    pub position_m: f64,
    /// Velocity noise standard deviation, per axis [m/s].
    pub velocity_m_s: f64,
    /// Attitude (roll, pitch, yaw) noise standard deviation, per axis [rad].
    pub attitude_rad: f64,
    /// Position bias, world NED [m].
    pub position_bias_ned_m: DVec3,
    /// Velocity bias, world NED [m/s].
    pub velocity_bias_ned_m_s: DVec3,
    /// Attitude bias (roll, pitch, yaw) [rad].
    pub attitude_bias_rad: DVec3,
}

/// One kind of fault with its target and parameters. A `link` or `uav` of `None` means every
/// UAV.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum FaultKind {
    /// Nothing sent on the link(s) arrives.
    Blackout {
        /// UAV whose link fails (`None`: all).
        link: Option<usize>,
    },
    /// The link's latency and jitter are replaced; the latency may ramp linearly over the
    /// window from `latency_s` to `end_latency_s`.
    Latency {
        /// UAV whose link (`None`: all).
        link: Option<usize>,
        /// Which way.
        direction: Direction,
        /// One-way latency at the window's start [s].
        latency_s: f64,
        /// One-way latency at the window's end (= `latency_s` without a ramp) [s].
        end_latency_s: f64,
        /// Half-width of the uniform jitter [s].
        jitter_s: f64,
    },
    /// Extra loss on top of the link's own.
    Loss {
        /// UAV whose link (`None`: all).
        link: Option<usize>,
        /// Which way.
        direction: Direction,
        /// How.
        loss: LossModel,
    },
    /// A message is delivered twice with `probability`, the copy up to `extra_delay_s` later.
    Duplicate {
        /// UAV whose link (`None`: all).
        link: Option<usize>,
        /// Which way.
        direction: Direction,
        /// Duplication probability.
        probability: f64,
        /// The copy arrives uniformly up to this much after the original [s].
        extra_delay_s: f64,
    },
    /// A message is held back by up to `extra_delay_s` with `probability`, so later ones
    /// overtake it.
    Reorder {
        /// UAV whose link (`None`: all).
        link: Option<usize>,
        /// Which way.
        direction: Direction,
        /// Probability a message is held back.
        probability: f64,
        /// Hold-back, uniform in `[0, extra_delay_s]` [s].
        extra_delay_s: f64,
    },
    /// Wind on the UAV(s): steady, gusts and turbulence, felt through parasitic drag.
    Wind {
        /// UAV (`None`: all).
        uav: Option<usize>,
        /// The wind field.
        wind: WindSpec,
    },
    /// The rotors give only `1 − fraction` of the commanded thrust and torque (a loss of
    /// effectiveness), and the limits drop alike.
    ThrustLoss {
        /// UAV.
        uav: usize,
        /// Lost share in `(0, 1]`.
        fraction: f64,
    },
    /// Noise and bias on what the UAV measures.
    Sensor {
        /// UAV (`None`: all).
        uav: Option<usize>,
        /// The noise and bias.
        sensor: SensorSpec,
    },
    /// The gripper does not respond.
    Gripper {
        /// UAV.
        uav: usize,
        /// To which command.
        fails: GripperFailure,
    },
    /// The UAV goes silent: its link is blacked out and its mission logic stops deciding
    /// (no leg starts, grips or releases; the leg clock stops, so it holds its reference).
    Silent {
        /// UAV.
        uav: usize,
    },
    /// A software agent crashes (its actor panics) at the window's start, losing its state.
    /// Restarted (by the actor runtime's supervisor), it recovers: an estimator from the last
    /// estimate it gave its UAV, the coordinator from the UAVs' telemetry, a UAV's mission
    /// software from its flight log after `reboot_s`. Not restarted, it is gone: its UAV's
    /// controller keeps the last estimate, or nobody coordinates, or the UAV's autopilot holds
    /// it where it stopped.
    Crash {
        /// Which agent.
        agent: Agent,
        /// Whether it is restarted.
        restart: bool,
        /// A UAV's mission software: how long it takes to come back [s] (0 for the other
        /// agents, which restart at once).
        reboot_s: f64,
    },
    /// A software agent hangs for the window: it answers nothing. The schedule's deadline
    /// for an answer is the end of the tick; past it the dispatcher falls back (the UAV's
    /// controller keeps the last estimate; the coordinator decides nothing and its inbox of
    /// those ticks is lost). The work of those ticks is lost; the agent resumes with its state
    /// as it was when it hung.
    Hang {
        /// Which agent.
        agent: Agent,
    },
}

/// A software agent that a crash fault can hit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "agent", content = "uav")]
pub enum Agent {
    /// UAV `i`'s mass estimator.
    Estimator(usize),
    /// UAV `i`'s mission software (phases, grips, radio, holds); its autopilot (the flight
    /// controller and the plant it flies, hosted by the same actor) does not crash.
    Uav(usize),
    /// The ground coordinator.
    Coordinator,
    /// The path planner (serves the UAVs' replans during the run).
    Planner,
}

impl Agent {
    /// The agent in a sentence ("uav1's estimator", "the coordinator", "the planner");
    /// `who` names UAV `i`.
    pub fn describe(&self, who: impl Fn(usize) -> String) -> String {
        match self {
            Agent::Estimator(i) => format!("{}'s estimator", who(*i)),
            Agent::Uav(i) => format!("{}'s mission software", who(*i)),
            Agent::Coordinator => "the coordinator".to_owned(),
            Agent::Planner => "the planner".to_owned(),
        }
    }
}

impl FaultKind {
    /// The kebab-case name used in scenario files and summaries.
    pub fn name(&self) -> &'static str {
        match self {
            FaultKind::Blackout { .. } => "blackout",
            FaultKind::Latency { .. } => "latency",
            FaultKind::Loss { .. } => "loss",
            FaultKind::Duplicate { .. } => "duplicate",
            FaultKind::Reorder { .. } => "reorder",
            FaultKind::Wind { .. } => "wind",
            FaultKind::ThrustLoss { .. } => "thrust-loss",
            FaultKind::Sensor { .. } => "sensor",
            FaultKind::Gripper { .. } => "gripper",
            FaultKind::Silent { .. } => "silent",
            FaultKind::Crash { .. } => "crash",
            FaultKind::Hang { .. } => "hang",
        }
    }

    /// Which way a radio fault acts (latency, loss, duplicate, reorder name one; every other
    /// kind acts both ways).
    pub fn direction(&self) -> Direction {
        match *self {
            FaultKind::Latency { direction, .. }
            | FaultKind::Loss { direction, .. }
            | FaultKind::Duplicate { direction, .. }
            | FaultKind::Reorder { direction, .. } => direction,
            _ => Direction::Both,
        }
    }

    /// The UAV whose link a radio fault acts on (`Some(None)`: every link; `None`: not a
    /// radio fault). A silent UAV's link is blacked out.
    pub fn radio_link(&self) -> Option<Option<usize>> {
        match *self {
            FaultKind::Blackout { link }
            | FaultKind::Latency { link, .. }
            | FaultKind::Loss { link, .. }
            | FaultKind::Duplicate { link, .. }
            | FaultKind::Reorder { link, .. } => Some(link),
            FaultKind::Silent { uav } => Some(Some(uav)),
            _ => None,
        }
    }

    /// Whether it acts on board UAV `i` (its plant, sensors, gripper or mission logic).
    pub fn acts_on_board(&self, i: usize) -> bool {
        match *self {
            FaultKind::Wind { uav, .. } | FaultKind::Sensor { uav, .. } => {
                uav.is_none_or(|u| u == i)
            }
            FaultKind::ThrustLoss { uav, .. }
            | FaultKind::Gripper { uav, .. }
            | FaultKind::Silent { uav } => uav == i,
            _ => false,
        }
    }
}

/// One injected fault.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fault {
    /// When it acts.
    pub window: Window,
    /// What it does.
    #[serde(flatten)]
    pub kind: FaultKind,
}

impl Fault {
    /// One line for people: "blackout of uav1's link, 101.60–101.80 s" (`names`: the UAVs'
    /// names, relay order).
    pub fn describe(&self, names: &[String]) -> String {
        let who = |i: Option<usize>| match i {
            Some(i) => names.get(i).cloned().unwrap_or_else(|| format!("uav #{i}")),
            None => "every UAV".to_owned(),
        };
        let link = |i: Option<usize>| match i {
            Some(_) => format!("{}'s link", who(i)),
            None => "every link".to_owned(),
        };
        let dir = |d: Direction| match d {
            Direction::Both => "",
            Direction::Uplink => " (uplink)",
            Direction::Downlink => " (downlink)",
        };
        let what = match &self.kind {
            FaultKind::Blackout { link: l } => format!("blackout of {}", link(*l)),
            FaultKind::Latency {
                link: l,
                direction,
                latency_s,
                end_latency_s,
                jitter_s,
            } => {
                let ramp = if end_latency_s != latency_s {
                    format!(" ramping to {end_latency_s:.3} s")
                } else {
                    String::new()
                };
                format!(
                    "latency {latency_s:.3} s ± {jitter_s:.3} s{ramp} on {}{}",
                    link(*l),
                    dir(*direction)
                )
            }
            FaultKind::Loss {
                link: l,
                direction,
                loss,
            } => match loss {
                LossModel::Independent { probability } => format!(
                    "{:.0} % loss on {}{}",
                    probability * 100.0,
                    link(*l),
                    dir(*direction)
                ),
                LossModel::GilbertElliott { p_bad_to_good, .. } => format!(
                    "bursty loss (Gilbert–Elliott, bursts of {:.1} messages) on {}{}",
                    1.0 / p_bad_to_good.max(1e-9),
                    link(*l),
                    dir(*direction)
                ),
            },
            FaultKind::Duplicate {
                link: l,
                direction,
                probability,
                ..
            } => format!(
                "{:.0} % duplication on {}{}",
                probability * 100.0,
                link(*l),
                dir(*direction)
            ),
            FaultKind::Reorder {
                link: l,
                direction,
                probability,
                extra_delay_s,
            } => format!(
                "{:.0} % of messages held back up to {extra_delay_s:.3} s on {}{}",
                probability * 100.0,
                link(*l),
                dir(*direction)
            ),
            FaultKind::Wind { uav, wind } => format!(
                "wind {:.1} m/s (gusts {:.1} m/s, turbulence σ {:.1} m/s) on {}",
                wind.steady_ned_m_s.length(),
                wind.gust_ned_m_s.length(),
                wind.turbulence_m_s,
                who(*uav)
            ),
            FaultKind::ThrustLoss { uav, fraction } => format!(
                "{}'s rotors lose {:.0} % of their thrust",
                who(Some(*uav)),
                fraction * 100.0
            ),
            FaultKind::Sensor { uav, sensor } => {
                let bias = sensor.position_bias_ned_m.length()
                    + sensor.velocity_bias_ned_m_s.length()
                    + sensor.attitude_bias_rad.length();
                let bias = if bias > 0.0 {
                    format!(
                        ", bias {:.3} m, {:.3} m/s, {:.4} rad",
                        sensor.position_bias_ned_m.length(),
                        sensor.velocity_bias_ned_m_s.length(),
                        sensor.attitude_bias_rad.length()
                    )
                } else {
                    String::new()
                };
                format!(
                    "sensor noise on {} (σ {:.3} m, {:.3} m/s, {:.4} rad{bias})",
                    who(*uav),
                    sensor.position_m,
                    sensor.velocity_m_s,
                    sensor.attitude_rad
                )
            }
            FaultKind::Gripper { uav, fails } => format!(
                "{}'s gripper fails to {}",
                who(Some(*uav)),
                match fails {
                    GripperFailure::Close => "close",
                    GripperFailure::Open => "open",
                }
            ),
            FaultKind::Silent { uav } => format!("{} goes silent", who(Some(*uav))),
            FaultKind::Crash {
                agent,
                restart,
                reboot_s,
            } => format!(
                "{} crashes{}",
                agent.describe(|i| who(Some(i))),
                match (restart, agent) {
                    (true, Agent::Uav(_)) => format!(" and reboots in {reboot_s:.2} s"),
                    (true, _) => " and is restarted".to_owned(),
                    (false, _) => " and is not restarted".to_owned(),
                }
            ),
            FaultKind::Hang { agent } => format!("{} hangs", agent.describe(|i| who(Some(i)))),
        };
        if matches!(self.kind, FaultKind::Crash { .. }) {
            return format!("{what} at {:.2} s", self.window.start_s);
        }
        let when = if self.window.end_s.is_finite() {
            format!("{:.2}–{:.2} s", self.window.start_s, self.window.end_s)
        } else {
            format!("from {:.2} s on", self.window.start_s)
        };
        format!("{what}, {when}")
    }
}

/// A fault starting or ending, for the logs and the recording.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "event")]
pub enum FaultEvent {
    /// Fault `fault` (index in `[[faults]]`) starts acting.
    Started {
        /// Index in `[[faults]]`.
        fault: usize,
        /// Its start [s].
        time_s: f64,
        /// [`Fault::describe`].
        what: String,
    },
    /// It stops acting.
    Ended {
        /// Index in `[[faults]]`.
        fault: usize,
        /// Its end [s].
        time_s: f64,
    },
}

/// One injected fault in the mission summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaultReport {
    /// Index in `[[faults]]`.
    pub index: usize,
    /// Kind (`blackout`, `wind`, …).
    pub kind: &'static str,
    /// [`Fault::describe`].
    pub what: String,
    /// Start [s].
    pub start_s: f64,
    /// End, `None` for a fault that lasts to the end [s].
    pub end_s: Option<f64>,
    /// Whether it had started by the end of the mission.
    pub acted: bool,
    /// Radio faults: messages it dropped (blackout, silence, loss). A crash of a UAV's
    /// mission software: messages that arrived while it was down, unheard.
    pub dropped: Option<u64>,
    /// Radio faults: messages it delayed beyond the link's latency (latency, reorder).
    pub delayed: Option<u64>,
    /// Radio faults: extra copies it made (duplicate).
    pub duplicated: Option<u64>,
    /// Hang faults: answers the hung agent missed at the deadline (each a fallback: its
    /// UAV flew a tick on the last estimate, or the coordinator decided nothing for a tick).
    pub missed: Option<u64>,
}

/// The random stream of fault `index` (its position in `[[faults]]`) for `lane` (the UAV it
/// draws for, or 0), from the mission seed: independent of every other stream.
pub fn fault_rng(seed: u64, index: usize, lane: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // The radio (stream 1) and the planner (1000 + …) keep theirs; faults take 2³² + ….
    rng.set_stream((1u64 << 32) + (index as u64) * 256 + lane as u64);
    rng
}

#[cfg(test)]
mod tests;
