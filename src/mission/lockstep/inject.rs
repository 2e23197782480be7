//! What a test may do to a running schedule between two ticks: put a message on the radio,
//! hold and release a link, add a fault. The harness of `skyrelay-actors` calls these; a run
//! without them is unchanged (no random draw moves).

use super::{Lockstep, Stage};
use crate::fault::{Agent, Direction, Fault, FaultKind};
use crate::mission::protocol::RadioMessage;
use crate::mission::uav::PayloadContact;
use crate::mission::{Endpoint, OnboardEstimate};

/// Why the schedule refused a test's action.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScheduleError {
    /// Only between two ticks (after `agents_done`, before `begin_tick`).
    #[error("the schedule is inside a tick: act between two ticks")]
    InsideTick,
    /// The mission has ended.
    #[error("the mission has ended")]
    Over,
    /// The time is before the next tick's start.
    #[error("{what} at {at_s} s is in the past: the next tick starts at {now_s} s")]
    InThePast {
        /// What was asked.
        what: &'static str,
        /// When [s].
        at_s: f64,
        /// Start of the next tick [s].
        now_s: f64,
    },
    /// A UAV index the mission does not have.
    #[error("{what}: there is no UAV {uav} (the mission has {n})")]
    NoSuchUav {
        /// What was asked.
        what: &'static str,
        /// The index given.
        uav: usize,
        /// UAVs in the mission.
        n: usize,
    },
    /// A fault's window is not a window.
    #[error("fault window: {problem}")]
    Window {
        /// What is wrong.
        problem: String,
    },
}

impl Lockstep {
    /// Start of the next tick [s]: the earliest time a test's action can take effect.
    pub fn now_s(&self) -> f64 {
        self.clock.time_s(self.k)
    }

    /// What each UAV's next tick gets from its estimator, by UAV.
    pub fn estimates(&self) -> &[OnboardEstimate] {
        &self.estimates
    }

    /// What each UAV's next tick gets from the referee (grip, carried mass), by UAV.
    pub fn contacts(&self) -> &[PayloadContact] {
        &self.contacts
    }

    /// Sets UAV `uav`'s estimate before the first tick (its estimator was replaced).
    pub(crate) fn set_initial_estimate(&mut self, uav: usize, payload_mass_kg: f64) {
        debug_assert_eq!(self.k, 0);
        self.estimates[uav].payload_mass_kg = payload_mass_kg;
    }

    /// The coordinator crashed and was not restarted.
    pub fn coordinator_gone(&self) -> bool {
        self.coordinator_dead
    }

    /// The scenario seed (the faults' streams derive from it).
    pub fn seed(&self) -> u64 {
        self.seed
    }

    fn between_ticks(&self) -> Result<(), ScheduleError> {
        match self.stage {
            Stage::Idle if self.finished.is_none() => Ok(()),
            Stage::Idle | Stage::Over => Err(ScheduleError::Over),
            Stage::Uavs | Stage::Agents => Err(ScheduleError::InsideTick),
        }
    }

    fn check_uav(&self, what: &'static str, uav: Option<usize>) -> Result<(), ScheduleError> {
        match uav {
            Some(uav) if uav >= self.n => Err(ScheduleError::NoSuchUav {
                what,
                uav,
                n: self.n,
            }),
            _ => Ok(()),
        }
    }

    /// Puts `message` on the radio to arrive at `at_s` (rounded to the physics step), past
    /// the link's latency, loss and faults; a UAV applies it at that step, the coordinator
    /// and the estimators at the end of that tick. `at_s` must not be before
    /// [`Lockstep::now_s`].
    pub fn inject(&mut self, at_s: f64, message: RadioMessage) -> Result<(), ScheduleError> {
        self.between_ticks()?;
        let now_s = self.now_s();
        if at_s.is_nan() || at_s < now_s {
            return Err(ScheduleError::InThePast {
                what: "a message",
                at_s,
                now_s,
            });
        }
        for end in [message.to, message.from] {
            if let Endpoint::Uav(i) | Endpoint::Estimator(i) = end {
                self.check_uav("a message", Some(i))?;
            }
        }
        let step = (at_s / self.clock.physics_dt_s).round() as u64;
        self.env.radio.inject(step, message);
        Ok(())
    }

    /// Holds what UAV `uav`'s link carries in `direction` from the next tick on: nothing is
    /// lost, it arrives in order once released ([`Lockstep::release_link`]).
    pub fn hold_link(&mut self, uav: usize, direction: Direction) -> Result<(), ScheduleError> {
        self.between_ticks()?;
        self.check_uav("hold a link", Some(uav))?;
        self.env.radio.hold(uav, direction);
        Ok(())
    }

    /// Releases a hold of [`Lockstep::hold_link`] (same UAV and direction): what it kept
    /// arrives in the next tick, from its first physics step. Returns how many messages.
    pub fn release_link(
        &mut self,
        uav: usize,
        direction: Direction,
    ) -> Result<usize, ScheduleError> {
        self.between_ticks()?;
        self.check_uav("release a link", Some(uav))?;
        let from_step = self.k * u64::from(self.clock.physics_steps_per_tick);
        Ok(self.env.radio.release(uav, direction, from_step))
    }

    /// Holds the traffic signals from UAV `from` to UAV `to` over the vehicle-to-vehicle
    /// radio (`sim.v2v = "radio"`) from the next tick on: `to` goes on with the newest it
    /// heard; nothing is lost, it arrives once released ([`Lockstep::release_v2v`]).
    pub fn hold_v2v(&mut self, from: usize, to: usize) -> Result<(), ScheduleError> {
        self.between_ticks()?;
        self.check_uav("hold a v2v link", Some(from))?;
        self.check_uav("hold a v2v link", Some(to))?;
        self.env.v2v.hold(from, to);
        Ok(())
    }

    /// Releases a hold of [`Lockstep::hold_v2v`]: what it kept reaches `to` at the next
    /// tick's start. Returns how many signals.
    pub fn release_v2v(&mut self, from: usize, to: usize) -> Result<usize, ScheduleError> {
        self.between_ticks()?;
        self.check_uav("release a v2v link", Some(from))?;
        self.check_uav("release a v2v link", Some(to))?;
        let from_step = self.k * u64::from(self.clock.physics_steps_per_tick);
        Ok(self.env.v2v.release(from, to, from_step))
    }

    /// Adds `fault` to the mission from its window's start, which must not be before
    /// [`Lockstep::now_s`]; returns its index (after the scenario's `[[faults]]`). It acts
    /// from the next tick on: on the physics from its start, on radio messages leaving
    /// after [`Lockstep::now_s`] (those of the last tick left at `now_s` already, so the same
    /// fault in the scenario, starting at `now_s`, would also have caught them). The radio
    /// applies a radio fault, the physical world one on board a vehicle, and the schedule a
    /// crash.
    pub fn add_fault(&mut self, fault: Fault) -> Result<usize, ScheduleError> {
        self.between_ticks()?;
        let (start_s, end_s) = (fault.window.start_s, fault.window.end_s);
        if !start_s.is_finite() || end_s.is_nan() || end_s <= start_s {
            return Err(ScheduleError::Window {
                problem: format!(
                    "start {start_s} s, end {end_s} s: the start must be finite and the end \
                     after it"
                ),
            });
        }
        let now_s = self.now_s();
        if start_s < now_s {
            return Err(ScheduleError::InThePast {
                what: "a fault",
                at_s: start_s,
                now_s,
            });
        }
        self.check_uav("a fault", target(&fault.kind))?;
        let index = self.env.faults.len();
        self.env.radio.add_fault(index, &fault, self.seed);
        self.env.world.add_fault(index, &fault, self.seed);
        self.env.faults.push(fault);
        self.added_faults.push((index, self.k));
        Ok(index)
    }

    /// Whether fault `index`'s boundary `b` [s] falls in tick `k`: the clock's rule, and a
    /// fault added between ticks at the very start of tick `k` belongs to tick `k` (by the
    /// clock's rule that instant was the end of the tick before, already run).
    pub(super) fn fault_boundary_in(&self, k: u64, index: usize, b: f64) -> bool {
        self.clock.holds(k, b)
            || (b == self.clock.time_s(k)
                && self
                    .added_faults
                    .iter()
                    .any(|&(i, at)| i == index && at == k))
    }
}

/// The UAV a fault names, if any.
fn target(kind: &FaultKind) -> Option<usize> {
    match *kind {
        FaultKind::Blackout { link }
        | FaultKind::Latency { link, .. }
        | FaultKind::Loss { link, .. }
        | FaultKind::Duplicate { link, .. }
        | FaultKind::Reorder { link, .. } => link,
        FaultKind::Wind { uav, .. } | FaultKind::Sensor { uav, .. } => uav,
        FaultKind::ThrustLoss { uav, .. }
        | FaultKind::Gripper { uav, .. }
        | FaultKind::Silent { uav } => Some(uav),
        FaultKind::Crash { agent, .. } | FaultKind::Hang { agent } => match agent {
            Agent::Estimator(i) | Agent::Uav(i) => Some(i),
            Agent::Coordinator | Agent::Planner => None,
        },
    }
}
