//! Example: the MPC position loop under faults (issue 32's sweep) — does a command ever
//! leave the limits, does a figure turn NaN, how often does the solver fall back, and how
//! does its completion compare with the PD's on the very same draws?
//!
//! ```text
//! cargo run --release --example mpc_fault_sweep [-- --runs N] [--position mpc|pd|both]
//!                                               [--show K] [--jobs J] [--set K=V]...
//! ```
//!
//! N runs (default 40; the README's figures are `--runs 1000 --position both`) of
//! paper-test1, each with its own faults drawn from its index ([`draw::overrides`]: gusts,
//! sensor noise, a thrust loss, radio latency, loss and a blackout), through the core's plain
//! loop on J threads (default: every core). `--position pd` flies the identical draws with
//! the report's PD instead of the MPC (every other key the same, the 20 rad/s filter
//! included); `both` flies each draw with both loops. Printed per loop: runs completed with
//! the 95 % Wilson interval, the commands beyond the limits (tilt set-points clipped or
//! thrust over `max_thrust_n`, summed over UAVs and runs), runs with a non-finite figure (a
//! UAV's RMSE or largest error), the MPC's solves, iterations and fallbacks; the failed runs
//! by cause (the summary's `cause`: a contact with what, by whom; the payload falling; the
//! time limit and where the mission was stuck; a divergence); with `both`, the draws one
//! loop completes and the other fails, the first K (default 3) of each with their reasons,
//! thrust losses and the command that repeats one. `tests/mpc.rs` flies the first 40 of the
//! same draws with the MPC and asserts them. `--set KEY=VALUE` (repeatable) overrides a
//! scenario key on every run after the draw's own (e.g. `control.mpc.disturbance_gain=0.1`).

mod draw;

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Mutex;

use skyrelay::mission::summary::Cause;
use skyrelay::mission::{MissionSummary, OutcomeKind, run_plain};

/// The position loops a sweep flies.
const LOOPS: [&str; 2] = ["mpc", "pd"];

/// The 95 % Wilson score interval of `k` successes in `n` trials.
fn wilson95(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (z, n, p) = (1.959_963_984_540_054, n as f64, k as f64 / n as f64);
    let denom = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / denom;
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// A failed run's cause as a class: what the first contact touched (and who), the payload
/// falling, the time limit (where it was stuck), a divergence.
fn cause_class(cause: &Cause) -> String {
    match cause {
        Cause::Contact { first, .. } => match first.kind {
            "bounds" | "ground" => format!("contact: {} with the {}", first.uav, first.kind),
            "uav" => format!("contact: {} and {} (separation)", first.uav, first.with),
            kind => format!("contact: {} with {kind} {}", first.uav, first.with),
        },
        Cause::PayloadFell { fall } => match fall {
            Some(f) => format!("payload fell (let go by {})", f.giver),
            None => "payload fell (no release)".to_owned(),
        },
        Cause::TimeLimit { stuck, .. } => {
            let kind = serde_json::to_value(stuck)
                .ok()
                .and_then(|v| v.get("kind").and_then(|k| k.as_str().map(str::to_owned)))
                .unwrap_or_else(|| "?".to_owned());
            format!("time limit ({kind})")
        }
        Cause::Diverged { uav, .. } => format!("diverged: {uav}"),
        Cause::Delivered { .. } => "delivered".to_owned(),
        Cause::TasksDone { .. } => "tasks done".to_owned(),
        Cause::TeamTooClose { .. } => "team members too close".to_owned(),
        Cause::TeamShortOfShare { member, .. } => format!("team: {member} short of its share"),
        Cause::Stopped => "stopped".to_owned(),
    }
}

/// The drawn thrust loss of run `i`, as the `faults` value says it.
fn thrust_loss(i: usize) -> String {
    let set = draw::overrides(i);
    let faults = set
        .iter()
        .find(|(k, _)| k == "faults")
        .map_or("", |(_, v)| v.as_str());
    faults
        .split("{ kind = ")
        .find(|f| f.starts_with("\"thrust-loss\""))
        .map_or_else(String::new, |f| {
            f.trim_end_matches([' ', ',', '}', ']']).to_owned()
        })
}

/// The `--set` pairs of run `i` flown by `position`, then the user's own `extra`.
fn pairs_of(i: usize, position: &str, extra: &[(String, String)]) -> Vec<(String, String)> {
    let mut set = draw::overrides(i);
    for (k, v) in &mut set {
        if k == "control.position" {
            *v = position.to_owned();
        }
    }
    set.extend(extra.iter().cloned());
    set
}

fn main() -> anyhow::Result<()> {
    // Assembly.
    let usage = "usage: [--runs N] [--position mpc|pd|both] [--show K] [--jobs J] [--set K=V]...";
    let mut extra: Vec<(String, String)> = Vec::new();
    let (mut runs, mut show) = (40usize, 3usize);
    let mut loops: Vec<&str> = vec!["mpc"];
    let mut jobs = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut args = std::env::args().skip(1);
    let number = |args: &mut dyn Iterator<Item = String>, flag: &str| {
        args.next()
            .ok_or_else(|| anyhow::anyhow!("{flag} needs a number ({usage})"))?
            .parse::<usize>()
            .map_err(|e| anyhow::anyhow!("{flag}: {e} ({usage})"))
    };
    while let Some(a) = args.next() {
        match a.as_str() {
            "--runs" => runs = number(&mut args, "--runs")?,
            "--show" => show = number(&mut args, "--show")?,
            "--jobs" => jobs = number(&mut args, "--jobs")?.max(1),
            "--position" => {
                loops = match args.next().as_deref() {
                    Some("mpc") => vec!["mpc"],
                    Some("pd") => vec!["pd"],
                    Some("both") => LOOPS.to_vec(),
                    other => anyhow::bail!("--position {other:?}: mpc, pd or both ({usage})"),
                }
            }
            "--set" => {
                let pair = args
                    .next()
                    .ok_or_else(|| anyhow::anyhow!("--set needs KEY=VALUE ({usage})"))?;
                let (k, v) = pair
                    .split_once('=')
                    .ok_or_else(|| anyhow::anyhow!("--set {pair}: needs KEY=VALUE ({usage})"))?;
                extra.push((k.to_owned(), v.to_owned()));
            }
            other => anyhow::bail!("unknown argument {other} ({usage})"),
        }
    }
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(format!("{}.toml", draw::SCENARIO));

    // Simulation: the draws interleaved, each with every loop asked for.
    let tasks: Mutex<Vec<(usize, &str)>> = Mutex::new(
        (0..runs)
            .flat_map(|i| loops.iter().map(move |&l| (i, l)))
            .rev()
            .collect(),
    );
    let results: Mutex<Vec<(usize, &str, MissionSummary)>> = Mutex::new(Vec::new());
    let failure: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    std::thread::scope(|s| {
        for _ in 0..jobs {
            s.spawn(|| {
                loop {
                    let Some((i, position)) = tasks.lock().expect("tasks").pop() else {
                        break;
                    };
                    let set = pairs_of(i, position, &extra);
                    let pairs: Vec<(&str, &str)> =
                        set.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
                    let run = skyrelay::scenario::load_with_overrides(&path, &pairs)
                        .map_err(anyhow::Error::from)
                        .and_then(|sc| run_plain(&sc).map_err(anyhow::Error::from));
                    match run {
                        Ok(summary) => results
                            .lock()
                            .expect("results")
                            .push((i, position, summary)),
                        Err(e) => {
                            *failure.lock().expect("failure") =
                                Some(e.context(format!("run {i} ({position})")))
                        }
                    }
                }
            });
        }
    });
    if let Some(e) = failure.into_inner().expect("failure") {
        return Err(e);
    }
    let mut results = results.into_inner().expect("results");
    results.sort_by_key(|(i, l, _)| (*i, *l));

    // Figures.
    for &position in &loops {
        report_loop(&results, position, runs);
    }
    if loops.len() == 2 {
        let by_draw: BTreeMap<usize, [bool; 2]> = (0..runs)
            .map(|i| {
                let done = |l: &str| {
                    results
                        .iter()
                        .any(|(j, p, s)| *j == i && *p == l && s.outcome == OutcomeKind::Completed)
                };
                (i, [done("mpc"), done("pd")])
            })
            .collect();
        let count = |want: [bool; 2]| by_draw.values().filter(|d| **d == want).count();
        println!(
            "\nsame draws: both complete {}, MPC only {}, PD only {}, neither {}",
            count([true, true]),
            count([true, false]),
            count([false, true]),
            count([false, false])
        );
        for (label, want, failing) in [
            (
                "completed by the PD, failed by the MPC",
                [false, true],
                "mpc",
            ),
            (
                "completed by the MPC, failed by the PD",
                [true, false],
                "pd",
            ),
        ] {
            println!("{label} (first {show}):");
            for (i, _) in by_draw.iter().filter(|(_, d)| **d == want).take(show) {
                show_failure(&results, *i, failing, &extra);
            }
        }
    } else {
        println!("failed runs (first {show}):");
        for (i, _, _) in results
            .iter()
            .filter(|(_, _, s)| s.outcome != OutcomeKind::Completed)
            .take(show)
        {
            show_failure(&results, *i, loops[0], &extra);
        }
    }
    Ok(())
}

/// One loop's lines: completion with its interval, the limits, the solver, the causes.
fn report_loop(results: &[(usize, &str, MissionSummary)], position: &str, runs: usize) {
    let mine: Vec<&MissionSummary> = results
        .iter()
        .filter(|(_, l, _)| *l == position)
        .map(|(_, _, s)| s)
        .collect();
    let completed = mine
        .iter()
        .filter(|s| s.outcome == OutcomeKind::Completed)
        .count();
    let (mut beyond, mut solves, mut iterations, mut fallbacks, mut max_iterations) =
        (0u64, 0u64, 0u64, 0u64, 0u32);
    let mut non_finite_runs = 0;
    let mut causes: BTreeMap<String, usize> = BTreeMap::new();
    for s in &mine {
        let mut finite = true;
        for u in &s.uavs {
            let f = u.control.loop_figures;
            beyond += u.control.beyond_limits;
            solves += f.solves;
            iterations += f.iterations;
            fallbacks += f.fallbacks;
            max_iterations = max_iterations.max(f.max_iterations);
            finite &= u.rms_position_error_m.is_finite() && u.max_position_error_m.is_finite();
        }
        non_finite_runs += usize::from(!finite);
        if s.outcome != OutcomeKind::Completed {
            *causes.entry(cause_class(&s.cause)).or_default() += 1;
        }
    }
    let (lo, hi) = wilson95(completed, mine.len());
    println!(
        "\n{} of {runs} runs of {} with the {} and drawn faults: {completed} completed ({:.1} %, 95 % interval {:.1}–{:.1} %)",
        mine.len(),
        draw::SCENARIO,
        position.to_uppercase(),
        100.0 * completed as f64 / mine.len().max(1) as f64,
        100.0 * lo,
        100.0 * hi
    );
    println!(
        "commands beyond the limits: {beyond}; runs with a non-finite figure: {non_finite_runs}"
    );
    if solves > 0 {
        println!(
            "MPC solves {solves}, {:.2} iterations on average (max {max_iterations}), fallbacks {fallbacks} ({:.4} % of the solves)",
            iterations as f64 / solves as f64,
            100.0 * fallbacks as f64 / solves as f64
        );
    }
    let mut causes: Vec<(String, usize)> = causes.into_iter().collect();
    causes.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
    println!("failed runs by cause:");
    for (cause, n) in causes {
        println!("  {n:>4}  {cause}");
    }
}

/// Run `i` flown by `position`: its reason, thrust loss and the command that repeats it.
fn show_failure(
    results: &[(usize, &str, MissionSummary)],
    i: usize,
    position: &str,
    extra: &[(String, String)],
) {
    let Some((_, _, s)) = results.iter().find(|(j, p, _)| *j == i && *p == position) else {
        return;
    };
    println!(
        "  run {i} ({position}, {}): {}",
        cause_class(&s.cause),
        s.reason
    );
    println!("    thrust loss: {}", thrust_loss(i));
    let args: Vec<String> = pairs_of(i, position, extra)
        .iter()
        .map(|(k, v)| format!("--set '{k}={v}'"))
        .collect();
    println!(
        "    skyrelay run scenarios/{}.toml {}",
        draw::SCENARIO,
        args.join(" ")
    );
}
