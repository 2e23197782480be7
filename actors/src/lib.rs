//! # skyrelay-actors
//!
//! The relay mission of the pure `skyrelay` core, run as kameo actors on tokio under a
//! deterministic lockstep clock, plus the `skyrelay` command line.
//!
//! ```text
//!                          ┌────────────────────── driver (async fn, owns k) ───────────────────────┐
//!                          │   asks ↓, every reply comes back ↑; no actor asks another actor       │
//!                          └──┬───────────┬──────────────┬────────────────┬───────────────┬────────┘
//!                  Tick(input)│  EstimatorStep│   EndOfTick  │   Exchange     │ RecordFrame/Events (tell)
//!                             ▼             ▼              ▼                ▼               ▼
//!                     UavActor[i]   EstimatorActor[i]  CoordinatorActor   LinkActor      RecorderActor
//!                     (UavUnit)     (EstimatorUnit)    (Coordinator +     (RadioLink:    (event log,
//!                                                       Referee)           delay, loss)   Rerun)
//!    radio traffic:  UAV outgoing ─┐                  coordinator outgoing ─┐
//!                                  └──────────── Exchange ──────────────────┴──▶ LinkActor ──▶ next tick's
//!                                                                                 inboxes (UAV, estimator, coordinator)
//!    PlannerActor (MissionPlanner): PlanLeg / FinishPlan, asked before the first tick.
//! ```
//!
//! * [`protocol`]: every message, on one page.
//! * [`driver`]: the lockstep tick loop ([`driver::run_mission`] is the entry point).
//! * [`clock`]: `--realtime` pacing against the wall clock (outside the simulated results).
//! * [`uav`], [`estimator`], [`coordinator`], [`planner`], [`link`], [`recorder_actor`]: the
//!   actors, each a thin wrapper around one core object of [`skyrelay::mission`].
//! * [`cli`], [`commands`], [`report`]: the `skyrelay` binary's arguments, commands and tables.
//! * [`recorder`] (Rerun encoding) and [`logging`] (tracing on the simulated clock): the rerun
//!   engineer's modules.

pub mod cli;
pub mod clock;
pub mod commands;
pub mod coordinator;
pub mod driver;
pub mod estimator;
pub mod link;
pub mod logging;
pub mod planner;
pub mod protocol;
pub mod recorder;
pub mod recorder_actor;
pub mod recording;
pub mod report;
pub mod uav;

pub use driver::{ActorRun, RunOptions, run_mission};
