//! The mission through the actor runtime: every shipped scenario's outcome, determinism
//! across runtimes and against the core's plain loop, and no deadlock.
//!
//! Every run is wrapped in `tokio::time::timeout`, so a deadlocked barrier fails the test
//! instead of hanging it (under paused time the timeout fires at once in wall time). Run them
//! in release mode (`cargo test --release --test actors`): a full mission is 10⁴–10⁵ ticks.

use std::path::{Path, PathBuf};
use std::time::Duration;

use skyrelay::mission::{MissionSetup, MissionSummary, OutcomeKind};
use skyrelay_actors::cli::RuntimeFlavor;
use skyrelay_actors::commands::{load_setup, runtime};
use skyrelay_actors::{RunOptions, run_mission};

/// Far more than any shipped mission needs, in wall time on the multi-thread runtime and in
/// (virtual) time on the paused one.
const TIMEOUT: Duration = Duration::from_secs(600);

fn scenario_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(name)
}

fn setup(name: &str) -> MissionSetup {
    load_setup(&scenario_path(name), None, &[]).unwrap_or_else(|e| panic!("{name}: {e:#}"))
}

/// Runs `setup` through the actors on a fresh runtime of `flavor`, failing on a deadlock.
fn run_actors(setup: &MissionSetup, flavor: RuntimeFlavor) -> MissionSummary {
    let rt = runtime(flavor).expect("runtime");
    let run = rt
        .block_on(async {
            tokio::time::timeout(TIMEOUT, run_mission(setup, &RunOptions::default())).await
        })
        .unwrap_or_else(|_| panic!("{}: the actor run did not finish (deadlock?)", setup.name))
        .unwrap_or_else(|e| panic!("{}: {e:#}", setup.name));
    run.summary
}

/// The summary's JSON without its `wall` object (the only wall-clock figures).
fn json_without_wall(s: &MissionSummary) -> String {
    let mut v = serde_json::to_value(s).expect("json");
    let wall = v.as_object_mut().and_then(|o| o.remove("wall"));
    assert!(wall.is_some(), "the summary has a wall object");
    serde_json::to_string_pretty(&v).expect("json")
}

/// Equal in every deterministic field, and byte for byte in the JSON outside `wall`.
fn assert_same(a: &MissionSummary, b: &MissionSummary, what: &str) {
    let (ja, jb) = (json_without_wall(a), json_without_wall(b));
    assert!(
        a.deterministic_eq(b) && ja == jb,
        "{what}: summaries differ\n--- a ---\n{ja}\n--- b ---\n{jb}"
    );
}

mod determinism {
    use super::*;
    use skyrelay::mission::{MissionParts, MissionPlanner};

    /// Every tick's digest through the plain loop.
    fn plain_digests(s: &MissionSetup) -> Vec<u64> {
        let plan = MissionPlanner::new(s)
            .expect("planner")
            .plan_all()
            .expect("plan");
        let mut parts = MissionParts::new(s, plan).expect("parts");
        parts.schedule.keep_digests();
        parts.run_to_end(&mut |_| {});
        parts.schedule.digests().expect("kept").to_vec()
    }

    /// Every tick's digest through the actors.
    fn actor_digests(s: &MissionSetup, flavor: RuntimeFlavor) -> Vec<u64> {
        let rt = runtime(flavor).expect("runtime");
        let options = RunOptions {
            tick_digests: true,
            ..RunOptions::default()
        };
        let run = rt
            .block_on(async { tokio::time::timeout(TIMEOUT, run_mission(s, &options)).await })
            .expect("no deadlock")
            .expect("runs");
        run.tick_digests.expect("kept")
    }

    /// The first tick at which two digest streams differ, if any.
    fn first_difference(a: &[u64], b: &[u64]) -> Option<usize> {
        (0..a.len().max(b.len())).find(|&i| a.get(i) != b.get(i))
    }

    /// The two dispatchers of the one schedule agree at every tick, not only in the summary:
    /// on a replan (mover-parks) and on a lossy, jittery link; a different seed moves the
    /// digests (they can fail).
    #[test]
    fn every_tick_of_the_actor_run_equals_the_plain_loop() {
        for (name, seed, overrides) in [
            ("mover-parks.toml", None, vec![]),
            (
                "paper-test1.toml",
                Some(7),
                vec![
                    ("comms.loss".to_string(), "0.2".to_string()),
                    ("comms.jitter_s".to_string(), "0.05".to_string()),
                ],
            ),
        ] {
            let s = load_setup(&scenario_path(name), seed, &overrides).expect("loads");
            let plain = plain_digests(&s);
            let actors = actor_digests(&s, RuntimeFlavor::MultiThread);
            assert!(plain.len() > 500, "{name}: {} ticks", plain.len());
            assert_eq!(
                first_difference(&plain, &actors),
                None,
                "{name}: plain and actor runs differ at that tick (of {} and {})",
                plain.len(),
                actors.len()
            );
        }
        let base = setup("relay.toml");
        let mut other = base.clone();
        other.seed += 1;
        let first = first_difference(&plain_digests(&base), &plain_digests(&other));
        assert!(first.is_some(), "another seed gives the same ticks");
    }

    /// A team carry (issue 31: the world's team hook, the leader's clock timing the load, the
    /// members' software letting go together) gives the same ticks through the actors, on both
    /// runtimes, as through the plain loop: `team-lift.toml`'s three, two and four members, and
    /// the three giving their carry up when uav2 loses half its thrust (the stop on the path,
    /// the landing, the run's end).
    #[test]
    fn a_team_carry_gives_the_ticks_of_the_plain_loop() {
        let homes = [
            "{ name = \"uav1\", home = [1.5, 11.0, 0.5] }",
            "{ name = \"uav2\", home = [0.8, 5.0, 0.5] }",
            "{ name = \"uav3\", home = [4.0, 6.0, 0.5] }",
            "{ name = \"uav4\", home = [4.0, 10.0, 0.5] }",
        ];
        let team_of = |n: usize| {
            let names: Vec<String> = (1..=n).map(|i| format!("\"uav{i}\"")).collect();
            (
                format!("[{}]", homes[..n].join(", ")),
                format!(
                    "[{{ kind = \"team-carry\", uavs = [{}], cone_deg = 30.0, min_separation_m = 0.6 }}]",
                    names.join(", ")
                ),
            )
        };
        let ((uav2, task2), (uav4, task4)) = (team_of(2), team_of(4));
        let loss = r#"[{ kind = "thrust-loss", uav = "uav2", fraction = 0.5, at_s = 70 }]"#;
        for (what, members, overrides) in [
            ("three", 3, vec![]),
            (
                "two",
                2,
                vec![("uav", uav2.as_str()), ("task", task2.as_str())],
            ),
            (
                "four",
                4,
                vec![("uav", uav4.as_str()), ("task", task4.as_str())],
            ),
            ("three, uav2 at half thrust", 3, vec![("faults", loss)]),
        ] {
            let plain = with_overrides_on_every_runtime("team-lift.toml", None, &overrides);
            assert!(
                plain.len() > 500,
                "team-lift, {what}: {} ticks",
                plain.len()
            );
            let owned: Vec<(String, String)> = overrides
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect();
            let s = load_setup(&scenario_path("team-lift.toml"), None, &owned).expect("loads");
            assert_eq!(s.roles.teams()[0].len(), members, "{what}");
        }
    }

    /// Transit UAVs (their one leg, their own departures, their hover at the goal, the holds
    /// and replans they make for each other), beside the relay and in a mission without
    /// payload, give the same ticks through the actors, on both runtimes, as through the
    /// plain loop.
    #[test]
    fn missions_with_transits_give_the_ticks_of_the_plain_loop() {
        for name in ["relay-crossing.toml", "swap-4.toml"] {
            let s = setup(name);
            let plain = plain_digests(&s);
            assert!(plain.len() > 500, "{name}: {} ticks", plain.len());
            for flavor in [RuntimeFlavor::CurrentThread, RuntimeFlavor::MultiThread] {
                let actors = actor_digests(&s, flavor);
                assert_eq!(
                    first_difference(&plain, &actors),
                    None,
                    "{name}: {flavor:?}"
                );
            }
        }
    }

    /// The payload on a cable (the world's body set of the hook's holder and its load) gives
    /// the same ticks through the actors, on both runtimes, as through the plain loop.
    #[test]
    fn the_cable_relay_gives_the_ticks_of_the_plain_loop() {
        let s = setup("cable-relay.toml");
        let plain = plain_digests(&s);
        assert!(plain.len() > 1000, "{} ticks", plain.len());
        for flavor in [RuntimeFlavor::CurrentThread, RuntimeFlavor::MultiThread] {
            let actors = actor_digests(&s, flavor);
            assert_eq!(first_difference(&plain, &actors), None, "{flavor:?}");
        }
    }

    /// paper-test1 with `faults` (a `[[faults]]` array in TOML) gives the same ticks through
    /// the actors, on both runtimes, as through the plain loop; returns the plain loop's.
    fn paper_test1_with_faults_on_every_runtime(faults: &str) -> Vec<u64> {
        with_faults_on_every_runtime("paper-test1.toml", None, faults)
    }

    /// As [`paper_test1_with_faults_on_every_runtime`], for scenario `name` at `seed`.
    fn with_faults_on_every_runtime(name: &str, seed: Option<u64>, faults: &str) -> Vec<u64> {
        with_overrides_on_every_runtime(name, seed, &[("faults", faults)])
    }

    /// Runs scenario `name` with `overrides` through the plain loop and the actors on both
    /// runtimes; asserts that they give the same ticks and returns the plain loop's digests.
    fn with_overrides_on_every_runtime(
        name: &str,
        seed: Option<u64>,
        overrides: &[(&str, &str)],
    ) -> Vec<u64> {
        let owned: Vec<(String, String)> = overrides
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        let s = load_setup(&scenario_path(name), seed, &owned).expect("loads");
        let plain = plain_digests(&s);
        for flavor in [RuntimeFlavor::CurrentThread, RuntimeFlavor::MultiThread] {
            let actors = actor_digests(&s, flavor);
            assert_eq!(
                first_difference(&plain, &actors),
                None,
                "{name} {overrides:?} {flavor:?}: plain and actor runs differ at that tick (of {} and {})",
                plain.len(),
                actors.len()
            );
        }
        plain
    }

    /// Traffic signals over the vehicle-to-vehicle radio (`sim.v2v = "radio"`, with the delay
    /// check: 0.2 s latency, 0.1 s jitter, 10 % loss) give the plain loop's ticks on both
    /// runtimes, and are not the ideal broadcast's run (the digests hash every report's
    /// traffic signal).
    #[test]
    fn traffic_signals_over_the_radio_give_the_ticks_of_the_plain_loop() {
        let run = |v2v| {
            with_overrides_on_every_runtime(
                "mid-air.toml",
                Some(62),
                &[
                    ("sim.v2v", v2v),
                    ("comms.latency_s", "0.2"),
                    ("comms.jitter_s", "0.1"),
                    ("comms.loss", "0.1"),
                ],
            )
        };
        let radio = run("radio");
        let ideal = run("ideal");
        assert!(radio.len() > 1000, "{} ticks", radio.len());
        assert!(first_difference(&ideal, &radio).is_some());
    }

    /// The disturbance feed-forward rides on the estimators' answers: under gusts and noise
    /// with it on, the actors give the plain loop's ticks on both runtimes, and the run is
    /// not the one without it (the digests hash every estimate's force).
    #[test]
    fn the_disturbance_feedforward_gives_the_ticks_of_the_plain_loop() {
        let weather = r#"[{ kind = "wind", gust = [-4.05, -2.0, 0], gust_period_s = 4 }, { kind = "sensor", position_m = 0.02 }]"#;
        let run = |feedforward| {
            with_overrides_on_every_runtime(
                "paper-test1.toml",
                Some(28),
                &[
                    ("faults", weather),
                    ("control.filter_natural_freq_rad_s", "20"),
                    ("control.disturbance_feedforward", feedforward),
                ],
            )
        };
        let fed = run("true");
        let plain_pd = run("false");
        assert!(first_difference(&plain_pd, &fed).is_some());
    }

    /// The MPC position loop (issue 32) gives the plain loop's ticks on both runtimes,
    /// under gusts and noise too, and is not the PD's run (the digests hash every report,
    /// the controller's counters with it).
    #[test]
    fn the_mpc_position_loop_gives_the_ticks_of_the_plain_loop() {
        let weather = r#"[{ kind = "wind", gust = [-4.05, -2.0, 0], gust_period_s = 4 }, { kind = "sensor", position_m = 0.02 }]"#;
        let run = |position| {
            with_overrides_on_every_runtime(
                "paper-test1.toml",
                Some(28),
                &[
                    ("faults", weather),
                    ("control.filter_natural_freq_rad_s", "20"),
                    ("control.position", position),
                ],
            )
        };
        let mpc = run("mpc");
        let pd = run("pd");
        assert!(first_difference(&pd, &mpc).is_some());
    }

    /// A mid-air handover aborted and retried under a lost link (the receiver lets go of the
    /// overdue shared hold, grips again, the giver lets go once the link is back) gives the
    /// plain loop's ticks on both runtimes, and differs from the run whose hold waits out
    /// the blackout.
    #[test]
    fn an_aborted_and_retried_mid_air_handover_gives_the_ticks_of_the_plain_loop() {
        let blackout = r#"[{ kind = "blackout", uav = "uav1", at_s = 110, duration_s = 25 }]"#;
        let aborted =
            with_overrides_on_every_runtime("mid-air.toml", None, &[("faults", blackout)]);
        let waited = plain_digests(
            &load_setup(
                &scenario_path("mid-air.toml"),
                None,
                &[
                    ("faults".to_owned(), blackout.to_owned()),
                    ("handover.shared_hold_timeout_s".to_owned(), "60".to_owned()),
                ],
            )
            .expect("loads"),
        );
        assert!(first_difference(&aborted, &waited).is_some());
    }

    /// A UAV's mission software crashing, through kameo's supervision (the UAV actor panics
    /// and comes back from the slot the driver filled with `FlightSoftware::crashed` of its
    /// checkpoint), gives the plain loop's ticks on both runtimes: a giver rebooting in the
    /// shared hold (the receiver aborts it, the retry completes), and a receiver whose
    /// software never comes back. Each crash moves the digests.
    #[test]
    fn a_crashed_uav_gives_the_ticks_of_the_plain_loop() {
        let faults = r#"[
            { kind = "crash", actor = "uav", uav = "uav1", at_s = 110.85, reboot_s = 12 },
            { kind = "crash", actor = "uav", uav = "uav2", at_s = 160, restart = false },
        ]"#;
        let crashed = with_overrides_on_every_runtime("mid-air.toml", None, &[("faults", faults)]);
        let clean = plain_digests(&setup("mid-air.toml"));
        assert!(first_difference(&crashed, &clean).is_some());
    }

    /// Crashes through kameo's supervision give the ticks of the plain loop's restarts: an
    /// estimator and the coordinator restarted (their actors panic and come back from their
    /// restart slots), and an estimator gone for good (its actor stopped). Each crash moves
    /// the digests (the restarted agents really lose their state).
    #[test]
    fn crashed_and_restarted_agents_give_the_ticks_of_the_plain_loop() {
        let faults = r#"[
            { kind = "crash", actor = "estimator", uav = "uav1", at_s = 80 },
            { kind = "crash", actor = "coordinator", at_s = 103.02 },
            { kind = "crash", actor = "estimator", uav = "uav2", at_s = 190, restart = false },
        ]"#;
        let plain = paper_test1_with_faults_on_every_runtime(faults);
        let clean = plain_digests(&setup("paper-test1.toml"));
        let first = first_difference(&clean, &plain).expect("the crashes change the run");
        // The first crash strikes at the end of tick 1599 (80 s); before it, nothing differs.
        assert_eq!(first, 1599);
    }

    /// Hung agents through the actors give the ticks of the plain loop: the estimator and
    /// the coordinator actors really block (a `Hang` message), the driver waits until the
    /// deadline, falls back, and lets them go when the hang ends; their work of those ticks is
    /// ignored. A crash during a hang ends it.
    #[test]
    fn hung_agents_give_the_ticks_of_the_plain_loop() {
        let faults = r#"[
            { kind = "hang", actor = "estimator", uav = "uav1", at_s = 80, duration_s = 1 },
            { kind = "hang", actor = "coordinator", at_s = 103.02, duration_s = 1 },
            { kind = "hang", actor = "estimator", uav = "uav2", at_s = 150, duration_s = 1 },
            { kind = "crash", actor = "estimator", uav = "uav2", at_s = 150.5 },
        ]"#;
        let plain = paper_test1_with_faults_on_every_runtime(faults);
        let clean = plain_digests(&setup("paper-test1.toml"));
        // The first hang misses the answer due at the end of tick 1599 (80 s).
        assert_eq!(first_difference(&clean, &plain), Some(1599));
    }

    /// The planner's faults through the actors give the ticks of the plain loop (mid-air seed
    /// 27, whose UAVs replan from 109.65 s on): restarted by its supervisor (the run of no
    /// crash: it keeps nothing between replans), hung over the replans (its actor blocks, the
    /// driver waits each request's deadline), and gone (its actor stopped; the schedule
    /// answers for it).
    #[test]
    fn planner_faults_give_the_ticks_of_the_plain_loop() {
        let clean = load_setup(&scenario_path("mid-air.toml"), Some(27), &[]).expect("loads");
        let clean = plain_digests(&clean);
        // The first replan is asked in tick 2318 (ending at 115.95 s) and its answer flown
        // from the next.
        let replan_tick = 2319;
        for (faults, differs_at) in [
            (
                r#"[{ kind = "crash", actor = "planner", at_s = 100 }]"#,
                None,
            ),
            (
                r#"[{ kind = "hang", actor = "planner", at_s = 100, duration_s = 20 }]"#,
                Some(replan_tick),
            ),
            (
                r#"[{ kind = "crash", actor = "planner", at_s = 1, restart = false }]"#,
                Some(replan_tick),
            ),
        ] {
            let plain = with_faults_on_every_runtime("mid-air.toml", Some(27), faults);
            assert_eq!(first_difference(&clean, &plain), differs_at, "{faults}");
        }
    }

    #[test]
    fn actor_run_equals_the_plain_loop_bit_for_bit() {
        let s = setup("paper-test1.toml");
        let plain = skyrelay::mission::run_plain(&s).expect("plain run");
        let actors = run_actors(&s, RuntimeFlavor::CurrentThread);
        assert_same(&plain, &actors, "plain vs actors (current-thread)");
        // The wall object holds what the caller timed; nothing else may differ.
        assert!(plain.wall.run_s.is_none() && actors.wall.planning_total_ms.is_some());
    }

    #[test]
    fn a_replan_through_the_planner_actor_equals_the_plain_loop() {
        let s = setup("mover-parks.toml");
        let plain = skyrelay::mission::run_plain(&s).expect("plain run");
        assert!(plain.uavs[0].replans >= 1, "no replan in mover-parks");
        let multi = run_actors(&s, RuntimeFlavor::MultiThread);
        assert_same(&plain, &multi, "plain vs actors (multi-thread), replan");
    }

    #[test]
    fn current_thread_and_multi_thread_runtimes_agree_run_after_run() {
        let s = setup("paper-test1.toml");
        let first = run_actors(&s, RuntimeFlavor::CurrentThread);
        let second = run_actors(&s, RuntimeFlavor::CurrentThread);
        assert_same(&first, &second, "two current-thread runs");
        let multi = run_actors(&s, RuntimeFlavor::MultiThread);
        assert_same(&first, &multi, "current-thread vs multi-thread");
        let multi_again = run_actors(&s, RuntimeFlavor::MultiThread);
        assert_same(&multi, &multi_again, "two multi-thread runs");
    }

    #[test]
    fn a_lossy_jittery_link_is_still_deterministic_and_equal_to_the_plain_loop() {
        let s = load_setup(
            &scenario_path("paper-test1.toml"),
            Some(7),
            &[
                ("comms.loss".into(), "0.2".into()),
                ("comms.jitter_s".into(), "0.05".into()),
            ],
        )
        .expect("overrides are valid");
        let plain = skyrelay::mission::run_plain(&s).expect("plain run");
        let multi = run_actors(&s, RuntimeFlavor::MultiThread);
        assert_same(&plain, &multi, "plain vs actors (multi-thread), lossy link");
    }
}

mod scenarios {
    use super::*;

    /// The outcome each shipped scenario must give. A scenario file without an entry here
    /// fails `every_shipped_scenario_has_an_expected_outcome`.
    const EXPECTED: &[(&str, OutcomeKind)] = &[
        ("paper-test1.toml", OutcomeKind::Completed),
        ("paper-test2.toml", OutcomeKind::Completed),
        ("paper-test3.toml", OutcomeKind::Completed),
        ("paper-test4.toml", OutcomeKind::Completed),
        ("paper-test5.toml", OutcomeKind::Failed),
        ("paper-delta3.toml", OutcomeKind::Completed),
        ("mid-air.toml", OutcomeKind::Completed),
        ("delay-500ms.toml", OutcomeKind::Completed),
        ("three-uav.toml", OutcomeKind::Completed),
        ("moving-obstacle.toml", OutcomeKind::Completed),
        ("moving-obstacle-in-time.toml", OutcomeKind::Completed),
        ("three-movers.toml", OutcomeKind::Completed),
        ("mover-parks.toml", OutcomeKind::Completed),
        ("relay.toml", OutcomeKind::Completed),
        ("relay-crossing.toml", OutcomeKind::Completed),
        ("swap-4.toml", OutcomeKind::Completed),
        ("swap-6.toml", OutcomeKind::Completed),
        ("cable-relay.toml", OutcomeKind::Completed),
        ("rotortm-point-mass.toml", OutcomeKind::Completed),
        ("team-lift.toml", OutcomeKind::Completed),
    ];

    fn shipped() -> Vec<String> {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
        let mut names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".toml"))
            .collect();
        names.sort();
        names
    }

    #[test]
    fn every_shipped_scenario_has_an_expected_outcome() {
        for name in shipped() {
            assert!(
                EXPECTED.iter().any(|(n, _)| *n == name),
                "{name} has no expected outcome in tests/actors.rs"
            );
        }
    }

    #[test]
    fn every_shipped_scenario_gives_its_expected_outcome_through_the_actors() {
        for name in shipped() {
            let Some(&(_, expected)) = EXPECTED.iter().find(|(n, _)| *n == name) else {
                continue;
            };
            let summary = run_actors(&setup(&name), RuntimeFlavor::CurrentThread);
            assert_eq!(summary.outcome, expected, "{name}: {}", summary.reason);
        }
    }
}

mod recording_rate {
    use super::*;

    /// The recording has its own rate: at the default 50 Hz on the default 50 ms lockstep
    /// every UAV samples two or three times per tick, every 20 ms of simulated time, and
    /// collecting the samples changes nothing in the run.
    #[test]
    fn frames_come_at_the_recording_rate_not_the_tick_rate() {
        let s = setup("paper-test1.toml");
        let period_s = 1.0 / s.record_rate_hz;
        assert!(
            s.lockstep_s > period_s,
            "the default tick is coarser than the recording"
        );
        let rt = runtime(RuntimeFlavor::CurrentThread).expect("runtime");
        let options = RunOptions {
            record_frames: true,
            ..RunOptions::default()
        };
        let run = rt
            .block_on(async { tokio::time::timeout(TIMEOUT, run_mission(&s, &options)).await })
            .expect("no deadlock")
            .expect("runs");
        let frames = &run.log.frames;
        let expected = (run.summary.sim_time_s / period_s).round() as usize;
        assert!(
            frames.len().abs_diff(expected) <= 1,
            "{} frames for {} s",
            frames.len(),
            run.summary.sim_time_s
        );
        for (j, f) in frames.iter().enumerate() {
            let t = (j + 1) as f64 * period_s;
            assert!(
                (f.time_s - t).abs() < 1e-9,
                "frame {j} at {} s, not {t} s",
                f.time_s
            );
            assert_eq!(f.positions_ned.len(), 2);
        }
        // Between samples the UAVs move: consecutive frames of one tick differ.
        let same_tick = frames
            .windows(2)
            .find(|w| w[0].k == w[1].k)
            .expect("two in a tick");
        assert_ne!(same_tick[0].positions_ned[0], same_tick[1].positions_ned[0]);
        let plain = skyrelay::mission::run_plain(&s).expect("plain run");
        assert_same(&plain, &run.summary, "recording vs plain loop");
    }
}
