//! One holder's body set ([`super::sling::Sling`]) in a wind: the load flies in the air its
//! holder's wind fault gives ([`super::PlantInput::air_ned`]), dragged by its own coefficient.

use glam::DVec3;

use super::PlantInput;
use super::sling::Sling;
use crate::control::{ControllerConfig, HierarchicalController};
use crate::dynamics::{QuadState, QuadrotorParams};
use crate::trajectory::ReferenceSample;
use crate::world::{Bounds, World};

const DT: f64 = 0.001;
const LOAD_KG: f64 = 0.1;
const CABLE_M: f64 = 1.0;

/// The load's lean from the vertical after a holder on the report's controller has held
/// still for `seconds` with its load in the air `air_ned` [rad] (only the load is dragged,
/// so the holder's controller holds it still and the load comes to rest in the wind).
fn lean_after(air_ned: Option<DVec3>, drag_kg_m: f64, seconds: f64) -> f64 {
    let bounds =
        Bounds::new(DVec3::new(-50.0, -50.0, -50.0), DVec3::new(50.0, 50.0, 0.0)).expect("bounds");
    let world = World::new(bounds, Vec::new(), Vec::new()).expect("an empty world");
    let p = QuadrotorParams::default();
    let hold = DVec3::new(0.0, 0.0, -10.0);
    let total_kg = p.mass_kg + LOAD_KG;
    let mut state = QuadState::hovering(hold, total_kg, p.gravity_m_s2);
    let mut sling = Sling::hook(
        0,
        &p,
        state,
        LOAD_KG,
        hold + DVec3::Z * CABLE_M,
        DVec3::ZERO,
        false,
        CABLE_M,
        0.05,
        drag_kg_m,
    )
    .expect("a valid set");
    let mut controller =
        HierarchicalController::new(&ControllerConfig::default(), &p).expect("controller");
    controller.reset(&state);
    let mut load = hold + DVec3::Z * CABLE_M;
    for _ in 0..(seconds / DT).round() as usize {
        let command = controller.update(&ReferenceSample::hold(hold), &state, total_kg, DT);
        let input = PlantInput {
            air_ned,
            ..PlantInput::calm(command)
        };
        let out = sling.step(DT, &input, &world);
        state = out.state;
        load = out.load_ned;
    }
    (load - state.position_ned).angle_between(DVec3::Z)
}

#[test]
fn a_wind_leans_the_load_to_the_angle_of_its_drag_over_its_weight() {
    // 5 m/s from the west on c_D = 0.01 kg/m: 0.25 N against 0.981 N, 14.30° downwind.
    let (w, c) = (5.0, 0.01);
    let want = (c * w * w / (LOAD_KG * 9.81)).atan();
    let lean = lean_after(Some(DVec3::new(0.0, w, 0.0)), c, 40.0);
    assert!(
        (lean - want).abs() < 1e-3,
        "{} against {}",
        lean.to_degrees(),
        want.to_degrees()
    );
    // Twice the coefficient, a steeper lean; a load moving with the air is not dragged.
    let steeper = lean_after(Some(DVec3::new(0.0, w, 0.0)), 2.0 * c, 40.0);
    assert!((steeper - (2.0 * c * w * w / (LOAD_KG * 9.81)).atan()).abs() < 1e-3);
    assert!(lean_after(Some(DVec3::ZERO), c, 10.0) < 1e-6);
}

#[test]
fn without_a_wind_fault_the_load_feels_no_drag() {
    // No wind acts on the holder: its load hangs straight, whatever its coefficient.
    assert!(lean_after(None, 0.5, 10.0) < 1e-6);
}
