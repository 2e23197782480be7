//! The commands behind the [`cli`](crate::cli) arguments: `run`, `check`, `plan`.

use std::io::Write as _;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context as _;
use skyrelay::frames::ned_to_enu;
use skyrelay::mission::{LegId, MissionPlanner, MissionSetup, MissionSummary, OutcomeKind};

use crate::cli::{
    CheckArgs, Cli, Command, PlanArgs, RecordingArgs, RunArgs, SweepArgs, SweepReportArgs,
};
use crate::clock::Pacing;
use crate::driver::RunOptions;
pub use crate::launch::{is_mission_failure, load_setup, load_setup_text, run_blocking, runtime};
use crate::logging::SimClock;
use crate::recorder::RecordSink;
use crate::report::{self, PlanLegRow, PlanPass};

/// Runs the command of a parsed command line (`skyrelay`'s `main`).
pub fn dispatch(cli: &Cli) -> anyhow::Result<ExitCode> {
    match &cli.command {
        Command::Run(args) => {
            let clock = SimClock::new();
            crate::logging::init_logging(args.recording.log_format, clock.clone())?;
            run(args, Some(clock))
        }
        Command::Check(args) => check(args),
        Command::Plan(args) => plan(args),
        // No tracing subscriber: J runs' stories interleaved on stderr would help nobody (a
        // line's command replays one run with its story).
        Command::Sweep(args) => sweep(args),
        Command::SweepReport(args) => sweep_report(args),
    }
}

/// Exit code: the mission completed (or the check/plan succeeded).
pub const EXIT_OK: u8 = 0;
/// Exit code: a mission failed (or a leg could not be planned).
pub const EXIT_FAILED: u8 = 1;
/// Exit code: bad input or any other error.
pub const EXIT_ERROR: u8 = 2;

/// Whether `e` comes from writing to a closed pipe (`skyrelay plan … | head`).
pub fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// Checks that `path`, given to `option`, can be written, before anything runs (a mission
/// that flies for minutes must not fail at the end for a typo in its output's directory):
/// not a directory, in a directory that exists, where a file can be made or this one
/// opened for writing. Nothing is left behind: a probe file made here is removed at once,
/// an existing file is opened without truncating.
pub fn check_output(option: &str, path: &Path) -> anyhow::Result<()> {
    let shown = path.display();
    if path.as_os_str().is_empty() {
        anyhow::bail!("{option}: the path is empty");
    }
    if path.is_dir() {
        anyhow::bail!("{option} {shown}: is a directory, not a file");
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        if dir.exists() {
            anyhow::bail!("{option} {shown}: {} is not a directory", dir.display());
        }
        anyhow::bail!(
            "{option} {shown}: the directory {} does not exist",
            dir.display()
        );
    }
    if path.exists() {
        std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .with_context(|| format!("{option} {shown}: the file cannot be written"))?;
    } else {
        std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
            .with_context(|| {
                format!(
                    "{option} {shown}: a file cannot be made in {}",
                    dir.display()
                )
            })?;
        std::fs::remove_file(path)
            .with_context(|| format!("{option} {shown}: removing the probe file"))?;
    }
    Ok(())
}

/// `skyrelay run`.
pub fn run(args: &RunArgs, sim_clock: Option<SimClock>) -> anyhow::Result<ExitCode> {
    // The outputs first: nothing is loaded, planned or flown for a run that cannot write them.
    if let Some(target) = args.json.as_deref().filter(|t| *t != "-") {
        check_output("--json", Path::new(target))?;
    }
    if let Some(save) = &args.recording.save {
        check_output("--save", save)?;
    }
    let sink = record_sink(&args.recording)?;
    if sink.is_enabled() && args.scenarios.len() > 1 {
        anyhow::bail!(
            "--save/--spawn/--connect record one scenario; {} were given",
            args.scenarios.len()
        );
    }
    let pacing = match args.realtime {
        None => Pacing::AsFastAsPossible,
        Some(factor) => Pacing::realtime(factor).map_err(anyhow::Error::msg)?,
    };
    // Validate every file first: a typo in the fifth file should not cost four runs.
    let mut setups = Vec::with_capacity(args.scenarios.len());
    for path in &args.scenarios {
        setups.push(load_setup(path, args.seed, &args.overrides)?);
    }
    let json_to_stdout = args.json.as_deref() == Some("-");
    // With `--json -`, stdout is only JSON; the tables go to stderr.
    let mut out: Box<dyn std::io::Write> = if json_to_stdout {
        Box::new(std::io::stderr())
    } else {
        Box::new(std::io::stdout())
    };
    let options = RunOptions {
        pacing,
        record_frames: false,
        sim_clock,
        sink,
        record_tree: args.recording.record_tree,
        open_on: args.recording.open_on,
        tick_digests: false,
        untimed: false,
    };
    let mut summaries: Vec<MissionSummary> = Vec::with_capacity(setups.len());
    // Missions that could not be planned or flown (exit code 1; no summary to show).
    let mut unflown = 0usize;
    for setup in &setups {
        writeln!(out, "scenario {}: seed {}", setup.name, setup.seed)?;
        let run = match run_blocking(setup, args.runtime, &options)
            .with_context(|| format!("running {}", setup.name))
        {
            Ok(run) => run,
            Err(e) if is_mission_failure(&e) => {
                unflown += 1;
                writeln!(out, "  outcome: failed: {e:#}")?;
                continue;
            }
            Err(e) => return Err(e),
        };
        warn_about_recording(&options.sink, &run.log);
        if setups.len() == 1 {
            report::print_summary(&mut out, &run.summary)?;
        } else {
            writeln!(
                out,
                "  {}: {}",
                report::outcome_name(run.summary.outcome),
                run.summary.reason
            )?;
        }
        summaries.push(run.summary);
    }
    if summaries.len() > 1 {
        writeln!(out)?;
        report::print_comparison(&mut out, &summaries)?;
    }
    if let Some(target) = &args.json {
        let text = if summaries.len() == 1 && setups.len() == 1 {
            serde_json::to_string_pretty(&summaries[0])?
        } else {
            serde_json::to_string_pretty(&summaries)?
        };
        write_json(target, &text)?;
    }
    let all_completed = unflown == 0
        && summaries
            .iter()
            .all(|s| s.outcome == OutcomeKind::Completed);
    Ok(ExitCode::from(if all_completed {
        EXIT_OK
    } else {
        EXIT_FAILED
    }))
}

/// The recording destination of the flags: `--save`, a live viewer (`--spawn` or
/// `--connect`, not both), or a live viewer and a file.
pub fn record_sink(args: &RecordingArgs) -> anyhow::Result<RecordSink> {
    if args.spawn && args.connect.is_some() {
        anyhow::bail!("give only one of --spawn, --connect (either may go with --save)");
    }
    let save = args.save.clone();
    let sink = match (args.spawn, &args.connect) {
        (true, _) => RecordSink::Spawn { save },
        (false, Some(url)) => RecordSink::Connect {
            url: url
                .clone()
                .unwrap_or_else(|| crate::recorder::DEFAULT_CONNECT_URL.to_owned()),
            save,
        },
        (false, None) => match save {
            Some(path) => RecordSink::Save(path),
            None => RecordSink::None,
        },
    };
    if args.record_tree && !sink.is_enabled() {
        anyhow::bail!("--record-tree needs a recording: add --save FILE.rrd, --spawn or --connect");
    }
    Ok(sink)
}

/// Warns (stderr) about what a run's recording lost: never an error, the summary stands.
pub fn warn_about_recording(sink: &RecordSink, log: &crate::recorder::RecorderLog) {
    let file = sink
        .file()
        .map(|p| format!("; {} is complete", p.display()));
    if let Some(t) = log.viewer_lost_after_s {
        eprintln!(
            "warning: the Rerun viewer went away during the run: the live view has no data after \
             about t = {t:.1} s{} (the summary below is complete)",
            file.clone().unwrap_or_default()
        );
    }
    if let Some(e) = &log.recording_error {
        eprintln!("warning: the Rerun recording is incomplete ({e}); the summary is not affected");
    }
}

fn write_json(target: &str, text: &str) -> anyhow::Result<()> {
    if target == "-" {
        writeln!(std::io::stdout(), "{text}")?;
    } else {
        std::fs::write(target, format!("{text}\n")).with_context(|| format!("writing {target}"))?;
    }
    Ok(())
}

/// How a scenario file spells an enum value (its serde name, e.g. `mid-air`).
fn spelling(value: &impl serde::Serialize) -> String {
    match serde_json::to_value(value) {
        Ok(serde_json::Value::String(s)) => s,
        other => format!("{other:?}"),
    }
}

/// `skyrelay check`.
pub fn check(args: &CheckArgs) -> anyhow::Result<ExitCode> {
    let mut bad = 0usize;
    for path in &args.scenarios {
        let mut out = std::io::stdout();
        match load_setup(path, None, &args.overrides) {
            Ok(s) => {
                let transits = s.uavs.len() - s.roles.carrying_order().len();
                let tasks = match (s.roles.carries_payload(), transits) {
                    (true, 0) => String::new(),
                    (true, n) => format!(", {n} on a transit"),
                    (false, _) => ", every one on a transit, no payload".to_owned(),
                };
                writeln!(
                    out,
                    "ok      {}  ({}, seed {}, {} UAVs{tasks}, {} handover, {})",
                    path.display(),
                    s.name,
                    s.seed,
                    s.uavs.len(),
                    spelling(&s.handover.mode),
                    spelling(&s.handover.protocol)
                )?
            }
            Err(e) => {
                bad += 1;
                writeln!(out, "invalid {e:#}")?;
            }
        }
    }
    Ok(ExitCode::from(if bad == 0 { EXIT_OK } else { EXIT_ERROR }))
}

fn point_names(setup: &MissionSetup, id: LegId) -> (String, String) {
    setup.roles.leg_ends(id.uav, id.leg)
}

/// One planning pass; the second value is why the legs' trajectories could not be built
/// (every leg planned, but the mission still cannot be flown).
fn plan_pass(setup: &MissionSetup) -> anyhow::Result<(PlanPass, Option<String>)> {
    let planner = MissionPlanner::new(setup)?;
    let mut legs = Vec::new();
    let mut plans = Vec::new();
    let t_all = Instant::now();
    for id in planner.legs() {
        let (from_p, to_p) = planner.endpoints(id);
        let (from, to) = point_names(setup, id);
        let t0 = Instant::now();
        let result = planner.plan_leg(id);
        let time_ms = t0.elapsed().as_secs_f64() * 1e3;
        let mut row = PlanLegRow {
            uav: setup.uavs[id.uav].name.clone(),
            leg: id.leg.index(),
            from,
            to,
            from_enu: ned_to_enu(from_p).to_array(),
            to_enu: ned_to_enu(to_p).to_array(),
            ok: result.is_ok(),
            error: None,
            iterations: None,
            nodes: None,
            time_ms,
            length_m: None,
            duration_s: None,
        };
        match result {
            Ok(p) => {
                row.iterations = Some(p.iterations);
                row.nodes = Some(p.nodes);
                row.length_m = Some(p.length_m);
                plans.push(p);
            }
            Err(e) => row.error = Some(e.to_string()),
        }
        legs.push(row);
    }
    let total_ms = t_all.elapsed().as_secs_f64() * 1e3;
    let mut unflyable = None;
    if plans.len() == legs.len() {
        // Trajectory durations need every leg (the route's time is split over all three).
        match planner.finish(plans) {
            Ok(mission) => {
                for (row, lt) in legs.iter_mut().zip(mission.legs.iter().flatten()) {
                    row.duration_s = Some(lt.duration_s());
                }
            }
            Err(e) => unflyable = Some(e.to_string()),
        }
    }
    let pass = PlanPass {
        seed: setup.seed,
        legs,
        total_ms,
    };
    Ok((pass, unflyable))
}

/// `skyrelay plan`.
pub fn plan(args: &PlanArgs) -> anyhow::Result<ExitCode> {
    let mut setup = load_setup(&args.scenario, args.seed, &args.overrides)?;
    if let Some(kind) = args.planner {
        setup.planner.kind = kind;
    }
    let first_seed = setup.seed;
    let mut passes = Vec::with_capacity(args.repeat as usize);
    let mut unflyable = Vec::new();
    for r in 0..u64::from(args.repeat) {
        setup.seed = first_seed.wrapping_add(r);
        let (pass, why) = plan_pass(&setup)?;
        if let Some(why) = why {
            unflyable.push(format!("seed {}: {why}", pass.seed));
        }
        passes.push(pass);
    }
    let all_ok = unflyable.is_empty() && passes.iter().all(|p| p.legs.iter().all(|l| l.ok));
    for why in &unflyable {
        eprintln!("cannot be flown: {why}");
    }
    if args.json {
        writeln!(
            std::io::stdout(),
            "{}",
            serde_json::to_string_pretty(&report::plan_json(
                &setup.name,
                first_seed,
                setup.planner.kind,
                &passes
            ))?
        )?;
    } else {
        let mut out = std::io::stdout();
        writeln!(
            out,
            "scenario {}: seed {}, planner {}",
            setup.name, first_seed, setup.planner.kind
        )?;
        report::print_plan(&mut out, setup.planner.kind, &passes)?;
    }
    Ok(ExitCode::from(if all_ok { EXIT_OK } else { EXIT_FAILED }))
}

/// `skyrelay sweep`.
pub fn sweep(args: &SweepArgs) -> anyhow::Result<ExitCode> {
    let svg = args
        .svg
        .clone()
        .unwrap_or_else(|| args.out.with_extension("svg"));
    // Both outputs before the first run: the picture is drawn only after the last one.
    check_output("--out", &args.out)?;
    check_output(
        if args.svg.is_some() {
            "--svg"
        } else {
            "--svg (default: --out with .svg)"
        },
        &svg,
    )?;
    let config = crate::sweep::SweepConfig::new(
        &args.scenario,
        args.runs,
        args.jobs.map(|j| j as usize),
        &args.vary,
        &args.overrides,
        args.shard.as_deref(),
        &args.out,
        args.resume,
    )?;
    crate::sweep::execute(&config, &crate::sweep::run::actor_run)?;
    report_sweep(
        std::slice::from_ref(&args.out),
        args.json,
        Some(&svg),
        args.bins,
    )
}

/// `skyrelay sweep-report`.
pub fn sweep_report(args: &SweepReportArgs) -> anyhow::Result<ExitCode> {
    if let Some(svg) = &args.svg {
        check_output("--svg", svg)?;
    }
    report_sweep(&args.files, args.json, args.svg.as_deref(), args.bins)
}

/// Prints the table of `files` (text or JSON), draws the picture; exit code 1 if a run
/// panicked or ended in an error.
fn report_sweep(
    files: &[std::path::PathBuf],
    json: bool,
    svg: Option<&Path>,
    bins: u16,
) -> anyhow::Result<ExitCode> {
    use crate::sweep::report;
    let table = report::table_of_files(files, usize::from(bins))?;
    let mut out = std::io::stdout();
    if json {
        writeln!(out, "{}", serde_json::to_string_pretty(&table)?)?;
    } else {
        report::print(&mut out, &table)?;
    }
    if let Some(path) = svg {
        crate::sweep::svg::write(&table, path)?;
        if !json {
            writeln!(out, "picture: {}", path.display())?;
        }
    }
    let broken = table.overall.outcomes["panicked"] + table.overall.outcomes["error"];
    Ok(ExitCode::from(if broken == 0 {
        EXIT_OK
    } else {
        EXIT_FAILED
    }))
}
