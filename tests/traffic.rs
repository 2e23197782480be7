//! UAV–UAV deconfliction (`src/mission/traffic.rs`): on seeds where independently planned
//! paths meet in time, the UAVs touch without it (and the run fails), and with it one gives
//! way and the mission completes with no contact. Run with `--release`.

use skyrelay::mission::MissionSetup;
use skyrelay::mission::{MissionSummary, OutcomeKind, run_setup};
use skyrelay::scenario::Scenario;

fn run(name: &str, seed: u64, deconflict: bool) -> MissionSummary {
    let path = format!("{}/scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let seed = seed.to_string();
    let flag = deconflict.to_string();
    let sc = Scenario::load_with_overrides(
        &path,
        &[("seed", seed.as_str()), ("sim.deconflict", flag.as_str())],
    )
    .expect("scenario loads");
    let s = run_setup(&MissionSetup::from_scenario(&sc)).expect("mission runs");
    eprintln!("{name} seed {seed} deconflict {deconflict}: {}", s.reason);
    s
}

fn uav_contacts(s: &MissionSummary) -> usize {
    s.safety.contacts.iter().filter(|c| c.kind == "uav").count()
}

/// Seeds of the shipped missions on which two UAVs touch without deconfliction
/// (`cargo run --release --example safety_seeds -- --seeds 300 --set sim.deconflict=false`
/// lists them).
const CROSSINGS: &[(&str, u64)] = &[
    ("relay", 121),
    ("relay", 217),
    ("three-uav", 201),
    ("mid-air", 62),
];

#[test]
fn without_deconfliction_crossing_paths_touch_and_fail_the_run() {
    for &(name, seed) in CROSSINGS {
        let s = run(name, seed, false);
        assert!(uav_contacts(&s) >= 1, "{name} seed {seed}: no UAV contact");
        assert_eq!(s.outcome, OutcomeKind::Failed, "{name} seed {seed}");
        assert!(s.uavs.iter().all(|u| u.gave_way == 0));
    }
}

#[test]
fn with_deconfliction_one_uav_gives_way_and_the_mission_completes() {
    for &(name, seed) in CROSSINGS {
        let s = run(name, seed, true);
        assert_eq!(
            s.outcome,
            OutcomeKind::Completed,
            "{name} seed {seed}: {}",
            s.reason
        );
        assert!(s.safety.contacts.is_empty(), "{:?}", s.safety.contacts);
        let gave_way: u32 = s.uavs.iter().map(|u| u.gave_way).sum();
        assert!(gave_way >= 1, "{name} seed {seed}: nobody gave way");
        // The closest two UAVs came stays above both spheres.
        assert!(
            s.safety.min_separation_m.is_some_and(|d| d > 0.4),
            "min separation {:?}",
            s.safety.min_separation_m
        );
    }
}

/// A run that ends at the time limit while a UAV gives way says so: mid-air seed 27 (one of
/// the seeds where the two UAVs stand in each other's way after the transfer and the replan
/// fails; README, "Safety on every seed").
#[test]
fn a_time_limit_reason_names_the_hold_in_progress() {
    let s = run("mid-air", 27, true);
    assert_eq!(s.outcome, OutcomeKind::Failed);
    assert!(
        s.reason.contains("; it had held since t = ") && s.reason.contains("giving way to uav1"),
        "{}",
        s.reason
    );
    assert!(s.safety.contacts.is_empty(), "{:?}", s.safety.contacts);
    // The same, as data: a time limit, stuck with a hold that gives way to uav1.
    let cause = serde_json::to_value(&s.cause).expect("json");
    assert_eq!(cause["kind"], "time-limit", "{cause}");
    assert_eq!(cause["stuck"]["hold"]["giving_way_to"], "uav1", "{cause}");
    assert_eq!(s.reason, s.cause.to_string());
}
