//! The harness's own tests: what it promises about injection, faults added while running,
//! holds, refusals, and the property tests' shrinking and reproduction. (The tests to copy
//! are in `harness.rs`.)

use std::process::Command as Process;

use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestError, TestRng, TestRunner};
use skyrelay::fault::{Direction, Fault, FaultKind, Window};
use skyrelay::mission::{Endpoint, OutcomeKind, RadioBody, RadioMessage, UavEvent};
use skyrelay_actors::harness::cases::{CaseSpace, ScenarioCase, cases};
use skyrelay_actors::harness::{Engine, SimBuilder, Stop};

fn short_relay() -> String {
    format!("{}/tests/data/sweep-short.toml", env!("CARGO_MANIFEST_DIR"))
}

fn attached_at(sim: &skyrelay_actors::harness::Sim, uav: usize) -> Option<f64> {
    sim.events().iter().find_map(|e| match e.uav_event(uav) {
        Some(UavEvent::Attached { time_s, .. }) => Some(*time_s),
        _ => None,
    })
}

/// A stale inheritance injected before the real one is the one the receiver's estimator
/// applies at its grip (the first per handover wins): the injection arrived, and the
/// estimate follows it.
#[test]
fn an_injected_inheritance_reaches_the_receivers_estimator() {
    let run = |inject: bool| {
        let mut sim = SimBuilder::from_file(short_relay()).build().expect("loads");
        if inject {
            let message = RadioMessage {
                from: Endpoint::Coordinator,
                to: Endpoint::Estimator(1),
                sent_tick: 0,
                body: RadioBody::InheritMass {
                    handover: 0,
                    payload_mass_kg: 0.5,
                },
            };
            sim.inject(1.0, message).expect("inject");
        }
        let stop = sim
            .run_until(200.0, |sim| attached_at(sim, 1).is_some())
            .expect("runs");
        assert_eq!(stop, Stop::Met);
        sim.step().expect("one more tick: the estimator's answer");
        (
            sim.uav(1).next_estimate_kg,
            sim.environment().radio.stats().injected,
        )
    };
    let (plain_kg, none) = run(false);
    let (injected_kg, one) = run(true);
    assert_eq!((none, one), (0, 1));
    assert!((plain_kg - 0.1).abs() < 0.03, "inherited {plain_kg}");
    assert!((injected_kg - 0.5).abs() < 0.03, "inherited {injected_kg}");
}

/// A crash of a UAV's mission software added while running is the one written in the
/// scenario, tick for tick, on the actors (the UAV actor panics and its supervisor restarts
/// it) and on the plain loop; and it changes the run.
#[test]
fn a_uav_crash_applied_while_running_equals_the_same_crash_in_the_scenario() {
    let (at_s, reboot_s) = (12.0, 2.0);
    let from_file = SimBuilder::from_file(short_relay())
        .set("faults.0.kind", "crash")
        .set("faults.0.actor", "uav")
        .set("faults.0.uav", "uav2")
        .set("faults.0.at_s", at_s.to_string())
        .set("faults.0.reboot_s", reboot_s.to_string())
        .build()
        .expect("loads");
    let mut file = from_file;
    let file_summary = file.run_to_end().expect("runs");
    for engine in [Engine::Actors, Engine::Plain] {
        let mut sim = SimBuilder::from_file(short_relay())
            .engine(engine)
            .build()
            .expect("loads");
        sim.run_until_time(at_s - 1.0).expect("runs");
        sim.apply_fault(Fault {
            window: Window {
                start_s: at_s,
                end_s: f64::INFINITY,
            },
            kind: FaultKind::Crash {
                agent: skyrelay::fault::Agent::Uav(1),
                restart: true,
                reboot_s,
            },
        })
        .expect("apply");
        let summary = sim.run_to_end().expect("runs");
        assert_eq!(sim.digest(), file.digest(), "{engine:?}");
        assert!(summary.deterministic_eq(&file_summary), "{engine:?}");
    }
    let mut clean = SimBuilder::from_file(short_relay()).build().expect("loads");
    clean.run_to_end().expect("runs");
    assert_ne!(clean.digest(), file.digest());
}

/// A fault added while running is the same fault as one written in the scenario: the two
/// runs agree tick for tick, on the actors and on the plain loop.
#[test]
fn a_fault_applied_while_running_equals_the_same_fault_in_the_scenario() {
    let (at_s, duration_s) = (12.0, 1.5);
    let from_file = |engine| {
        let mut sim = SimBuilder::from_file(short_relay())
            .set("faults.0.kind", "blackout")
            .set("faults.0.uav", "uav1")
            .set("faults.0.at_s", at_s.to_string())
            .set("faults.0.duration_s", duration_s.to_string())
            .engine(engine)
            .build()
            .expect("loads");
        let s = sim.run_to_end().expect("runs");
        (sim.digest(), s)
    };
    let applied = |engine| {
        let mut sim = SimBuilder::from_file(short_relay())
            .engine(engine)
            .build()
            .expect("loads");
        // Before the window: messages leaving at `now` have left already, so a radio
        // fault starting exactly now would miss the ones sent at that instant.
        sim.run_until_time(at_s - 1.0).expect("runs");
        let index = sim
            .apply_fault(Fault {
                window: Window {
                    start_s: at_s,
                    end_s: at_s + duration_s,
                },
                kind: FaultKind::Blackout { link: Some(0) },
            })
            .expect("apply");
        assert_eq!(index, 0);
        let s = sim.run_to_end().expect("runs");
        (sim.digest(), s)
    };
    let (file_digest, file_summary) = from_file(Engine::Actors);
    assert!(
        file_summary.faults[0].dropped.unwrap_or(0) > 0,
        "the blackout dropped nothing"
    );
    for engine in [Engine::Actors, Engine::Plain] {
        let (digest, summary) = applied(engine);
        assert_eq!(digest, file_digest, "{engine:?}");
        assert!(summary.deterministic_eq(&file_summary), "{engine:?}");
    }
    // And without the fault the run differs: the digest sees it.
    let mut clean = SimBuilder::from_file(short_relay()).build().expect("loads");
    clean.run_to_end().expect("runs");
    assert_ne!(clean.digest(), file_digest);
}

/// A hold keeps messages (in order) and loses none; the released ones arrive in the next
/// tick.
#[test]
fn a_held_link_keeps_its_messages_and_delivers_them_on_release() {
    let mut sim = SimBuilder::from_file(short_relay()).build().expect("loads");
    sim.run_until_time(5.0).expect("runs");
    sim.hold_link(1, Direction::Uplink).expect("hold");
    let heard = sim.coordinator().expect("running").uavs[1].telemetry_sent_tick;
    sim.run_until_time(6.0).expect("runs");
    let during = sim.coordinator().expect("running").uavs[1].telemetry_sent_tick;
    let held = sim.environment().radio.held();
    assert!(held >= 15, "held {held} messages in 1 s");
    // Nothing sent after the hold began got through (uav2's link: 0.1 s, two ticks).
    assert!(
        during.zip(heard).is_some_and(|(d, h)| d <= h + 2),
        "heard {during:?} during the hold, {heard:?} before"
    );
    let release_tick = sim.ticks();
    assert_eq!(
        sim.release_link(1, Direction::Uplink).expect("release"),
        held
    );
    sim.step().expect("runs");
    // The held telemetry arrived at once: the newest of it was sent in the last 0.1 s of
    // the hold (what was sent later is still on its way, as usual).
    let after = sim.coordinator().expect("running").uavs[1]
        .telemetry_sent_tick
        .expect("heard");
    assert!(
        after + 3 >= release_tick,
        "newest telemetry sent at tick {after}, released at {release_tick}"
    );
    let summary = sim.run_to_end().expect("runs");
    assert_eq!(
        summary.outcome,
        OutcomeKind::Completed,
        "{}",
        summary.reason
    );
    assert_eq!(summary.radio.lost, 0);
}

/// Impossible requests are refused with a reason, never a panic.
#[test]
fn impossible_requests_are_refused_by_name() {
    let mut sim = SimBuilder::from_file(short_relay()).build().expect("loads");
    sim.run_until_time(2.0).expect("runs");
    let message = RadioMessage {
        from: Endpoint::Coordinator,
        to: Endpoint::Uav(0),
        sent_tick: 0,
        body: RadioBody::Command(skyrelay::mission::Command::Release),
    };
    let past = sim.inject(1.0, message.clone()).expect_err("in the past");
    assert!(past.to_string().contains("in the past"), "{past}");
    let nobody = RadioMessage {
        to: Endpoint::Uav(7),
        ..message
    };
    let e = sim.inject(3.0, nobody).expect_err("no UAV 7");
    assert!(e.to_string().contains("no UAV 7"), "{e}");
    let e = sim.hold_link(9, Direction::Both).expect_err("no UAV 9");
    assert!(e.to_string().contains("no UAV 9"), "{e}");
    let backwards = Fault {
        window: Window {
            start_s: 5.0,
            end_s: 4.0,
        },
        kind: FaultKind::Blackout { link: None },
    };
    let e = sim.apply_fault(backwards).expect_err("end before start");
    assert!(e.to_string().contains("fault window"), "{e}");
    let e = SimBuilder::from_file(short_relay())
        .set("comms.latency_s", "-1")
        .build()
        .expect_err("negative latency");
    assert!(format!("{e:#}").contains("comms.latency_s"), "{e:#}");
    let summary = sim.run_to_end().expect("the refusals changed nothing");
    assert_eq!(
        summary.outcome,
        OutcomeKind::Completed,
        "{}",
        summary.reason
    );
}

/// Shrinking ends in the smallest failing scenario, written as a TOML file, with a command
/// that reproduces the failure; one millisecond less latency passes.
#[test]
fn shrinking_ends_in_a_minimal_scenario_that_skyrelay_run_reproduces() {
    let dir = std::env::temp_dir().join(format!("skyrelay-cases-test-{}", std::process::id()));
    // SAFETY: no other thread of this test binary reads the environment while this test runs
    // (cases.rs reads SKYRELAY_CASE_DIR only inside `check`, called below on this thread).
    unsafe { std::env::set_var("SKYRELAY_CASE_DIR", &dir) };
    let bound_s = 3.0;
    let property = |case: ScenarioCase| -> Result<(), TestCaseError> {
        case.check(Engine::Plain, |sim| {
            let summary = sim.run_to_end().map_err(|e| e.to_string())?;
            match summary.handovers[0].sync_time_s {
                Some(s) if s <= bound_s => Ok(()),
                other => Err(format!("sync time {other:?} s > {bound_s} s")),
            }
        })
    };
    let space = CaseSpace {
        max_latency_s: 4.0,
        max_loss: 0.0,
        max_seed: 50,
        ..CaseSpace::default()
    };
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases: 16,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]),
    );
    let result = runner.run(&cases(short_relay(), space), property);
    let Err(TestError::Fail(why, minimal)) = result else {
        panic!("the property should fail: {result:?}");
    };
    let why = why.to_string();
    eprintln!("{why}");
    assert!(why.contains("--- reproduce with ---"), "{why}");
    assert!(why.contains("skyrelay run"), "{why}");
    assert!(why.contains("[comms]"), "the TOML is in the message: {why}");
    // The written file reproduces it through the binary.
    let path = minimal.write(&dir).expect("written");
    let sync_of = |extra: &[&str]| -> f64 {
        let out = Process::new(env!("CARGO_BIN_EXE_skyrelay"))
            .arg("run")
            .arg(&path)
            .args(["--json", "-"])
            .args(extra)
            .output()
            .expect("skyrelay runs");
        let json: serde_json::Value =
            serde_json::from_slice(&out.stdout).expect("a JSON summary on stdout");
        json["handovers"][0]["sync_time_s"]
            .as_f64()
            .expect("a sync time")
    };
    assert!(sync_of(&[]) > bound_s, "skyrelay run does not reproduce it");
    // Minimal: 1 ms less latency passes (latency shrinks on a 1 ms grid), and the seed
    // shrank as far as it could while failing.
    let less = minimal.latency_s - 0.001;
    let (uav1, uav2) = (
        format!("comms.link.0.latency_s={less}"),
        format!("comms.link.1.latency_s={less}"),
    );
    assert!(
        minimal.latency_s > 0.0 && sync_of(&["--set", &uav1, "--set", &uav2]) <= bound_s,
        "not minimal: {minimal:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A stray `Release` reaching the giver of a two-phase mid-air handover before the receiver
/// holds changes nothing: the giver lets go only while it feels the receiver holding too.
/// Under the distance trigger the same message drops the payload: the trigger releases on
/// the word alone (the article's protocol), so the check is what keeps two-phase safe.
#[test]
fn a_stray_release_never_drops_the_payload_in_a_two_phase_mid_air_handover() {
    let mid_air = format!("{}/../scenarios/mid-air.toml", env!("CARGO_MANIFEST_DIR"));
    let run = |protocol: &str| {
        let mut sim = SimBuilder::from_file(&mid_air)
            .set("handover.protocol", protocol)
            .build()
            .expect("loads");
        // On the way to the handover, carrying the payload, 5 s after leaving the pickup.
        let stop = sim
            .run_until(300.0, |sim| {
                sim.uav(0).attached && sim.uav(0).phase == skyrelay::mission::Phase::Transport
            })
            .expect("runs");
        assert_eq!(stop, Stop::Met);
        sim.run_until_time(sim.time_s() + 5.0).expect("runs");
        assert!(sim.uav(0).attached);
        let stray = RadioMessage {
            from: Endpoint::Coordinator,
            to: Endpoint::Uav(0),
            sent_tick: sim.ticks(),
            body: RadioBody::Command(skyrelay::mission::Command::Release),
        };
        let at = sim.time_s() + 1.0;
        sim.inject(at, stray).expect("inject");
        sim.run_to_end().expect("runs")
    };
    let two_phase = run("two-phase");
    assert_eq!(
        two_phase.outcome,
        OutcomeKind::Completed,
        "{}",
        two_phase.reason
    );
    assert!(!two_phase.payload.dropped);
    let trigger = run("distance-trigger");
    assert!(
        trigger.payload.dropped,
        "the distance trigger releases on the word alone: {} {:?}",
        trigger.reason, trigger.payload
    );
    assert_eq!(trigger.outcome, OutcomeKind::Failed);
}

/// `finish` gives what `skyrelay run` gives (the same summary and the recorder's event log,
/// with the harness's typed events in the same order), and `edit_setup` changes the mission
/// in code: a second payload gram moves the run.
#[test]
fn finish_gives_skyrelay_runs_results_and_edit_setup_changes_the_mission() {
    let mut sim = SimBuilder::from_file(short_relay()).build().expect("loads");
    while sim.step().expect("runs") {}
    let uav_events: Vec<_> = sim
        .events()
        .iter()
        .filter_map(|e| match &e.what {
            skyrelay_actors::harness::What::Uav { uav, event } => Some((*uav, *event)),
            _ => None,
        })
        .collect();
    let digest = sim.digest();
    let summary = sim.summary();
    let run = sim.finish().expect("finishes");
    assert!(run.summary.deterministic_eq(&summary));
    let logged: Vec<_> = run.log.events.iter().map(|e| (e.uav, e.event)).collect();
    assert_eq!(logged, uav_events);
    let command = skyrelay_actors::commands::run_blocking(
        &skyrelay_actors::commands::load_setup(short_relay().as_ref(), None, &[]).expect("loads"),
        skyrelay_actors::cli::RuntimeFlavor::CurrentThread,
        &skyrelay_actors::RunOptions::default(),
    )
    .expect("runs");
    assert!(
        command.summary.deterministic_eq(&summary),
        "skyrelay run's path agrees"
    );
    let mut heavier = SimBuilder::from_file(short_relay())
        .edit_setup(|s| s.payload_mass_kg += 0.001)
        .build()
        .expect("loads");
    heavier.run_to_end().expect("runs");
    assert_ne!(heavier.digest(), digest);
}

/// The tracing capture also sees the actors on the multi-thread runtime's worker threads,
/// and the same story as on the current thread.
#[test]
fn the_capture_sees_the_actors_on_every_runtime() {
    let story = |engine| {
        let mut sim = SimBuilder::from_file(short_relay())
            .engine(engine)
            .capture_tracing("info")
            .build()
            .expect("loads");
        sim.run_to_end().expect("runs");
        let mut lines: Vec<(String, String)> = sim
            .trace()
            .expect("captured")
            .records()
            .into_iter()
            .filter(|r| r.in_span("uav") || r.in_span("estimator") || r.in_span("coordinator"))
            .map(|r| (format!("{:?}", r.spans), r.message))
            .collect();
        // Actors on different threads log in their own order within a tick.
        lines.sort();
        lines
    };
    let current = story(Engine::Actors);
    assert!(
        current
            .iter()
            .any(|(_, m)| m.contains("inherits the giver's estimate"))
    );
    assert_eq!(story(Engine::ActorsMultiThread), current);
}
