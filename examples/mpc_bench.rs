//! Example: the MPC position loop against the PD on one aggressive minimum-snap leg, and the
//! MPC's solve time.
//!
//! ```text
//!  min-snap leg ──preview──► HierarchicalController (PD | MPC) ──► dynamics::step (RK4, 1 kHz)
//!                                  ▲ state                                  │
//!                                  └────────────────────────────────────────┘
//! ```
//! Run with `cargo run --release --example mpc_bench [-- --repeat N]`.
//!
//! The leg: four waypoints, 21 m of path in 6 s, with peaks of about 5.6 m/s and 8 m/s²,
//! beyond what the 0.6 rad tilt limit gives (g tan 0.6 = 6.7 m/s²), flown by the default
//! 0.3 kg vehicle with a known 0.1 kg payload. Printed for each loop: tracking RMSE and
//! largest error (‖p − p_ref‖ over the leg and 2 s after), commands beyond the limits (tilt
//! set-points clipped, thrust over `max_thrust_n`), `∫‖jerk‖² dt` of the vehicle (its
//! acceleration differenced at 1 kHz) [m²/s⁵]; and for the MPC the solves, iterations,
//! fallbacks, first inputs on a constraint, and the wall time of each update that solves
//! (median and p99 over `N` repeats of the leg, and again with each solve at its fastest
//! over the repeats, which make the same solves bit for bit: on a shared machine the pooled
//! p99 measures the other jobs' preemptions; wall clock, so only here, never in a summary).
//! `--filter W` sets both loops' attitude-reference filter [rad/s] (default: the report's
//! 800); the torque column counts updates whose torque command exceeds the rotors' limit.

use std::time::Instant;

use skyrelay::DVec3;
use skyrelay::control::{
    ClarabelMpc, ControllerConfig, HierarchicalController, MpcPosition, PositionController,
    PositionKind, ReferencePreview,
};
use skyrelay::dynamics::{self, Disturbance, QuadState, QuadrotorParams};
use skyrelay::trajectory::{MotionLimits, ReferenceSample, Trajectory};

/// What one closed-loop flight of the leg measured.
struct Flight {
    rmse_m: f64,
    max_error_m: f64,
    jerk_integral: f64,
    beyond_limits: u64,
    torque_saturated: u64,
    solve_times_us: Vec<f64>,
    figures: skyrelay::control::ControlFigures,
}

fn fly(
    config: &ControllerConfig,
    leg: &Trajectory,
    timed: bool,
) -> Result<Flight, Box<dyn std::error::Error>> {
    let mut controller = HierarchicalController::new(config, &QuadrotorParams::default())?;
    fly_controller(&mut controller, leg, timed)
}

/// Flies the leg with a controller built by the caller (the solver comparison's).
fn fly_with(
    controller: &mut HierarchicalController,
    leg: &Trajectory,
) -> Result<Flight, Box<dyn std::error::Error>> {
    fly_controller(controller, leg, false)
}

fn fly_controller(
    controller: &mut HierarchicalController,
    leg: &Trajectory,
    timed: bool,
) -> Result<Flight, Box<dyn std::error::Error>> {
    let params = QuadrotorParams::default();
    let mass = params.mass_kg + 0.1;
    let reference = |t: f64| -> ReferenceSample { leg.at(t.min(leg.end_time_s())) };
    let start = reference(0.0);
    let mut state = QuadState::hovering(start.position_ned, mass, params.gravity_m_s2);
    controller.reset(&state);
    let dt = 0.001;
    let steps = ((leg.duration_s() + 2.0) / dt).round() as usize;
    let (mut sq, mut max_err, mut jerk_integral) = (0.0, 0.0_f64, 0.0);
    let mut buffer: Vec<ReferenceSample> = Vec::new();
    let mut solve_times_us = Vec::new();
    let (mut v_prev, mut a_prev) = (state.velocity_ned, DVec3::ZERO);
    let mut torque_saturated = 0;
    for i in 0..steps {
        let t = i as f64 * dt;
        let request = controller.preview_request();
        buffer.clear();
        for k in 0..request.samples {
            buffer.push(reference(t + k as f64 * request.step_s));
        }
        let preview = ReferencePreview::new(&buffer, request.step_s).ok_or("empty preview")?;
        let began = timed.then(Instant::now);
        let command = controller.update_previewed(&preview, &state, mass, dt);
        if let Some(began) = began
            && request.samples > 1
        {
            solve_times_us.push(began.elapsed().as_secs_f64() * 1e6);
        }
        let max_torque = DVec3::from_array(params.max_torque_nm);
        torque_saturated += u64::from(command.torque_body_nm.abs().cmpgt(max_torque).any());
        state = dynamics::step(&params, mass, &state, &command, &Disturbance::default(), dt);
        let e = state.position_ned.distance(reference(t + dt).position_ned);
        sq += e * e;
        max_err = max_err.max(e);
        let a = (state.velocity_ned - v_prev) / dt;
        if i > 1 {
            let jerk = (a - a_prev) / dt;
            jerk_integral += jerk.length_squared() * dt;
        }
        (v_prev, a_prev) = (state.velocity_ned, a);
    }
    let figures = controller.figures();
    Ok(Flight {
        rmse_m: (sq / steps as f64).sqrt(),
        max_error_m: max_err,
        jerk_integral,
        beyond_limits: figures.beyond_limits,
        torque_saturated,
        solve_times_us,
        figures,
    })
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = ((p / 100.0) * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut repeat = 20usize;
    let mut filter_rad_s = ControllerConfig::default().filter_natural_freq_rad_s;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--repeat" => repeat = args.next().ok_or("--repeat needs a number")?.parse()?,
            "--filter" => filter_rad_s = args.next().ok_or("--filter needs a number")?.parse()?,
            other => {
                return Err(format!(
                    "unknown argument {other} (usage: [--repeat N] [--filter RAD_S])"
                )
                .into());
            }
        }
    }
    // Assembly: the aggressive leg (NED, up is −z).
    let waypoints = [
        DVec3::new(0.0, 0.0, -2.0),
        DVec3::new(6.0, 3.0, -3.0),
        DVec3::new(10.0, -3.0, -2.5),
        DVec3::new(16.0, 0.0, -3.5),
    ];
    let limits = MotionLimits {
        max_speed_m_s: 20.0,
        max_acceleration_m_s2: 20.0,
    };
    let leg = Trajectory::minimum_snap(&waypoints, 6.0, 0.0, &limits, &|_, _| true)?;
    let (v_peak, a_peak) = leg.peak_speed_and_acceleration(400);
    println!(
        "leg: {} waypoints, {:.1} s, peak speed {v_peak:.2} m/s, peak acceleration {a_peak:.2} m/s²",
        waypoints.len(),
        leg.duration_s()
    );
    let pd = ControllerConfig {
        filter_natural_freq_rad_s: filter_rad_s,
        ..ControllerConfig::default()
    };
    let mut mpc = ControllerConfig {
        position: PositionKind::Mpc,
        ..pd
    };
    // Settings to try without rebuilding: MPC_SET="admm_rho=0.2,max_iterations=300".
    if let Ok(set) = std::env::var("MPC_SET") {
        for pair in set.split(',').filter(|p| !p.is_empty()) {
            let (key, value) = pair.split_once('=').ok_or("MPC_SET: key=value")?;
            let v: f64 = value.parse()?;
            let m = &mut mpc.mpc;
            match key {
                "admm_rho" => m.admm_rho = v,
                "admm_rho_jerk" => m.admm_rho_jerk = v,
                "admm_rho_snap" => m.admm_rho_snap = v,
                "snap_weight" => m.snap_weight = [v; 3],
                "snap_weight_z" => m.snap_weight[2] = v,
                "snap_weight_xy" => m.snap_weight[..2].fill(v),
                "jerk_weight_xy" => m.jerk_weight[..2].fill(v),
                "jerk_weight_z" => m.jerk_weight[2] = v,
                "tilt_acceleration_share" => m.tilt_acceleration_share = v,
                "velocity_weight_z" => m.velocity_weight[2] = v,
                "position_weight_z" => m.position_weight[2] = v,
                "max_iterations" => m.max_iterations = v as u32,
                "tolerance" => m.tolerance = v,
                "max_speed_m_s" => m.max_speed_m_s = v,
                "max_jerk_m_s3" => m.max_jerk_m_s3 = v,
                "jerk_weight" => m.jerk_weight = [v; 3],
                "position_weight_xy" => m.position_weight[..2].fill(v),
                "velocity_weight_xy" => m.velocity_weight[..2].fill(v),
                "horizon_s" => m.horizon_s = v,
                other => return Err(format!("MPC_SET: unknown key {other}").into()),
            }
        }
    }

    // Simulation.
    println!(
        "{:<5} {:>9} {:>9} {:>14} {:>16} {:>14}",
        "loop", "RMSE [m]", "max [m]", "beyond limits", "torque at limit", "∫‖jerk‖² dt"
    );
    let mut times = Vec::new();
    let mut fastest: Vec<f64> = Vec::new();
    let mut mpc_flight = None;
    for (name, config) in [("pd", &pd), ("mpc", &mpc)] {
        let f = fly(config, &leg, false)?;
        println!(
            "{name:<5} {:>9.4} {:>9.4} {:>14} {:>16} {:>14.1}",
            f.rmse_m, f.max_error_m, f.beyond_limits, f.torque_saturated, f.jerk_integral
        );
        if name == "mpc" {
            for _ in 0..repeat {
                let run = fly(config, &leg, true)?.solve_times_us;
                // Every repeat makes the same solves, bit for bit: keep each one's fastest.
                if fastest.is_empty() {
                    fastest.clone_from(&run);
                } else if fastest.len() == run.len() {
                    for (f, t) in fastest.iter_mut().zip(&run) {
                        *f = f.min(*t);
                    }
                } else {
                    return Err("the repeats made different numbers of solves".into());
                }
                times.extend(run);
            }
            mpc_flight = Some(f);
        }
    }
    // The own ADMM against clarabel on the same QPs: the leg's plans as posed (warm start
    // included), each solved by both in turn, `repeat` rounds, wall time of the solve alone.
    let cases = {
        let params = QuadrotorParams::default();
        let max_alpha = (params.max_torque_nm[0] / params.inertia_kg_m2[0])
            .min(params.max_torque_nm[1] / params.inertia_kg_m2[1]);
        let mut position = MpcPosition::new(
            &mpc.mpc,
            params.gravity_m_s2,
            params.max_thrust_n,
            mpc.max_tilt_rad,
            max_alpha,
        )?;
        position.capture_problems();
        let mut c = HierarchicalController::with_position(
            &mpc,
            &params,
            PositionController::Mpc(position),
        )?;
        fly_with(&mut c, &leg)?;
        match c.position_loop() {
            PositionController::Mpc(m) => m.captured().to_vec(),
            _ => return Err("not the MPC".into()),
        }
    };
    let mut clarabel = ClarabelMpc::new(&cases[0]).ok_or("clarabel refused the QP")?;
    let (mut admm_us, mut ip_us) = (Vec::new(), Vec::new());
    let (mut infeasible, mut ip_iterations) = (0usize, 0u64);
    for round in 0..repeat.max(1) {
        for case in &cases {
            let mut own = case.clone();
            let began = Instant::now();
            std::hint::black_box(own.solve_admm());
            admm_us.push(began.elapsed().as_secs_f64() * 1e6);
            let began = Instant::now();
            let r = clarabel.solve(case);
            ip_us.push(began.elapsed().as_secs_f64() * 1e6);
            if round == 0 {
                match r {
                    Ok(s) => ip_iterations += u64::from(s.iterations),
                    Err(_) => infeasible += 1,
                }
            }
        }
    }
    admm_us.sort_by(f64::total_cmp);
    ip_us.sort_by(f64::total_cmp);
    println!(
        "same {} QPs x {repeat}, interleaved, wall time per solve: ADMM-Riccati median {:.1} µs, p99 {:.1} µs; clarabel median {:.1} µs, p99 {:.1} µs ({:.1} iterations on average, {infeasible} found infeasible); median ratio {:.0}x",
        cases.len(),
        percentile(&admm_us, 50.0),
        percentile(&admm_us, 99.0),
        percentile(&ip_us, 50.0),
        percentile(&ip_us, 99.0),
        ip_iterations as f64 / (cases.len() - infeasible).max(1) as f64,
        percentile(&ip_us, 50.0) / percentile(&admm_us, 50.0),
    );
    let f = mpc_flight.ok_or("no MPC flight")?;
    let l = f.figures.loop_figures;
    times.sort_by(f64::total_cmp);
    fastest.sort_by(f64::total_cmp);
    println!(
        "mpc: {} solves, {:.1} iterations on average (max {}), {} fallbacks, {} first inputs on a constraint, {} commands clamped",
        l.solves,
        l.iterations as f64 / l.solves.max(1) as f64,
        l.max_iterations,
        l.fallbacks,
        l.at_constraint,
        l.clamped
    );
    println!(
        "mpc solve (update that plans, horizon {} steps), all {} solves of the repeats: median {:.1} µs, p99 {:.1} µs, max {:.1} µs",
        mpc.mpc.steps(),
        times.len(),
        percentile(&times, 50.0),
        percentile(&times, 99.0),
        times.last().copied().unwrap_or(f64::NAN),
    );
    println!(
        "mpc solve, each of the {} solves at its fastest over the {repeat} repeats (what another job's preemption does not inflate): median {:.1} µs, p99 {:.1} µs, max {:.1} µs",
        fastest.len(),
        percentile(&fastest, 50.0),
        percentile(&fastest, 99.0),
        fastest.last().copied().unwrap_or(f64::NAN),
    );
    Ok(())
}
