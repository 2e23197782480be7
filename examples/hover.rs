//! Example: one UAV hovers, picks up an unknown 0.1 kg payload, and estimates its mass online.
//!
//! ```text
//!  reference ──► HierarchicalController ──► ActuatorCommand ──► dynamics::step (RK4, 1 kHz)
//!                   ▲ m̂ = m + Δm̂                                    │ state
//!                   └──── MassEstimator (every 50th step, Ts = 0.05 s) ◄┘
//! ```
//! Run with `cargo run --release --example hover`.

use skyrelay::DVec3;
use skyrelay::control::{ControllerConfig, HierarchicalController};
use skyrelay::dynamics::{self, Disturbance, QuadState, QuadrotorParams};
use skyrelay::estimate::{Estimator, EstimatorConfig, EstimatorInput, MassEstimator};
use skyrelay::trajectory::ReferenceSample;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // Assembly.
    let params = QuadrotorParams::default(); // the report's 0.3 kg vehicle
    let mut controller = HierarchicalController::new(&ControllerConfig::default(), &params)?;
    let mut estimator = Estimator::new(&EstimatorConfig::default(), &params)?; // order 1, K1 = 15
    let hover_point = DVec3::new(0.0, 0.0, -5.0); // 5 m above the ground (NED)
    let reference = ReferenceSample::hold(hover_point);
    let mut state = QuadState::hovering(hover_point, params.mass_kg, params.gravity_m_s2);
    controller.reset(&state);
    estimator.reset(0.0, &EstimatorInput::from_state(&state));
    let (dt, payload_kg, pickup_s) = (0.001, 0.1, 2.0);

    // Simulation.
    println!("   t [s]   payload estimate [kg]   altitude error [cm]");
    let mut estimate = 0.0;
    for k in 0..15_000 {
        let t = k as f64 * dt;
        if k % 50 == 0 {
            estimate = estimator.update(&EstimatorInput::from_state(&state));
        }
        let command = controller.update(&reference, &state, params.mass_kg + estimate, dt);
        if k % 1000 == 0 {
            let e_z = controller.telemetry().position_error_ned.z;
            println!("{t:8.1}   {estimate:21.4}   {:19.2}", -100.0 * e_z);
        }
        // The mass switch: the plant carries the payload from `pickup_s` on.
        let true_mass = params.mass_kg + if t >= pickup_s { payload_kg } else { 0.0 };
        state = dynamics::step(
            &params,
            true_mass,
            &state,
            &command,
            &Disturbance::default(),
            dt,
        );
    }

    // The estimate has converged and the altitude error is gone.
    let error_kg = (estimator.payload_mass_kg() - payload_kg).abs();
    println!(
        "final estimate {:.4} kg (true {payload_kg} kg)",
        estimator.payload_mass_kg()
    );
    assert!(
        error_kg < 0.005 * payload_kg,
        "estimate off by {error_kg} kg"
    );
    assert!(controller.telemetry().position_error_ned.length() < 0.01);
    Ok(())
}
