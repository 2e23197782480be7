//! The lockstep driver: plain async code (not an actor: nobody asks it) that dispatches the
//! core's one schedule ([`skyrelay::mission::Lockstep`], which owns the clock and the
//! environment) to the actors. [`start_mission`] plans, starts the recorder and spawns,
//! [`StartedMission::step`] runs one tick (`skyrelay run` loops over it in [`run_mission`]; the
//! test harness steps it), [`finish_mission`] makes the summary:
//!
//! ```text
//! StartedMission::step:
//!     TickDriver::tick           the schedule's tick, each step a message to the actors
//!     recorder.observe(tick)     the recorder room's one entry per tick (the TickView the
//!                                plain loop's observer sees): the story log, one RecordTick
//!     driver.pace                against the wall clock (--realtime only)
//! ```
//!
//! The order inside a tick is the schedule's, written once in `src/mission/lockstep.rs` (its
//! module docs); the message of each step is in [`crate::protocol`]. Every reply comes back to
//! the driver and is handed to the schedule in relay order, so the run is the same as the
//! plain loop's and the same on a current-thread and on a multi-thread runtime.

use kameo::actor::ActorRef;
use skyrelay::mission::{
    Lockstep, MissionParts, MissionPlan, MissionPlanner, MissionSetup, MissionSummary,
    PlanningReport, TickRecord,
};

use crate::clock::Pacing;
use crate::logging::SimClock;
use crate::planner::PlannerActor;
use crate::protocol::{FinishPlan, PlanLeg};
use crate::recorder::{MissionRecorder, RecordSink, RecorderLog, RecorderOptions, RecordingSpec};

mod actors;
mod tick;

pub use actors::{MissionActors, SupervisedPlanner};
pub use tick::TickDriver;

/// How to run a mission through the actors.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// As fast as possible (default) or paced against the wall clock.
    pub pacing: Pacing,
    /// Send every recorded frame to the recorder actor (off: only events go there).
    pub record_frames: bool,
    /// Simulated time, written at the start of every tick (log timestamps, see `logging`).
    pub sim_clock: Option<SimClock>,
    /// Where the Rerun recording goes ([`RecordSink::None`]: no recording, no cost).
    pub sink: RecordSink,
    /// Also draw every planner's search tree in the recording.
    pub record_tree: bool,
    /// The tab the recording opens on.
    pub open_on: crate::recorder::OpenOn,
    /// Keep a digest of every tick ([`ActorRun::tick_digests`]).
    pub tick_digests: bool,
    /// Read no wall clock at all: planning times stay `None` and MPC solves untimed (the
    /// test harness).
    pub untimed: bool,
}

/// Seconds since the first call (the process's wall clock, lent to the core to time the
/// MPC's solves: a plain function, as [`skyrelay::control::SolveClock`] is).
fn wall_clock_s() -> f64 {
    static START: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();
    START
        .get_or_init(std::time::Instant::now)
        .elapsed()
        .as_secs_f64()
}

/// What a mission run through the actors produced.
#[derive(Debug, Clone)]
pub struct ActorRun {
    /// The summary (planning ms filled by the planner actor; `wall_time_s` by the caller).
    pub summary: MissionSummary,
    /// Ticks run.
    pub ticks: u64,
    /// The recorder's event log (and frames, if enabled).
    pub log: RecorderLog,
    /// One digest per tick, if [`RunOptions::tick_digests`] was set (for the equivalence
    /// with the plain loop, [`skyrelay::mission::Lockstep::digests`]).
    pub tick_digests: Option<Vec<u64>>,
}

/// A mission planned and spawned, before its first tick: what [`run_mission`] runs to the
/// end and the test harness steps.
#[derive(Debug)]
pub struct StartedMission {
    /// The agents, as actors.
    pub actors: MissionActors,
    /// The schedule (clock, radio, referee), which stays with the driver.
    pub schedule: Lockstep,
    /// The planning figures, for the summary.
    pub planning: PlanningReport,
    /// The UAVs' names, relay order.
    pub names: Vec<String>,
    /// The run's recorder (the event log, and the Rerun recording if any).
    pub recorder: MissionRecorder,
}

impl StartedMission {
    /// One tick as `skyrelay run` runs it: the schedule dispatched to the actors
    /// ([`TickDriver::tick`]), the tick shown to the recorder ([`MissionRecorder::observe`]),
    /// the wall clock waited for (`--realtime` only). `None` once the mission is over.
    pub async fn step(&mut self, driver: &mut TickDriver) -> anyhow::Result<Option<TickRecord>> {
        let Some(tick) = driver.tick(&self.actors, &mut self.schedule).await? else {
            return Ok(None);
        };
        self.recorder.observe(&self.schedule, &tick.view()).await?;
        driver.pace(self.schedule.clock().time_s(tick.end.k + 1));
        Ok(Some(tick))
    }

    /// Stops every actor, the recorder's too, after what each has queued.
    pub async fn shutdown(self) {
        self.actors.shutdown().await;
        self.recorder.shutdown().await;
    }
}

/// Plans every leg through a planner actor (canonical leg order), then times the legs.
/// Returns the plan and the planning report with wall-clock milliseconds filled in.
pub async fn plan_mission(setup: &MissionSetup) -> anyhow::Result<(MissionPlan, PlanningReport)> {
    let names: Vec<String> = setup.uavs.iter().map(|u| u.name.clone()).collect();
    let actor = actors::spawn_planner(PlannerActor::new(MissionPlanner::new(setup)?, names));
    let result = plan_with(&actor, setup).await;
    let _ = actor.stop_gracefully().await;
    actor.wait_for_shutdown().await;
    result
}

/// Plans every leg of `setup` through `actor` (canonical leg order), then times the legs
/// (when the planner is timed).
async fn plan_with(
    actor: &ActorRef<PlannerActor>,
    setup: &MissionSetup,
) -> anyhow::Result<(MissionPlan, PlanningReport)> {
    let legs = MissionPlanner::legs_of(&setup.roles);
    async {
        let mut plans = Vec::with_capacity(legs.len());
        let mut leg_ms = Vec::with_capacity(legs.len());
        for id in legs {
            let timed = actor.ask(PlanLeg(id)).await.map_err(flatten)?;
            plans.push(timed.plan);
            leg_ms.extend(timed.wall_ms);
        }
        let plan = *actor.ask(FinishPlan(plans)).await.map_err(flatten)?;
        let report = PlanningReport::new(&plan, &leg_ms);
        anyhow::Ok((plan, report))
    }
    .await
}

/// Plans, assembles and runs the mission of `setup` through the actors, on the current tokio
/// runtime. `summary.wall_time_s` is left `None` (the caller times the run).
pub async fn run_mission(setup: &MissionSetup, options: &RunOptions) -> anyhow::Result<ActorRun> {
    let mut mission = start_mission(setup, options, |_| Ok(())).await?;
    let result = async {
        let mut driver = TickDriver::new(&mission.names, options);
        while mission.step(&mut driver).await?.is_some() {}
        finish_mission(&mission).await
    }
    .await;
    mission.shutdown().await;
    result
}

/// Plans `setup` through a planner actor, starts the recorder (with a Rerun sink: opened
/// before the first tick, so a missing viewer is an error at once, with the scene, the plans
/// and the start events logged while the plan is at hand), assembles the mission (which
/// `edit` may change before the first tick: the harness swaps an estimator there) and
/// spawns its actors.
pub async fn start_mission(
    setup: &MissionSetup,
    options: &RunOptions,
    edit: impl FnOnce(&mut MissionParts) -> anyhow::Result<()>,
) -> anyhow::Result<StartedMission> {
    let names: Vec<String> = setup.uavs.iter().map(|u| u.name.clone()).collect();
    let planner =
        SupervisedPlanner::spawn(MissionPlanner::new(setup)?, &names, !options.untimed).await;
    let prepared = async {
        let (plan, planning) = plan_with(&planner.planner, setup).await?;
        let recorder = MissionRecorder::start(setup, &plan, &recording_spec(setup, options))?;
        let assembled = (|| {
            let mut parts = MissionParts::new(setup, plan)?;
            if recorder.wants_samples() {
                parts.schedule.world_mut().set_recording(true);
            }
            if options.tick_digests {
                parts.schedule.keep_digests();
            }
            if !options.untimed {
                parts
                    .schedule
                    .world_mut()
                    .set_solve_clock(Some(wall_clock_s));
            }
            edit(&mut parts)?;
            anyhow::Ok(parts)
        })();
        match assembled {
            Ok(parts) => anyhow::Ok((parts, planning, recorder)),
            Err(e) => {
                recorder.shutdown().await;
                Err(e)
            }
        }
    }
    .await;
    let (parts, planning, recorder) = match prepared {
        Ok(p) => p,
        Err(e) => {
            planner.stop().await;
            return Err(e);
        }
    };
    let (actors, schedule) = MissionActors::spawn_with(parts, &names, planner).await;
    Ok(StartedMission {
        actors,
        schedule,
        planning,
        names,
        recorder,
    })
}

/// What the recorder is asked to record under `options`.
fn recording_spec(setup: &MissionSetup, options: &RunOptions) -> RecordingSpec {
    RecordingSpec {
        sink: options.sink.clone(),
        keep_frames: options.record_frames,
        options: RecorderOptions {
            record_tree: options.record_tree,
            open_on: options.open_on,
            flush_every_frames: RecorderOptions::flush_every_frames_for(
                options.pacing,
                setup.record_rate_hz,
            ),
            ..RecorderOptions::default()
        },
    }
}

/// The summary of a mission that has run, and the recorder's log (its final flush).
pub async fn finish_mission(mission: &StartedMission) -> anyhow::Result<ActorRun> {
    let summary = mission.schedule.summary(&mission.planning);
    // A recording error is reported by the caller (`log.recording_error`): it never costs
    // the summary or the exit code.
    let log = mission.recorder.finish(&summary).await?;
    Ok(ActorRun {
        summary,
        ticks: mission.schedule.ticks_run(),
        log,
        tick_digests: mission.schedule.digests().map(<[u64]>::to_vec),
    })
}

/// Keeps a planner's own error (a [`skyrelay::mission::MissionError`]) as the error, so the
/// caller can tell bad input from a broken actor.
fn flatten<M, E>(e: kameo::error::SendError<M, E>) -> anyhow::Error
where
    E: std::error::Error + Send + Sync + 'static,
{
    match e {
        kameo::error::SendError::HandlerError(e) => anyhow::Error::new(e),
        other => anyhow::anyhow!("planner actor: {other}"),
    }
}
