//! `skyrelay sweep` and `skyrelay sweep-report`: many seeded runs of one scenario with keys
//! drawn per run, one results line per run, one table and one picture.
//!
//! ```text
//!  SCENARIO.toml, --set (fixed), --vary KEY=SPEC, --runs N, --shard I/K
//!        │ spec: parse the flags; validate every key's values by loading the scenario
//!        ▼
//!  run indices i = 0..N with i mod K = I, minus those already in the file (--resume)
//!        │ draw: seed and values of run i from (scenario seed, i) alone
//!        ▼
//!  run: J worker threads, each run = `skyrelay run SCENARIO --seed S --set …`
//!       (a fresh current-thread runtime per run; a panic becomes the run's outcome)
//!        │ lines over a channel, in completion order
//!        ▼
//!  results: one JSON line per run, written and flushed as it ends   progress: bar / lines
//!        │ at the end, or from `sweep-report FILE…` (the K shard files of one sweep)
//!        ▼
//!  report: table (Wilson 95 %, p50/p90/p99, by key bin, by cause)   svg: the picture
//! ```
//!
//! A run's line holds its index, seed, drawn `--set` pairs, outcome, cause, the full
//! summary and the `skyrelay run …` command that reproduces it alone.

pub mod draw;
pub mod progress;
pub mod report;
pub mod results;
pub mod run;
pub mod spec;
pub mod svg;

use std::path::{Path, PathBuf};

use anyhow::Context as _;

use crate::launch::load_setup;
use results::{Header, RunOutcome, Writer};
use run::{RunContext, Runner};
use spec::{Shard, Vary};

/// A validated sweep: what `skyrelay sweep` was asked to run.
#[derive(Debug, Clone)]
pub struct SweepConfig {
    /// The scenario file, as given (the reproducing commands name it so).
    pub scenario: PathBuf,
    /// Runs of the whole sweep (every shard).
    pub runs: u64,
    /// Worker threads.
    pub jobs: usize,
    /// The varied keys, in order.
    pub vary: Vec<Vary>,
    /// Fixed `--set` pairs for every run.
    pub fixed: Vec<(String, String)>,
    /// The slice of the runs to run here.
    pub shard: Shard,
    /// The results file.
    pub out: PathBuf,
    /// Continue the results file instead of refusing an existing one.
    pub resume: bool,
    /// Show progress on stderr.
    pub progress: bool,
}

impl SweepConfig {
    /// Checks the flags that need no scenario: the SPECs, the shard, repeated keys.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        scenario: &Path,
        runs: u64,
        jobs: Option<usize>,
        vary: &[String],
        fixed: &[(String, String)],
        shard: Option<&str>,
        out: &Path,
        resume: bool,
    ) -> anyhow::Result<SweepConfig> {
        let vary = vary
            .iter()
            .map(|v| Vary::parse(v))
            .collect::<Result<Vec<_>, _>>()?;
        for (i, v) in vary.iter().enumerate() {
            if vary[..i].iter().any(|w| w.key == v.key) {
                anyhow::bail!("--vary {v}: {} is varied twice", v.key);
            }
            if fixed.iter().any(|(k, _)| *k == v.key) {
                anyhow::bail!(
                    "--vary {v}: {} is also fixed with --set; give it once",
                    v.key
                );
            }
        }
        if let Some((k, _)) = fixed.iter().find(|(k, _)| k == "seed") {
            anyhow::bail!(
                "--set {k}=…: a sweep's runs draw their seeds from the scenario's seed; change \
                 the seed in the file"
            );
        }
        let shard = match shard {
            Some(s) => Shard::parse(s)?,
            None => Shard::default(),
        };
        if runs == 0 {
            anyhow::bail!("--runs 0: a sweep needs at least one run");
        }
        let jobs =
            jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from));
        Ok(SweepConfig {
            scenario: scenario.to_owned(),
            runs,
            jobs: jobs.max(1),
            vary,
            fixed: fixed.to_vec(),
            shard,
            out: out.to_owned(),
            resume,
            progress: true,
        })
    }

    fn pairs_text(pairs: &[(String, String)]) -> String {
        pairs
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join(" ")
    }

    /// Loads the scenario with every key's extreme or listed values, and with the first run's
    /// draw: an unknown key or a value the scenario refuses stops the sweep before any run.
    /// Returns the results header.
    pub fn validate(&self) -> anyhow::Result<(Header, RunContext)> {
        let base = load_setup(&self.scenario, None, &self.fixed)?;
        let bytes = std::fs::read(&self.scenario)
            .with_context(|| format!("reading {}", self.scenario.display()))?;
        for v in &self.vary {
            for value in v.probe_values() {
                let mut pairs = self.fixed.clone();
                pairs.push((v.key.clone(), value.clone()));
                load_setup(&self.scenario, None, &pairs).map_err(|e| {
                    anyhow::anyhow!("--vary {v}: the scenario refuses {}={value}: {e:#}", v.key)
                })?;
            }
        }
        let ctx = RunContext {
            scenario: self.scenario.clone(),
            base_seed: base.seed,
            fixed: self.fixed.clone(),
            vary: self.vary.clone(),
        };
        if let Some(first) = (0..self.runs).find(|&i| self.shard.holds(i)) {
            let d = draw::draw(base.seed, first, &self.vary);
            load_setup(&self.scenario, Some(d.seed), &ctx.overrides(&d)).map_err(|e| {
                anyhow::anyhow!(
                    "--vary: the values drawn for run {first} ({}) are refused together: {e:#}",
                    Self::pairs_text(&d.set)
                )
            })?;
        } else {
            anyhow::bail!(
                "--shard {}: none of the {} runs falls in this shard (run i is in shard i mod {})",
                self.shard,
                self.runs,
                self.shard.count
            );
        }
        let header = Header {
            format: results::FORMAT,
            scenario: base.name.clone(),
            scenario_file: self.scenario.display().to_string(),
            scenario_fnv1a: format!("{:016x}", crate::recorder::fnv1a64(&bytes)),
            seed: base.seed,
            runs: self.runs,
            vary: self.vary.iter().map(ToString::to_string).collect(),
            set: self.fixed.iter().map(|(k, v)| format!("{k}={v}")).collect(),
            shard: self.shard,
        };
        Ok((header, ctx))
    }
}

/// What a sweep did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SweepDone {
    /// Runs run now.
    pub ran: u64,
    /// Runs found in the file already (`--resume`).
    pub resumed: u64,
    /// Of the runs run now, those that panicked.
    pub panicked: u64,
    /// Of the runs run now, those that ended in another error.
    pub errors: u64,
}

/// Runs the sweep (`runner` flies one run: [`run::actor_run`] in the binary), writing each
/// line as it finishes.
pub fn execute(cfg: &SweepConfig, runner: &Runner) -> anyhow::Result<SweepDone> {
    let (header, ctx) = cfg.validate()?;
    let exists = cfg.out.exists();
    if exists && !cfg.resume {
        anyhow::bail!(
            "--out {}: the file exists; add --resume to continue that sweep, or remove it",
            cfg.out.display()
        );
    }
    let (mut writer, done) = if exists {
        let found = results::existing(&cfg.out)
            .with_context(|| format!("--resume {}", cfg.out.display()))?;
        if let Some(why) = found.header.mismatch(&header) {
            anyhow::bail!("--resume: {} holds another sweep: {why}", cfg.out.display());
        }
        if found.header.shard != header.shard {
            anyhow::bail!(
                "--resume: {} holds shard {}, not {}",
                cfg.out.display(),
                found.header.shard,
                header.shard
            );
        }
        if let Some(bad) = found
            .runs
            .iter()
            .find(|&&r| r >= cfg.runs || !cfg.shard.holds(r))
        {
            anyhow::bail!(
                "--resume: {} holds run {bad}, which is not in shard {} of {} runs",
                cfg.out.display(),
                cfg.shard,
                cfg.runs
            );
        }
        if found.torn {
            eprintln!(
                "sweep: {}: cutting a torn last line (an interrupted write); its run runs again",
                cfg.out.display()
            );
        }
        (Writer::append(&cfg.out, found.whole_len)?, found.runs)
    } else {
        (
            Writer::create(&cfg.out, &header)?,
            std::collections::BTreeSet::new(),
        )
    };
    let todo: Vec<u64> = (0..cfg.runs)
        .filter(|&i| cfg.shard.holds(i) && !done.contains(&i))
        .collect();
    let mut result = SweepDone {
        resumed: done.len() as u64,
        ..SweepDone::default()
    };
    let progress = cfg
        .progress
        .then(|| progress::Progress::new(todo.len() as u64));
    if let Some(p) = &progress {
        let resumed = if done.is_empty() {
            String::new()
        } else {
            format!(" ({} already in the file)", done.len())
        };
        let shard = if cfg.shard.count > 1 {
            format!(", shard {} of {} runs", cfg.shard, cfg.runs)
        } else {
            String::new()
        };
        p.note(&format!(
            "sweep {}: {} runs on {} threads{shard}{resumed}, results to {}",
            header.scenario,
            todo.len(),
            cfg.jobs.min(todo.len().max(1)),
            cfg.out.display()
        ));
    }
    let mut progress = progress;
    run::run_pool(&ctx, &todo, cfg.jobs, runner, |line| {
        writer
            .run(&line)
            .with_context(|| format!("writing {}", cfg.out.display()))?;
        result.ran += 1;
        match line.outcome {
            RunOutcome::Panicked => result.panicked += 1,
            RunOutcome::Error => result.errors += 1,
            _ => {}
        }
        if let Some(p) = &mut progress {
            if matches!(line.outcome, RunOutcome::Panicked | RunOutcome::Error) {
                p.note(&format!(
                    "sweep: run {} {}: {} (reproduce: {})",
                    line.run,
                    line.outcome.name(),
                    line.message.as_deref().unwrap_or(""),
                    line.command
                ));
            }
            p.finished(line.outcome);
        }
        Ok(())
    })?;
    if let Some(p) = &progress {
        p.end();
    }
    Ok(result)
}
