//! Example: planning in time (`planner.kind = "sipp"`, issue 33): how long a leg takes to plan,
//! and what the missions planned in time do over many seeds.
//!
//! ```text
//! cargo run --release --example plan_in_time_bench [-- [--plan-seeds S] [--fly-seeds N] [--first-seed F] [--sipp-only]]
//! ```
//!
//! *Planning* (`--plan-seeds S`, default 5): every bundled scenario without transit tasks with `planner.kind =
//! "sipp"`, seeds 1..=S. Each leg is planned in time once more from the departure the
//! mission's plan gave it (`MissionPlanner::plan_leg_in_time`: the roadmap, the
//! safe-interval search, the whole leg's check in time), and that call is timed with the wall
//! clock; the table gives per scene the median and largest time per leg. A receiver's first
//! leg is planned up to 6 times by the departure search in the mission's plan; this times one.
//!
//! *Flying* (`--fly-seeds N`, default 0: off): moving-obstacle and mover-parks on seeds
//! F..F+N−1 (`--first-seed F`, default 1) through the plain loop, each as bundled (space planner) and with `planner.kind =
//! "sipp"`, and three-movers (planned in time as bundled): runs completed, runs with a contact, runs ended by the time limit while a UAV held,
//! holds and replans over all runs, the sync time of the first handover (median, 90th
//! percentile by nearest rank, largest) and the median mission time. `--sipp-only` flies those planned in time only.

use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

use skyrelay::mission::{MissionPlanner, MissionSummary, OutcomeKind, run_plain};

fn main() -> anyhow::Result<()> {
    // Assembly.
    let mut plan_seeds: u64 = 5;
    let mut fly_seeds: u64 = 0;
    let mut first_seed: u64 = 1;
    let mut sipp_only = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut number = || -> anyhow::Result<u64> {
            Ok(args
                .next()
                .ok_or_else(|| anyhow::anyhow!("{a} needs a number"))?
                .parse()?)
        };
        match a.as_str() {
            "--plan-seeds" => plan_seeds = number()?,
            "--fly-seeds" => fly_seeds = number()?,
            "--first-seed" => first_seed = number()?,
            "--sipp-only" => sipp_only = true,
            other => anyhow::bail!("unknown argument {other}"),
        }
    }
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();

    // Simulation: planning.
    if plan_seeds > 0 {
        println!("planning in time, seeds 1..={plan_seeds}, one call per leg [ms]");
        println!(
            "{:<24} {:>5} {:>9} {:>9} {:>9}",
            "scenario", "legs", "median", "max", "failed"
        );
        let mut all_ms: Vec<f64> = Vec::new();
        for file in &files {
            // Planning in time does not plan transit tasks or a team carry yet (the
            // scenario refuses planner.kind = "sipp" with either): those scenes are left
            // out, and said so.
            let own = skyrelay::scenario::load(file)?;
            if (0..own.uavs.len()).any(|i| own.roles.transit(i).is_some()) {
                println!("{:<24} left out: it has transit tasks", own.name);
                continue;
            }
            if !own.roles.teams().is_empty() {
                println!("{:<24} left out: it is a team carry", own.name);
                continue;
            }
            let mut ms: Vec<f64> = Vec::new();
            let mut failed = 0;
            let mut name = String::new();
            for seed in 1..=plan_seeds {
                let seed_text = seed.to_string();
                let setup = skyrelay::scenario::load_with_overrides(
                    file,
                    &[("planner.kind", "sipp"), ("seed", seed_text.as_str())],
                )?;
                name = setup.name.clone();
                let planner = MissionPlanner::new(&setup)?;
                let plans: Vec<_> = planner
                    .legs()
                    .into_iter()
                    .map(|id| planner.plan_leg(id))
                    .collect::<Result<_, _>>()?;
                let speeds = planner.route_split_speeds_m_s(&plans)?;
                let Ok(timed) = planner.finish(plans) else {
                    failed += 1;
                    continue;
                };
                let departures = planner.planned_departures_s(&timed);
                for id in planner.legs() {
                    let speed = speeds[id.uav][id.leg.index()];
                    let depart = departures[id.uav][id.leg.index()];
                    let t0 = Instant::now();
                    let leg = planner.plan_leg_in_time(id, depart, speed);
                    let elapsed = t0.elapsed().as_secs_f64() * 1e3;
                    match leg {
                        Ok(_) => ms.push(elapsed),
                        Err(_) => failed += 1,
                    }
                }
            }
            all_ms.extend(&ms);
            println!(
                "{:<24} {:>5} {:>9.2} {:>9.2} {:>9}",
                name,
                ms.len(),
                median(&mut ms),
                ms.iter().copied().fold(0.0, f64::max),
                failed
            );
        }
        println!(
            "{:<24} {:>5} {:>9.2} {:>9.2}",
            "all",
            all_ms.len(),
            median(&mut all_ms),
            all_ms.iter().copied().fold(0.0, f64::max)
        );
    }

    // Simulation: flying.
    if fly_seeds > 0 {
        let last_seed = first_seed + fly_seeds - 1;
        println!("\nflying, seeds {first_seed}..={last_seed}, plain loop");
        println!(
            "{:<28} {:>5} {:>9} {:>8} {:>14} {:>6} {:>7} {:>11} {:>11} {:>11} {:>11}",
            "scenario",
            "runs",
            "completed",
            "contact",
            "held to limit",
            "holds",
            "replans",
            "median sync",
            "p90 sync",
            "max sync",
            "median time"
        );
        let jobs = std::thread::available_parallelism().map_or(1, |n| n.get());
        // (file, planner override, planned in time)
        for (file, kind, sipp) in [
            ("moving-obstacle", None, false),
            ("moving-obstacle-in-time", None, true),
            ("mover-parks", None, false),
            ("mover-parks", Some("sipp"), true),
            ("three-movers", None, true),
        ] {
            if sipp_only && !sipp {
                continue;
            }
            let path = dir.join(format!("{file}.toml"));
            let overrides: Vec<(&str, &str)> =
                kind.map(|k| ("planner.kind", k)).into_iter().collect();
            let base = skyrelay::scenario::load_with_overrides(&path, &overrides)?;
            let tasks: Mutex<Vec<u64>> = Mutex::new((first_seed..=last_seed).rev().collect());
            let results: Mutex<Vec<MissionSummary>> = Mutex::new(Vec::new());
            let unflown = Mutex::new(0_usize);
            std::thread::scope(|s| {
                for _ in 0..jobs {
                    s.spawn(|| {
                        loop {
                            let Some(seed) = tasks.lock().expect("tasks").pop() else {
                                return;
                            };
                            let mut sc = base.clone();
                            sc.seed = seed;
                            match run_plain(&sc) {
                                Ok(summary) => results.lock().expect("results").push(summary),
                                Err(e) => {
                                    eprintln!("{} seed {seed}: {e}", base.name);
                                    *unflown.lock().expect("unflown") += 1;
                                }
                            }
                        }
                    });
                }
            });
            let results = results.into_inner().expect("results");
            let label = match kind {
                Some(k) => format!("{} ({k})", base.name),
                None => base.name.clone(),
            };
            let count =
                |f: &dyn Fn(&MissionSummary) -> bool| results.iter().filter(|s| f(s)).count();
            let mut syncs: Vec<f64> = results
                .iter()
                .filter_map(|s| s.handovers.first().and_then(|h| h.sync_time_s))
                .collect();
            let mut times: Vec<f64> = results.iter().map(|s| s.sim_time_s).collect();
            println!(
                "{:<28} {:>5} {:>9} {:>8} {:>14} {:>6} {:>7} {:>9.2} s {:>9.2} s {:>9.2} s {:>9.2} s{}",
                label,
                results.len(),
                count(&|s| s.outcome == OutcomeKind::Completed),
                count(&|s| !s.safety.contacts.is_empty()),
                count(&held_to_the_limit),
                results
                    .iter()
                    .map(|s| s.uavs.iter().map(|u| u.holds).sum::<u32>())
                    .sum::<u32>(),
                results
                    .iter()
                    .map(|s| s.uavs.iter().map(|u| u.replans).sum::<u32>())
                    .sum::<u32>(),
                median(&mut syncs),
                quantile(&syncs, 0.9),
                syncs.last().copied().unwrap_or(f64::NAN),
                median(&mut times),
                match *unflown.lock().expect("unflown") {
                    0 => String::new(),
                    n => format!("  ({n} not flown: planning failed)"),
                }
            );
        }
    }
    Ok(())
}

/// A run the time limit ended while a UAV was holding (its cause names a hold).
fn held_to_the_limit(s: &MissionSummary) -> bool {
    let cause = serde_json::to_value(&s.cause).unwrap_or_default();
    cause["kind"] == "time-limit" && has_hold(&cause)
}

fn has_hold(v: &serde_json::Value) -> bool {
    match v {
        serde_json::Value::Object(m) => m
            .iter()
            .any(|(k, x)| (k == "hold" && !x.is_null()) || has_hold(x)),
        serde_json::Value::Array(a) => a.iter().any(has_hold),
        _ => false,
    }
}

/// The `q` quantile of sorted `v` (nearest rank; NaN for none).
fn quantile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let rank = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
    v[rank - 1]
}

/// Median (NaN for none); sorts `v`.
fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}
