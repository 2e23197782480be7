//! Example: how fast the cable-suspended payload's physics runs. One UAV (0.3 kg) flies a
//! 2 m circle with a 0.1 kg load on a 1 m cable in a 2 m/s wind on the load, for a
//! simulated 300 s at 1 kHz; every 10 s a 0.15 s, 6 N downdraft pushes the UAV down faster
//! than the load can fall, so the cable goes slack and snaps taut again. Then the same
//! commands are replayed through the physics alone, and through the rigid model
//! (`dynamics::step` with the total mass) for comparison.
//!
//! ```text
//!  circle reference ──► HierarchicalController (m̂ = m_Q + m_L) ──► ActuatorCommand
//!                                ▲                                      │ held 1 ms
//!                                └─── UAV state ◄── BodySet::step (RK4 over UAV + load,
//!                                                    cable tension, slack/taut switches)
//! ```
//! Run with `cargo run --release --example cable_bench`. "× real time" is simulated time
//! divided by the loop's time, best of three runs: the thread's CPU time (Linux; what the
//! code costs, whatever else shares the cores) and the wall time.

use std::time::Instant;

use skyrelay::DVec3;
use skyrelay::control::{ControllerConfig, HierarchicalController};
use skyrelay::dynamics::{self, ActuatorCommand, Disturbance, QuadState, QuadrotorParams};
use skyrelay::physics::{BodySet, Cable, CableMode, LoadForcing, Motion, PointLoad, Vehicle};
use skyrelay::trajectory::ReferenceSample;

const DT: f64 = 0.001;
const SIMULATED_S: f64 = 300.0;
const LOAD_KG: f64 = 0.1;
const LENGTH_M: f64 = 1.0;

/// The circle: radius 2 m, 0.5 rad/s, 5 m up (NED).
fn reference(t: f64) -> ReferenceSample {
    let (r, w) = (2.0, 0.5);
    let (s, c) = (w * t).sin_cos();
    ReferenceSample {
        position_ned: DVec3::new(r * c, r * s, -5.0),
        velocity_ned: DVec3::new(-r * w * s, r * w * c, 0.0),
        acceleration_ned: DVec3::new(-r * w * w * c, -r * w * w * s, 0.0),
        ..ReferenceSample::hold(DVec3::ZERO)
    }
}

fn new_set(params: &QuadrotorParams) -> Result<BodySet, Box<dyn std::error::Error>> {
    // On the circle at its speed, the load hanging below.
    let start = reference(0.0);
    let mut state = QuadState::hovering(
        start.position_ned,
        params.mass_kg + LOAD_KG,
        params.gravity_m_s2,
    );
    state.velocity_ned = start.velocity_ned;
    let uav = Vehicle {
        params: params.clone(),
        state,
        motion: Motion::Free,
    };
    let load = PointLoad {
        mass_kg: LOAD_KG,
        position_ned: start.position_ned + DVec3::new(0.0, 0.0, LENGTH_M),
        velocity_ned: start.velocity_ned,
    };
    let cable = Cable {
        vehicle: 0,
        load: 0,
        length_m: LENGTH_M,
    };
    let mut set = BodySet::new(params.gravity_m_s2, vec![uav], vec![load], vec![cable])?;
    set.set_load_forcing(
        0,
        LoadForcing {
            wind_ned_m_s: DVec3::new(2.0, 0.0, 0.0),
            drag_kg_m: 0.005,
            ..LoadForcing::default()
        },
    );
    Ok(set)
}

/// The downdraft on the UAV at `t` [N, NED].
fn downdraft(t: f64) -> Disturbance {
    let push = if t % 10.0 >= 5.0 && t % 10.0 < 5.15 {
        6.0
    } else {
        0.0
    };
    Disturbance {
        force_ned_n: DVec3::new(0.0, 0.0, push),
        ..Disturbance::default()
    }
}

/// What one closed-loop run saw.
#[derive(Default)]
struct Flight {
    commands: Vec<(ActuatorCommand, Disturbance)>,
    max_swing_rad: f64,
    min_tension_n: f64,
    max_tension_n: f64,
    switches: usize,
    max_tracking_error_m: f64,
}

fn fly(params: &QuadrotorParams) -> Result<Flight, Box<dyn std::error::Error>> {
    let mut set = new_set(params)?;
    let mut controller = HierarchicalController::new(&ControllerConfig::default(), params)?;
    controller.reset(&set.vehicles()[0].state);
    let steps = (SIMULATED_S / DT) as usize;
    let mut flight = Flight {
        commands: Vec::with_capacity(steps),
        min_tension_n: f64::INFINITY,
        ..Flight::default()
    };
    for k in 0..steps {
        let t = k as f64 * DT;
        let state = set.vehicles()[0].state;
        let command = controller.update(&reference(t), &state, params.mass_kg + LOAD_KG, DT);
        set.set_command(0, command, downdraft(t));
        set.step(DT);
        flight.commands.push((command, downdraft(t)));
        let cable = set.loads()[0].position_ned - set.vehicles()[0].state.position_ned;
        flight.max_swing_rad = flight.max_swing_rad.max(cable.angle_between(DVec3::Z));
        let status = set.status()[0];
        if status.mode == CableMode::Taut {
            flight.min_tension_n = flight.min_tension_n.min(status.tension_n);
            flight.max_tension_n = flight.max_tension_n.max(status.tension_n);
        }
        flight.switches += set.events().len();
        if t > 20.0 {
            let error =
                (set.vehicles()[0].state.position_ned - reference(t + DT).position_ned).length();
            flight.max_tracking_error_m = flight.max_tracking_error_m.max(error);
        }
    }
    assert_eq!(set.capped_steps(), 0);
    Ok(flight)
}

/// This thread's CPU time [s], from Linux's `/proc/thread-self/schedstat` (nanoseconds on
/// the CPU): unlike wall time it does not count the time other processes held the cores.
fn thread_cpu_s() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

/// Best of three runs of `run`: (wall time [s], CPU time [s] when the system gives it).
fn best_of_three(mut run: impl FnMut()) -> (f64, Option<f64>) {
    let mut best = (f64::INFINITY, None::<f64>);
    for _ in 0..3 {
        let (wall, cpu) = (Instant::now(), thread_cpu_s());
        run();
        let wall_s = wall.elapsed().as_secs_f64();
        let cpu_s = cpu.zip(thread_cpu_s()).map(|(a, b)| b - a);
        best.0 = best.0.min(wall_s);
        best.1 = match (best.1, cpu_s) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
    }
    best
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // Assembly.
    let params = QuadrotorParams::default();
    let flight = fly(&params)?;

    // Simulation, timed.
    let closed_loop_s = best_of_three(|| {
        std::hint::black_box(fly(&params).map(|f| f.switches).unwrap_or(0));
    });
    let physics_s = best_of_three(|| {
        let Ok(mut set) = new_set(&params) else {
            return;
        };
        for (command, disturbance) in &flight.commands {
            set.set_command(0, *command, *disturbance);
            set.step(DT);
        }
        std::hint::black_box(set.loads()[0].position_ned);
    });
    let rigid_s = best_of_three(|| {
        let start = reference(0.0);
        let total = params.mass_kg + LOAD_KG;
        let mut state = QuadState::hovering(start.position_ned, total, params.gravity_m_s2);
        state.velocity_ned = start.velocity_ned;
        for (command, disturbance) in &flight.commands {
            state = dynamics::step(&params, total, &state, command, disturbance, DT);
        }
        std::hint::black_box(state.position_ned);
    });

    let steps = flight.commands.len() as f64;
    println!("UAV 0.3 kg + load {LOAD_KG} kg on a {LENGTH_M} m cable, {SIMULATED_S} s at 1 kHz");
    println!(
        "swing max {:.2} deg, tension {:.4}..{:.4} N (hanging weight {:.4} N), {} switches, tracking error max {:.3} m after 20 s",
        flight.max_swing_rad.to_degrees(),
        flight.min_tension_n,
        flight.max_tension_n,
        LOAD_KG * params.gravity_m_s2,
        flight.switches,
        flight.max_tracking_error_m,
    );
    println!(
        "{:42} {:>12} {:>14} {:>12}",
        "", "CPU ns/step", "x real (CPU)", "x real (wall)"
    );
    for (name, (wall_s, cpu_s)) in [
        ("closed loop (controller + cable physics)", closed_loop_s),
        ("cable physics alone (BodySet::step)", physics_s),
        ("rigid model alone (dynamics::step)", rigid_s),
    ] {
        let cpu_s = cpu_s.unwrap_or(wall_s);
        println!(
            "{name:42} {:12.1} {:14.0} {:12.0}",
            cpu_s / steps * 1e9,
            SIMULATED_S / cpu_s,
            SIMULATED_S / wall_s
        );
    }
    // The flight is sane: the tension never pushed, every downdraft slackened the cable and
    // it snapped taut again (at least two switches per downdraft), the swing stayed bounded.
    assert!(flight.min_tension_n >= 0.0);
    assert!(
        flight.switches >= 2 * (SIMULATED_S / 10.0) as usize,
        "{} switches",
        flight.switches
    );
    assert!(flight.max_swing_rad < 45f64.to_radians());
    Ok(())
}
