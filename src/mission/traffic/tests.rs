//! The traffic rules' tests: who gives way to whom, on exact intents.

use super::*;

fn signal(uav: usize, carrying: bool, phase: Phase, intent: Vec<DVec3>) -> TrafficSignal {
    TrafficSignal {
        uav,
        phase,
        carrying,
        giving_way_to: None,
        time_s: 0.0,
        intent_ned: intent,
        promised_until_s: f64::INFINITY,
        max_speed_m_s: 0.0,
    }
}

fn line(from: DVec3, velocity: DVec3, n: usize, dt: f64) -> Vec<DVec3> {
    (0..n).map(|j| from + velocity * (j as f64 * dt)).collect()
}

#[test]
fn closest_approach_is_found_between_samples() {
    // Two UAVs cross at right angles; at the samples they are 1 m apart, halfway between
    // two samples they meet.
    let a = vec![DVec3::new(-0.5, 0.0, 0.0), DVec3::new(0.5, 0.0, 0.0)];
    let b = vec![DVec3::new(0.0, -0.5, 0.0), DVec3::new(0.0, 0.5, 0.0)];
    assert!(a[0].distance(b[0]) > 0.7 && a[1].distance(b[1]) > 0.7);
    assert!(closing_below(&a, &b, 0.1));
    assert!((closest_approach(a[0] - b[0], a[1] - b[1])).abs() < 1e-12);
}

#[test]
fn tracks_that_move_apart_or_stay_far_are_no_conflict() {
    let a = line(DVec3::ZERO, DVec3::X, 13, 0.25);
    // Starts 0.5 m away and moves off: never closer than at the start.
    let b = line(DVec3::new(0.0, 0.5, 0.0), DVec3::Y, 13, 0.25);
    assert!(!closing_below(&a, &b, 0.9));
    // Parallel, 2 m apart.
    let c = line(DVec3::new(0.0, 2.0, 0.0), DVec3::X, 13, 0.25);
    assert!(!closing_below(&a, &c, 0.9));
    // Head-on from 3 m: they would meet at 1 s.
    let d = line(DVec3::new(3.0, 0.0, 0.0), -2.0 * DVec3::X, 13, 0.25);
    assert!(closing_below(&a, &d, 0.9));
    // The threshold is what decides: the closest approach of a pass 0.8 m to the side.
    let e = line(DVec3::new(3.0, 0.8, 0.0), -2.0 * DVec3::X, 13, 0.25);
    assert!(closing_below(&a, &e, 0.81));
    assert!(!closing_below(&a, &e, 0.79));
}

#[test]
fn right_of_way_is_a_strict_order() {
    let p = vec![DVec3::ZERO];
    let carrier = signal(1, true, Phase::Transport, p.clone());
    let first = signal(0, false, Phase::ToPickup, p.clone());
    let returning = signal(0, false, Phase::Return, p.clone());
    let later = signal(2, false, Phase::ToPickup, p);
    let r = rules();
    assert!(r.has_right_of_way(&carrier, &first));
    assert!(!r.has_right_of_way(&first, &carrier));
    assert!(r.has_right_of_way(&first, &later));
    assert!(r.has_right_of_way(&later, &returning));
    assert!(!r.has_right_of_way(&returning, &later));
    for (a, b) in [(&carrier, &first), (&first, &later), (&later, &returning)] {
        assert_ne!(r.has_right_of_way(a, b), r.has_right_of_way(b, a));
    }
    // The order is the carrying order, not the UAVs' index.
    let reversed = TrafficRules {
        roles: Roles::chain(vec![2, 1, 0]).unwrap(),
        ..rules()
    };
    assert!(reversed.has_right_of_way(&later, &first));
    assert!(!reversed.has_right_of_way(&first, &later));
}

fn rules() -> TrafficRules {
    TrafficRules {
        roles: Roles::relay(3).unwrap(),
        handover_points_ned: vec![DVec3::new(10.0, 0.0, 0.0), DVec3::new(20.0, 0.0, 0.0)],
        handover_area_m: 2.0,
        separation_m: 0.9,
        passing_m: 0.6,
        sling_m: 0.0,
        team_points_ned: Vec::new(),
        team_area_m: 0.0,
    }
}

#[test]
fn the_uav_without_right_of_way_gives_way_and_the_other_flies_on() {
    let rules = rules();
    let a_path = line(DVec3::ZERO, DVec3::X, 13, 0.25);
    let b_path = line(DVec3::new(3.0, 0.0, 0.0), -DVec3::X, 13, 0.25);
    let a = signal(0, false, Phase::ToPickup, a_path.clone());
    let b = signal(1, false, Phase::ToPickup, b_path.clone());
    assert_eq!(
        rules.give_way_to(&b, &b_path, std::slice::from_ref(&a)),
        Some(0)
    );
    assert_eq!(
        rules.give_way_to(&a, &a_path, std::slice::from_ref(&b)),
        None
    );
    // Once b holds (its intent stops short), a still flies on; had b stopped in a's way,
    // a would give way to it too.
    let b_held = signal(
        1,
        false,
        Phase::ToPickup,
        vec![DVec3::new(2.9, 0.0, 0.0); 13],
    );
    assert_eq!(
        rules.give_way_to(&a, &a_path, std::slice::from_ref(&b_held)),
        Some(1)
    );
    let mut b_aside = b_held.clone();
    b_aside.intent_ned = vec![DVec3::new(2.0, 3.0, 0.0); 13];
    assert_eq!(rules.give_way_to(&a, &a_path, &[b_aside]), None);
}

#[test]
fn a_uav_passes_one_that_waits_for_it_closer_than_the_separation_but_not_through_it() {
    let rules = rules();
    let a_path = line(DVec3::ZERO, DVec3::X, 13, 0.25);
    let a = signal(0, false, Phase::ToPickup, a_path.clone());
    // b stands 0.75 m beside a's path: inside the separation, outside the passing margin.
    let mut b = signal(
        1,
        false,
        Phase::ToPickup,
        vec![DVec3::new(2.0, 0.75, 0.0); 13],
    );
    assert_eq!(
        rules.give_way_to(&a, &a_path, std::slice::from_ref(&b)),
        Some(1)
    );
    b.giving_way_to = Some(0);
    assert_eq!(
        rules.give_way_to(&a, &a_path, std::slice::from_ref(&b)),
        None
    );
    // Standing in a's way, it still stops a (the two then replan).
    b.intent_ned = vec![DVec3::new(2.0, 0.3, 0.0); 13];
    assert_eq!(
        rules.give_way_to(&a, &a_path, std::slice::from_ref(&b)),
        Some(1)
    );
}

#[test]
fn a_handover_pair_is_left_to_its_protocol_until_the_transfer_is_done() {
    let rules = rules();
    let h = DVec3::new(10.0, 0.0, 0.0);
    let giver = signal(0, true, Phase::Handover, vec![h; 13]);
    let receiver_path = line(h + DVec3::new(1.0, 0.0, 0.0), -DVec3::X, 13, 0.25);
    let receiver = signal(1, false, Phase::Pickup, receiver_path.clone());
    assert!(rules.left_to_handover(&giver, &receiver));
    assert_eq!(
        rules.give_way_to(&receiver, &receiver_path, std::slice::from_ref(&giver)),
        None
    );
    // Transfer done: the receiver carries, the giver no longer; they are traffic again.
    let giver_after = signal(0, false, Phase::Return, vec![h; 13]);
    let receiver_after = signal(1, true, Phase::Pickup, receiver_path.clone());
    assert!(!rules.left_to_handover(&giver_after, &receiver_after));
    // Outside the area they are traffic even before the transfer.
    let far = signal(
        1,
        false,
        Phase::ToPickup,
        vec![h + DVec3::new(5.0, 0.0, 0.0); 13],
    );
    assert!(!rules.left_to_handover(&giver, &far));
    // A pair that is not of one handover (0 and 2) is always traffic.
    let third = signal(2, false, Phase::Pickup, vec![h; 13]);
    assert!(!rules.left_to_handover(&giver, &third));
    // The pair is the roles' pair: with UAV 0 handing to UAV 2, 0 and 2 are the pair.
    let skip = TrafficRules {
        roles: Roles::chain(vec![0, 2, 1]).unwrap(),
        ..rules.clone()
    };
    assert!(skip.left_to_handover(&giver, &third));
    assert!(!skip.left_to_handover(&giver, &receiver));
}

#[test]
fn a_uav_starting_from_a_hold_waits_for_a_moving_one_without_the_right_of_way() {
    let rules = rules();
    // The carrier (right of way) would start towards where the returning UAV, already
    // moving, is heading: flying on it never waits for it, starting it does.
    let carrier_path = line(DVec3::ZERO, DVec3::X, 13, 0.25);
    let carrier = signal(1, true, Phase::Transport, carrier_path.clone());
    let returning = signal(
        0,
        false,
        Phase::Return,
        line(
            DVec3::new(2.0, 0.5, 0.0),
            DVec3::new(0.0, -0.2, 0.0),
            13,
            0.25,
        ),
    );
    let others = std::slice::from_ref(&returning);
    assert_eq!(rules.give_way_to(&carrier, &carrier_path, others), None);
    assert_eq!(
        rules.give_way_to_on_start(&carrier, &carrier_path, others),
        Some(0)
    );
    // One that moves away from the starter's path does not hold it.
    let leaving = signal(
        0,
        false,
        Phase::Return,
        line(
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            13,
            0.25,
        ),
    );
    assert_eq!(
        rules.give_way_to_on_start(&carrier, &carrier_path, &[leaving]),
        None
    );
}

#[test]
fn a_uav_crossing_under_a_carrier_gives_way_to_its_slung_load() {
    // The carrier flies east at 2 m/s; the other crosses north 1 m below its track, where
    // a 1 m cable's load hangs: 1 m from the carrier's centre, clear of a 0.9 m
    // separation, but through the load.
    let carrier = signal(
        0,
        true,
        Phase::Transport,
        line(DVec3::new(-3.0, 0.0, -10.0), 2.0 * DVec3::X, 13, 0.25),
    );
    let crossing = line(DVec3::new(0.0, -3.0, -9.0), 2.0 * DVec3::Y, 13, 0.25);
    let me = signal(1, false, Phase::ToPickup, crossing.clone());
    let rigid = rules();
    assert_eq!(
        rigid.give_way_to(&me, &crossing, std::slice::from_ref(&carrier)),
        None
    );
    let slung = TrafficRules {
        sling_m: 1.0,
        ..rules()
    };
    assert_eq!(
        slung.give_way_to(&me, &crossing, std::slice::from_ref(&carrier)),
        Some(0)
    );
    // Crossing 1 m above instead: clear of the load too.
    let above = line(DVec3::new(0.0, -3.0, -11.0), 2.0 * DVec3::Y, 13, 0.25);
    let me_above = signal(1, false, Phase::ToPickup, above.clone());
    assert_eq!(slung.give_way_to(&me_above, &above, &[carrier]), None);
}

/// The blind spot of swap-4 over the radio at 200 ms: uav4 backed up along its path to give
/// way to uav2 coming head-on, and uav2, seeing it move, flew on; where the back-up ended
/// uav4 stood still, too late for uav2 to stop (0.40 m between centres). A UAV giving way to
/// `me` whose intent comes to rest is given way to (at the passing distance) like one
/// standing still; one that keeps moving is not, and one that comes to rest without giving
/// way to `me` is left to give way itself.
#[test]
fn a_uav_that_gives_way_by_backing_up_to_a_stop_is_not_run_into() {
    let r = rules();
    // uav1 (right of way) flies +X at 2 m/s from 0; uav2 starts 3 m ahead and backs up
    // +X at 0.5 m/s for 1 s, then stands at 3.5 m for the rest of the 3 s horizon.
    let me_path = line(DVec3::ZERO, 2.0 * DVec3::X, 13, 0.25);
    let me = signal(0, false, Phase::ToPickup, me_path.clone());
    let backing: Vec<DVec3> = (0..13)
        .map(|j| DVec3::new(3.0 + 0.5 * (j as f64 * 0.25).min(1.0), 0.0, 0.0))
        .collect();
    let mut other = signal(1, false, Phase::ToPickup, backing);
    other.giving_way_to = Some(0);
    assert!(!other.standing_still() && other.comes_to_rest());
    assert_eq!(r.give_way_to(&me, &me_path, &[other.clone()]), Some(1));
    // Backing up for the whole horizon (faster than uav1 closes in: it is never caught).
    let mut away = signal(
        1,
        false,
        Phase::ToPickup,
        line(3.0 * DVec3::X, 2.5 * DVec3::X, 13, 0.25),
    );
    away.giving_way_to = Some(0);
    assert!(!away.comes_to_rest());
    assert_eq!(r.give_way_to(&me, &me_path, &[away]), None);
    // Coming to rest without giving way to uav1: it is its own to give way.
    other.giving_way_to = None;
    assert_eq!(r.give_way_to(&me, &me_path, &[other]), None);
}
