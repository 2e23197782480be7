//! Example: how a team carry scales with the team's size (issue 31's "the README plots
//! allocation time and simulation speed against N"), for N = 2…10 members.
//!
//! Each team is N default UAVs on a ring around a 1 kg point load resting on open ground, on
//! cables leaning 30° out, each `max(1, 0.6 / sin(π/N))` m long so that neighbours hang at
//! least 0.6 m apart in formation (1 m up to N = 5, 1.94 m at N = 10). The team flies the
//! control core's loop at 1 kHz for 20 s of simulated time, as the mission's team hook does
//! (`vehicle/team_world.rs`): the load force from the load's true state (PD 1 / 1.5), its
//! minimum-norm split (`Team::shares`) fed in over the hook's 4 s ramp, each member's report
//! controller on its member reference, and the team's body set (`TeamSling`: every member's
//! plant, the load and the cables, integrated together). The flight: the members hover at
//! their slots, cables 5 % slack, above the load resting on the ground; the load's reference
//! holds 2 cm into the ground for 4 s while the shares ramp in, climbs 1.5 m over 5 s, crosses
//! 8 m level over 8 s and holds for 3 s.
//!
//! Figures, each defined where it is printed:
//! - **simulation speed**: simulated seconds per wall-clock second of the whole loop (team
//!   controller, allocation, N member controllers, physics), the fastest of 3 flights;
//! - **allocation time**: the load forces of that flight split again, one call each, timed by
//!   the wall clock (`Instant`, about 25 ns to read, counted in), the median and the 99th
//!   percentile over the 20 000 forces: the minimum-norm closed form (`team::allocate`) and the
//!   cone program with thrust limits and a 0.3 m separation (`SeparatedAllocation::solve`,
//!   which returns the closed form where it meets every constraint; the paths it took are
//!   counted);
//! - **deterministic**: the 3 flights end in bit-identical states (the example fails if not);
//! - the flight's load tracking error (largest distance from its reference after the lift-off).
//!
//! Run with `cargo run --release --example team_scale_bench [-- --svg docs/team-scale.svg]`.

use std::time::Instant;

use anyhow::{Context as _, bail};
use plotters::prelude::*;
use skyrelay::DVec3;
use skyrelay::control::{ControllerConfig, HierarchicalController};
use skyrelay::dynamics::{QuadState, QuadrotorParams};
use skyrelay::mission::vehicle::HOOK_RAMP_S;
use skyrelay::mission::vehicle::{HookedMember, PlantInput, TeamSling};
use skyrelay::team::{AllocationPath, SeparatedAllocation, Share, Team, allocate};
use skyrelay::trajectory::{ReferenceSample, Trajectory};
use skyrelay::world::{Bounds, World};

/// Physics and control step [s].
const DT: f64 = 0.001;
/// Simulated time per flight [s].
const FLIGHT_S: f64 = 20.0;
/// The load's mass [kg] and sphere [m].
const LOAD_KG: f64 = 1.0;
const LOAD_RADIUS_M: f64 = 0.05;
/// The cables' lean at hover [°].
const CONE_DEG: f64 = 30.0;
/// Flights per team size (the fastest counts; all must agree bit for bit).
const FLIGHTS: usize = 3;

/// One team size's figures.
struct Row {
    n: usize,
    cable_m: f64,
    /// Simulated seconds per wall second.
    speed_x_real: f64,
    closed_median_us: f64,
    closed_p99_us: f64,
    cone_median_us: f64,
    cone_p99_us: f64,
    /// Forces the cone program answered by its closed form, its dual, clarabel.
    paths: [usize; 3],
    max_load_error_m: f64,
}

/// What one flight gives: its wall time [s], the load forces it split, its final states (for
/// the determinism check) and its largest load error after the lift-off [m].
struct Flight {
    wall_s: f64,
    forces: Vec<DVec3>,
    final_states: Vec<QuadState>,
    max_load_error_m: f64,
}

fn open_ground() -> anyhow::Result<World> {
    let bounds = Bounds::new(DVec3::new(-50.0, -50.0, -50.0), DVec3::new(50.0, 50.0, 0.0))?;
    Ok(World::new(bounds, Vec::new(), Vec::new())?)
}

fn cable_m(n: usize) -> f64 {
    (0.6 / (std::f64::consts::PI / n as f64).sin()).max(1.0)
}

fn team(n: usize, params: &QuadrotorParams) -> anyhow::Result<Team> {
    Ok(Team::new(
        Team::ring(n, params.mass_kg, params.max_thrust_n, cable_m(n)),
        CONE_DEG.to_radians(),
        LOAD_KG,
        DVec3::splat(1.0),
        DVec3::splat(1.5),
        params.gravity_m_s2,
    )?)
}

fn fly(n: usize, world: &World) -> anyhow::Result<Flight> {
    let params = QuadrotorParams::default();
    let team = team(n, &params)?;
    let rest_ned = DVec3::new(0.0, 0.0, -LOAD_RADIUS_M);
    // Each member's slot, where the split of the load's hover force puts it.
    let hover =
        team.shares(team.load_force_ned(&ReferenceSample::hold(rest_ned), rest_ned, DVec3::ZERO))?;
    let mut states: Vec<QuadState> = hover
        .iter()
        .map(|share| {
            QuadState::hovering(
                rest_ned + 0.95 * share.offset_from_load_ned,
                params.mass_kg,
                params.gravity_m_s2,
            )
        })
        .collect();
    let hooked = states
        .iter()
        .map(|s| HookedMember {
            params: params.clone(),
            state: *s,
            cable_m: cable_m(n),
        })
        .collect();
    let mut sling = TeamSling::hook(
        (0..n).collect(),
        hooked,
        LOAD_KG,
        rest_ned,
        DVec3::ZERO,
        true,
        LOAD_RADIUS_M,
        0.0,
    )?;
    let mut controllers = states
        .iter()
        .map(|s| {
            let mut c = HierarchicalController::new(&ControllerConfig::default(), &params)?;
            c.reset(s);
            Ok(c)
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let start_ned = rest_ned + DVec3::Z * 0.02;
    let top_ned = rest_ned - DVec3::Z * 1.5;
    let path = Trajectory::septic(
        &[start_ned, start_ned, top_ned, top_ned + DVec3::X * 8.0],
        &[HOOK_RAMP_S, 5.0, 8.0],
        0.0,
    )?;
    let (mut load_ned, mut load_velocity_ned) = (rest_ned, DVec3::ZERO);
    let steps = (FLIGHT_S / DT).round() as usize;
    let mut forces = Vec::with_capacity(steps);
    let mut commands: Vec<PlantInput> = Vec::with_capacity(n);
    let (mut lifted, mut max_load_error_m) = (false, 0.0_f64);
    let began = Instant::now();
    for k in 0..steps {
        let t = k as f64 * DT;
        let reference = path.at(t);
        let force = team.load_force_ned(&reference, load_ned, load_velocity_ned);
        forces.push(force);
        let shares = team
            .shares(force)
            .with_context(|| format!("N = {n}: the split at step {k}"))?;
        let ramp = (t / HOOK_RAMP_S).min(1.0);
        commands.clear();
        for (i, c) in controllers.iter_mut().enumerate() {
            let share = Share {
                force_on_load_ned: shares[i].force_on_load_ned * ramp,
                tension_n: shares[i].tension_n * ramp,
                ..shares[i]
            };
            let member = team.member_reference(i, &reference, &share);
            let command = c.update(&member, &states[i], params.mass_kg, DT);
            commands.push(PlantInput::calm(command));
        }
        let out = sling.step(DT, &commands, world);
        lifted |= out.lifted_off;
        states.clone_from(&out.states);
        (load_ned, load_velocity_ned) = (out.load_ned, out.load_velocity_ned);
        if lifted {
            let r = path.at((k + 1) as f64 * DT);
            max_load_error_m = max_load_error_m.max(load_ned.distance(r.position_ned));
        }
    }
    let wall_s = began.elapsed().as_secs_f64();
    if !lifted {
        bail!("N = {n}: the team never lifted the load");
    }
    Ok(Flight {
        wall_s,
        forces,
        final_states: states,
        max_load_error_m,
    })
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// Median and 99th percentile of `run` over `forces`, one timed call each [µs].
fn per_call_us(forces: &[DVec3], mut run: impl FnMut(DVec3)) -> (f64, f64) {
    let mut us: Vec<f64> = forces
        .iter()
        .map(|&f| {
            let began = Instant::now();
            run(f);
            began.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    us.sort_by(f64::total_cmp);
    (percentile(&us, 0.5), percentile(&us, 0.99))
}

fn row(n: usize, world: &World) -> anyhow::Result<Row> {
    let mut flights = Vec::with_capacity(FLIGHTS);
    for _ in 0..FLIGHTS {
        flights.push(fly(n, world)?);
    }
    let first = &flights[0];
    for other in &flights[1..] {
        if first.final_states != other.final_states || first.forces != other.forces {
            bail!(
                "N = {n}: two flights of the same team differ (the simulation is not deterministic)"
            );
        }
    }
    let wall_s = flights
        .iter()
        .map(|f| f.wall_s)
        .fold(f64::INFINITY, f64::min);
    let params = QuadrotorParams::default();
    let team = team(n, &params)?;
    let directions: Vec<DVec3> = team.members().iter().map(|m| m.direction_ned).collect();
    let cone = CONE_DEG.to_radians();
    let (closed_median_us, closed_p99_us) = per_call_us(&first.forces, |f| {
        std::hint::black_box(allocate(f, &directions, cone));
    });
    let mut qp = SeparatedAllocation::new(&team, 0.3)?;
    let preferred: Vec<Vec<DVec3>> = first
        .forces
        .iter()
        .map(|&f| allocate(f, &directions, cone))
        .collect();
    let mut k = 0;
    let (mut failed, mut paths) = (0usize, [0usize; 3]);
    let (cone_median_us, cone_p99_us) = per_call_us(&first.forces, |f| {
        match qp.solve(f, &preferred[k]) {
            Ok(a) => {
                paths[match a.path {
                    AllocationPath::ClosedForm => 0,
                    AllocationPath::Dual => 1,
                    AllocationPath::ConeProgram => 2,
                }] += 1;
            }
            Err(_) => failed += 1,
        }
        k += 1;
    });
    if failed > 0 {
        bail!("N = {n}: the cone program refused {failed} of the flight's forces");
    }
    Ok(Row {
        n,
        cable_m: cable_m(n),
        speed_x_real: FLIGHT_S / wall_s,
        closed_median_us,
        closed_p99_us,
        cone_median_us,
        cone_p99_us,
        paths,
        max_load_error_m: first.max_load_error_m,
    })
}

/// One line of the allocation chart: its label, colour and figure.
type Series = (&'static str, RGBColor, fn(&Row) -> f64);

fn plot(rows: &[Row], path: &str) -> anyhow::Result<()> {
    let draw = || -> Result<(), Box<dyn std::error::Error>> {
        let root = SVGBackend::new(path, (1100, 420)).into_drawing_area();
        root.fill(&WHITE)?;
        let (left, right) = root.split_horizontally(550);
        let n_range = 1.5f64..10.5;
        let times: Vec<f64> = rows
            .iter()
            .flat_map(|r| [r.closed_median_us, r.cone_p99_us, r.cone_median_us])
            .collect();
        let lo = times.iter().copied().fold(f64::INFINITY, f64::min) / 2.0;
        let hi = times.iter().copied().fold(0.0, f64::max) * 2.0;
        let mut chart = ChartBuilder::on(&left)
            .caption("allocation time per call", ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(n_range.clone(), (lo..hi).log_scale())?;
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .x_labels(9)
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.2}"))
            .x_desc("team members N")
            .y_desc("wall time [µs]")
            .draw()?;
        let series: [Series; 3] = [
            (
                "min-norm closed form, median",
                RGBColor(31, 119, 180),
                |r| r.closed_median_us,
            ),
            ("cone program, median", RGBColor(214, 39, 40), |r| {
                r.cone_median_us
            }),
            ("cone program, p99", RGBColor(255, 152, 150), |r| {
                r.cone_p99_us
            }),
        ];
        for (label, color, value) in series {
            let points: Vec<(f64, f64)> = rows.iter().map(|r| (r.n as f64, value(r))).collect();
            chart
                .draw_series(LineSeries::new(points.clone(), color.stroke_width(2)))?
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color));
            chart.draw_series(points.iter().map(|&p| Circle::new(p, 3, color.filled())))?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperLeft)
            .draw()?;
        let top = rows.iter().map(|r| r.speed_x_real).fold(0.0, f64::max) * 1.1;
        let mut chart = ChartBuilder::on(&right)
            .caption("simulation speed (team loop at 1 kHz)", ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(n_range, 0.0..top)?;
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .x_labels(9)
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.0}"))
            .x_desc("team members N")
            .y_desc("simulated s per wall s")
            .draw()?;
        let color = RGBColor(44, 160, 44);
        let points: Vec<(f64, f64)> = rows.iter().map(|r| (r.n as f64, r.speed_x_real)).collect();
        chart.draw_series(LineSeries::new(points.clone(), color.stroke_width(2)))?;
        chart.draw_series(points.iter().map(|&p| Circle::new(p, 3, color.filled())))?;
        root.present()?;
        Ok(())
    };
    draw().map_err(|e| anyhow::anyhow!("drawing {path}: {e}"))
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let svg = match args.as_slice() {
        [] => None,
        [flag, path] if flag == "--svg" => Some(path.clone()),
        _ => bail!("usage: team_scale_bench [--svg PATH]"),
    };
    let world = open_ground()?;
    println!(
        "{:>2} {:>9} {:>16} {:>26} {:>26} {:>26} {:>14} {:>13}",
        "N",
        "cable [m]",
        "speed [x real]",
        "min-norm median/p99 [µs]",
        "cone median/p99 [µs]",
        "cone by closed/dual/clarabel",
        "load err [cm]",
        "deterministic"
    );
    let mut rows = Vec::new();
    for n in 2..=10 {
        let r = row(n, &world)?;
        println!(
            "{:>2} {:>9.2} {:>16.0} {:>15.3} / {:>8.3} {:>15.3} / {:>8.3} {:>26} {:>14.2} {:>13}",
            r.n,
            r.cable_m,
            r.speed_x_real,
            r.closed_median_us,
            r.closed_p99_us,
            r.cone_median_us,
            r.cone_p99_us,
            format!("{} / {} / {}", r.paths[0], r.paths[1], r.paths[2]),
            100.0 * r.max_load_error_m,
            format!("{FLIGHTS} of {FLIGHTS}")
        );
        rows.push(r);
    }
    if let Some(path) = svg {
        plot(&rows, &path)?;
        println!("wrote {path}");
    }
    Ok(())
}
