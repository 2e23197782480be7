//! The rigid-load set held still: RotorTM's six-robot box, the lever rule on a bar, and
//! refused input.

use glam::DQuat;

use super::{AttachedCable, RigidLoad, RigidSet};
use crate::DVec3;
use crate::dynamics::ActuatorCommand;
use crate::physics::fixtures::{DT, G, vehicle};
use crate::physics::{CableMode, Motion, Vehicle};

/// Holders straight above each attach point of `load` on cables of `length_m`.
fn hung(load: RigidLoad, attach_body_m: &[DVec3], length_m: f64, motion: Motion) -> RigidSet {
    hung_with_thrust(load, attach_body_m, length_m, motion, &[])
}

/// [`hung`], holder `i`'s rotors giving `thrusts_n[i]` [N] from the start (zero if absent).
fn hung_with_thrust(
    load: RigidLoad,
    attach_body_m: &[DVec3],
    length_m: f64,
    motion: Motion,
    thrusts_n: &[f64],
) -> RigidSet {
    let vehicles: Vec<Vehicle> = attach_body_m
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let mut v = vehicle(0.3, load.point_ned(*r) - DVec3::Z * length_m, motion);
            v.state.thrust_n = thrusts_n.get(i).copied().unwrap_or(0.0);
            v
        })
        .collect();
    let cables = attach_body_m
        .iter()
        .enumerate()
        .map(|(i, r)| AttachedCable {
            vehicle: i,
            load: 0,
            attach_body_m: *r,
            length_m,
        })
        .collect();
    RigidSet::new(G, vehicles, vec![load], cables).expect("a valid set")
}

/// RotorTM's FedEx box (`load_params/fedex_box_payload.yaml`) and its six attach points
/// (`attach_mechanism/cable/6_robots_fedex_box_0_5m.yaml`), z up there, so z = −0.2286 m here.
fn rotortm_box() -> (RigidLoad, Vec<DVec3>) {
    let load = RigidLoad::at_rest(
        0.25,
        DVec3::new(0.000601, 0.000589, 0.01076),
        DVec3::new(0.0, 0.0, -5.0),
    );
    let (x, y, z) = (0.3048, 0.3048, -0.2286);
    let attach = vec![
        DVec3::new(x, -y, z),
        DVec3::new(x, y, z),
        DVec3::new(-x, y, z),
        DVec3::new(-x, -y, z),
        DVec3::new(x, 0.0, z),
        DVec3::new(-x, 0.0, z),
    ];
    (load, attach)
}

/// Steps `set` for `seconds` and returns the largest displacement of load 0's centre [m] and
/// rotation [rad] from where it started.
fn hold(set: &mut RigidSet, seconds: f64) -> (f64, f64) {
    let start = set.loads()[0];
    let (mut moved, mut turned) = (0.0_f64, 0.0_f64);
    for _ in 0..(seconds / DT).round() as usize {
        set.step(DT);
        assert!(set.events().is_empty(), "{:?}", set.events());
        let now = set.loads()[0];
        moved = moved.max(now.position_ned.distance(start.position_ned));
        turned = turned.max(rotation_rad(start.world_from_body, now.world_from_body));
    }
    (moved, turned)
}

/// The angle of the rotation from `a` to `b` [rad], accurate near zero (`angle_between`'s
/// `acos` is not: it reads 3e-8 rad for a rounding).
fn rotation_rad(a: DQuat, b: DQuat) -> f64 {
    2.0 * (a.inverse() * b).xyz().length().asin()
}

#[test]
fn rotortms_six_robot_box_on_vertical_cables_pulls_0_409_n_on_each_and_stays_put_for_10_s() {
    let (load, attach) = rotortm_box();
    let mut set = hung(load, &attach, 0.5, Motion::Pinned);
    // Six vertical cables on a box constrain three of its freedoms: A is singular and the
    // minimum-norm tensions are the equal split m g / 6 = 0.40875 N.
    let share = 0.25 * G / 6.0;
    assert!((share - 0.409).abs() < 5e-4);
    for s in set.status() {
        assert_eq!(s.mode, CableMode::Taut);
        assert!((s.tension_n - share).abs() <= 1e-9 * share, "{s:?}");
    }
    let (moved, turned) = hold(&mut set, 10.0);
    assert!(moved < 1e-9 && turned < 1e-9, "{moved} m, {turned} rad");
    for s in set.status() {
        assert!((s.tension_n - share).abs() <= 1e-9 * share, "{s:?}");
    }
}

/// A 1 kg bar along x held `d1` and `d2` from its centre of mass.
fn bar(d1: f64, d2: f64) -> (RigidLoad, Vec<DVec3>) {
    let load = RigidLoad::at_rest(
        1.0,
        DVec3::new(1e-3, 0.09, 0.09),
        DVec3::new(1.0, 2.0, -5.0),
    );
    (
        load,
        vec![DVec3::new(-d1, 0.0, 0.0), DVec3::new(d2, 0.0, 0.0)],
    )
}

#[test]
fn a_bar_held_off_centre_by_anchored_holders_takes_the_lever_rule_shares_for_10_s() {
    let (d1, d2) = (0.3, 0.7);
    let (load, attach) = bar(d1, d2);
    let mut set = hung(load, &attach, 1.0, Motion::Pinned);
    let shares = [G * d2 / (d1 + d2), G * d1 / (d1 + d2)];
    let check = |set: &RigidSet| {
        for (s, share) in set.status().iter().zip(shares) {
            assert!(
                (s.tension_n - share).abs() <= 1e-9 * share,
                "{s:?} against {share}"
            );
        }
    };
    check(&set);
    let (moved, turned) = hold(&mut set, 10.0);
    assert!(moved < 1e-9 && turned < 1e-9, "{moved} m, {turned} rad");
    check(&set);
}

#[test]
fn a_bar_held_off_centre_by_hovering_holders_stays_in_equilibrium_for_10_s() {
    let (d1, d2) = (0.25, 0.55);
    let (load, attach) = bar(d1, d2);
    let shares = [G * d2 / (d1 + d2), G * d1 / (d1 + d2)];
    // Each holder's thrust carries itself and its share.
    let thrusts = shares.map(|share| 0.3 * G + share);
    let mut set = hung_with_thrust(load, &attach, 1.0, Motion::Free, &thrusts);
    for (i, thrust_n) in thrusts.into_iter().enumerate() {
        let command = ActuatorCommand {
            thrust_n,
            torque_body_nm: DVec3::ZERO,
        };
        set.set_command(i, command, Default::default());
    }
    let holders: Vec<DVec3> = set
        .vehicles()
        .iter()
        .map(|v| v.state.position_ned)
        .collect();
    let (moved, turned) = hold(&mut set, 10.0);
    assert!(moved < 1e-9 && turned < 1e-9, "{moved} m, {turned} rad");
    for (v, p) in set.vehicles().iter().zip(&holders) {
        assert!(v.state.position_ned.distance(*p) < 1e-9);
    }
    for (s, share) in set.status().iter().zip(shares) {
        assert!(
            (s.tension_n - share).abs() <= 1e-9 * share,
            "{s:?} against {share}"
        );
    }
}

#[test]
fn a_tilted_box_hangs_its_weight_on_its_cables_whatever_its_attitude() {
    // Four cables on RotorTM's box, the box turned 20° about z and the holders anchored
    // above the turned corners: the vertical tensions still sum to the weight and, by the
    // box's symmetry, share it equally.
    let (mut load, attach) = rotortm_box();
    load.world_from_body = DQuat::from_rotation_z(20f64.to_radians());
    let mut set = hung(load, &attach[..4], 0.5, Motion::Pinned);
    for s in set.status() {
        assert!((s.tension_n - 0.25 * G / 4.0).abs() < 1e-9, "{s:?}");
    }
    let (moved, turned) = hold(&mut set, 2.0);
    assert!(moved < 1e-9 && turned < 1e-9, "{moved} m, {turned} rad");
}

#[test]
fn bad_rigid_sets_are_refused_naming_the_field() {
    let (load, attach) = bar(0.5, 0.5);
    let vehicles = vec![vehicle(0.3, DVec3::new(0.0, 0.0, -7.0), Motion::Pinned)];
    let cable = |length_m| AttachedCable {
        vehicle: 0,
        load: 0,
        attach_body_m: attach[0],
        length_m,
    };
    let mut flat = load;
    flat.inertia_body_kg_m2.y = 0.0;
    let e = RigidSet::new(G, vehicles.clone(), vec![flat], vec![cable(3.0)]).expect_err("I");
    assert!(e.to_string().contains("loads[0].inertia_body_kg_m2"), "{e}");
    let mut skew = load;
    skew.world_from_body = DQuat::from_xyzw(0.0, 0.0, 0.1, 1.0);
    let e = RigidSet::new(G, vehicles.clone(), vec![skew], vec![cable(3.0)]).expect_err("q");
    assert!(e.to_string().contains("loads[0].world_from_body"), "{e}");
    let e = RigidSet::new(G, vehicles.clone(), vec![load], vec![cable(1.0)]).expect_err("far");
    assert!(
        e.to_string().contains("cables[0]") && e.to_string().contains("beyond"),
        "{e}"
    );
    let mut stray = cable(3.0);
    stray.load = 1;
    let e = RigidSet::new(G, vehicles, vec![load], vec![stray]).expect_err("load");
    assert!(e.to_string().contains("cables[0].load"), "{e}");
}
