//! A slung load flown along a rest-to-rest leg by the report's controller, on the physics
//! body set (UAV and load integrated together): the plain reference (the UAV follows the plan,
//! the load swings after it) against the flatness reference (`control::slung`: the load
//! follows the plan shifted down by the cable).

use skyrelay::DVec3;
use skyrelay::control::slung::carrier_reference;
use skyrelay::control::{ControllerConfig, HierarchicalController};
use skyrelay::dynamics::{Disturbance, QuadState, QuadrotorParams};
use skyrelay::physics::{BodySet, Cable, CableMode, Motion, PointLoad, Vehicle};
use skyrelay::trajectory::Trajectory;

const G: f64 = 9.81;
const DT: f64 = 0.001;
const UAV_KG: f64 = 0.3;
const LOAD_KG: f64 = 0.1;
const CABLE_M: f64 = 1.0;

/// What a flight along the leg gave.
#[derive(Debug)]
struct Flight {
    /// Largest swing angle (cable from the vertical) at any step [deg].
    max_swing_deg: f64,
    /// Largest swing angle from 1 s after the plan stopped to the end [deg].
    residual_swing_deg: f64,
    /// Largest distance of the load from the plan shifted down by the cable [m].
    max_load_error_m: f64,
}

fn leg(metres: f64, seconds: f64) -> Trajectory {
    let start = DVec3::new(0.0, 0.0, -10.0);
    Trajectory::septic(&[start, start + DVec3::X * metres], &[seconds], 0.0).expect("a leg")
}

/// Flies `leg` and 6 s of hover after it, the load hanging at rest on its `cable_m` cable
/// under the UAV at the start; with `flatness_cable_m` the flatness reference computed for a
/// cable of that length, else the plain reference.
fn fly(leg: &Trajectory, flatness_cable_m: Option<f64>, cable_m: f64) -> Flight {
    let params = QuadrotorParams {
        mass_kg: UAV_KG,
        gravity_m_s2: G,
        ..QuadrotorParams::default()
    };
    let start = leg.start_point();
    let uav = Vehicle {
        state: QuadState::hovering(start, UAV_KG + LOAD_KG, G),
        params: params.clone(),
        motion: Motion::Free,
    };
    let load = PointLoad {
        mass_kg: LOAD_KG,
        position_ned: start + DVec3::Z * cable_m,
        velocity_ned: DVec3::ZERO,
    };
    let cable = Cable {
        vehicle: 0,
        load: 0,
        length_m: cable_m,
    };
    let mut set = BodySet::new(G, vec![uav], vec![load], vec![cable]).expect("a valid set");
    let mut controller =
        HierarchicalController::new(&ControllerConfig::default(), &params).expect("defaults");
    controller.reset(&set.vehicles()[0].state);
    let stop_s = leg.duration_s();
    let steps = ((stop_s + 6.0) / DT).round() as usize;
    let mut flight = Flight {
        max_swing_deg: 0.0,
        residual_swing_deg: 0.0,
        max_load_error_m: 0.0,
    };
    for k in 0..steps {
        let t = k as f64 * DT;
        let plan = leg.at(t);
        let reference = match flatness_cable_m {
            Some(l) => {
                let [snap, crackle] = leg.snap_crackle_at(t);
                carrier_reference(&plan, snap, crackle, l, G, UAV_KG, LOAD_KG)
            }
            None => plan,
        };
        let state = set.vehicles()[0].state;
        let command = controller.update(&reference, &state, UAV_KG + LOAD_KG, DT);
        set.set_command(0, command, Disturbance::default());
        set.step(DT);
        assert_eq!(set.status()[0].mode, CableMode::Taut, "slack at {t} s");
        let uav = set.vehicles()[0].state.position_ned;
        let load = set.loads()[0].position_ned;
        let hang = load - uav;
        let swing_deg = hang.truncate().length().atan2(hang.z).to_degrees();
        flight.max_swing_deg = flight.max_swing_deg.max(swing_deg);
        if t + DT >= stop_s + 1.0 {
            flight.residual_swing_deg = flight.residual_swing_deg.max(swing_deg);
        }
        let wanted = leg.at(t + DT).position_ned + DVec3::Z * cable_m;
        flight.max_load_error_m = flight.max_load_error_m.max(load.distance(wanted));
    }
    assert_eq!(set.capped_steps(), 0);
    flight
}

#[test]
fn on_a_leg_the_vehicle_can_follow_the_flatness_reference_halves_the_loads_error() {
    // 8 m rest to rest in 8 s (peak 0.94 m/s²). Measured: the load's largest distance from
    // its plan 0.121 m plain, 0.065 m with the flatness reference; the swing at most 6.3° and
    // 6.0°.
    let leg = leg(8.0, 8.0);
    let plain = fly(&leg, None, CABLE_M);
    let flat = fly(&leg, Some(CABLE_M), CABLE_M);
    println!("plain {plain:?}\nflatness {flat:?}");
    assert!(plain.max_load_error_m > 0.1, "plain {plain:?}");
    assert!(
        flat.max_load_error_m < 0.6 * plain.max_load_error_m,
        "flatness {flat:?} against plain {plain:?}"
    );
    // The reference is only as good as its model: computed for a 2 m cable, the load on its
    // 1 m cable strays farther.
    let wrong = fly(&leg, Some(2.0), CABLE_M);
    assert!(
        wrong.max_load_error_m > 1.3 * flat.max_load_error_m,
        "wrong cable {wrong:?} against the right one {flat:?}"
    );
}

#[test]
fn at_the_septic_laws_stop_the_flatness_reference_leaves_more_swing_than_the_plain_one() {
    // Why the mission does not fly it (README, "Flying a slung load"): the septic law stops
    // with a jump in snap, so the flatness reference's acceleration jumps by L·s/g there, a
    // tilt step that the report's vehicle (2 N·m on 0.2416 kg·m²: 8 rad/s²) follows only
    // slowly; the swing it leaves is larger than the plain reference's. Measured on 8 m in
    // 8 s: 1.76° against 0.61° from 1 s after the stop; on 8 m in 4 s: 31.6° against 5.0°.
    let leg = leg(8.0, 8.0);
    let plain = fly(&leg, None, CABLE_M);
    let flat = fly(&leg, Some(CABLE_M), CABLE_M);
    assert!(
        flat.residual_swing_deg > 2.0 * plain.residual_swing_deg,
        "flatness {flat:?} against plain {plain:?}"
    );
}
