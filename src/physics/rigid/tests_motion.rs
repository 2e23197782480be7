//! The rigid-load set in motion against closed forms: a bifilar torsion pendulum, the two
//! normal modes of a body on one cable, energy on a taut unforced system, and momentum of a
//! free tumbling system through its snaps.

use glam::DQuat;

use super::{AttachedCable, RigidLoad, RigidSet};
use crate::DVec3;
use crate::dynamics::ActuatorCommand;
use crate::physics::fixtures::{DT, G, mean_period, vehicle};
use crate::physics::{CableMode, Motion};

/// Times [s] at which `signal` crosses zero upwards over `steps` steps (linear interpolation).
fn upward_crossings(
    set: &mut RigidSet,
    steps: usize,
    signal: impl Fn(&RigidSet) -> f64,
) -> Vec<f64> {
    let mut crossings = Vec::new();
    let mut previous = signal(set);
    for k in 1..=steps {
        set.step(DT);
        assert_eq!(set.capped_steps(), 0);
        let now = signal(set);
        if previous < 0.0 && now >= 0.0 {
            crossings.push((k - 1) as f64 * DT + DT * previous / (previous - now));
        }
        previous = now;
    }
    crossings
}

#[test]
fn a_bar_on_two_vertical_cables_twists_with_the_bifilar_period() {
    // Twist θ about the vertical: each end moves b θ sideways, each cable leans b θ / L and
    // pulls m g / 2, so I_z θ̈ = −m g b² θ / L: T = 2π √(I_z L / (m g b²)).
    let (m, b, length, iz) = (1.0, 0.5, 1.0, 1.0 / 12.0);
    let mut load = RigidLoad::at_rest(m, DVec3::new(1e-3, iz, iz), DVec3::new(0.0, 0.0, -5.0));
    let attach = [DVec3::new(-b, 0.0, 0.0), DVec3::new(b, 0.0, 0.0)];
    let holders =
        attach.map(|r| vehicle(0.3, load.point_ned(r) - DVec3::Z * length, Motion::Pinned));
    // Twisted by θ0 the ends move 2 b sin(θ0/2) sideways: the bar hangs that much higher.
    let theta0 = 2f64.to_radians();
    load.world_from_body = DQuat::from_rotation_z(theta0);
    let aside = 2.0 * b * (0.5 * theta0).sin();
    load.position_ned.z =
        holders[0].state.position_ned.z + (length * length - aside * aside).sqrt();
    let cables = (0..2)
        .map(|i| AttachedCable {
            vehicle: i,
            load: 0,
            attach_body_m: attach[i],
            length_m: length,
        })
        .collect();
    let mut set = RigidSet::new(G, holders.to_vec(), vec![load], cables).expect("valid");
    let yaw = |s: &RigidSet| {
        let x = s.loads()[0].world_from_body * DVec3::X;
        x.y.atan2(x.x)
    };
    let crossings = upward_crossings(&mut set, 12_000, yaw);
    let period = mean_period(&crossings);
    let expected = std::f64::consts::TAU * (iz * length / (m * G * b * b)).sqrt();
    assert!(crossings.len() >= 9, "{crossings:?}");
    // The 2° amplitude's own lengthening is below 1e-4 (the lift of the bar is second order).
    assert!(
        (period / expected - 1.0).abs() < 5e-4,
        "{period} s against {expected} s"
    );
}

/// A body of mass `m` and pitch inertia `iy` hung by one cable of length `l` from a pinned
/// holder at its point `d` above its centre of mass, the cable at `phi` and the body at
/// `theta` from the vertical (x–z plane), at rest.
fn on_one_cable(m: f64, iy: f64, l: f64, d: f64, phi: f64, theta: f64) -> RigidSet {
    let holder = vehicle(0.3, DVec3::new(0.0, 0.0, -10.0), Motion::Pinned);
    // NED: the attach point l below the holder, swung by φ towards +x; the body pitched by θ
    // about +y carries its centre d further along (sin θ, 0, cos θ).
    let attach = holder.state.position_ned + DVec3::new(phi.sin(), 0.0, phi.cos()) * l;
    let mut load = RigidLoad::at_rest(
        m,
        DVec3::new(iy, iy, 0.5 * iy),
        attach + DVec3::new(theta.sin(), 0.0, theta.cos()) * d,
    );
    load.world_from_body = DQuat::from_rotation_y(theta);
    let cable = AttachedCable {
        vehicle: 0,
        load: 0,
        attach_body_m: DVec3::new(0.0, 0.0, -d),
        length_m: l,
    };
    RigidSet::new(G, vec![holder], vec![load], vec![cable]).expect("valid")
}

fn pitch(set: &RigidSet) -> f64 {
    let z = set.loads()[0].world_from_body * DVec3::Z;
    z.x.atan2(z.z)
}

#[test]
fn a_body_on_one_cable_swings_in_the_two_normal_modes_of_its_closed_form() {
    // Small angles φ (cable), θ (body): M = [m l², m l d; m l d, m d² + I], K = diag(m g l,
    // m g d); det(K − ω² M) = 0, and the mode (φ, θ) ∝ (ω² d / (g − ω² l), 1).
    let (m, iy, l, d) = (1.0, 0.05, 1.0, 0.2);
    let (m11, m12, m22) = (m * l * l, m * l * d, m * d * d + iy);
    let (k11, k22) = (m * G * l, m * G * d);
    let a = m11 * m22 - m12 * m12;
    let b = -(k11 * m22 + k22 * m11);
    let c = k11 * k22;
    let root = (b * b - 4.0 * a * c).sqrt();
    for omega2 in [(-b - root) / (2.0 * a), (-b + root) / (2.0 * a)] {
        let ratio = omega2 * d / (G - omega2 * l);
        let theta0 = 1f64.to_radians() / ratio.abs().max(1.0);
        let mut set = on_one_cable(m, iy, l, d, ratio * theta0, theta0);
        let expected = std::f64::consts::TAU / omega2.sqrt();
        let steps = (10.0 * expected / DT) as usize;
        let crossings = upward_crossings(&mut set, steps, pitch);
        let period = mean_period(&crossings);
        assert!(
            (period / expected - 1.0).abs() < 1e-3,
            "mode ω² = {omega2}: {period} s against {expected} s"
        );
    }
}

#[test]
fn a_taut_undamped_unforced_body_on_one_cable_keeps_its_energy() {
    // Released far from the small angles (cable 25°, body −40°), 10 s.
    let mut set = on_one_cable(1.0, 0.05, 1.0, 0.2, 25f64.to_radians(), -40f64.to_radians());
    let energy = |s: &RigidSet| s.kinetic_energy_j() + s.potential_energy_j();
    let e0 = energy(&set);
    let mut worst: f64 = 0.0;
    let mut swing: f64 = 0.0;
    for _ in 0..10_000 {
        set.step(DT);
        assert_eq!(set.status()[0].mode, CableMode::Taut);
        worst = worst.max((energy(&set) - e0).abs());
        swing = swing.max(set.kinetic_energy_j());
    }
    // Measured: a few 1e-10 J drift against about 1 J of kinetic energy in the swing.
    assert!(swing > 0.5, "{swing} J");
    assert!(worst < 1e-8, "energy drift {worst} J");
}

#[test]
fn a_tumbling_free_system_keeps_its_angular_momentum_and_falls_with_g_through_its_snaps() {
    // Two unpowered vehicles on slack cables to a box, everything spinning about z and the
    // box also tumbling about x; the vehicles drift out, their cables snap taut and hold.
    let mut load = RigidLoad::at_rest(
        0.8,
        DVec3::new(0.02, 0.03, 0.04),
        DVec3::new(0.0, 0.0, -20.0),
    );
    load.angular_velocity_body_rad_s = DVec3::new(0.7, 0.0, 1.5);
    let spin = DVec3::new(0.0, 0.0, 1.5);
    let attach = [DVec3::new(0.3, 0.05, -0.1), DVec3::new(-0.3, 0.0, 0.1)];
    let mut vehicles = Vec::new();
    for (i, r) in attach.iter().enumerate() {
        let out = if i == 0 { DVec3::X } else { -DVec3::X };
        let p = load.point_ned(*r) + out * 0.97;
        let mut v = vehicle(0.3, p, Motion::AttitudeLocked);
        v.state.velocity_ned = spin.cross(p - load.position_ned) + out * 0.2;
        v.state.thrust_n = 0.0;
        vehicles.push(v);
    }
    let cables = (0..2)
        .map(|i| AttachedCable {
            vehicle: i,
            load: 0,
            attach_body_m: attach[i],
            length_m: 1.0,
        })
        .collect();
    let mut set = RigidSet::new(G, vehicles, vec![load], cables).expect("valid");
    for i in 0..2 {
        set.set_command(
            i,
            ActuatorCommand {
                thrust_n: 0.0,
                torque_body_nm: DVec3::ZERO,
            },
            Default::default(),
        );
    }
    assert!(set.status().iter().all(|s| s.mode == CableMode::Slack));
    let total_mass = 0.8 + 0.6;
    let (p0, l0) = (set.momentum_ned(), set.angular_momentum_about_centre_ned());
    let mut snaps = 0;
    for k in 1..=3000 {
        set.step(DT);
        snaps += set.events().iter().filter(|e| e.impulse_n_s > 0.0).count();
        let t = k as f64 * DT;
        let p = set.momentum_ned();
        let expected = p0 + DVec3::Z * (total_mass * G * t);
        assert!(
            (p - expected).length() < 1e-9 * expected.length(),
            "at {t} s: {p} against {expected}"
        );
        let l = set.angular_momentum_about_centre_ned();
        assert!(
            (l - l0).length() < 1e-9 * l0.length(),
            "at {t} s: {l} against {l0}"
        );
    }
    assert!(snaps >= 2, "both cables snap taut: {snaps}");
}

#[test]
fn a_bar_swinging_under_free_holders_with_constant_thrust_keeps_its_energy() {
    // Holders free to translate under a constant thrust (attitude locked level): the thrust
    // is a constant force with the potential T z, so KE + m g (−z) + Σ T_i z_i is conserved
    // while every cable stays taut. The bar starts turning and moving.
    let mut load = RigidLoad::at_rest(
        1.0,
        DVec3::new(1e-3, 1.0 / 12.0, 1.0 / 12.0),
        DVec3::new(0.0, 0.0, -5.0),
    );
    let attach = [DVec3::new(-0.5, 0.0, 0.0), DVec3::new(0.5, 0.0, 0.0)];
    let thrusts = [0.3 * G + 0.5 * G, 0.3 * G + 0.5 * G];
    let vehicles = (0..2)
        .map(|i| {
            let mut v = vehicle(
                0.3,
                load.point_ned(attach[i]) - DVec3::Z,
                Motion::AttitudeLocked,
            );
            v.state.thrust_n = thrusts[i];
            v
        })
        .collect();
    load.velocity_ned = DVec3::new(0.2, -0.1, 0.0);
    // Turning about the vertical (a pitch rate would move an end towards its holder at once).
    load.angular_velocity_body_rad_s = DVec3::new(0.0, 0.0, 0.2);
    let cables = (0..2)
        .map(|i| AttachedCable {
            vehicle: i,
            load: 0,
            attach_body_m: attach[i],
            length_m: 1.0,
        })
        .collect();
    let mut set = RigidSet::new(G, vehicles, vec![load], cables).expect("valid");
    for (i, thrust_n) in thrusts.into_iter().enumerate() {
        set.set_command(
            i,
            ActuatorCommand {
                thrust_n,
                torque_body_nm: DVec3::ZERO,
            },
            Default::default(),
        );
    }
    let energy = |s: &RigidSet| {
        let thrust: f64 = s
            .vehicles()
            .iter()
            .zip(thrusts)
            .map(|(v, t)| t * v.state.position_ned.z)
            .sum();
        s.kinetic_energy_j() + s.potential_energy_j() + thrust
    };
    let e0 = energy(&set);
    let mut worst: f64 = 0.0;
    for _ in 0..2000 {
        set.step(DT);
        assert!(set.events().is_empty(), "{:?}", set.events());
        assert!(
            set.status()
                .iter()
                .all(|s| s.mode == CableMode::Taut && s.tension_n > 0.5),
            "{:?}",
            set.status()
        );
        worst = worst.max((energy(&set) - e0).abs());
    }
    assert!(worst < 1e-8, "energy drift {worst} J");
}
