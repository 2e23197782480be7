//! clarabel against the MPC's own ADMM on the plans a closed-loop flight poses (here, not in
//! `mpc/tests.rs`, because it builds the controller around a given MPC through
//! [`PositionController`], which imports `mpc`: `mpc`'s own tests must not import it back).

use glam::DVec3;

use super::mpc::tests::{fly, mpc_config};
use super::{ClarabelMpc, HierarchicalController, MpcPosition, PositionController};
use crate::dynamics::{QuadState, QuadrotorParams};
use crate::trajectory::ReferenceSample;

#[test]
fn clarabel_and_the_own_admm_solve_the_same_qp_to_the_same_plan() {
    // The plans of a far set-point step on a 3 m/s limit (the speed, tilt, jerk and snap
    // limits bind in turn), kept as posed, solved again by the ADMM at a tight tolerance
    // and by clarabel (an interior-point method, its own tolerance 1e-8).
    let params = QuadrotorParams::default();
    let m = params.mass_kg;
    let start = QuadState::hovering(DVec3::new(0.0, 0.0, -1.0), m, params.gravity_m_s2);
    let goal = DVec3::new(6.0, -4.0, -4.0);
    let mut config = mpc_config();
    config.mpc.max_speed_m_s = 3.0;
    let cfg = &config.mpc;
    let max_tilt_acceleration = params.max_torque_nm[0] / params.inertia_kg_m2[0];
    let mut mpc = MpcPosition::new(
        cfg,
        params.gravity_m_s2,
        params.max_thrust_n,
        config.max_tilt_rad,
        max_tilt_acceleration,
    )
    .expect("mpc");
    mpc.capture_problems();
    let mut c =
        HierarchicalController::with_position(&config, &params, PositionController::Mpc(mpc))
            .expect("controller");
    c.reset(&start);
    fly(
        &mut c,
        &params,
        start,
        |_| ReferenceSample::hold(goal),
        m,
        m,
        DVec3::ZERO,
        4.0,
        |_, _, _, _| {},
    );
    let PositionController::Mpc(mpc) = c.position_loop() else {
        panic!("the MPC");
    };
    let cases = mpc.captured();
    assert_eq!(cases.len(), 80);
    let mut clarabel = ClarabelMpc::new(&cases[0]).expect("clarabel");
    let (mut worst, mut compared, mut infeasible): (f64, usize, usize) = (0.0, 0, 0);
    for case in cases.iter().step_by(4) {
        let admm = case.clone().solve_admm_with(1e-5, 20_000);
        // Some of these plans are infeasible (the vehicle cannot be held to the limit from
        // where it is): clarabel says so, and the ADMM must not claim to have converged.
        let Ok(ip) = clarabel.solve(case) else {
            infeasible += 1;
            assert!(!admm.converged, "{admm:?}");
            continue;
        };
        // Its tail is slow on some (the snap weight is 5e-6 per step): the plans it brings
        // to 1e-5 within 20 000 iterations are compared.
        if !admm.converged {
            continue;
        }
        compared += 1;
        for (a, b) in admm.snaps.iter().zip(&ip.snaps) {
            // In the acceleration's units, what the snap changes it by over a step: h² Δu.
            worst = worst.max(cfg.step_s * cfg.step_s * (*a - *b).abs().max_element());
        }
    }
    // Measured: 9 compared (largest difference 1.8e-4 m/s²), 8 infeasible, 3 left.
    assert!(
        compared >= 8 && infeasible >= 1,
        "{compared} compared, {infeasible} infeasible"
    );
    assert!(worst < 5e-4, "{worst} m/s²");
}
