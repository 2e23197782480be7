//! Flying a slung load in closed loop (issue 30, "Flying it"): the swing damping of
//! [`crate::control::swing`] against its linear model and against the plain controller, and
//! the mass estimators reading the load through the cable.
//!
//! The model check uses a test stand: the vehicle's attitude locked level
//! ([`Motion::AttitudeLocked`]), its thrust holding the height and its horizontal force set
//! to exactly `m̂ μ` (a force on the body), so that the four-state model of
//! [`SwingPlant::axis_model`] is the whole truth up to the small-angle terms. With the
//! report's attitude loop in the way (the other tests) the model is only a guide: that loop
//! follows a 3.6 rad/s pitch oscillation at about 94 % of its amplitude (its 800 rad/s
//! reference filter's `η̈_d`, averaged over the 1 ms step, does not match the plant's
//! double integration of it), which slows the plain controller's swing decay from the
//! model's 0.535 /s to 0.50 /s.

use glam::DVec3;
use nalgebra::Vector4;

use super::fixtures::{DT, G};
use super::{BodySet, Cable, CableMode, Motion, PointLoad, Vehicle};
use crate::control::swing::{SwingDamper, SwingMeasurement, SwingPlant};
use crate::control::{ControlGains, ControllerConfig, HierarchicalController};
use crate::dynamics::{Disturbance, QuadState, QuadrotorParams};
use crate::estimate::{Estimator, EstimatorConfig, EstimatorInput, EstimatorKind, MassEstimator};
use crate::trajectory::ReferenceSample;

const UAV_KG: f64 = 0.3;
const LOAD_KG: f64 = 0.1;
const CABLE_M: f64 = 1.0;
const HOVER: DVec3 = DVec3::new(0.0, 0.0, -10.0);

fn params() -> QuadrotorParams {
    QuadrotorParams {
        mass_kg: UAV_KG,
        gravity_m_s2: G,
        ..QuadrotorParams::default()
    }
}

/// The UAV hovering at `at` with the load on its cable `swing_rad` north of straight down,
/// both at rest.
fn slung(at: DVec3, swing_rad: f64) -> BodySet {
    slung_moving(at, swing_rad, Motion::Free)
}

fn slung_moving(at: DVec3, swing_rad: f64, motion: Motion) -> BodySet {
    let p = params();
    let uav = Vehicle {
        state: QuadState::hovering(at, UAV_KG + LOAD_KG, G),
        params: p,
        motion,
    };
    let load = PointLoad {
        mass_kg: LOAD_KG,
        position_ned: at + DVec3::new(swing_rad.sin(), 0.0, swing_rad.cos()) * CABLE_M,
        velocity_ned: DVec3::ZERO,
    };
    let cable = Cable {
        vehicle: 0,
        load: 0,
        length_m: CABLE_M,
    };
    BodySet::new(G, vec![uav], vec![load], vec![cable]).expect("a valid set")
}

fn swing_of(set: &BodySet) -> SwingMeasurement {
    let (v, l) = (&set.vehicles()[0].state, &set.loads()[0]);
    SwingMeasurement::between(
        v.position_ned,
        v.velocity_ned,
        l.position_ned,
        l.velocity_ned,
    )
}

fn plant() -> SwingPlant {
    SwingPlant {
        gains: ControlGains::default(),
        vehicle_kg: UAV_KG,
        load_kg: LOAD_KG,
        mass_estimate_kg: UAV_KG + LOAD_KG,
        cable_m: CABLE_M,
        gravity_m_s2: G,
    }
}

fn tuned() -> SwingDamper {
    SwingDamper::tuned(&plant()).expect("a valid plant")
}

/// Flies `set` for `seconds` after `reference` (time from the start) with the controller
/// knowing the total mass, the damper (if any) shaping the reference; returns the load's
/// north offset from the UAV at every step and the time of the step.
fn fly(
    set: &mut BodySet,
    reference: impl Fn(f64) -> ReferenceSample,
    damping: Option<SwingDamper>,
    seconds: f64,
) -> Vec<(f64, f64)> {
    let p = params();
    let mut controller =
        HierarchicalController::new(&ControllerConfig::default(), &p).expect("default gains");
    controller.reset(&set.vehicles()[0].state);
    let steps = (seconds / DT).round() as usize;
    let mut offsets = Vec::with_capacity(steps);
    for k in 0..steps {
        let t = k as f64 * DT;
        let swing = swing_of(set);
        let wanted = reference(t);
        let shaped = damping.map_or(wanted, |d| d.shape(&wanted, &swing));
        let state = set.vehicles()[0].state;
        let command = controller.update(&shaped, &state, UAV_KG + LOAD_KG, DT);
        set.set_command(0, command, Disturbance::default());
        set.step(DT);
        assert_eq!(set.status()[0].mode, CableMode::Taut, "slack at {t} s");
        offsets.push((t + DT, swing_of(set).offset_ned.x));
    }
    assert_eq!(set.capped_steps(), 0);
    offsets
}

/// The test stand of the module docs for `seconds` from a `swing_rad` swing, with `damper`
/// (none: the plain PD); returns `(t, d_north)` at every step.
fn test_stand(damper: Option<SwingDamper>, swing_rad: f64, seconds: f64) -> Vec<(f64, f64)> {
    let gains = ControlGains::default();
    let m_hat = UAV_KG + LOAD_KG;
    let mut set = slung_moving(HOVER, swing_rad, Motion::AttitudeLocked);
    let steps = (seconds / DT).round() as usize;
    let mut offsets = Vec::with_capacity(steps);
    for k in 0..steps {
        let s = set.vehicles()[0].state;
        let e = s.position_ned - HOVER;
        let axis =
            |i: usize| -gains.position[i].kp * e[i] - gains.position[i].kd * s.velocity_ned[i];
        let swing = swing_of(&set);
        let extra = damper.map_or(DVec3::ZERO, |d| d.acceleration_ned(&swing));
        let mu = DVec3::new(axis(0), axis(1), axis(2)) + extra;
        // Level attitude: the thrust holds the height, the horizontal force is m̂ μ exactly.
        let command = crate::dynamics::ActuatorCommand {
            thrust_n: m_hat * (G - mu.z),
            torque_body_nm: DVec3::ZERO,
        };
        let push = Disturbance {
            force_ned_n: DVec3::new(m_hat * mu.x, m_hat * mu.y, 0.0),
            ..Disturbance::default()
        };
        set.set_command(0, command, push);
        set.step(DT);
        assert_eq!(set.status()[0].mode, CableMode::Taut, "slack at step {k}");
        offsets.push(((k + 1) as f64 * DT, swing_of(&set).offset_ned.x));
    }
    offsets
}

/// The largest gap [m] between `flown` and the linear model's `d(t)` (north axis, from rest
/// with the load `swing_rad` off), the model solved exactly by its matrix exponential.
fn gap_to_model(flown: &[(f64, f64)], damping: [f64; 2], swing_rad: f64) -> f64 {
    let model = plant().axis_model(0, damping);
    let start = Vector4::new(0.0, 0.0, CABLE_M * swing_rad.sin(), 0.0);
    flown
        .iter()
        .step_by(50)
        .map(|&(t, d)| ((model * t).exp() * start)[2] - d)
        .fold(0.0, |worst: f64, gap| worst.max(gap.abs()))
}

#[test]
fn on_a_test_stand_the_swing_follows_the_linear_model_with_and_without_damping() {
    let swing = 3f64.to_radians();
    let d0 = CABLE_M * swing.sin();
    let damper = tuned();
    for (name, d, gains) in [
        ("plain", None, [0.0, 0.0]),
        ("damped", Some(damper), damper.gains()[0]),
    ] {
        let flown = test_stand(d, swing, 20.0);
        let gap = gap_to_model(&flown, gains, swing);
        assert!(
            gap < 0.01 * d0,
            "{name}: {gap} m off the model (d0 = {d0} m)"
        );
        // The comparison can tell a wrong gain: the model with k_s 20 % off (or, plain, a
        // 0.2 /s rate gain) is farther from the flight than the tolerance.
        let wrong = if d.is_some() {
            [gains[0] * 1.2, gains[1]]
        } else {
            [0.2, 0.0]
        };
        let off = gap_to_model(&flown, wrong, swing);
        assert!(off > 0.03 * d0, "{name}: a wrong gain is only {off} m off");
    }
}

/// The largest |swing angle| [rad] in `[from_s, to_s)` of a flight's north offsets.
fn swing_between(offsets: &[(f64, f64)], from_s: f64, to_s: f64) -> f64 {
    offsets
        .iter()
        .filter(|(t, _)| *t >= from_s && *t < to_s)
        .map(|(_, x)| (x / CABLE_M).asin().abs())
        .fold(0.0, f64::max)
}

#[test]
fn with_the_reports_controller_damping_settles_a_swinging_load_faster() {
    let swing = 10f64.to_radians();
    let settle = |damper: Option<SwingDamper>| {
        let mut set = slung(HOVER, swing);
        let offsets = fly(&mut set, |_| ReferenceSample::hold(HOVER), damper, 12.0);
        swing_between(&offsets, 6.0, 12.0)
    };
    let (plain, damped) = (settle(None), settle(Some(tuned())));
    // Measured: 0.62° plain, 0.33° damped (0.54×). The model promises more (its slowest
    // decay 0.81 /s against 0.535 /s, e^{−1.6} ≈ 0.19× over 6 s): the gains sit where the
    // model's two modes meet, which the report's attitude loop (module docs) shifts.
    assert!(plain > 0.4f64.to_radians(), "plain: {plain} rad");
    assert!(
        damped < 0.6 * plain,
        "damped {damped} rad against plain {plain} rad"
    );
}

/// Hovers with the load hanging (swinging `swing_rad` at the start) and `kind`'s estimate in
/// the loop from zero; returns (the estimate after `seconds` [kg], the first time it stays
/// within 5 % of the load [s]).
fn estimate_through_the_cable(kind: EstimatorKind, swing_rad: f64, seconds: f64) -> (f64, f64) {
    let p = params();
    let config = EstimatorConfig {
        kind,
        ..EstimatorConfig::default()
    };
    let mut estimator = Estimator::new(&config, &p).expect("valid estimator");
    let mut controller =
        HierarchicalController::new(&ControllerConfig::default(), &p).expect("default gains");
    let mut set = slung(HOVER, swing_rad);
    controller.reset(&set.vehicles()[0].state);
    estimator.reset(0.0, &EstimatorInput::from_state(&set.vehicles()[0].state));
    let every = (config.sample_time_s / DT).round() as usize;
    let mut estimate = 0.0;
    let mut within_since = None;
    for k in 0..(seconds / DT).round() as usize {
        let state = set.vehicles()[0].state;
        let command =
            controller.update(&ReferenceSample::hold(HOVER), &state, UAV_KG + estimate, DT);
        set.set_command(0, command, Disturbance::default());
        set.step(DT);
        if (k + 1) % every == 0 {
            estimate = estimator.update(&EstimatorInput::from_state(&set.vehicles()[0].state));
            let t = (k + 1) as f64 * DT;
            if (estimate - LOAD_KG).abs() <= 0.05 * LOAD_KG {
                within_since.get_or_insert(t);
            } else {
                within_since = None;
            }
        }
    }
    (estimate, within_since.unwrap_or(f64::INFINITY))
}

#[test]
fn the_estimators_find_the_load_through_the_cable() {
    // The load hangs from the start (as after a lift-off) and the estimate starts at zero:
    // the UAV sags, the observer sees the cable's pull as payload weight.
    for kind in [EstimatorKind::Momentum, EstimatorKind::Ekf] {
        for swing_deg in [0.0, 10.0] {
            let (estimate, settled_s) =
                estimate_through_the_cable(kind, f64::to_radians(swing_deg), 20.0);
            assert!(
                (estimate - LOAD_KG).abs() <= 0.05 * LOAD_KG,
                "{kind:?}, {swing_deg}° swing: {estimate} kg"
            );
            assert!(
                settled_s < 10.0,
                "{kind:?}, {swing_deg}° swing: within 5 % only from {settled_s} s"
            );
        }
    }
}
