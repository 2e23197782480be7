//! A harness for deterministic-clock tests of your own: build a mission, step it, look
//! inside, poke it, compare runs.
//!
//! [`Sim`] drives the same actors as `skyrelay run` (the same
//! [`start_mission`](crate::driver::start_mission) and
//! [`StartedMission::step`](crate::driver::StartedMission::step): the tick and its recorder), on a tokio
//! runtime of its own whose clock is paused, or the plain
//! loop ([`Engine::Plain`]) for comparison. Nothing in it reads the wall clock: a test never
//! waits on real time, and the same scenario and seed give the same run, tick for tick.
//!
//! ```text
//! SimBuilder::from_file / from_toml / from_setup   (+ .set("key", "value"), .seed, .engine,
//!     │                                               .estimator, .fault, .capture_tracing)
//!     ▼ build(): plan (planner actor), assemble, spawn
//! Sim ── step() / run_until_time(t) / run_until(limit, |sim| ...) / run_to_end()
//!     ├─ read:  uav(i), coordinator(), payload(), events(), environment(), trace()
//!     ├─ poke (between ticks): inject(at, message), hold_link / release_link, apply_fault
//!     └─ compare: digest(), tick_digests(), summary()
//! ```
//!
//! A first test: fly the bundled relay, stop when UAV1 releases the payload, and check what
//! the coordinator heard.
//!
//! ```
//! use skyrelay_actors::harness::{SimBuilder, Stop};
//! use skyrelay::mission::UavEvent;
//!
//! # fn main() -> anyhow::Result<()> {
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/sweep-short.toml");
//! let mut sim = SimBuilder::from_file(path).seed(3).build()?;
//! let stop = sim.run_until(120.0, |sim| {
//!     sim.events().iter().any(|e| matches!(e.uav_event(0), Some(UavEvent::Released { .. })))
//! })?;
//! assert_eq!(stop, Stop::Met);
//! let view = sim.coordinator().expect("the coordinator is running");
//! assert!(view.uavs[0].telemetry.is_some());
//! let summary = sim.run_to_end()?;
//! assert_eq!(summary.outcome, skyrelay::mission::OutcomeKind::Completed);
//! # Ok(())
//! # }
//! ```

use anyhow::Context as _;
use skyrelay::dynamics::QuadState;
use skyrelay::fault::{Direction, Fault};
use skyrelay::mission::{
    CoordinatorView, Environment, Lockstep, MissionParts, MissionSetup, MissionSummary, Outcome,
    PayloadSnapshot, Phase, PlanningReport, RadioMessage, TickRecord, UavTickReport,
};
use std::future::Future;
use tracing::Dispatch;

use crate::driver::{StartedMission, TickDriver, finish_mission};
use crate::logging::SimClock;
use crate::protocol::Inspect;

mod builder;
pub mod cases;
mod events;
pub mod trace;

pub use builder::SimBuilder;

pub use events::{SimEvent, What, uav_event_time_s};
pub use trace::{TraceLog, TraceRecord, TraceSpan};

/// Which runtime runs the mission.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Engine {
    /// The actors on a current-thread tokio runtime with its clock paused: `skyrelay run`'s
    /// default.
    #[default]
    Actors,
    /// The actors on tokio's multi-thread runtime (`skyrelay run --runtime multi-thread`).
    ActorsMultiThread,
    /// The plain loop: the same core objects stepped by function calls, no actors.
    Plain,
}

/// Why [`Sim::run_until`] and [`Sim::run_until_time`] returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stop {
    /// The predicate held (or the time was reached).
    Met,
    /// The mission ended first ([`Sim::outcome`] says how).
    Ended,
    /// The simulated-time limit came first.
    Limit,
}

/// A tokio runtime for `engine` (paused clock on the current thread); with a capture, every
/// worker thread of a multi-thread runtime dispatches to it.
fn runtime(engine: Engine, dispatch: Option<Dispatch>) -> anyhow::Result<tokio::runtime::Runtime> {
    let rt = match engine {
        Engine::Actors | Engine::Plain => tokio::runtime::Builder::new_current_thread()
            .enable_time()
            .start_paused(true)
            .build(),
        Engine::ActorsMultiThread => {
            let mut b = tokio::runtime::Builder::new_multi_thread();
            b.worker_threads(2).enable_time();
            if let Some(d) = dispatch {
                b.on_thread_start(move || {
                    // The worker lives as long as the runtime, which the Sim owns: keep the
                    // capture set for the thread's whole life.
                    std::mem::forget(tracing::dispatcher::set_default(&d));
                });
            }
            b.build()
        }
    };
    rt.context("building the harness's tokio runtime")
}

/// Runs `f` to completion on `rt`, inside the capture if there is one.
fn enter<F: Future>(rt: &tokio::runtime::Runtime, dispatch: &Option<Dispatch>, f: F) -> F::Output {
    match dispatch {
        Some(d) => tracing::dispatcher::with_default(d, || rt.block_on(f)),
        None => rt.block_on(f),
    }
}

enum Running {
    Actors {
        /// `None` once shut down.
        mission: Option<Box<StartedMission>>,
        driver: Box<TickDriver>,
    },
    Plain {
        parts: Box<MissionParts>,
        planning: PlanningReport,
    },
}

/// One UAV as the last tick left it.
#[derive(Debug, Clone, PartialEq)]
pub struct UavSnapshot {
    /// Index, relay order.
    pub uav: usize,
    /// Scenario name.
    pub name: String,
    /// End of the last tick [s] (0 before the first).
    pub time_s: f64,
    /// True state (NED; [`skyrelay::frames::ned_to_enu`] for the scenario's ENU).
    pub state: QuadState,
    /// Mission phase.
    pub phase: Phase,
    /// The gripper holds the payload.
    pub attached: bool,
    /// The gripper is closed (on the payload or on nothing).
    pub gripper_closed: bool,
    /// Holding for a mover or another UAV.
    pub holding: bool,
    /// Distance from its reference [m].
    pub position_error_m: f64,
    /// The estimate its controller flew the last tick with [kg].
    pub payload_estimate_kg: f64,
    /// The estimate its controller gets next tick (its estimator's latest answer) [kg].
    pub next_estimate_kg: f64,
    /// Payload mass its plant carries next tick (half while two UAVs share it; 0 when not
    /// attached) [kg].
    pub carried_kg: f64,
}

/// A mission under test (see the [module docs](self)).
pub struct Sim {
    rt: tokio::runtime::Runtime,
    dispatch: Option<Dispatch>,
    trace: Option<TraceLog>,
    sim_clock: SimClock,
    run: Running,
    setup: MissionSetup,
    uavs: Vec<UavSnapshot>,
    last: Vec<UavTickReport>,
    log: Vec<SimEvent>,
}

impl std::fmt::Debug for Sim {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Sim")
            .field("scenario", &self.setup.name)
            .field("seed", &self.setup.seed)
            .field("time_s", &self.time_s())
            .field("outcome", &self.outcome())
            .finish_non_exhaustive()
    }
}

impl Sim {
    fn schedule_ref(&self) -> &Lockstep {
        match &self.run {
            Running::Plain { parts, .. } => &parts.schedule,
            Running::Actors { mission, .. } => {
                &mission.as_ref().expect("the mission is running").schedule
            }
        }
    }

    fn schedule_mut(&mut self) -> &mut Lockstep {
        match &mut self.run {
            Running::Plain { parts, .. } => &mut parts.schedule,
            Running::Actors { mission, .. } => {
                &mut mission.as_mut().expect("the mission is running").schedule
            }
        }
    }

    /// The mission as loaded (after overrides and edits).
    pub fn setup(&self) -> &MissionSetup {
        &self.setup
    }

    /// Simulated time: the end of the last tick run [s].
    pub fn time_s(&self) -> f64 {
        self.schedule_ref().now_s()
    }

    /// Ticks run so far.
    pub fn ticks(&self) -> u64 {
        self.schedule_ref().ticks_run()
    }

    /// The outcome, once the mission has ended.
    pub fn outcome(&self) -> Option<&Outcome> {
        self.schedule_ref().outcome()
    }

    /// Whether another tick can run (the mission has not ended nor reached its time limit).
    pub fn is_running(&self) -> bool {
        let s = self.schedule_ref();
        s.outcome().is_none() && s.ticks_run() < s.clock().max_ticks
    }

    /// Runs one tick; `false` (and nothing run) once the mission is over.
    pub fn step(&mut self) -> anyhow::Result<bool> {
        if !self.is_running() {
            return Ok(false);
        }
        let tick: Option<TickRecord> = match &mut self.run {
            Running::Plain { parts, .. } => parts.step(),
            Running::Actors {
                mission, driver, ..
            } => {
                let m = mission.as_mut().expect("the mission is running");
                enter(&self.rt, &self.dispatch, m.step(driver))?
            }
        };
        let Some(tick) = tick else {
            return Ok(false);
        };
        let time_s = self.time_s();
        events::append(&mut self.log, &tick, time_s);
        let schedule = self.schedule_ref();
        let (estimates, contacts) = (schedule.estimates().to_vec(), schedule.contacts().to_vec());
        for (r, snap) in tick.reports.iter().zip(&mut self.uavs) {
            *snap = UavSnapshot {
                uav: r.uav,
                name: snap.name.clone(),
                time_s: r.time_s,
                state: r.state,
                phase: r.phase,
                attached: r.attached,
                gripper_closed: r.gripper_closed,
                holding: r.holding,
                position_error_m: r.position_error_m,
                payload_estimate_kg: r.payload_estimate_kg,
                next_estimate_kg: estimates[r.uav].payload_mass_kg,
                carried_kg: contacts[r.uav].carried_kg,
            };
        }
        self.last = tick.reports;
        Ok(true)
    }

    /// Runs ticks until `done(self)` holds after a tick, the mission ends, or simulated time
    /// reaches `limit_s` [s] (checked before each tick, so it runs up to one tick past it).
    pub fn run_until(
        &mut self,
        limit_s: f64,
        mut done: impl FnMut(&Sim) -> bool,
    ) -> anyhow::Result<Stop> {
        anyhow::ensure!(!limit_s.is_nan(), "run_until: the time limit is NaN");
        if done(self) {
            return Ok(Stop::Met);
        }
        loop {
            if !self.is_running() {
                return Ok(Stop::Ended);
            }
            if self.time_s() >= limit_s {
                return Ok(Stop::Limit);
            }
            self.step()?;
            if done(self) {
                return Ok(Stop::Met);
            }
        }
    }

    /// Runs ticks until simulated time reaches `t_s` [s] (the first tick end at or after
    /// it), or the mission ends.
    pub fn run_until_time(&mut self, t_s: f64) -> anyhow::Result<Stop> {
        // Half a physics step of slack: tick ends are sums of floats.
        let eps = 0.5 * self.schedule_ref().clock().physics_dt_s;
        self.run_until(f64::INFINITY, |sim| sim.time_s() >= t_s - eps)
    }

    /// Runs to the end (outcome or time limit) and returns the summary.
    pub fn run_to_end(&mut self) -> anyhow::Result<MissionSummary> {
        while self.step()? {}
        Ok(self.summary())
    }

    /// The summary as it stands (complete once the mission is over; wall times `None`).
    pub fn summary(&self) -> MissionSummary {
        match &self.run {
            Running::Plain { parts, planning } => parts.schedule.summary(planning),
            Running::Actors { mission, .. } => {
                let m = mission.as_ref().expect("the mission is running");
                m.schedule.summary(&m.planning)
            }
        }
    }

    /// UAV `i` (relay order) as the last tick left it.
    ///
    /// # Panics
    /// If the mission has no UAV `i`.
    pub fn uav(&self, i: usize) -> &UavSnapshot {
        &self.uavs[i]
    }

    /// Every UAV, relay order.
    pub fn uavs(&self) -> &[UavSnapshot] {
        &self.uavs
    }

    /// The index of the UAV called `name`.
    pub fn uav_index(&self, name: &str) -> Option<usize> {
        self.uavs.iter().position(|u| u.name == name)
    }

    /// The last tick's full reports, by UAV (empty before the first tick; their radio
    /// messages already handed to the radio).
    pub fn last_reports(&self) -> &[UavTickReport] {
        &self.last
    }

    /// What the coordinator knows now (from the radio traffic it received); `None` once it
    /// crashed for good.
    pub fn coordinator(&self) -> Option<CoordinatorView> {
        match &self.run {
            Running::Plain { parts, .. } => {
                (!parts.schedule.coordinator_gone()).then(|| parts.coordinator.view())
            }
            Running::Actors { mission, .. } => {
                let m = mission.as_ref()?;
                if m.schedule.coordinator_gone() {
                    return None;
                }
                enter(&self.rt, &self.dispatch, async {
                    m.actors.coordinator.ask(Inspect).await
                })
                .ok()
                .map(|b| *b)
            }
        }
    }

    /// Where the payload is, by the referee.
    pub fn payload(&self) -> PayloadSnapshot {
        self.schedule_ref().environment().referee.payload_snapshot()
    }

    /// The environment: the radio and the referee (ground truth), read-only.
    pub fn environment(&self) -> &Environment {
        self.schedule_ref().environment()
    }

    /// Everything that happened so far, in order.
    pub fn events(&self) -> &[SimEvent] {
        &self.log
    }

    /// The captured tracing events, if [`SimBuilder::capture_tracing`] was asked for.
    pub fn trace(&self) -> Option<&TraceLog> {
        self.trace.as_ref()
    }

    /// The simulated clock the captured tracing events are stamped with.
    pub fn sim_clock(&self) -> &SimClock {
        &self.sim_clock
    }

    /// Puts `message` on the radio to arrive at `at_s` [s] (physics-step resolution), past
    /// the link's latency, loss and faults. `at_s` ≥ [`Sim::time_s`].
    pub fn inject(&mut self, at_s: f64, message: RadioMessage) -> anyhow::Result<()> {
        Ok(self.schedule_mut().inject(at_s, message)?)
    }

    /// Holds UAV `uav`'s link in `direction` from the next tick: its messages wait, in
    /// order, until [`Sim::release_link`]; none is lost.
    pub fn hold_link(&mut self, uav: usize, direction: Direction) -> anyhow::Result<()> {
        Ok(self.schedule_mut().hold_link(uav, direction)?)
    }

    /// Releases a hold (same UAV and direction): what it kept arrives in the next tick.
    /// Returns how many messages.
    pub fn release_link(&mut self, uav: usize, direction: Direction) -> anyhow::Result<usize> {
        Ok(self.schedule_mut().release_link(uav, direction)?)
    }

    /// Adds `fault` from its window's start (≥ [`Sim::time_s`]); returns its index in the
    /// mission's fault list (after the scenario's).
    pub fn apply_fault(&mut self, fault: Fault) -> anyhow::Result<usize> {
        match &mut self.run {
            Running::Plain { parts, .. } => Ok(parts.add_fault(fault)?),
            Running::Actors { mission, .. } => {
                let m = mission.as_mut().context("the mission has shut down")?;
                // The schedule gives it to the radio and to the vehicles on board.
                let index = m.schedule.add_fault(fault)?;
                Ok(index)
            }
        }
    }

    /// One digest per tick run: every report, the coordinator's output and the estimates
    /// (the dispatchers' equivalence digests, [`Lockstep::digests`]).
    pub fn tick_digests(&self) -> &[u64] {
        self.schedule_ref().digests().unwrap_or_default()
    }

    /// One number for the whole run so far (FNV-1a over the tick digests): equal for two
    /// runs that were equal tick for tick.
    pub fn digest(&self) -> u64 {
        fnv1a(self.tick_digests())
    }

    /// What `skyrelay run` would have produced from here: the summary and the recorder's
    /// event log (actors only; runs the mission to its end first).
    pub fn finish(mut self) -> anyhow::Result<crate::ActorRun> {
        while self.step()? {}
        match &self.run {
            Running::Actors { mission, .. } => {
                let m = mission.as_ref().context("the mission has shut down")?;
                enter(&self.rt, &self.dispatch, finish_mission(m))
            }
            Running::Plain { .. } => {
                anyhow::bail!("finish: the plain loop has no recorder; use run_to_end")
            }
        }
    }
}

impl Drop for Sim {
    fn drop(&mut self) {
        if let Running::Actors {
            mission, driver, ..
        } = &mut self.run
            && let Some(m) = mission.take()
        {
            // A hung actor blocks until let go; it would never stop.
            driver.release_hung();
            enter(&self.rt, &self.dispatch, m.shutdown());
        }
    }
}

/// FNV-1a (64 bit, [`crate::recorder::fnv1a64`]) over the little-endian bytes of `values`.
fn fnv1a(values: &[u64]) -> u64 {
    let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    crate::recorder::fnv1a64(&bytes)
}

#[cfg(test)]
mod tests {
    use super::fnv1a;

    #[test]
    fn fnv1a_moves_with_every_value_and_its_order() {
        assert_eq!(fnv1a(&[]), 0xcbf2_9ce4_8422_2325);
        assert_ne!(fnv1a(&[1, 2]), fnv1a(&[2, 1]));
        assert_ne!(fnv1a(&[1, 2]), fnv1a(&[1, 3]));
    }
}
