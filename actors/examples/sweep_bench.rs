//! Example: the sweep's throughput with 1 and 2 worker threads, and its peak memory for a
//! small and a large sweep.
//!
//! ```text
//!  sweep_bench (parent) ── spawns itself ──▶ child: one sweep in-process (skyrelay sweep's
//!        │                                    code: validate, worker pool, results file,
//!        │                                    final table and picture), prints runs, wall
//!        ▼                                    seconds and VmHWM from /proc/self/status
//!  throughput: --jobs 1 and --jobs 2 children interleaved, ROUNDS times; ratio of medians
//!  memory:     a SMALL and a LARGE sweep at --jobs 2, peak RSS of each child
//! ```
//!
//! Each child is a fresh process, so its VmHWM is the sweep's own peak. CI runs it with no
//! arguments (about 20 s); the README's figures come from
//! `cargo run --release --example sweep_bench -- --rounds 5 --throughput-runs 60 --small 100 --large 10000`.
//!
//! Options: `--scenario PATH` (default `actors/tests/data/sweep-short.toml`, ~60 ms a run),
//! `--rounds R` (3), `--throughput-runs N` (20), `--small N` (20), `--large N` (200).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use skyrelay_actors::sweep::{self, SweepConfig, report, run, svg};

/// The varied key of every benchmark sweep (so the draws and the bins are exercised).
const VARY: &str = "comms.link.0.latency_s=0..0.3";

#[derive(Debug)]
struct Args {
    scenario: PathBuf,
    rounds: usize,
    throughput_runs: u64,
    small: u64,
    large: u64,
    child: Option<(u64, usize)>,
}

fn parse_args() -> anyhow::Result<Args> {
    let mut a = Args {
        scenario: Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/sweep-short.toml"),
        rounds: 3,
        throughput_runs: 20,
        small: 20,
        large: 200,
        child: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || {
            it.next()
                .ok_or_else(|| anyhow::anyhow!("{flag} needs a value"))
        };
        match flag.as_str() {
            "--scenario" => a.scenario = value()?.into(),
            "--rounds" => a.rounds = value()?.parse()?,
            "--throughput-runs" => a.throughput_runs = value()?.parse()?,
            "--small" => a.small = value()?.parse()?,
            "--large" => a.large = value()?.parse()?,
            "--child" => {
                let runs = value()?.parse()?;
                let jobs = value()?.parse()?;
                a.child = Some((runs, jobs));
            }
            other => anyhow::bail!("unknown argument {other}"),
        }
    }
    Ok(a)
}

/// Peak resident set size of this process [kB] (Linux).
fn vm_hwm_kb() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
}

/// CPU time of this process so far, every thread, user + system [s] (Linux: fields 14 and
/// 15 of /proc/self/stat, in clock ticks of 1/100 s).
fn cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The command name (field 2) may hold spaces; the fields after it follow its ')'.
    let rest = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| fields.get(i)?.parse::<f64>().ok();
    // rest starts at field 3, so field 14 is index 11.
    Some((ticks(11)? + ticks(12)?) / 100.0)
}

/// The child: one sweep as `skyrelay sweep` runs it, then its table and picture.
fn child(scenario: &Path, runs: u64, jobs: usize) -> anyhow::Result<()> {
    let dir = std::env::temp_dir();
    let out = dir.join(format!("sweep_bench-{}.jsonl", std::process::id()));
    let _ = std::fs::remove_file(&out);
    let mut cfg = SweepConfig::new(
        scenario,
        runs,
        Some(jobs),
        &[VARY.to_owned()],
        &[],
        None,
        &out,
        false,
    )?;
    cfg.progress = false;
    let (t0, cpu0) = (Instant::now(), cpu_s().unwrap_or(0.0));
    let done = sweep::execute(&cfg, &run::actor_run)?;
    let wall_s = t0.elapsed().as_secs_f64();
    let cpu = cpu_s().unwrap_or(0.0) - cpu0;
    // The peak of the runs alone, before the table reads the file back.
    let runs_hwm_kb = vm_hwm_kb().unwrap_or(0);
    let table = report::table_of_files(&[&out], 5)?;
    let svg_text = svg::render(&table)?;
    let bytes = std::fs::metadata(&out).map_or(0, |m| m.len());
    let _ = std::fs::remove_file(&out);
    println!(
        "runs={} wall_s={wall_s:.4} cpu_s={cpu:.2} runs_vmhwm_kb={runs_hwm_kb} vmhwm_kb={} \
         completed={} results_bytes={bytes} svg_bytes={}",
        done.ran,
        vm_hwm_kb().unwrap_or(0),
        table.overall.completed,
        svg_text.len()
    );
    Ok(())
}

#[derive(Debug, Clone, Copy)]
struct ChildRun {
    runs: u64,
    wall_s: f64,
    cpu_s: f64,
    vmhwm_kb: u64,
}

fn spawn(scenario: &Path, runs: u64, jobs: usize) -> anyhow::Result<ChildRun> {
    let exe = std::env::current_exe()?;
    let o = Command::new(exe)
        .arg("--scenario")
        .arg(scenario)
        .args(["--child", &runs.to_string(), &jobs.to_string()])
        .output()?;
    let text = String::from_utf8_lossy(&o.stdout);
    if !o.status.success() {
        anyhow::bail!(
            "child failed: {}{}",
            text,
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let field = |name: &str| -> anyhow::Result<f64> {
        text.split_whitespace()
            .find_map(|w| w.strip_prefix(name))
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| anyhow::anyhow!("no {name} in {text}"))
    };
    Ok(ChildRun {
        runs: field("runs=")? as u64,
        wall_s: field("wall_s=")?,
        cpu_s: field("cpu_s=")?,
        vmhwm_kb: field("vmhwm_kb=")? as u64,
    })
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> anyhow::Result<()> {
    let args = parse_args()?;
    if let Some((runs, jobs)) = args.child {
        return child(&args.scenario, runs, jobs);
    }
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    println!(
        "sweep_bench: {} (vary {VARY}), {cores} cores",
        args.scenario.display()
    );

    // Throughput: --jobs 1 and --jobs 2 interleaved, so both see the same machine.
    // The CPU time per run says whether a second thread costs work (contention) or only
    // waits for a core another process holds.
    let (mut one, mut two) = (Vec::new(), Vec::new());
    let (mut cpu_one, mut cpu_two) = (Vec::new(), Vec::new());
    for round in 0..args.rounds {
        for (jobs, list, cpu) in [
            (1usize, &mut one, &mut cpu_one),
            (2, &mut two, &mut cpu_two),
        ] {
            let c = spawn(&args.scenario, args.throughput_runs, jobs)?;
            let rate = c.runs as f64 / c.wall_s;
            let cpu_ms = 1e3 * c.cpu_s / c.runs as f64;
            println!(
                "  round {round}: --jobs {jobs}: {} runs in {:.2} s = {rate:.1} runs/s, \
                 {cpu_ms:.0} ms CPU per run",
                c.runs, c.wall_s
            );
            list.push(rate);
            cpu.push(cpu_ms);
        }
    }
    let (r1, r2) = (median(one), median(two));
    println!(
        "throughput ({} runs per sweep, median of {} interleaved rounds): --jobs 1 {r1:.1} runs/s, \
         --jobs 2 {r2:.1} runs/s, ratio {:.2}x (target >= 1.85x on 2 cores); CPU per run \
         {:.0} ms / {:.0} ms",
        args.throughput_runs,
        args.rounds,
        r2 / r1,
        median(cpu_one),
        median(cpu_two)
    );

    // Memory: peak RSS of a small and a large sweep, each in its own process.
    let small = spawn(&args.scenario, args.small, 2)?;
    let large = spawn(&args.scenario, args.large, 2)?;
    let growth = large.vmhwm_kb as f64 / small.vmhwm_kb as f64 - 1.0;
    println!(
        "peak memory (--jobs 2): {} runs {:.1} MB, {} runs {:.1} MB ({:+.1} %; target within 10 %); \
         the large sweep ran at {:.1} runs/s",
        small.runs,
        small.vmhwm_kb as f64 / 1024.0,
        large.runs,
        large.vmhwm_kb as f64 / 1024.0,
        100.0 * growth,
        large.runs as f64 / large.wall_s
    );
    assert!(
        small.runs == args.small && large.runs == args.large,
        "every run ran"
    );
    Ok(())
}
