//! Example: are the shipped missions safe on every seed, not only on their own?
//!
//! Runs each scenario given (default: every `scenarios/*.toml` meant to complete) on seeds
//! 1..=N through the core's plain loop (the same objects and order as `skyrelay run`), on
//! every core of the machine, and prints per scenario: runs completed, runs with a contact
//! (any UAV–obstacle, UAV–UAV, ground or bounds contact, which fails the run), the deepest
//! contact, the smallest UAV separation, and the seeds that failed with their reasons.
//!
//! ```text
//! cargo run --release --example safety_seeds [-- [--seeds N] [--master-seed M] [--all] [--set KEY=VALUE]... [SCENARIO.toml ...]]
//! ```
//!
//! `--master-seed M` flies N seeds drawn from M (ChaCha8, 32-bit seeds as a user would type
//! them) instead of 1..=N: seeds a user meets, not the ones the suite was tuned on. The same
//! M gives the same seeds.
//!
//! `--set` overrides a scenario key as `skyrelay run --set` does (for example
//! `--set sim.deconflict=false` shows the UAV–UAV contacts that deconfliction prevents);
//! `--all` prints every failed seed's reason, not only the first three.
//!
//! CI runs it with the default 2 seeds per scenario; issue 10's evidence is `--seeds 300`
//! (README, "Safety on every seed").

use std::path::PathBuf;
use std::sync::Mutex;

use skyrelay::mission::{MissionSummary, OutcomeKind, run_plain};

/// Scenarios that are meant to fail (and why), left out of the default list.
const MEANT_TO_FAIL: &[&str] = &["paper-test5"];

fn main() -> anyhow::Result<()> {
    // Assembly.
    let mut seeds: u64 = 2;
    let mut files: Vec<PathBuf> = Vec::new();
    let mut overrides: Vec<(String, String)> = Vec::new();
    let mut show_all = false;
    let mut master_seed: Option<u64> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--seeds" => {
                seeds = args
                    .next()
                    .ok_or_else(|| anyhow::anyhow!("--seeds needs a number"))?
                    .parse()?
            }
            "--set" => {
                let kv = args
                    .next()
                    .ok_or_else(|| anyhow::anyhow!("--set needs KEY=VALUE"))?;
                let (k, v) = kv
                    .split_once('=')
                    .ok_or_else(|| anyhow::anyhow!("--set {kv}: expected KEY=VALUE"))?;
                overrides.push((k.to_owned(), v.to_owned()));
            }
            "--master-seed" => {
                master_seed = Some(
                    args.next()
                        .ok_or_else(|| anyhow::anyhow!("--master-seed needs a number"))?
                        .parse()?,
                )
            }
            "--all" => show_all = true,
            _ => files.push(PathBuf::from(a)),
        }
    }
    if files.is_empty() {
        let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios");
        let mut all: Vec<PathBuf> = std::fs::read_dir(&dir)?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .filter(|p| {
                p.file_stem()
                    .is_some_and(|s| !MEANT_TO_FAIL.iter().any(|m| s == *m))
            })
            .collect();
        all.sort();
        files = all;
    }
    let jobs = std::thread::available_parallelism().map_or(1, |n| n.get());

    let run_seeds: Vec<u64> = match master_seed {
        Some(m) => {
            use rand::{Rng, SeedableRng};
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(m);
            println!("seeds drawn from master seed {m}");
            (0..seeds).map(|_| u64::from(rng.random::<u32>())).collect()
        }
        None => (1..=seeds).collect(),
    };

    // Simulation.
    println!(
        "{:<16} {:>5} {:>9} {:>13} {:>15} {:>16}  failed seeds",
        "scenario", "runs", "completed", "with contact", "deepest [cm]", "min sep [m]"
    );
    for file in &files {
        let pairs: Vec<(&str, &str)> = overrides
            .iter()
            .map(|(k, v)| (k.as_str(), v.as_str()))
            .collect();
        let base = skyrelay::scenario::load_with_overrides(file, &pairs)?;
        let tasks: Mutex<Vec<u64>> = Mutex::new(run_seeds.iter().rev().copied().collect());
        let results: Mutex<Vec<(u64, MissionSummary)>> = Mutex::new(Vec::new());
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
                            Ok(summary) => results.lock().expect("results").push((seed, summary)),
                            Err(e) => eprintln!("{} seed {seed}: {e}", base.name),
                        }
                    }
                });
            }
        });
        let mut results = results.into_inner().expect("results");
        results.sort_by_key(|(seed, _)| *seed);
        let completed = results
            .iter()
            .filter(|(_, s)| s.outcome == OutcomeKind::Completed)
            .count();
        let with_contact = results
            .iter()
            .filter(|(_, s)| !s.safety.contacts.is_empty())
            .count();
        let deepest = results
            .iter()
            .flat_map(|(_, s)| s.safety.contacts.iter().map(|c| c.max_depth_m))
            .fold(0.0_f64, f64::max);
        let min_sep = results
            .iter()
            .filter_map(|(_, s)| s.safety.min_separation_m)
            .fold(f64::INFINITY, f64::min);
        let failed: Vec<String> = results
            .iter()
            .filter(|(_, s)| s.outcome != OutcomeKind::Completed)
            .map(|(seed, _)| seed.to_string())
            .collect();
        println!(
            "{:<16} {:>5} {:>9} {:>13} {:>15.1} {:>16.3}  {}",
            base.name,
            results.len(),
            completed,
            with_contact,
            deepest * 100.0,
            min_sep,
            failed.join(",")
        );
        for (seed, s) in results
            .iter()
            .filter(|(_, s)| s.outcome != OutcomeKind::Completed)
            .take(if show_all { usize::MAX } else { 3 })
        {
            println!("    seed {seed}: {}", s.reason);
        }
    }
    Ok(())
}
