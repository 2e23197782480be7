//! The `skyrelay` command line: raw arguments (clap) → validated options → commands.
//!
//! Configuration is parsed in two stages (as ripgrep does): [`Cli`] is what clap reads; the
//! commands turn it into scenarios (through the core's validation, so `--set` overrides get
//! the same checks and messages as the file) and run options. Exit codes: 0 mission completed
//! (or check/plan succeeded), 1 mission failed (or a leg could not be planned), 2 bad input or
//! any other error; clap's own usage errors also exit with 2.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};
use skyrelay::plan::PlannerKind;

/// Cooperative multi-UAV payload transport: plan, fly and relay a payload of unknown mass.
#[derive(Debug, Parser)]
#[command(name = "skyrelay", version, about, propagate_version = true)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run one or more missions through the actor runtime and print their summaries.
    Run(RunArgs),
    /// Validate scenario files without running them.
    Check(CheckArgs),
    /// Plan every leg of a scenario's mission and print the planner's figures.
    Plan(PlanArgs),
    /// Run a scenario many times with seeds and drawn keys; one JSON line per run, a table
    /// and a picture.
    Sweep(SweepArgs),
    /// The table (and picture) of sweep results files, e.g. the K shard files of one sweep.
    SweepReport(SweepReportArgs),
}

/// `skyrelay run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Scenario files (TOML); with several, a comparison table is printed.
    #[arg(required = true, value_name = "SCENARIO.toml")]
    pub scenarios: Vec<PathBuf>,
    /// Override the scenario's seed (0 to 2^63 − 1, as a seed in the file).
    #[arg(long, value_name = "N", value_parser = seed_parser())]
    pub seed: Option<u64>,
    /// Override a scenario key, e.g. `--set estimator.order=3` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = parse_key_value)]
    pub overrides: Vec<(String, String)>,
    /// Write the summary as JSON to PATH (`-` for stdout); several scenarios give an array.
    #[arg(long, value_name = "PATH|-")]
    pub json: Option<String>,
    /// Pace the run against the wall clock: FACTOR simulated seconds per wall second (1 if
    /// no value is given). Without it the run goes as fast as possible.
    #[arg(long, value_name = "FACTOR", num_args = 0..=1, require_equals = true)]
    pub realtime: Option<Option<f64>>,
    /// Tokio runtime flavour. The results are identical; current-thread is faster (about 3×
    /// without a recording, 1.2× with one, on paper-test1). multi-thread is there to show
    /// that nothing depends on task scheduling, and for actors of your own that block.
    #[arg(long, value_enum, default_value_t = RuntimeFlavor::CurrentThread)]
    pub runtime: RuntimeFlavor,
    /// Recording and logging.
    #[command(flatten)]
    pub recording: RecordingArgs,
}

/// Recording (Rerun) and logging flags; with none of the recording flags nothing is recorded.
#[derive(Debug, Args, Clone, Default)]
pub struct RecordingArgs {
    /// Save a Rerun recording to this `.rrd` file (also together with --spawn or --connect).
    #[arg(long, value_name = "out.rrd")]
    pub save: Option<PathBuf>,
    /// Start a Rerun viewer (the `rerun` binary on PATH) and stream to it.
    #[arg(long)]
    pub spawn: bool,
    /// Stream to a running Rerun viewer (default URL if none is given).
    #[arg(long, value_name = "URL", num_args = 0..=1, require_equals = true)]
    pub connect: Option<Option<String>>,
    /// Also record each planner's search tree.
    #[arg(long)]
    pub record_tree: bool,
    /// The tab the recording opens on: overview, pickup or handover<N> (the camera then
    /// starts close to that point).
    #[arg(long, value_name = "TAB", default_value = "overview")]
    pub open_on: crate::recorder::OpenOn,
    /// Log format on stderr (filter with RUST_LOG, e.g. `RUST_LOG=debug`).
    #[arg(long, value_enum, default_value_t = crate::logging::LogFormat::Text)]
    pub log_format: crate::logging::LogFormat,
}

impl RecordingArgs {
    /// Whether any recording flag was given.
    pub fn records(&self) -> bool {
        self.save.is_some() || self.spawn || self.connect.is_some()
    }
}

/// `--runtime`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ValueEnum)]
pub enum RuntimeFlavor {
    /// One thread, tokio time paused (virtual): the default.
    #[default]
    CurrentThread,
    /// tokio's work-stealing pool (time cannot be paused there). Slower here: each tick's
    /// few asks wake workers on other threads, which costs more than the ~12 µs of physics a
    /// UAV steps per tick that it lets run in parallel.
    MultiThread,
}

/// `skyrelay check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// Scenario files (TOML).
    #[arg(required = true, value_name = "SCENARIO.toml")]
    pub scenarios: Vec<PathBuf>,
    /// Override a scenario key before validating (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = parse_key_value)]
    pub overrides: Vec<(String, String)>,
}

/// `skyrelay plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// Scenario file (TOML).
    #[arg(value_name = "SCENARIO.toml")]
    pub scenario: PathBuf,
    /// Planner (default: the scenario's `planner.kind`).
    #[arg(long, value_parser = parse_planner)]
    pub planner: Option<PlannerKind>,
    /// Override the scenario's seed (the first seed with `--repeat`; 0 to 2^63 − 1).
    #[arg(long, value_name = "N", value_parser = seed_parser())]
    pub seed: Option<u64>,
    /// Print JSON instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Plan N times with seeds seed..seed+N-1 and report median/min/max.
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub repeat: u32,
    /// Override a scenario key (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = parse_key_value)]
    pub overrides: Vec<(String, String)>,
}

/// `skyrelay sweep`.
#[derive(Debug, Args)]
#[command(after_long_help = SWEEP_HELP)]
pub struct SweepArgs {
    /// Scenario file (TOML).
    #[arg(value_name = "SCENARIO.toml")]
    pub scenario: PathBuf,
    /// Runs in the whole sweep (all shards together); run i's seed and values derive from
    /// the scenario's seed and i alone.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub runs: u64,
    /// Worker threads, each running one mission at a time (default: the machine's cores).
    #[arg(long, value_name = "J", value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub jobs: Option<u32>,
    /// Vary a scenario key per run (repeatable): `lo..hi` uniform, `a,b,c` one of the list,
    /// `lo..hi/steps` a grid of steps + 1 points walked in run order. E.g.
    /// `--vary comms.link.1.latency_s=0..0.5`.
    #[arg(long = "vary", value_name = "KEY=SPEC")]
    pub vary: Vec<String>,
    /// Override a scenario key in every run (repeatable), as `skyrelay run --set`.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = parse_key_value)]
    pub overrides: Vec<(String, String)>,
    /// Run only slice I of K (0-based: 0/3, 1/3, 2/3): the runs i with i mod K = I.
    #[arg(long, value_name = "I/K")]
    pub shard: Option<String>,
    /// Results file (JSON Lines: a header line, then one line per finished run).
    #[arg(long, value_name = "results.jsonl")]
    pub out: PathBuf,
    /// Continue an existing results file of the same sweep: skip the runs it holds.
    #[arg(long)]
    pub resume: bool,
    /// Where to write the picture (default: the results file with the extension .svg).
    #[arg(long, value_name = "PATH.svg")]
    pub svg: Option<PathBuf>,
    /// Bins per range key in the table and the picture.
    #[arg(long, value_name = "N", default_value_t = 5, value_parser = clap::value_parser!(u16).range(1..=200))]
    pub bins: u16,
    /// Print the final table as JSON on stdout instead of text.
    #[arg(long)]
    pub json: bool,
}

/// `skyrelay sweep-report`.
#[derive(Debug, Args)]
pub struct SweepReportArgs {
    /// Results files of one sweep (its shards, in any order).
    #[arg(required = true, value_name = "results.jsonl")]
    pub files: Vec<PathBuf>,
    /// Print the table as JSON on stdout instead of text.
    #[arg(long)]
    pub json: bool,
    /// Also draw the picture to this SVG file.
    #[arg(long, value_name = "PATH.svg")]
    pub svg: Option<PathBuf>,
    /// Bins per range key.
    #[arg(long, value_name = "N", default_value_t = 5, value_parser = clap::value_parser!(u16).range(1..=200))]
    pub bins: u16,
}

const SWEEP_HELP: &str = "\
Each run is `skyrelay run SCENARIO --seed S --set KEY=VALUE ...` with its own seed and drawn
values; its line in the results file holds that command, so any line reproduces alone.
Runs that cannot be planned are lines with outcome `unflown`, a run that panics is a line
with outcome `panicked`; the sweep goes on. Lines are written in the order runs finish.

Examples:
  skyrelay sweep scenarios/relay.toml --runs 300 --vary comms.latency_s=0..0.6/3 \\
      --vary comms.loss=0..0.1 --out results.jsonl
  skyrelay sweep scenarios/relay.toml --runs 3000 --shard 0/3 --vary ... --out shard0.jsonl
  skyrelay sweep-report shard0.jsonl shard1.jsonl shard2.jsonl --svg sweep.svg

Exit codes: 0 every run of the shard has a line, 1 some run panicked or ended in an error,
2 bad input (an unknown key, an empty range, a shard out of range, a results file of
another sweep given to --resume).";

/// Parses `key=value` (the key is a dotted scenario path; the value is TOML).
pub fn parse_key_value(s: &str) -> Result<(String, String), String> {
    let (key, value) = s
        .split_once('=')
        .ok_or_else(|| format!("expected KEY=VALUE, got \"{s}\""))?;
    let key = key.trim();
    if key.is_empty() {
        return Err(format!("empty key in \"{s}\""));
    }
    Ok((key.to_owned(), value.trim().to_owned()))
}

/// Seeds a scenario file can hold (a TOML integer is an `i64`).
fn seed_parser() -> clap::builder::RangedU64ValueParser<u64> {
    clap::value_parser!(u64).range(..=i64::MAX as u64)
}

fn parse_planner(s: &str) -> Result<PlannerKind, String> {
    s.parse::<PlannerKind>().map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_value_pairs_split_at_the_first_equals_sign() {
        assert_eq!(parse_key_value("a.b=1"), Ok(("a.b".into(), "1".into())));
        assert_eq!(
            parse_key_value("name=\"x=y\""),
            Ok(("name".into(), "\"x=y\"".into()))
        );
        assert!(parse_key_value("nokey").is_err());
        assert!(parse_key_value("=3").is_err());
    }

    #[test]
    fn realtime_takes_an_optional_factor() {
        let c = Cli::try_parse_from(["skyrelay", "run", "a.toml", "--realtime"]).expect("parses");
        let Command::Run(r) = c.command else {
            panic!("run")
        };
        assert_eq!(r.realtime, Some(None));
        let c = Cli::try_parse_from(["skyrelay", "run", "a.toml", "--realtime=4", "b.toml"])
            .expect("parses");
        let Command::Run(r) = c.command else {
            panic!("run")
        };
        assert_eq!(r.realtime, Some(Some(4.0)));
        assert_eq!(r.scenarios.len(), 2);
        assert!(!r.recording.records());
    }

    #[test]
    fn plan_accepts_the_three_planners_and_refuses_others() {
        let c = Cli::try_parse_from([
            "skyrelay",
            "plan",
            "a.toml",
            "--planner",
            "rrt-star",
            "--repeat",
            "5",
        ])
        .expect("parses");
        let Command::Plan(p) = c.command else {
            panic!("plan")
        };
        assert_eq!(p.planner, Some(PlannerKind::RrtStar));
        assert_eq!(p.repeat, 5);
        assert!(Cli::try_parse_from(["skyrelay", "plan", "a.toml", "--planner", "prm"]).is_err());
        assert!(Cli::try_parse_from(["skyrelay", "plan", "a.toml", "--repeat", "0"]).is_err());
    }
}
