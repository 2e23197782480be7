//! Example: the cost of recording a real run.
//!
//! ```text
//! paper-test1 ──actors──▶ summary                       (no recording)
//! paper-test1 ──actors──▶ summary + RecorderActor ──▶ .rrd (`skyrelay run --save`)
//! ```
//!
//! Runs `scenarios/paper-test1.toml` through the actor runtime (as `skyrelay run` does: planning,
//! the tick loop, the recorder's final flush; the default 50 Hz recording on the default
//! 50 ms lockstep, then on a 10 ms one) without a recording and with
//! one saved to a temporary `.rrd` file, alternating, best of `REPEATS` each; prints both wall
//! times, their ratio, the median of each round's ratio (recorded over plain, back to back) and
//! the file size, then removes the file. Issue 16's targets: at most
//! 1.5× the run without recording, file below 20 MB. The two runs must give the same summary.
//!
//! ```text
//! cargo run --release --example record_bench [-- SCENARIO.toml [REPEATS]]
//! ```

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context as _;
use skyrelay_actors::cli::RuntimeFlavor;
use skyrelay_actors::commands::{load_setup, runtime};
use skyrelay_actors::recorder::RecordSink;
use skyrelay_actors::{RunOptions, run_mission};

/// A temporary file, removed on drop (also when the example fails half-way).
struct TempFile(PathBuf);

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

fn main() -> anyhow::Result<()> {
    // Assembly.
    let mut args = std::env::args().skip(1);
    let path = args.next().map(PathBuf::from).unwrap_or_else(|| {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenarios/paper-test1.toml")
    });
    let repeats: usize = args.next().map(|s| s.parse()).transpose()?.unwrap_or(3);
    anyhow::ensure!(repeats >= 1, "REPEATS must be at least 1");
    // The default (50 Hz: two or three samples per 50 ms tick, sent in one message) and the
    // same recording on a 10 ms tick (a frame message every other tick).
    let configs = [
        Vec::new(),
        vec![("sim.lockstep_s".to_string(), "0.01".to_string())],
    ];
    for config in &configs {
        let setup = load_setup(&path, None, config)?;
        measure(&setup, repeats)?;
    }
    Ok(())
}

/// Best of `repeats` runs without and with a saved recording, alternating; prints the figures.
fn measure(setup: &skyrelay::mission::MissionSetup, repeats: usize) -> anyhow::Result<()> {
    let file = TempFile(
        std::env::temp_dir().join(format!("skyrelay-record-bench-{}.rrd", std::process::id())),
    );
    let plain = RunOptions::default();
    let recorded = RunOptions {
        sink: RecordSink::Save(file.0.clone()),
        ..RunOptions::default()
    };

    // Simulation: alternate, so both see the same machine load; keep the best of each.
    let mut best = [f64::INFINITY; 2];
    // Each round's recorded run over its own plain run: a load that drifts between rounds
    // moves both, so their median is steadier than the ratio of the two bests.
    let mut round_ratios = Vec::with_capacity(repeats);
    let mut sim_time_s = 0.0;
    let mut bytes = 0;
    for _ in 0..repeats {
        let mut summaries = Vec::with_capacity(2);
        let mut round = [0.0; 2];
        for (i, options) in [&plain, &recorded].into_iter().enumerate() {
            let rt = runtime(RuntimeFlavor::CurrentThread)?;
            let t0 = Instant::now();
            let run = rt.block_on(run_mission(setup, options))?;
            round[i] = t0.elapsed().as_secs_f64();
            best[i] = best[i].min(round[i]);
            summaries.push(run.summary);
        }
        round_ratios.push(round[1] / round[0]);
        anyhow::ensure!(
            summaries[0].deterministic_eq(&summaries[1]),
            "recording changed the run"
        );
        sim_time_s = summaries[0].sim_time_s;
        bytes = std::fs::metadata(&file.0)
            .with_context(|| format!("the recording {}", file.0.display()))?
            .len();
    }

    let [without, with] = best;
    let ratio = with / without;
    round_ratios.sort_by(f64::total_cmp);
    let median = round_ratios[round_ratios.len() / 2];
    let (lo, hi) = (round_ratios[0], round_ratios[round_ratios.len() - 1]);
    let mb = bytes as f64 / 1e6;
    println!(
        "scenario            {} ({sim_time_s:.1} s simulated, recorded at {} Hz, lockstep {} ms, best of {repeats})",
        setup.name,
        setup.record_rate_hz,
        setup.lockstep_s * 1e3
    );
    println!("without recording   {without:8.3} s wall");
    println!("with --save         {with:8.3} s wall");
    println!(
        "recording cost      {ratio:8.3}× best over best ({}: target ≤ 1.5×)",
        if ratio <= 1.5 { "met" } else { "NOT met" }
    );
    println!(
        "                    {median:8.3}× median of the {repeats} rounds' ratios ({}; \
         rounds {lo:.3}–{hi:.3}×)",
        if median <= 1.5 { "met" } else { "NOT met" }
    );
    println!(
        "file size           {mb:8.2} MB ({}: target < 20 MB)",
        if mb < 20.0 { "met" } else { "NOT met" }
    );
    println!();
    Ok(())
}
