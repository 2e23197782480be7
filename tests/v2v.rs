//! Traffic signals over the vehicle-to-vehicle radio (`sim.v2v = "radio"`) and RMADER's delay
//! check (`src/mission/lockstep/v2v.rs`, `src/mission/traffic/seen.rs`,
//! `src/mission/uav/promise.rs`). Run with `--release`.

use skyrelay::mission::{MissionSummary, OutcomeKind};

mod common;

fn uav_contacts(s: &MissionSummary) -> usize {
    s.safety.contacts.iter().filter(|c| c.kind == "uav").count()
}

/// The first tick at which a UAV gives way to another in `name` at `seed` over the radio:
/// (tick, the one that gives way, the one it gives way to).
fn first_give_way(name: &str, seed: u64) -> Option<(u64, usize, usize)> {
    let seed = seed.to_string();
    let (mut p, _) = common::assembled(name, &[("seed", &seed), ("sim.v2v", "radio")]);
    while let Some(t) = p.step() {
        if let Some(r) = t.reports.iter().find(|r| r.traffic.giving_way_to.is_some()) {
            return Some((t.end.k, r.uav, r.traffic.giving_way_to.unwrap_or(0)));
        }
    }
    None
}

/// `name` at `seed` over the radio, the signals of `from` to `to` held over ticks
/// `[hold_from, hold_to)` (a committed trajectory delayed far beyond the check window), with
/// the delay check `check`.
fn with_signals_held(
    name: &str,
    seed: u64,
    check: bool,
    (from, to): (usize, usize),
    (hold_from, hold_to): (u64, u64),
) -> MissionSummary {
    let (seed, check) = (seed.to_string(), check.to_string());
    let (mut p, report) = common::assembled(
        name,
        &[
            ("seed", &seed),
            ("sim.v2v", "radio"),
            ("sim.v2v_delay_check", &check),
        ],
    );
    loop {
        let k = p.schedule.ticks_run();
        if k == hold_from {
            p.schedule.hold_v2v(from, to).expect("between ticks");
        }
        if k == hold_to {
            p.schedule.release_v2v(from, to).expect("between ticks");
        }
        if p.step().is_none() {
            break;
        }
    }
    p.schedule.summary(&report)
}

/// Crossings of the shipped missions (seeds where, without deconfliction, two UAVs touch:
/// `tests/traffic.rs`) and how long before the first give-way the signals of the UAV given way
/// to stop reaching the one that gives way [ticks].
const HELD: &[(&str, u64, u64)] = &[
    ("relay", 113, 80),
    ("relay", 262, 40),
    ("three-uav", 145, 40),
];

/// The signals of the UAV with the right of way stop reaching the one that must give way to
/// it, from 2–4 s before the give-way for 20 s (far beyond the check window, here one tick:
/// the links have no latency). With the delay check the receiver's promise of the other runs
/// out a tick later, it assumes the other anywhere within its top speed of the last promised
/// point, and holds: no contact, the mission completes. Without it, the receiver trusts the
/// stale intent (the other standing where it promised to be 3 s on) and flies into it.
#[test]
fn a_committed_trajectory_delayed_beyond_the_check_window_is_never_flown_into() {
    for &(name, seed, lead) in HELD {
        let (k, gives, to) = first_give_way(name, seed).expect("a UAV gives way");
        let held = (k - lead, k + 400);
        let with = with_signals_held(name, seed, true, (to, gives), held);
        assert_eq!(
            (with.outcome, uav_contacts(&with)),
            (OutcomeKind::Completed, 0),
            "{name} seed {seed}, signals of uav{} to uav{} held: {}",
            to + 1,
            gives + 1,
            with.reason
        );
        let without = with_signals_held(name, seed, false, (to, gives), held);
        assert!(
            uav_contacts(&without) >= 1,
            "{name} seed {seed}: without the check no contact ({})",
            without.reason
        );
    }
}

/// Every link loses 10 % of what it carries (the coordinator's radio and each pair's
/// vehicle-to-vehicle link): the signals that get through keep the UAVs apart on the
/// crossing seeds and on the first seeds of every multi-UAV mission, with no contact and the
/// closest two UAVs came above both spheres; and the loss really acted on the signals.
#[test]
fn lost_v2v_signals_never_bring_two_uavs_inside_their_separation() {
    let mut cases: Vec<(&str, u64)> = vec![
        ("relay", 113),
        ("relay", 262),
        ("three-uav", 145),
        ("mid-air", 62),
    ];
    for name in [
        "relay",
        "mid-air",
        "three-uav",
        "delay-500ms",
        "moving-obstacle",
    ] {
        cases.extend((1..=3).map(|s| (name, s)));
    }
    for (name, seed) in cases {
        let seed_s = seed.to_string();
        let (mut p, report) = common::assembled(
            name,
            &[
                ("seed", &seed_s),
                ("sim.v2v", "radio"),
                ("comms.loss", "0.1"),
                ("comms.link", "[]"),
            ],
        );
        p.run_to_end(&mut |_| {});
        let s = p.schedule.summary(&report);
        let v2v = p.schedule.environment().v2v.stats();
        assert!(
            v2v.lost > v2v.sent / 20 && v2v.lost < v2v.sent / 5,
            "{name} seed {seed}: {v2v:?}"
        );
        assert_eq!(uav_contacts(&s), 0, "{name} seed {seed}: {}", s.reason);
        assert!(
            s.safety.min_separation_m.is_some_and(|d| d > 0.4),
            "{name} seed {seed}: min separation {:?}",
            s.safety.min_separation_m
        );
    }
}

/// A radio without latency, loss or faults, and without the delay check, delivers every
/// signal at the tick start the ideal broadcast does, and the receivers trust it as the ideal
/// broadcast's: the same summary as `sim.v2v = "ideal"`. (The pairs draw from their own
/// streams, so the coordinator's radio is not moved either.)
#[test]
fn a_perfect_radio_without_the_check_flies_the_ideal_broadcasts_mission() {
    for (name, seed) in [("relay", 113), ("mid-air", 62), ("relay", 2)] {
        let seed = seed.to_string();
        let run = |v2v: &str| {
            let setup = common::scenario(
                name,
                &[
                    ("seed", &seed),
                    ("sim.v2v", v2v),
                    ("sim.v2v_delay_check", "false"),
                    ("comms.link", "[]"),
                ],
            );
            skyrelay::mission::run_plain(&setup).expect("runs")
        };
        let (ideal, radio) = (run("ideal"), run("radio"));
        assert!(
            ideal.deterministic_eq(&radio),
            "{name} seed {seed}: {} / {}",
            ideal.reason,
            radio.reason
        );
        let gave_way: u32 = ideal.uavs.iter().map(|u| u.gave_way).sum();
        assert!(gave_way > 0 || name != "relay" || seed != "113");
    }
}

/// One draw of the randomized radio campaign on three-uav (`fault_campaign --only "radio,
/// two-phase" --run N --scenario three-uav` prints it): the two-phase protocol over the v2v
/// radio with the delay check, every link's latency, jitter and loss, and one blackout of
/// `blackout_uav`'s link for `duration_s` from `at_s`.
fn three_uav_campaign_draw(
    seed: &str,
    (latency_s, jitter_s, loss): (&str, &str, &str),
    (blackout_uav, at_s, duration_s): (&str, &str, &str),
) -> skyrelay::mission::MissionSetup {
    let faults = format!(
        r#"[{{ kind = "blackout", uav = "{blackout_uav}", at_s = {at_s}, duration_s = {duration_s} }}]"#
    );
    common::scenario(
        "three-uav",
        &[
            ("seed", seed),
            ("handover.protocol", "two-phase"),
            ("sim.v2v", "radio"),
            ("comms.latency_s", latency_s),
            ("comms.jitter_s", jitter_s),
            ("comms.loss", loss),
            ("comms.link", "[]"),
            ("faults", &faults),
        ],
    )
}

/// The randomized radio campaign's three-uav run 128 (`fault_campaign --only "radio,
/// two-phase" --run 128 --scenario three-uav`): uav2's link blacked out for 10 s from 134.4 s,
/// just as it lets go at the second handover's platform. Blacked out, it holds there for the
/// ball of a UAV it no longer hears; it is in phase `return` all the while. The coordinator
/// clears the receiver (uav3) only once it sees the giver on its way out (moving level at
/// `GIVER_MOVING_M_S` or more, or `giver_clear_m` = 0.9 m from the handover point), not as
/// soon as it hears it in phase `return`: the mission completes with the pair as far apart
/// as the two level moves keep them (1 m). (Cleared on the phase alone, uav3 moved in onto
/// the standing giver: 13.8 cm of contact, 0.262 m between centres.)
#[test]
fn a_relay_receiver_moves_in_only_once_the_giver_is_seen_out_of_the_way() {
    let setup = three_uav_campaign_draw(
        "129",
        (
            "0.3765100120954705",
            "0.1301883564648818",
            "0.08422509908500322",
        ),
        ("uav2", "134.38114496070176", "9.991799678769953"),
    );
    let clear_m = skyrelay::mission::giver_clear_m(&setup);
    assert!((clear_m - 0.9).abs() < 1e-12, "{clear_m}");
    let s = skyrelay::mission::run_plain(&setup).expect("runs");
    assert_eq!(
        (s.outcome, uav_contacts(&s)),
        (OutcomeKind::Completed, 0),
        "{}",
        s.reason
    );
    let closest = s.safety.min_separation_m.expect("three UAVs");
    assert!(closest > clear_m - 0.05, "closest two UAVs {closest} m");
}

/// The randomized radio campaign's three-uav run 143: uav1's link blacked out from 138.1 s
/// while it returns home. uav2, the second handover's giver, has let go and started its exit
/// (so uav3 is cleared and moves in) when the delay check's ball around uav1's last promised
/// point reaches it, and it holds mid-exit at 143.05 s. The receiver then meets the held
/// giver as traffic (a UAV standing still), not as the pair the protocol keeps apart, and
/// stops short of it: no contact. (Left to the protocol, uav3 moved in onto it: 4.3 cm of
/// contact at 145.06 s, 0.357 m between centres.)
#[test]
fn a_relay_receiver_stops_short_of_a_giver_held_on_its_way_out() {
    let setup = three_uav_campaign_draw(
        "144",
        (
            "0.04340501469996616",
            "0.04350300876653393",
            "0.04880119133609298",
        ),
        ("uav1", "138.09534306517995", "6.7896557114887806"),
    );
    let s = skyrelay::mission::run_plain(&setup).expect("runs");
    assert_eq!(
        (s.outcome, uav_contacts(&s)),
        (OutcomeKind::Completed, 0),
        "{}",
        s.reason
    );
    let closest = s.safety.min_separation_m.expect("three UAVs");
    assert!(closest > 0.45, "closest two UAVs {closest} m");
}
