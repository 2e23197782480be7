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
//! cargo run --release -p skyrelay-actors --example record_synthetic -- [OUT.rrd] [DURATION_S] [RATE_HZ] [--tree]
//! ```

use std::time::Instant;

use anyhow::Context as _;
use skyrelay_actors::recorder::synthetic::SyntheticMission;
use skyrelay_actors::recorder::{RecordSink, Recorder, RecorderOptions};

fn main() -> anyhow::Result<()> {
    let mut positional = Vec::new();
    let mut record_tree = false;
    for arg in std::env::args().skip(1) {
        if arg == "--tree" {
            record_tree = true;
        } else {
            positional.push(arg);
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
    Ok(())
}
