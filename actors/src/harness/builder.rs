//! [`SimBuilder`]: where a [`Sim`]'s mission comes from, what it changes, and how it starts.

use std::path::{Path, PathBuf};

use skyrelay::estimate::Estimator;
use skyrelay::fault::Fault;
use skyrelay::mission::{MissionParts, MissionSetup, PlanningReport};

use super::{Engine, Running, Sim, UavSnapshot, enter, runtime, trace};
use crate::driver::{RunOptions, TickDriver, start_mission};
use crate::logging::SimClock;

/// Where the mission comes from.
#[derive(Debug, Clone)]
enum Source {
    File(PathBuf),
    Toml { text: String, name: String },
    Setup(Box<MissionSetup>),
}

/// A change to the mission setup, made in code ([`SimBuilder::edit_setup`]).
type SetupEdit = Box<dyn FnOnce(&mut MissionSetup)>;

/// Builds a [`Sim`]: from a scenario file, a TOML string or a [`MissionSetup`] made in code,
/// with `--set`-style overrides, a seed, a runtime, estimators and faults of your own.
#[must_use]
pub struct SimBuilder {
    source: Source,
    overrides: Vec<(String, String)>,
    seed: Option<u64>,
    engine: Engine,
    estimators: Vec<(usize, Estimator)>,
    faults: Vec<Fault>,
    tracing: Option<String>,
    edit: Vec<SetupEdit>,
}

impl std::fmt::Debug for SimBuilder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimBuilder")
            .field("source", &self.source)
            .field("overrides", &self.overrides)
            .field("seed", &self.seed)
            .field("engine", &self.engine)
            .field("estimators", &self.estimators)
            .field("faults", &self.faults)
            .field("tracing", &self.tracing)
            .field("edits", &self.edit.len())
            .finish()
    }
}

impl SimBuilder {
    fn new(source: Source) -> SimBuilder {
        SimBuilder {
            source,
            overrides: Vec::new(),
            seed: None,
            engine: Engine::default(),
            estimators: Vec::new(),
            faults: Vec::new(),
            tracing: None,
            edit: Vec::new(),
        }
    }

    /// The scenario file at `path`, loaded as `skyrelay run` loads it.
    pub fn from_file(path: impl AsRef<Path>) -> SimBuilder {
        Self::new(Source::File(path.as_ref().to_path_buf()))
    }

    /// A scenario given as TOML text (`name` labels it in errors and the summary). A bad
    /// value is refused by name, as `skyrelay check` refuses it:
    ///
    /// ```
    /// use skyrelay_actors::harness::{Engine, SimBuilder};
    ///
    /// let text = include_str!("../../tests/data/sweep-short.toml");
    /// let bad = SimBuilder::from_toml(text, "short").set("comms.link.0.loss", "2").build();
    /// assert!(format!("{:#}", bad.unwrap_err()).contains("comms.link"));
    ///
    /// // The same run on the actors and on the plain loop, tick for tick.
    /// let digest = |engine| -> anyhow::Result<u64> {
    ///     let mut sim = SimBuilder::from_toml(text, "short").engine(engine).build()?;
    ///     sim.run_to_end()?;
    ///     Ok(sim.digest())
    /// };
    /// assert_eq!(digest(Engine::Actors)?, digest(Engine::Plain)?);
    /// # anyhow::Ok(())
    /// ```
    pub fn from_toml(text: impl Into<String>, name: impl Into<String>) -> SimBuilder {
        Self::new(Source::Toml {
            text: text.into(),
            name: name.into(),
        })
    }

    /// A mission built in code ([`MissionSetup::paper`], or a file loaded by `skyrelay::scenario::load`
    /// then changed); overrides do not apply to it (change its fields instead).
    pub fn from_setup(setup: MissionSetup) -> SimBuilder {
        Self::new(Source::Setup(Box::new(setup)))
    }

    /// Overrides one key, as `skyrelay run --set key=value` does (`"comms.link.0.latency_s"`,
    /// `"0.8"`).
    pub fn set(mut self, key: impl Into<String>, value: impl Into<String>) -> SimBuilder {
        self.overrides.push((key.into(), value.into()));
        self
    }

    /// The seed, as `--seed` (default: the scenario's).
    pub fn seed(mut self, seed: u64) -> SimBuilder {
        self.seed = Some(seed);
        self
    }

    /// The runtime ([`Engine::Actors`] by default).
    pub fn engine(mut self, engine: Engine) -> SimBuilder {
        self.engine = engine;
        self
    }

    /// UAV `uav` flies with `estimator` instead of the scenario's (a user's own through
    /// [`Estimator::custom`]).
    pub fn estimator(mut self, uav: usize, estimator: Estimator) -> SimBuilder {
        self.estimators.push((uav, estimator));
        self
    }

    /// Adds `fault` before the first tick (after the scenario's `[[faults]]`).
    pub fn fault(mut self, fault: Fault) -> SimBuilder {
        self.faults.push(fault);
        self
    }

    /// Changes the mission setup in code after loading (and overrides), before planning.
    pub fn edit_setup(mut self, edit: impl FnOnce(&mut MissionSetup) + 'static) -> SimBuilder {
        self.edit.push(Box::new(edit));
        self
    }

    /// Captures the run's tracing events, filtered by `directives` (`RUST_LOG` syntax, e.g.
    /// `"info"` or `"debug"`), into [`Sim::trace`]. The actors emit them; the plain loop
    /// emits none.
    pub fn capture_tracing(mut self, directives: impl Into<String>) -> SimBuilder {
        self.tracing = Some(directives.into());
        self
    }

    /// The setup the mission will fly (loaded, overridden, edited), without planning it.
    pub fn load(&mut self) -> anyhow::Result<MissionSetup> {
        let mut setup = match &self.source {
            Source::File(path) => crate::launch::load_setup(path, self.seed, &self.overrides)?,
            Source::Toml { text, name } => {
                crate::launch::load_setup_text(text, name, self.seed, &self.overrides)?
            }
            Source::Setup(setup) => {
                anyhow::ensure!(
                    self.overrides.is_empty(),
                    "overrides apply to a scenario file or text, not to a MissionSetup built \
                     in code: change its fields"
                );
                let mut setup = (**setup).clone();
                if let Some(seed) = self.seed {
                    setup.seed = seed;
                }
                setup
            }
        };
        for edit in self.edit.drain(..) {
            edit(&mut setup);
        }
        Ok(setup)
    }

    /// Plans and assembles the mission, ready for its first tick.
    pub fn build(mut self) -> anyhow::Result<Sim> {
        let setup = self.load()?;
        let sim_clock = SimClock::new();
        let trace = match &self.tracing {
            Some(d) => Some(trace::capture(d, sim_clock.clone())?),
            None => None,
        };
        let dispatch = trace.as_ref().map(|(d, _)| d.clone());
        let rt = runtime(self.engine, dispatch.clone())?;
        let names: Vec<String> = setup.uavs.iter().map(|u| u.name.clone()).collect();
        let estimators = std::mem::take(&mut self.estimators);
        let faults = std::mem::take(&mut self.faults);
        let mut initial = Vec::new();
        let edit = |parts: &mut MissionParts| -> anyhow::Result<()> {
            for (uav, e) in estimators {
                parts.replace_estimator(uav, e)?;
            }
            for f in faults {
                parts.add_fault(f)?;
            }
            parts.schedule.keep_digests();
            initial = parts
                .uavs
                .iter()
                .enumerate()
                .map(|(i, u)| (*parts.schedule.world().vehicle(i).state(), u.phase()))
                .collect();
            Ok(())
        };
        let run = match self.engine {
            Engine::Plain => {
                let (parts, planning) = plain_parts(&setup, edit)?;
                Running::Plain {
                    parts: Box::new(parts),
                    planning,
                }
            }
            Engine::Actors | Engine::ActorsMultiThread => {
                let options = RunOptions {
                    sim_clock: Some(sim_clock.clone()),
                    untimed: true,
                    ..RunOptions::default()
                };
                let mission = enter(&rt, &dispatch, start_mission(&setup, &options, edit))?;
                Running::Actors {
                    driver: Box::new(TickDriver::new(&mission.names, &options)),
                    mission: Some(Box::new(mission)),
                }
            }
        };
        let schedule = match &run {
            Running::Plain { parts, .. } => &parts.schedule,
            Running::Actors { mission, .. } => &mission.as_ref().expect("just started").schedule,
        };
        let uavs = initial
            .into_iter()
            .enumerate()
            .map(|(i, (state, phase))| UavSnapshot {
                uav: i,
                name: names[i].clone(),
                time_s: 0.0,
                state,
                phase,
                attached: false,
                gripper_closed: false,
                holding: false,
                position_error_m: 0.0,
                payload_estimate_kg: schedule.estimates()[i].payload_mass_kg,
                next_estimate_kg: schedule.estimates()[i].payload_mass_kg,
                carried_kg: schedule.contacts()[i].carried_kg,
            })
            .collect();
        Ok(Sim {
            rt,
            dispatch,
            trace: trace.map(|(_, log)| log),
            sim_clock,
            run,
            setup,
            uavs,
            last: Vec::new(),
            log: Vec::new(),
        })
    }
}

/// The plain loop's mission: planned by the core's planner, untimed.
fn plain_parts(
    setup: &MissionSetup,
    edit: impl FnOnce(&mut MissionParts) -> anyhow::Result<()>,
) -> anyhow::Result<(MissionParts, PlanningReport)> {
    let (mut parts, planning) = MissionParts::planned(setup, None)?;
    edit(&mut parts)?;
    Ok((parts, planning))
}
