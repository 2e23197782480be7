//! Example: the PD and the MPC position loops side by side on the bundled missions, same
//! seeds, through the core's plain loop.
//!
//! ```text
//! cargo run --release --example controller_compare [-- --seeds N] [--only NAME] [--set K=V]...
//! ```
//!
//! Per scenario and loop, over seeds 1..=N (default 3), means over seeds of: tracking RMSE
//! and largest error (each UAV's `rms_position_error_m` / `max_position_error_m`, averaged
//! and maxed over UAVs), the pickup sag (`peak_z_sag_after_pickup_m` of the UAVs that took
//! the whole weight, maxed), the grip error of the handovers (`grip_error_m`, maxed), the
//! commands beyond the limits (tilt set-points clipped or thrust over the limit, summed over
//! UAVs), `∫‖jerk‖² dt` of the UAVs' motion (each UAV's `jerk_sq_integral_m2_s5`, summed
//! over UAVs; and of it, the share at the software's calls, `jerk_sq_at_software_calls_m2_s5`),
//! and for the MPC its solves, mean iterations and fallbacks; completed runs; and the
//! simulation speed (simulated time over the wall time of `run_plain`, × real time; and over
//! the thread's on-CPU time, read from Linux's `/proc/thread-self/schedstat`, which a shared
//! machine's other jobs do not inflate: `–` where that file is missing).

use std::path::PathBuf;
use std::time::Instant;

use skyrelay::mission::{MissionSummary, OutcomeKind, run_plain};

const SCENARIOS: &[&str] = &[
    "paper-test1",
    "paper-test2",
    "paper-test3",
    "paper-test4",
    "relay",
    "mid-air",
];

#[derive(Default)]
struct Row {
    runs: usize,
    completed: usize,
    rmse: f64,
    max_err: f64,
    sag: f64,
    grip: f64,
    jerk: f64,
    jerk_at_calls: f64,
    beyond: u64,
    solves: u64,
    iterations: u64,
    fallbacks: u64,
    sim_s: f64,
    wall_s: f64,
    cpu_s: Option<f64>,
}

/// The calling thread's time on a CPU so far [s] (Linux; `None` elsewhere).
fn thread_cpu_s() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

impl Row {
    fn add(&mut self, s: &MissionSummary, wall_s: f64, cpu_s: Option<f64>) {
        self.runs += 1;
        self.completed += usize::from(s.outcome == OutcomeKind::Completed);
        let n = s.uavs.len().max(1) as f64;
        self.rmse += s.uavs.iter().map(|u| u.rms_position_error_m).sum::<f64>() / n;
        self.max_err += s
            .uavs
            .iter()
            .map(|u| u.max_position_error_m)
            .fold(0.0, f64::max);
        self.sag += s
            .uavs
            .iter()
            .filter_map(|u| u.peak_z_sag_after_pickup_m)
            .fold(0.0, f64::max);
        self.grip += s
            .handovers
            .iter()
            .filter_map(|h| h.grip_error_m)
            .fold(0.0, f64::max);
        self.jerk += s.uavs.iter().map(|u| u.jerk_sq_integral_m2_s5).sum::<f64>();
        self.jerk_at_calls += s
            .uavs
            .iter()
            .map(|u| u.jerk_sq_at_software_calls_m2_s5)
            .sum::<f64>();
        for u in &s.uavs {
            self.beyond += u.control.beyond_limits;
            self.solves += u.control.loop_figures.solves;
            self.iterations += u.control.loop_figures.iterations;
            self.fallbacks += u.control.loop_figures.fallbacks;
        }
        self.sim_s += s.sim_time_s;
        self.wall_s += wall_s;
        self.cpu_s = match (self.runs, self.cpu_s, cpu_s) {
            (1, _, c) => c,
            (_, Some(a), Some(c)) => Some(a + c),
            _ => None,
        };
    }
}

fn main() -> anyhow::Result<()> {
    let mut seeds = 3u64;
    let mut only: Option<String> = None;
    let mut extra: Vec<(String, String)> = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--seeds" => {
                seeds = args
                    .next()
                    .ok_or_else(|| anyhow::anyhow!("--seeds needs a number"))?
                    .parse()?
            }
            "--only" => only = args.next(),
            "--set" => {
                let pair = args
                    .next()
                    .ok_or_else(|| anyhow::anyhow!("--set needs key=value"))?;
                let (k, v) = pair
                    .split_once('=')
                    .ok_or_else(|| anyhow::anyhow!("--set needs key=value"))?;
                extra.push((k.to_owned(), v.to_owned()));
            }
            other => anyhow::bail!(
                "unknown argument {other} (usage: [--seeds N] [--only NAME] [--set KEY=VALUE]...)"
            ),
        }
    }
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    println!(
        "{:<12} {:<4} {:>5} {:>9} {:>8} {:>8} {:>8} {:>9} {:>6} {:>7} {:>7} {:>6} {:>5} {:>8} {:>8}",
        "scenario",
        "loop",
        "done",
        "RMSE [m]",
        "max [m]",
        "sag [m]",
        "grip [m]",
        "∫‖j‖² dt",
        "calls",
        "beyond",
        "solves",
        "iters",
        "fb",
        "× real",
        "× cpu"
    );
    for name in SCENARIOS
        .iter()
        .filter(|n| only.as_deref().is_none_or(|o| n.starts_with(o)))
    {
        let path = dir.join(format!("{name}.toml"));
        for position in ["pd", "mpc"] {
            let mut row = Row::default();
            for seed in 1..=seeds {
                let seed_text = seed.to_string();
                let mut pairs = vec![("seed", seed_text.as_str()), ("control.position", position)];
                pairs.extend(extra.iter().map(|(k, v)| (k.as_str(), v.as_str())));
                let scenario = skyrelay::scenario::load_with_overrides(&path, &pairs)?;
                let (began, cpu_began) = (Instant::now(), thread_cpu_s());
                let summary = run_plain(&scenario)?;
                let cpu = thread_cpu_s()
                    .zip(cpu_began)
                    .map(|(end, start)| end - start);
                row.add(&summary, began.elapsed().as_secs_f64(), cpu);
            }
            let k = row.runs.max(1) as f64;
            println!(
                "{:<12} {:<4} {:>2}/{:<2} {:>9.4} {:>8.4} {:>8.4} {:>8.4} {:>9.0} {:>5.1}% {:>7} {:>7} {:>6.1} {:>5} {:>8.0} {:>8}",
                name,
                position,
                row.completed,
                row.runs,
                row.rmse / k,
                row.max_err / k,
                row.sag / k,
                row.grip / k,
                row.jerk / k,
                100.0 * row.jerk_at_calls / row.jerk.max(f64::MIN_POSITIVE),
                row.beyond,
                row.solves,
                row.iterations as f64 / row.solves.max(1) as f64,
                row.fallbacks,
                row.sim_s / row.wall_s,
                row.cpu_s
                    .map_or_else(|| "–".to_owned(), |c| format!("{:.0}", row.sim_s / c)),
            );
        }
    }
    Ok(())
}
