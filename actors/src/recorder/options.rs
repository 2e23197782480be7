//! What a recording is made of and how it is made: the timeline names, the batch size, the
//! recorder's options and the tab it opens on.

use crate::clock::Pacing;

/// Name of the simulated-time timeline (a duration).
pub const SIM_TIME: &str = "sim_time";
/// Name of the step-counter timeline (a sequence).
pub const STEP: &str = "step";

/// Frames per batch of a run as fast as the machine allows ([`RecorderOptions`]).
///
/// Every chunk costs Rerun's file writer a fixed amount of work (its Arrow schema, two
/// re-parsings, a row of the file's index: about 0.3 M instructions whatever its size), so
/// fewer, bigger chunks make the recording cheaper: 3000 frames instead of 1000 took about an
/// eighth off the writer's work for paper-test1. 3000 rows keep the widest plot entity (nine series:
/// 3000 × (9 × 8 B + 36 B of row id, times and offset) ≈ 324 kB) under the viewer store's
/// limits for one chunk (4096 rows, 384 KiB), so the viewer keeps the chunks as they come.
/// Unpaced, 3000 frames are under 50 ms of wall time, so a live viewer still updates often.
pub const FLUSH_EVERY_FRAMES: usize = 3000;

/// How the recorder behaves; [`Default`] suits a 20–50 Hz recording.
#[derive(Debug, Clone, PartialEq)]
pub struct RecorderOptions {
    /// Draw the RRT tree edges of each plan (`--record-tree`).
    pub record_tree: bool,
    /// Send the buffered columns every this many frames (and at [`Recorder::finish`]).
    /// Larger batches make fewer, bigger chunks; a live viewer updates once per batch.
    ///
    /// The default, [`FLUSH_EVERY_FRAMES`], suits a run as fast as the machine allows; a run
    /// paced for a person to watch ([`RecorderOptions::flush_every_frames_for`]) sends smaller
    /// batches more often.
    pub flush_every_frames: usize,
    /// Trail sampling period [s] (sim time).
    pub trail_sample_period_s: f64,
    /// UAV bodies are drawn this many times their true size [-].
    pub uav_draw_scale: f64,
    /// Which tab the viewer opens on, and where its 3D camera looks (`--open-on`).
    pub open_on: OpenOn,
}

/// The tab a recording opens on (`--open-on overview|pickup|handoverN`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OpenOn {
    /// The overview, the camera on the whole mission.
    #[default]
    Overview,
    /// The first pickup's tab, the camera close to the pickup point.
    Pickup,
    /// Handover `n` (1-based)'s tab, the camera close to its handover point.
    Handover(usize),
}

impl std::str::FromStr for OpenOn {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || format!("expected overview, pickup or handover<N> (N = 1, 2, …), got {s:?}");
        match s {
            "overview" => Ok(Self::Overview),
            "pickup" => Ok(Self::Pickup),
            _ => match s.strip_prefix("handover").map(str::parse::<usize>) {
                Some(Ok(n)) if n >= 1 => Ok(Self::Handover(n)),
                _ => Err(bad()),
            },
        }
    }
}

impl RecorderOptions {
    /// Frames per batch ([`RecorderOptions::flush_every_frames`]) for a run at `pacing`,
    /// recorded at `record_rate_hz`: [`FLUSH_EVERY_FRAMES`] as fast as the machine allows;
    /// paced at `factor` simulated seconds per wall second, two batches per wall second, so a
    /// live viewer follows the run smoothly (the cost does not matter when the run waits for
    /// the wall clock).
    pub fn flush_every_frames_for(pacing: Pacing, record_rate_hz: f64) -> usize {
        let Pacing::Realtime { factor } = pacing else {
            return FLUSH_EVERY_FRAMES;
        };
        let frames = (0.5 * record_rate_hz * factor).ceil();
        if frames.is_finite() && frames >= 1.0 {
            (frames as usize).min(FLUSH_EVERY_FRAMES)
        } else {
            1
        }
    }
}

impl Default for RecorderOptions {
    fn default() -> Self {
        Self {
            record_tree: false,
            flush_every_frames: FLUSH_EVERY_FRAMES,
            trail_sample_period_s: 0.2,
            uav_draw_scale: 1.0,
            open_on: OpenOn::Overview,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_paced_run_sends_two_batches_per_wall_second() {
        let paced =
            |factor| RecorderOptions::flush_every_frames_for(Pacing::Realtime { factor }, 50.0);
        // 50 Hz in real time: 25 frames per half second; 4x: 100.
        assert_eq!(paced(1.0), 25);
        assert_eq!(paced(4.0), 100);
        // Never fewer than one frame, never more than an unpaced run's batch.
        assert_eq!(paced(1e-3), 1);
        assert_eq!(paced(1e3), FLUSH_EVERY_FRAMES);
        assert_eq!(
            RecorderOptions::flush_every_frames_for(Pacing::AsFastAsPossible, 50.0),
            FLUSH_EVERY_FRAMES
        );
    }
}
