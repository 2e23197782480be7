//! Example: the cost and size of a recording, on a synthetic two-UAV mission.
//!
//! ```text
//! SyntheticMission ──frames──▶ Recorder ──send_columns──▶ .rrd file
//! ```
//!
//! Records a 300 s mission at 50 Hz (15 001 frames, 2 UAVs, 1 mover, 2 links) to a file and
//! prints the time spent in the recorder per frame and the file size, to compare with the cost
//! of a real run (issue 5: at most 1.5× the run without recording, and below 20 MB).
//!
//! ```text
//! cargo run --release -p skyrelay-actors --example record_synthetic -- \
//!     [OUT.rrd] [DURATION_S] [RATE_HZ] [--tree] [--baseline scenarios/paper-test1.toml]
//! ```
//!
//! With `--baseline`, it also times the plain (actor-free) run of that scenario with
//! `skyrelay::mission::run_plain` and prints the projected ratio (run + recording at 50 Hz for
//! the run's simulated duration) / run. That is an estimate until the runtime feeds the recorder
//! itself: the actor run costs more than the plain loop, so the real ratio is lower.

use std::time::Instant;

use anyhow::Context as _;
use skyrelay_actors::recorder::synthetic::SyntheticMission;
use skyrelay_actors::recorder::{RecordSink, Recorder, RecorderOptions};

fn main() -> anyhow::Result<()> {
    let mut positional = Vec::new();
    let mut record_tree = false;
    let mut baseline = None;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--tree" => record_tree = true,
            "--baseline" => baseline = Some(args.next().context("--baseline needs a scenario")?),
            _ => positional.push(arg),
        }
    }
    let out = positional
        .first()
        .cloned()
        .unwrap_or_else(|| "target/synthetic.rrd".to_owned());
    let duration_s: f64 = match positional.get(1) {
        Some(s) => s.parse().context("DURATION_S")?,
        None => 300.0,
    };
    let rate_hz: f64 = match positional.get(2) {
        Some(s) => s.parse().context("RATE_HZ")?,
        None => 50.0,
    };

    // Assembly.
    let mission = SyntheticMission::new(duration_s, rate_hz);
    let frames: Vec<_> = (0..mission.frame_count())
        .map(|k| mission.frame(k))
        .collect();
    let events = mission.events();
    let options = RecorderOptions {
        record_tree,
        ..RecorderOptions::default()
    };

    // Simulation: only the recorder is timed; the frames exist already, as in a run.
    let started = Instant::now();
    let mut recorder = Recorder::start(
        &RecordSink::Save(out.clone().into()),
        &mission.scene,
        options,
    )?;
    for plan in &mission.plans {
        recorder.record_plan(plan)?;
    }
    let mut next_event = 0;
    let frames_started = Instant::now();
    for frame in &frames {
        while next_event < events.len() && events[next_event].step <= frame.step {
            recorder.record_event(&events[next_event])?;
            next_event += 1;
        }
        recorder.record_frame(frame)?;
    }
    let frames_elapsed = frames_started.elapsed();
    recorder.finish()?;
    let total = started.elapsed();

    let bytes = std::fs::metadata(&out)
        .with_context(|| format!("reading back {out}"))?
        .len();
    let n = frames.len() as f64;
    println!("recording     {out}");
    println!(
        "mission       {duration_s} s at {rate_hz} Hz: {} frames, {} UAVs, tree {}",
        frames.len(),
        mission.scene.uavs.len(),
        if record_tree { "on" } else { "off" }
    );
    println!(
        "record_frame  {:.2} µs/frame ({:.1} ms for all frames, sending batches included)",
        frames_elapsed.as_secs_f64() * 1e6 / n,
        frames_elapsed.as_secs_f64() * 1e3
    );
    println!(
        "total         {:.1} ms from start to flushed file ({:.2} µs/frame)",
        total.as_secs_f64() * 1e3,
        total.as_secs_f64() * 1e6 / n
    );
    println!(
        "file size     {:.2} MB ({:.0} bytes/frame)",
        bytes as f64 / 1e6,
        bytes as f64 / n
    );

    if let Some(path) = baseline {
        let scenario = skyrelay::scenario::load(&path)?;
        let mut best = f64::INFINITY;
        let mut sim_time_s = 0.0;
        for _ in 0..3 {
            let started = Instant::now();
            let summary = skyrelay::mission::run_plain(&scenario)?;
            best = best.min(started.elapsed().as_secs_f64());
            sim_time_s = summary.sim_time_s;
        }
        // Recorder cost scales with frames and, roughly, with the number of UAVs.
        let uav_factor = scenario.uavs.len() as f64 / mission.scene.uavs.len() as f64;
        let record_s = total.as_secs_f64() / n * (sim_time_s * rate_hz + 1.0) * uav_factor;
        println!(
            "baseline      {path}: run_plain {:.1} ms for {sim_time_s:.1} s simulated ({} UAVs)",
            best * 1e3,
            scenario.uavs.len()
        );
        println!(
            "projected     recording at {rate_hz} Hz adds {:.1} ms: ratio {:.2} (target <= 1.5)",
            record_s * 1e3,
            (best + record_s) / best
        );
    }
    Ok(())
}
