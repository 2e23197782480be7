//! # skyrelay-actors
//!
//! The relay mission of the pure `skyrelay` core, run as kameo actors on tokio under a
//! deterministic lockstep clock, plus the `skyrelay` command line.
//!
//! ```text
//!               ┌──────── driver (async fn): dispatches the core's schedule ────────┐
//!               │  Lockstep (clock; environment: world + radio + referee; order)     │
//!               │  asks ↓, every reply comes back ↑; no actor asks another actor     │
//!               └──┬─────────────┬───────────────┬──────────────┬──────────┬────────┘
//!  Begin/Wake/EndTick│ EstimatorStep│    EndOfTick│        Replan│  RecordTick (tell)
//!                  ▼              ▼               ▼              ▼          ▼
//!          UavActor[i]   EstimatorActor[i]  CoordinatorActor  PlannerActor  RecorderActor
//!       (FlightSoftware) (EstimatorUnit)    (Coordinator)     (MissionPlanner) (event log, Rerun)
//!   each UAV's vehicle is the schedule's physical world's, lent to its software per call.
//!   radio traffic travels inside these messages and through the schedule's radio.
//!   PlannerActor also answers PlanLeg / FinishPlan before the first tick.
//! ```
//!
//! * [`protocol`]: every message, on one page.
//! * [`driver`]: dispatches the core's schedule to the actors ([`driver::run_mission`] is the
//!   entry point).
//! * [`clock`]: `--realtime` pacing against the wall clock (outside the simulated results).
//! * [`uav`], [`estimator`], [`coordinator`], [`planner`]: the actors, each a thin wrapper
//!   around one core object of [`skyrelay::mission`].
//! * [`cli`], [`commands`], [`report`]: the `skyrelay` binary's arguments, commands and tables;
//!   [`launch`]: loading a scenario and flying it, shared by the commands, the sweep and the
//!   harness.
//! * [`harness`]: deterministic-clock tests of your own: step a mission, read its state and
//!   events, inject messages, hold links, add faults, compare digests; proptest strategies
//!   for scenarios ([`harness::cases`]).
//! * [`sweep`]: `skyrelay sweep` and `sweep-report` (many seeded runs, their JSON lines,
//!   the table and the picture).
//! * [`story`]: the one wording of every event, for the tracing log and the recording alike.
//! * [`recorder`]: the run's record in one room (one entry, [`recorder::MissionRecorder`], fed
//!   every tick as the plain loop's observer is; its actor; the Rerun writer); [`logging`]:
//!   tracing on the simulated clock.

pub mod cli;
pub mod clock;
pub mod commands;
pub mod coordinator;
pub mod driver;
pub mod estimator;
pub mod harness;
pub mod launch;
pub mod logging;
pub mod planner;
pub mod protocol;
pub mod recorder;
pub mod report;
pub mod story;
pub mod supervisor;
pub mod sweep;
pub mod uav;

pub use driver::{ActorRun, RunOptions, run_mission};
