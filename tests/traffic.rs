//! UAV–UAV deconfliction (`src/mission/traffic.rs`): on seeds where independently planned
//! paths meet in time, the UAVs touch without it (and the run fails), and with it one gives
//! way and the mission completes with no contact. Run with `--release`.

use skyrelay::mission::{MissionSummary, OutcomeKind, run_plain};

fn run(name: &str, seed: u64, deconflict: bool) -> MissionSummary {
    run_with(name, seed, deconflict, &[])
}

fn run_with(name: &str, seed: u64, deconflict: bool, more: &[(&str, &str)]) -> MissionSummary {
    let path = format!("{}/scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let seed = seed.to_string();
    let flag = deconflict.to_string();
    let mut overrides = vec![("seed", seed.as_str()), ("sim.deconflict", flag.as_str())];
    overrides.extend_from_slice(more);
    let sc = skyrelay::scenario::load_with_overrides(&path, &overrides).expect("scenario loads");
    let s = run_plain(&sc).expect("mission runs");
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
    ("relay", 113),
    ("relay", 262),
    ("three-uav", 145),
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

/// Mid-air seeds 27 and 234: after the transfer the two UAVs stand in each other's way (the
/// giver, returning, gives way to the carrier beside it, and the carrier waits for the giver
/// standing within the passing distance). Without replanning (`sim.replan_after_s = 0`) both
/// hold until the time limit, and the reason says so; with it the giver's new path (planned
/// from where it stands, beside the carrier) takes it away, and the carrier starts again only
/// once the giver's path no longer closes in on it (`TrafficRules::give_way_to_on_start`):
/// both complete with no contact (on seed 234 the giver came within 0.26 m of the carrier
/// before that rule).
#[test]
fn two_uavs_in_each_others_way_replan_or_the_reason_names_the_hold() {
    for seed in [27, 234] {
        let s = run_with("mid-air", seed, true, &[("sim.replan_after_s", "0")]);
        assert_eq!(s.outcome, OutcomeKind::Failed);
        assert!(
            s.reason.contains("; it had held since t = ")
                && s.reason.contains("giving way to uav1"),
            "{}",
            s.reason
        );
        assert!(s.safety.contacts.is_empty(), "{:?}", s.safety.contacts);
        // The same, as data: a time limit, stuck with a hold that gives way to uav1.
        let cause = serde_json::to_value(&s.cause).expect("json");
        assert_eq!(cause["kind"], "time-limit", "{cause}");
        assert_eq!(cause["stuck"]["hold"]["giving_way_to"], "uav1", "{cause}");
        assert_eq!(s.reason, s.cause.to_string());

        let s = run("mid-air", seed, true);
        assert_eq!(
            s.outcome,
            OutcomeKind::Completed,
            "seed {seed}: {}",
            s.reason
        );
        assert!(s.safety.contacts.is_empty(), "{:?}", s.safety.contacts);
        assert!(s.uavs[0].replans >= 1, "seed {seed}: uav1 did not replan");
    }
}
