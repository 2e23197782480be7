//! Loading a scenario into a mission setup and flying it on a fresh runtime: what the
//! `run`, `check` and `plan` commands, the sweep, the harness and the benchmarks share.

use std::path::Path;
use std::time::Instant;

use anyhow::Context as _;
use skyrelay::mission::{MissionError, MissionSetup};
use skyrelay::scenario;

use crate::cli::RuntimeFlavor;
use crate::driver::{ActorRun, RunOptions, run_mission};

/// Loads and validates one scenario into a mission setup; the error names the file, and
/// for a parse error the line and column, the field and the problem.
pub fn load_setup(
    path: &Path,
    seed: Option<u64>,
    overrides: &[(String, String)],
) -> anyhow::Result<MissionSetup> {
    // Every scenario error names the file (and where in it the key is written).
    // The scenario's validation includes everything the mission checks when it is assembled
    // (tick grid, handover geometry), so what `run` would refuse, `check` refuses too.
    Ok(with_override_pairs(seed, overrides, |pairs| {
        scenario::load_with_overrides(path, pairs)
    })?)
}

/// As [`load_setup`], for a scenario given as TOML text (`name` labels it in errors).
pub fn load_setup_text(
    text: &str,
    name: &str,
    seed: Option<u64>,
    overrides: &[(String, String)],
) -> anyhow::Result<MissionSetup> {
    with_override_pairs(seed, overrides, |pairs| {
        scenario::from_toml_with_overrides(text, name, pairs)
    })
    .with_context(|| format!("scenario {name}"))
}

/// Calls `f` with the `--set` overrides and `--seed` as one more (`seed = N`), in the order
/// applied, as the borrowed pairs the scenario loaders take.
fn with_override_pairs<T>(
    seed: Option<u64>,
    overrides: &[(String, String)],
    f: impl FnOnce(&[(&str, &str)]) -> T,
) -> T {
    let seed = seed.map(|s| s.to_string());
    let mut pairs: Vec<(&str, &str)> = overrides
        .iter()
        .map(|(k, v)| (k.as_str(), v.as_str()))
        .collect();
    pairs.extend(seed.as_deref().map(|s| ("seed", s)));
    f(&pairs)
}

/// Whether `e` is a legal mission that could not be planned or flown (a leg without a path,
/// a trajectory that cannot be built): exit code 1, not 2.
pub fn is_mission_failure(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        matches!(
            c.downcast_ref::<MissionError>(),
            Some(MissionError::Planning { .. } | MissionError::Trajectory { .. })
        )
    })
}

/// Builds the tokio runtime of a run: current-thread with paused (virtual) time by default.
pub fn runtime(flavor: RuntimeFlavor) -> anyhow::Result<tokio::runtime::Runtime> {
    let rt = match flavor {
        RuntimeFlavor::CurrentThread => tokio::runtime::Builder::new_current_thread()
            .enable_time()
            .start_paused(true)
            .build(),
        RuntimeFlavor::MultiThread => tokio::runtime::Builder::new_multi_thread()
            .enable_time()
            .build(),
    };
    rt.context("building the tokio runtime")
}

/// Runs `setup` through the actors on a fresh runtime and fills the wall-time field.
pub fn run_blocking(
    setup: &MissionSetup,
    flavor: RuntimeFlavor,
    options: &RunOptions,
) -> anyhow::Result<ActorRun> {
    let rt = runtime(flavor)?;
    let t0 = Instant::now();
    let mut run = rt.block_on(run_mission(setup, options))?;
    run.summary.wall.run_s = Some(t0.elapsed().as_secs_f64());
    Ok(run)
}
