//! Example: data_driven_mpc's "loop" on skyrelay's plant — an indicative run beside the
//! 0.241 m / 1.488 ms that uzh-rpg/data_driven_mpc's README reports for its nominal MPC.
//!
//! ```text
//!  loop reference ──preview──► HierarchicalController (PD | MPC) ──► dynamics::step (RK4, 1 kHz)
//!                                    ▲ state                                   │
//!                                    └─────────────────────────────────────────┘
//! ```
//! Run with `cargo run --release --example ddmpc_loop`.
//!
//! The reference is their `loop_trajectory` (`src/utils/trajectories.py`) with the
//! arguments of their `trajectory_test.py` defaults: radius 5 m, linear acceleration
//! 1 m/s², peak axial speed 8 m/s (8.27 m/s reached), clockwise, no yaw, 2 s ramps: the
//! angular acceleration `α = a/r` ramps in as `sin²`, holds, turns over as a cosine over
//! 4 s, holds at `−α` and ramps out, 20 s in all. Here it is integrated in closed form for
//! each sample (a fine RK4 table plus one RK4 step), and its jerk is the exact derivative.
//!
//! The plant is skyrelay's default vehicle (0.3 kg, no payload), which has no drag and no
//! noise; theirs (the "simplified simulator") has quadratic drag, thrust and torque noise
//! and motor noise: **a reference point, not a contest**. The loop's 13.7 m/s² of
//! centripetal acceleration needs a 0.95 rad tilt, beyond the default 0.6 rad limit, so
//! both loops fly with `max_tilt_rad = 1.0`, and the MPC with a jerk limit of 40 m/s³ and
//! all of the rotors' angular acceleration (`tilt_acceleration_share = 1`: the loop's jerk
//! and snap are beyond its defaults); every other key is at its default (the MPC
//! plans every 50 ms over 1 s; they solve every 20 ms over 1 s, 10 nodes, by acados from
//! Python). Printed per loop: their "RMSE" (the mean over samples of ‖p − p_ref‖, which is
//! what their script computes), the root-mean-square of ‖p − p_ref‖, the largest error, all
//! at 1 kHz over the 20 s; commands beyond the limits; and for the MPC the mean and median
//! wall time of the updates that solve (their figure is the mean).

use std::time::Instant;

use skyrelay::DVec3;
use skyrelay::control::{ControllerConfig, HierarchicalController, PositionKind, ReferencePreview};
use skyrelay::dynamics::{self, Disturbance, QuadState, QuadrotorParams};
use skyrelay::trajectory::ReferenceSample;

/// Their loop: radius [m], linear acceleration [m/s²], peak speed [m/s], ramp [s].
const RADIUS_M: f64 = 5.0;
const LIN_ACC_M_S2: f64 = 1.0;
const V_MAX_M_S: f64 = 8.0;
const RAMP_S: f64 = 2.0;
/// Altitude of the loop's plane, NED [m].
const Z_NED_M: f64 = -1.0;

/// The angle law of `loop_trajectory`: duration and the angular acceleration and its rate.
struct Loop {
    alpha: f64,
    total_s: f64,
    coast_s: f64,
    /// `(θ, ω)` every `TABLE_S`.
    table: Vec<(f64, f64)>,
}

const TABLE_S: f64 = 1e-3;

impl Loop {
    fn new() -> Self {
        let total_s = 2.0 * V_MAX_M_S / LIN_ACC_M_S2 + 2.0 * RAMP_S;
        let mut l = Loop {
            alpha: LIN_ACC_M_S2 / RADIUS_M,
            total_s,
            coast_s: (total_s - 4.0 * RAMP_S) / 2.0,
            table: Vec::new(),
        };
        let steps = (total_s / TABLE_S).ceil() as usize + 1;
        let mut x = (0.0, 0.0);
        for k in 0..=steps {
            l.table.push(x);
            x = l.rk4(k as f64 * TABLE_S, x, TABLE_S);
        }
        l
    }

    /// `(α, α̇)` at `t` [rad/s², rad/s³] (0 outside the 20 s).
    fn angular_acceleration(&self, t: f64) -> (f64, f64) {
        let (a, tr, c) = (self.alpha, RAMP_S, self.coast_s);
        let w = std::f64::consts::PI / (2.0 * tr);
        if !(0.0..self.total_s).contains(&t) {
            (0.0, 0.0)
        } else if t < tr {
            (a * (w * t).sin().powi(2), a * w * (2.0 * w * t).sin())
        } else if t < tr + c {
            (a, 0.0)
        } else if t < 3.0 * tr + c {
            let tau = t - tr - c;
            (a * (w * tau).cos(), -a * w * (w * tau).sin())
        } else if t < 3.0 * tr + 2.0 * c {
            (-a, 0.0)
        } else {
            let tau = t - 3.0 * tr - 2.0 * c;
            (
                a * (w * tau).sin().powi(2) - a,
                a * w * (2.0 * w * tau).sin(),
            )
        }
    }

    fn rk4(&self, t: f64, (th, om): (f64, f64), h: f64) -> (f64, f64) {
        let f = |t: f64, om: f64| (om, self.angular_acceleration(t).0);
        let k1 = f(t, om);
        let k2 = f(t + h / 2.0, om + h / 2.0 * k1.1);
        let k3 = f(t + h / 2.0, om + h / 2.0 * k2.1);
        let k4 = f(t + h, om + h * k3.1);
        (
            th + h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0),
            om + h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1),
        )
    }

    /// The reference at `t` (held at its end).
    fn at(&self, t: f64) -> ReferenceSample {
        let t = t.clamp(0.0, self.total_s);
        let k = ((t / TABLE_S).floor() as usize).min(self.table.len() - 1);
        let (th, w) = self.rk4(k as f64 * TABLE_S, self.table[k], t - k as f64 * TABLE_S);
        let (al, al_dot) = self.angular_acceleration(t);
        let (s, c) = th.sin_cos();
        let r = RADIUS_M;
        ReferenceSample {
            position_ned: DVec3::new(r * s, r * c, Z_NED_M),
            velocity_ned: DVec3::new(r * w * c, -r * w * s, 0.0),
            acceleration_ned: DVec3::new(r * (al * c - w * w * s), -r * (al * s + w * w * c), 0.0),
            jerk_ned: DVec3::new(
                r * (al_dot * c - 3.0 * al * w * s - w * w * w * c),
                -r * (al_dot * s + 3.0 * al * w * c - w * w * w * s),
                0.0,
            ),
            ..ReferenceSample::default()
        }
    }
}

struct Flight {
    mean_error_m: f64,
    rms_error_m: f64,
    max_error_m: f64,
    beyond_limits: u64,
    fallbacks: u64,
    solve_us: Vec<f64>,
}

fn fly(config: &ControllerConfig, reference: &Loop) -> Result<Flight, Box<dyn std::error::Error>> {
    let params = QuadrotorParams::default();
    let mass = params.mass_kg;
    let mut controller = HierarchicalController::new(config, &params)?;
    let mut state = QuadState::hovering(reference.at(0.0).position_ned, mass, params.gravity_m_s2);
    controller.reset(&state);
    let dt = 0.001;
    let steps = (reference.total_s / dt).round() as usize;
    let (mut sum, mut sq, mut max) = (0.0, 0.0, 0.0_f64);
    let mut buffer = Vec::new();
    let mut solve_us = Vec::new();
    for i in 0..steps {
        let t = i as f64 * dt;
        let e = state.position_ned.distance(reference.at(t).position_ned);
        (sum, sq, max) = (sum + e, sq + e * e, max.max(e));
        let request = controller.preview_request();
        buffer.clear();
        buffer.extend((0..request.samples).map(|k| reference.at(t + k as f64 * request.step_s)));
        let preview = ReferencePreview::new(&buffer, request.step_s).ok_or("empty preview")?;
        let began = Instant::now();
        let command = controller.update_previewed(&preview, &state, mass, dt);
        if request.samples > 1 {
            solve_us.push(began.elapsed().as_secs_f64() * 1e6);
        }
        state = dynamics::step(&params, mass, &state, &command, &Disturbance::default(), dt);
    }
    let f = controller.figures();
    Ok(Flight {
        mean_error_m: sum / steps as f64,
        rms_error_m: (sq / steps as f64).sqrt(),
        max_error_m: max,
        beyond_limits: f.beyond_limits,
        fallbacks: f.loop_figures.fallbacks,
        solve_us,
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // Assembly.
    let reference = Loop::new();
    let peak = (0..20_000)
        .map(|i| reference.at(i as f64 * 1e-3).velocity_ned.length())
        .fold(0.0, f64::max);
    println!(
        "loop: radius {RADIUS_M} m, {:.0} s, peak speed {peak:.3} m/s (data_driven_mpc: 8.273 m/s)",
        reference.total_s
    );
    let pd = ControllerConfig {
        max_tilt_rad: 1.0,
        ..ControllerConfig::default()
    };
    // The loop's jerk reaches v³/r² = 22.6 m/s³ and its snap v⁴/r³ = 37 m/s⁴: above the
    // MPC's default jerk limit (15 m/s³) and near its snap limit (half the rotors' angular
    // acceleration times g, 41 m/s⁴), so the plan may use all of it.
    let mut mpc = ControllerConfig {
        position: PositionKind::Mpc,
        ..pd
    };
    mpc.mpc.max_jerk_m_s3 = 40.0;
    mpc.mpc.tilt_acceleration_share = 1.0;

    // Simulation.
    println!(
        "{:<5} {:>15} {:>13} {:>9} {:>7} {:>10} {:>16} {:>18}",
        "loop",
        "mean ‖e‖ [m]",
        "RMS ‖e‖ [m]",
        "max [m]",
        "beyond",
        "fallbacks",
        "solve mean [µs]",
        "solve median [µs]"
    );
    for (name, config) in [("pd", &pd), ("mpc", &mpc)] {
        let f = fly(config, &reference)?;
        let mut times = f.solve_us.clone();
        times.sort_by(f64::total_cmp);
        let (mean, median) = if times.is_empty() {
            ("–".to_owned(), "–".to_owned())
        } else {
            (
                format!("{:.1}", times.iter().sum::<f64>() / times.len() as f64),
                format!("{:.1}", times[times.len() / 2]),
            )
        };
        println!(
            "{name:<5} {:>15.4} {:>13.4} {:>9.4} {:>7} {:>10} {:>16} {:>18}",
            f.mean_error_m,
            f.rms_error_m,
            f.max_error_m,
            f.beyond_limits,
            f.fallbacks,
            mean,
            median
        );
    }
    println!(
        "data_driven_mpc (their README, simplified simulator with drag and noise): 0.2410 m, 1488 µs mean"
    );
    Ok(())
}
