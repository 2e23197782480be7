//! The faults of one run of the MPC fault sweep, drawn from its index alone (shared by
//! `examples/mpc_fault_sweep` and `tests/mpc.rs`).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The scenario the sweep flies.
pub const SCENARIO: &str = "paper-test1";

/// The keys every run sets: the MPC position loop, and the attitude filter at 20 rad/s
/// (the report's 800 rad/s cannot take position noise: scenarios/README).
pub const FIXED: &[(&str, &str)] = &[
    ("control.position", "mpc"),
    ("control.filter_natural_freq_rad_s", "20"),
];

/// The `--set` pairs of run `i`: gusts of peak [0, 5] m/s from a random heading (period
/// 4 s), position noise σ in [0, 2] cm and velocity noise σ in [0, 5] cm/s on every UAV; a
/// thrust loss of [0, 30] % on one UAV for [1, 60] s starting in [0, 250] s; every link's
/// latency in [0, 300] ms, jitter in [0, 100] ms and loss in [0, 10] %, and a blackout of
/// one UAV's link for [0, 10] s starting in [0, 250] s; and the seed `i + 1`.
pub fn overrides(i: usize) -> Vec<(String, String)> {
    let mut rng = ChaCha8Rng::seed_from_u64(0x3232 + i as u64);
    let peak = rng.random_range(0.0..=5.0);
    let heading = rng.random_range(0.0..std::f64::consts::TAU);
    let (gx, gy) = (peak * heading.cos(), peak * heading.sin());
    let position_m = rng.random_range(0.0..=0.02);
    let velocity_m_s = rng.random_range(0.0..=0.05);
    let weak = rng.random_range(1..=2);
    let fraction = rng.random_range(0.001..=0.3);
    let loss_at = rng.random_range(0.0..250.0);
    let loss_s = rng.random_range(1.0..=60.0);
    let latency = rng.random_range(0.0..=0.3);
    let jitter = rng.random_range(0.0..=0.1);
    let loss = rng.random_range(0.0..=0.1);
    let silent = rng.random_range(1..=2);
    let blackout_at = rng.random_range(0.0..250.0);
    let blackout_s = rng.random_range(0.001..=10.0);
    let mut set: Vec<(String, String)> = FIXED
        .iter()
        .map(|&(k, v)| (k.to_owned(), v.to_owned()))
        .collect();
    set.extend([
        ("comms.link".into(), "[]".into()),
        ("comms.latency_s".into(), format!("{latency}")),
        ("comms.jitter_s".into(), format!("{jitter}")),
        ("comms.loss".into(), format!("{loss}")),
        (
            "faults".into(),
            format!(
                "[{{ kind = \"wind\", gust = [{gx}, {gy}, 0], gust_period_s = 4 }}, \
                 {{ kind = \"sensor\", position_m = {position_m}, velocity_m_s = {velocity_m_s} }}, \
                 {{ kind = \"thrust-loss\", uav = \"uav{weak}\", fraction = {fraction}, at_s = {loss_at}, duration_s = {loss_s} }}, \
                 {{ kind = \"blackout\", uav = \"uav{silent}\", at_s = {blackout_at}, duration_s = {blackout_s} }}]"
            ),
        ),
        ("seed".into(), (i + 1).to_string()),
    ]);
    set
}
