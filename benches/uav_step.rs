//! Benchmark of one UAV step: physics (RK4) + control + estimator, at 1 kHz with the
//! estimator running every 50th step (Ts = 0.05 s). Two figures: the average step (the
//! estimator's cost spread over 50 steps) and the worst step (the one that runs it), plus
//! the three parts alone. Target: at most 1 µs per UAV step.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use skyrelay::DVec3;
use skyrelay::control::{ControllerConfig, HierarchicalController};
use skyrelay::dynamics::{self, ActuatorCommand, Disturbance, QuadState, QuadrotorParams};
use skyrelay::estimate::{
    Estimator, EstimatorConfig, EstimatorInput, EstimatorKind, MassEstimator,
};
use skyrelay::trajectory::ReferenceSample;

const DT: f64 = 0.001;

/// A hovering UAV carrying 0.1 kg, with everything it needs for one step.
struct Uav {
    params: QuadrotorParams,
    controller: HierarchicalController,
    estimator: Estimator,
    state: QuadState,
    reference: ReferenceSample,
    estimate: f64,
    step: u64,
}

impl Uav {
    fn new(kind: EstimatorKind, order: u8) -> Self {
        let params = QuadrotorParams::default();
        let controller =
            HierarchicalController::new(&ControllerConfig::default(), &params).expect("config");
        let config = EstimatorConfig {
            kind,
            order,
            ..Default::default()
        };
        let estimator = Estimator::new(&config, &params).expect("config");
        let position = DVec3::new(0.0, 0.0, -5.0);
        let state = QuadState::hovering(position, params.mass_kg + 0.1, params.gravity_m_s2);
        Self {
            params,
            controller,
            estimator,
            state,
            reference: ReferenceSample::hold(position),
            estimate: 0.0,
            step: 0,
        }
    }

    /// One 1 kHz step; the estimator runs when `run_estimator` is true.
    #[inline]
    fn advance(&mut self, run_estimator: bool) {
        if run_estimator {
            self.estimate = self
                .estimator
                .update(&EstimatorInput::from_state(&self.state));
        }
        let mass = self.params.mass_kg + self.estimate;
        let command = self
            .controller
            .update(&self.reference, &self.state, mass, DT);
        self.state = dynamics::step(
            &self.params,
            self.params.mass_kg + 0.1,
            &self.state,
            &command,
            &Disturbance::default(),
            DT,
        );
        self.step += 1;
    }
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("uav_step");
    for (name, kind, order) in [
        ("momentum1", EstimatorKind::Momentum, 1),
        ("momentum3", EstimatorKind::Momentum, 3),
        ("ekf", EstimatorKind::Ekf, 1),
    ] {
        let mut uav = Uav::new(kind, order);
        group.bench_function(format!("average/{name}"), |b| {
            b.iter(|| {
                let run = uav.step.is_multiple_of(50);
                uav.advance(black_box(run));
            })
        });
        let mut uav = Uav::new(kind, order);
        group.bench_function(format!("worst/{name}"), |b| {
            b.iter(|| uav.advance(black_box(true)))
        });
    }

    let params = QuadrotorParams::default();
    let state = QuadState::hovering(DVec3::new(0.0, 0.0, -5.0), 0.4, params.gravity_m_s2);
    let command = ActuatorCommand {
        thrust_n: 3.9,
        torque_body_nm: DVec3::new(1e-3, -2e-3, 5e-4),
    };
    group.bench_function("part/physics_rk4", |b| {
        b.iter(|| {
            dynamics::step(
                &params,
                0.4,
                black_box(&state),
                black_box(&command),
                &Disturbance::default(),
                DT,
            )
        })
    });
    let mut controller =
        HierarchicalController::new(&ControllerConfig::default(), &params).expect("config");
    let reference = ReferenceSample::hold(DVec3::new(0.1, 0.0, -5.0));
    group.bench_function("part/control", |b| {
        b.iter(|| controller.update(black_box(&reference), black_box(&state), 0.4, DT))
    });
    let mut estimator = Estimator::new(&EstimatorConfig::default(), &params).expect("config");
    let input = EstimatorInput::from_state(&state);
    group.bench_function("part/estimator_momentum1", |b| {
        b.iter(|| estimator.update(black_box(&input)))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
