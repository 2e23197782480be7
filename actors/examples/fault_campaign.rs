//! Example: the fault campaigns of issue 12 — how often does the relay complete, and does
//! it ever drop the payload, when the radio and the weather turn bad?
//!
//! ```text
//! cargo run --release --example fault_campaign [-- [--runs N] [--all] [--only NAME_START] [--run I] [--scenario NAME]]
//! ```
//!
//! Two campaigns, each over N seeded runs per scenario (default 3, for CI; the README's
//! figures are `--runs 300`), through the core's plain loop on every core:
//! * **radio**: per run, every link's latency uniform in [0, 500] ms, jitter in [0, 200] ms,
//!   loss in [0, 10] % (delay-500ms keeps its 500 ms), and one blackout of a random UAV's link lasting [0, 10] s that starts
//!   uniformly in the first 250 s; on paper-test1, mid-air, three-uav and delay-500ms, with
//!   the two-phase protocol and again with the distance trigger; and with the two-phase
//!   protocol and the UAVs' traffic signals over the same radio (`sim.v2v = "radio"`, issue
//!   33), with and without the delay check;
//! * **weather**: per run, gusts of peak [0, 5] m/s from a random horizontal direction
//!   (period 4 s) on every UAV from 0 s on, and 2 cm position noise on what every UAV
//!   measures; with `control.filter_natural_freq_rad_s = 20` (the report's 800 rad/s
//!   attitude-reference filter cannot take any position noise: scenarios/README); and again
//!   with integral action in the position loop (`control.position_ki`), with the momentum
//!   observer's disturbance force fed forward (`control.disturbance_feedforward`), and with
//!   both (neither is in the report); and with the MPC position loop (`control.position =
//!   "mpc"`, issue 32) alone, with the momentum observer and with the EKF (and the PD with
//!   the EKF, its baseline).
//!
//! Printed per scenario: runs, completed (with its Wilson 95 % interval), payload drops, runs
//! with a contact, and the handover error at the grip (p50 / p90 / p99 over all handovers of
//! completed and failed runs alike; the interval and the nearest-rank percentiles are the
//! sweep report's own, `skyrelay_actors::sweep::report`). The parameters of each run derive
//! from its index only; `--run I` flies run `I` alone (of `--scenario NAME`, or of each) and
//! prints its outcome and the closest two UAVs came.

use std::path::PathBuf;
use std::sync::Mutex;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use skyrelay::mission::MissionSetup;
use skyrelay::mission::{MissionSummary, OutcomeKind, run_plain};
use skyrelay_actors::sweep::report::{Z95, percentile, wilson};

/// One campaign: its name, the scenarios, and the overrides of run `i`.
struct Campaign {
    name: &'static str,
    scenarios: &'static [&'static str],
    fixed: &'static [(&'static str, &'static str)],
    draw: fn(&mut ChaCha8Rng, &MissionSetup) -> Vec<(String, String)>,
}

/// Latency, jitter and loss on every link, and one blackout of one link. A scenario that
/// is about its latency (delay-500ms) keeps it.
fn radio(rng: &mut ChaCha8Rng, base: &MissionSetup) -> Vec<(String, String)> {
    let uavs = base.uavs.len();
    let drawn = rng.random_range(0.0..=0.5);
    let own = base.links[0].latency_s;
    let latency = if own > 0.0 { own } else { drawn };
    let jitter = rng.random_range(0.0..=0.2);
    let loss = rng.random_range(0.0..=0.1);
    let uav = rng.random_range(1..=uavs);
    let at = rng.random_range(0.0..250.0);
    let duration = rng.random_range(0.001..=10.0);
    vec![
        ("comms.latency_s".into(), format!("{latency}")),
        ("comms.jitter_s".into(), format!("{jitter}")),
        ("comms.loss".into(), format!("{loss}")),
        // Per-UAV links of a scenario keep their own values: override them too.
        ("comms.link".into(), "[]".into()),
        (
            "faults".into(),
            format!(
                r#"[{{ kind = "blackout", uav = "uav{uav}", at_s = {at}, duration_s = {duration} }}]"#
            ),
        ),
    ]
}

/// Gusts up to 5 m/s from a random direction and 2 cm position noise.
fn weather(rng: &mut ChaCha8Rng, _base: &MissionSetup) -> Vec<(String, String)> {
    let peak = rng.random_range(0.0..=5.0);
    let heading = rng.random_range(0.0..std::f64::consts::TAU);
    let (gx, gy) = (peak * heading.cos(), peak * heading.sin());
    vec![(
        "faults".into(),
        format!(
            r#"[{{ kind = "wind", gust = [{gx}, {gy}, 0], gust_period_s = 4 }}, {{ kind = "sensor", position_m = 0.02 }}]"#
        ),
    )]
}

const CAMPAIGNS: &[Campaign] = &[
    Campaign {
        name: "radio, two-phase",
        scenarios: &["paper-test1", "mid-air", "three-uav", "delay-500ms"],
        fixed: &[("handover.protocol", "two-phase")],
        draw: radio,
    },
    Campaign {
        name: "radio, distance-trigger",
        scenarios: &["paper-test1", "mid-air", "three-uav", "delay-500ms"],
        fixed: &[("handover.protocol", "distance-trigger")],
        draw: radio,
    },
    Campaign {
        name: "radio, two-phase, v2v radio",
        scenarios: &["paper-test1", "mid-air", "three-uav", "delay-500ms"],
        fixed: &[("handover.protocol", "two-phase"), ("sim.v2v", "radio")],
        draw: radio,
    },
    Campaign {
        name: "radio, two-phase, v2v radio without the delay check",
        scenarios: &["paper-test1", "mid-air", "three-uav", "delay-500ms"],
        fixed: &[
            ("handover.protocol", "two-phase"),
            ("sim.v2v", "radio"),
            ("sim.v2v_delay_check", "false"),
        ],
        draw: radio,
    },
    Campaign {
        name: "weather, two-phase",
        scenarios: &["paper-test1", "mid-air", "three-uav"],
        fixed: &[("control.filter_natural_freq_rad_s", "20")],
        draw: weather,
    },
    Campaign {
        name: "weather, two-phase, position integral",
        scenarios: &["paper-test1", "mid-air", "three-uav"],
        fixed: &[
            ("control.filter_natural_freq_rad_s", "20"),
            ("control.position_ki", POSITION_KI),
        ],
        draw: weather,
    },
    Campaign {
        name: "weather, two-phase, disturbance feed-forward",
        scenarios: &["paper-test1", "mid-air", "three-uav"],
        fixed: &[
            ("control.filter_natural_freq_rad_s", "20"),
            ("control.disturbance_feedforward", "true"),
        ],
        draw: weather,
    },
    Campaign {
        name: "weather, two-phase, feed-forward and integral",
        scenarios: &["paper-test1", "mid-air", "three-uav"],
        fixed: &[
            ("control.filter_natural_freq_rad_s", "20"),
            ("control.disturbance_feedforward", "true"),
            ("control.position_ki", POSITION_KI),
        ],
        draw: weather,
    },
    Campaign {
        name: "weather, two-phase, mpc",
        scenarios: &["paper-test1", "mid-air", "three-uav"],
        fixed: &[
            ("control.filter_natural_freq_rad_s", "20"),
            ("control.position", "mpc"),
        ],
        draw: weather,
    },
    Campaign {
        name: "weather, two-phase, mpc, ekf",
        scenarios: &["paper-test1", "mid-air", "three-uav"],
        fixed: &[
            ("control.filter_natural_freq_rad_s", "20"),
            ("control.position", "mpc"),
            ("estimator.kind", "ekf"),
        ],
        draw: weather,
    },
    Campaign {
        name: "weather, two-phase, pd, ekf",
        scenarios: &["paper-test1", "mid-air", "three-uav"],
        fixed: &[
            ("control.filter_natural_freq_rad_s", "20"),
            ("estimator.kind", "ekf"),
        ],
        draw: weather,
    },
];

/// The weather campaign's integral gains (x, y, z) [1/s³]: horizontal only (the payload's
/// weight stays the estimator's), with an integral time `k_p / k_i` of 2.5 and 2 s, well inside
/// the loops' stability bound `k_i < k_p k_d` (10 and 12).
const POSITION_KI: &str = "[2, 2, 0]";

/// One run: its index, its `--set` pairs, its summary.
type RunResult = (usize, Vec<(String, String)>, MissionSummary);

fn main() -> anyhow::Result<()> {
    let mut runs = 3usize;
    let mut show_all = false;
    let mut only: Option<String> = None;
    let mut one_run: Option<usize> = None;
    let mut one_scenario: Option<String> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--runs" => {
                runs = args
                    .next()
                    .ok_or_else(|| anyhow::anyhow!("--runs needs a number"))?
                    .parse()?
            }
            "--all" => show_all = true,
            "--only" => {
                only = Some(
                    args.next()
                        .ok_or_else(|| anyhow::anyhow!("--only needs a campaign name's start"))?,
                )
            }
            "--run" => {
                one_run = Some(
                    args.next()
                        .ok_or_else(|| anyhow::anyhow!("--run needs a run index"))?
                        .parse()?,
                )
            }
            "--scenario" => {
                one_scenario = Some(
                    args.next()
                        .ok_or_else(|| anyhow::anyhow!("--scenario needs a scenario name"))?,
                )
            }
            other => anyhow::bail!(
                "unknown argument {other} (usage: [--runs N] [--all] [--only NAME_START] [--run I] [--scenario NAME])"
            ),
        }
    }
    let jobs = std::thread::available_parallelism().map_or(1, |n| n.get());
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    for campaign in CAMPAIGNS
        .iter()
        .filter(|c| only.as_deref().is_none_or(|o| c.name.starts_with(o)))
    {
        println!("\n{} ({runs} runs per scenario)", campaign.name);
        println!(
            "{:<14} {:>5} {:>10} {:>17} {:>6} {:>9}  {:>24}",
            "scenario",
            "runs",
            "completed",
            "95 % interval",
            "drops",
            "contacts",
            "grip error p50/p90/p99 [m]"
        );
        for name in campaign
            .scenarios
            .iter()
            .filter(|n| one_scenario.as_deref().is_none_or(|o| o == **n))
        {
            let path = dir.join(format!("{name}.toml"));
            // Without its per-UAV links (as every run overrides them), so that each link is
            // the file's `[comms]` one.
            let base = skyrelay::scenario::load_with_overrides(&path, &[("comms.link", "[]")])?;
            let tasks: Mutex<Vec<usize>> = Mutex::new(match one_run {
                Some(i) => vec![i],
                None => (0..runs).rev().collect(),
            });
            let results: Mutex<Vec<RunResult>> = Mutex::new(Vec::new());
            let failure: Mutex<Option<anyhow::Error>> = Mutex::new(None);
            std::thread::scope(|s| {
                for _ in 0..jobs {
                    s.spawn(|| {
                        while let Some(i) = tasks.lock().expect("tasks").pop() {
                            let mut rng = ChaCha8Rng::seed_from_u64(0xfa17 + i as u64);
                            let mut set: Vec<(String, String)> = campaign
                                .fixed
                                .iter()
                                .map(|&(k, v)| (k.to_owned(), v.to_owned()))
                                .collect();
                            set.extend((campaign.draw)(&mut rng, &base));
                            set.push(("seed".into(), (i + 1).to_string()));
                            let pairs: Vec<(&str, &str)> =
                                set.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
                            let run = skyrelay::scenario::load_with_overrides(&path, &pairs)
                                .map_err(anyhow::Error::from)
                                .and_then(|sc| run_plain(&sc).map_err(anyhow::Error::from));
                            match run {
                                Ok(summary) => {
                                    results.lock().expect("results").push((i, set, summary))
                                }
                                Err(e) => {
                                    *failure.lock().expect("failure") =
                                        Some(e.context(format!("{name} run {i}")))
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
            results.sort_by_key(|(i, ..)| *i);
            let n = results.len();
            let completed = results
                .iter()
                .filter(|(.., s)| s.outcome == OutcomeKind::Completed)
                .count();
            let drops = results.iter().filter(|(.., s)| s.payload.dropped).count();
            let contacts = results
                .iter()
                .filter(|(.., s)| !s.safety.contacts.is_empty())
                .count();
            let mut errors: Vec<f64> = results
                .iter()
                .flat_map(|(.., s)| s.handovers.iter().filter_map(|h| h.grip_error_m))
                .collect();
            errors.sort_by(f64::total_cmp);
            let q = |p: f64| percentile(&errors, p).unwrap_or(f64::NAN);
            let (lo, hi) = wilson(completed as u64, n as u64, Z95).unwrap_or((f64::NAN, f64::NAN));
            println!(
                "{:<14} {:>5} {:>9.1}% {:>7.1}–{:>5.1} % {:>6} {:>9}  {:>8.3} / {:.3} / {:.3}",
                name,
                n,
                100.0 * completed as f64 / n.max(1) as f64,
                100.0 * lo,
                100.0 * hi,
                drops,
                contacts,
                q(50.0),
                q(90.0),
                q(99.0),
            );
            // The controllers' counters: commands the extraction had to clip (tilt or thrust
            // beyond the limits), and the MPC's solves and fallbacks; any NaN in a summary.
            let (mut beyond, mut solves, mut fallbacks, mut non_finite) = (0u64, 0u64, 0u64, 0);
            for (.., s) in &results {
                for u in &s.uavs {
                    beyond += u.control.beyond_limits;
                    solves += u.control.loop_figures.solves;
                    fallbacks += u.control.loop_figures.fallbacks;
                    if !(u.rms_position_error_m.is_finite() && u.max_position_error_m.is_finite()) {
                        non_finite += 1;
                    }
                }
            }
            println!(
                "    commands beyond the limits {beyond}; MPC solves {solves}, fallbacks {fallbacks}; non-finite figures {non_finite}"
            );
            // The closest any two UAVs came, against the handover's minimum separation (the
            // floor of a mid-air pair's; contacts already count a pair inside it).
            let closest = results
                .iter()
                .filter_map(|(.., s)| s.safety.min_separation_m)
                .fold(f64::INFINITY, f64::min);
            let min_sep = base.handover.min_separation_m;
            let inside = results
                .iter()
                .filter(|(.., s)| s.safety.min_separation_m.is_some_and(|d| d < min_sep))
                .count();
            println!(
                "    closest two UAVs came {closest:.3} m; runs inside handover.min_separation_m = {min_sep:.2} m: {inside}"
            );
            if one_run.is_some() {
                for (i, set, s) in &results {
                    println!(
                        "    run {i}: {:?}, closest two UAVs {:?} m: {}",
                        s.outcome, s.safety.min_separation_m, s.reason
                    );
                    let args: Vec<String> = set
                        .iter()
                        .map(|(k, v)| format!("--set '{k}={v}'"))
                        .collect();
                    println!("      {}", args.join(" "));
                }
            }
            // Mid-air holds the receiver let go of (a lost link in the hold): each retried.
            let aborted: Vec<u32> = results
                .iter()
                .map(|(.., s)| s.handovers.iter().map(|h| h.aborted_holds).sum())
                .filter(|&a| a > 0)
                .collect();
            if !aborted.is_empty() {
                println!(
                    "    {} runs aborted a shared hold ({} holds in all; {} of them completed)",
                    aborted.len(),
                    aborted.iter().sum::<u32>(),
                    results
                        .iter()
                        .filter(|(.., s)| s.outcome == OutcomeKind::Completed
                            && s.handovers.iter().any(|h| h.aborted_holds > 0))
                        .count()
                );
            }
            for (i, set, s) in results
                .iter()
                .filter(|(.., s)| s.outcome != OutcomeKind::Completed)
                .take(if show_all { usize::MAX } else { 2 })
            {
                let args: Vec<String> = set
                    .iter()
                    .map(|(k, v)| format!("--set '{k}={v}'"))
                    .collect();
                println!("    run {i}: {}", s.reason);
                println!(
                    "      skyrelay run scenarios/{name}.toml {}",
                    args.join(" ")
                );
            }
        }
    }
    Ok(())
}
