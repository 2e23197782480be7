//! Example: planner benchmark on the report's scene.
//!
//! Plans the six legs of the report's mission (UAV1 home1→take→put→home1, UAV2
//! home2→put→put2→home2) on the reconstructed nine-block scene with clearance 0.4 m and
//! delta 5 m, for 50 seeds per planner, and prints median / min / max of the time for all six
//! legs together and of their total path length. The reference length is the shortest
//! six-leg total found by RRT* with a long budget and shortcutting (best of several seeds per
//! leg). Run with `cargo run --release --example plan_bench`.
//!
//! Targets (issue 3): RRT < 2 ms and RRT-Connect < 1 ms for the six legs together; RRT*
//! within 10 % of the reference length.
//!
//! Two extra modes feed the OMPL comparison in `bench/ompl/` (see its README):
//! - `--export-ompl FILE` writes the paper scene, the planner settings and the six legs in the
//!   text format `bench/ompl/plan_legs.cpp` reads, and exits;
//! - `--export-checks DIR` writes two scenes (the paper scene, and a scene of yawed boxes,
//!   walls and cylinders) with random point and segment queries and skyrelay's answers
//!   (`World::is_point_free`, `World::is_segment_free`), for `bench/ompl/compare.sh`.

use std::error::Error;
use std::fmt::Write as _;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use skyrelay::plan::{PlannerConfig, PlannerKind, plan};
use skyrelay::world::{Bounds, Obstacle, PaperMission, Shape, World};

const SEEDS: u64 = 50;
const REFERENCE_SEEDS: u64 = 6;
const REFERENCE_STAR_ITERATIONS: usize = 20_000;

struct Row {
    label: String,
    times_ms: Vec<f64>,
    lengths_m: Vec<f64>,
    iterations: Vec<f64>,
    failures: usize,
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.as_slice() {
        [] => {
            run_benchmark();
            Ok(())
        }
        [flag, file] if flag == "--export-ompl" => export_ompl(Path::new(file)),
        [flag, dir] if flag == "--export-checks" => export_checks(Path::new(dir)),
        _ => {
            eprintln!("usage: plan_bench [--export-ompl FILE | --export-checks DIR]");
            return ExitCode::from(2);
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("plan_bench: {e}");
            ExitCode::from(2)
        }
    }
}

fn run_benchmark() {
    // Assembly.
    let world = World::paper_scene();
    let legs = PaperMission::default().legs();
    let base = PlannerConfig::default();
    let variants: Vec<(String, PlannerConfig)> = PlannerKind::ALL
        .into_iter()
        .flat_map(|kind| {
            [false, true].map(|shortcut| {
                let label = format!("{kind}{}", if shortcut { " +shortcut" } else { "" });
                (
                    label,
                    PlannerConfig {
                        kind,
                        shortcut,
                        ..base.clone()
                    },
                )
            })
        })
        .collect();

    // Reference: long-budget RRT* with shortcutting, best per leg over a few seeds.
    let reference_config = PlannerConfig {
        kind: PlannerKind::RrtStar,
        star_iterations: REFERENCE_STAR_ITERATIONS,
        max_iterations: REFERENCE_STAR_ITERATIONS * 2,
        shortcut: true,
        shortcut_iterations: 500,
        ..base.clone()
    };
    let mut reference_m = 0.0;
    for leg in &legs {
        let best = (0..REFERENCE_SEEDS)
            .filter_map(|seed| {
                let mut rng = ChaCha8Rng::seed_from_u64(1_000_000 + seed);
                plan(
                    &reference_config,
                    &world,
                    leg.start_ned,
                    leg.goal_ned,
                    &mut rng,
                )
                .ok()
            })
            .map(|p| p.length_m())
            .fold(f64::INFINITY, f64::min);
        reference_m += best;
    }

    // Simulation (well, planning).
    let mut rows = Vec::new();
    for (label, config) in &variants {
        // Warm-up pass, not measured.
        let mut rng = ChaCha8Rng::seed_from_u64(u64::MAX);
        for leg in &legs {
            let _ = plan(config, &world, leg.start_ned, leg.goal_ned, &mut rng);
        }
        let mut row = Row {
            label: label.clone(),
            times_ms: Vec::new(),
            lengths_m: Vec::new(),
            iterations: Vec::new(),
            failures: 0,
        };
        for seed in 0..SEEDS {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let t0 = Instant::now();
            let plans: Vec<_> = legs
                .iter()
                .map(|leg| plan(config, &world, leg.start_ned, leg.goal_ned, &mut rng))
                .collect();
            let elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
            if plans.iter().any(Result::is_err) {
                row.failures += 1;
                continue;
            }
            let plans: Vec<_> = plans.into_iter().flatten().collect();
            row.times_ms.push(elapsed_ms);
            row.lengths_m.push(plans.iter().map(|p| p.length_m()).sum());
            row.iterations
                .push(plans.iter().map(|p| p.iterations as f64).sum());
        }
        rows.push(row);
    }

    println!(
        "paper scene, 6 legs, clearance {} m, delta {} m, {SEEDS} seeds (times for the six legs together)",
        base.clearance_m, base.delta_m
    );
    println!(
        "{:<22} {:>9} {:>9} {:>9}   {:>9} {:>9} {:>9}  {:>8} {:>7} {:>5}",
        "planner",
        "med ms",
        "min ms",
        "max ms",
        "med m",
        "min m",
        "max m",
        "med it",
        "vs ref",
        "fail"
    );
    for row in &rows {
        let (tm, t0, t1) = stats(&row.times_ms);
        let (lm, l0, l1) = stats(&row.lengths_m);
        let (im, _, _) = stats(&row.iterations);
        println!(
            "{:<22} {tm:>9.3} {t0:>9.3} {t1:>9.3}   {lm:>9.2} {l0:>9.2} {l1:>9.2}  {im:>8.0} {:>+6.1}% {:>5}",
            row.label,
            (lm / reference_m - 1.0) * 100.0,
            row.failures
        );
    }
    println!(
        "reference (rrt-star, {REFERENCE_STAR_ITERATIONS} iterations, shortcut, best of {REFERENCE_SEEDS} seeds per leg): {reference_m:.2} m"
    );
}

/// Median, min, max (NaN for an empty sample).
fn stats(v: &[f64]) -> (f64, f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    let median = if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    };
    (median, s[0], s[n - 1])
}

/// The scene in `bench/ompl/plan_legs.cpp`'s text format (NED metres; see its header comment).
/// Floats are printed with Rust's shortest round-trip form, so C++ reads the same doubles.
fn ompl_scene_text(
    header: &str,
    world: &World,
    config: &PlannerConfig,
    legs: &[(DVec3, DVec3)],
) -> Result<String, Box<dyn Error>> {
    if !world.moving().is_empty() {
        return Err("moving obstacles have no OMPL counterpart".into());
    }
    let b = world.bounds();
    let (lo, hi) = (b.min_ned, b.max_ned);
    let mut out = String::new();
    writeln!(out, "# {header}")?;
    writeln!(
        out,
        "bounds {} {} {} {} {} {}",
        lo.x, lo.y, lo.z, hi.x, hi.y, hi.z
    )?;
    // skyrelay's ground: the half-space z_ned >= 0 is solid for the clearance sphere.
    writeln!(out, "ground 0")?;
    writeln!(out, "clearance {}", config.clearance_m)?;
    writeln!(out, "delta {}", config.delta_m)?;
    writeln!(out, "range_goal {}", config.range_goal_m)?;
    writeln!(out, "approach_height {}", config.approach_height_m)?;
    for o in world.obstacles() {
        let c = o.center_ned;
        match o.shape {
            Shape::Cuboid { half_extents: h } => writeln!(
                out,
                "box {} {} {} {} {} {} {}",
                c.x, c.y, c.z, h.x, h.y, h.z, o.yaw_rad
            )?,
            Shape::Cylinder {
                radius_m,
                half_height_m,
            } => writeln!(
                out,
                "cyl {} {} {} {radius_m} {half_height_m}",
                c.x, c.y, c.z
            )?,
        }
    }
    for (s, g) in legs {
        writeln!(out, "leg {} {} {} {} {} {}", s.x, s.y, s.z, g.x, g.y, g.z)?;
    }
    Ok(out)
}

fn export_ompl(file: &Path) -> Result<(), Box<dyn Error>> {
    let legs: Vec<(DVec3, DVec3)> = PaperMission::default()
        .legs()
        .iter()
        .map(|l| (l.start_ned, l.goal_ned))
        .collect();
    let text = ompl_scene_text(
        "paper scene and legs, from `cargo run --release --example plan_bench -- --export-ompl`",
        &World::paper_scene(),
        &PlannerConfig::default(),
        &legs,
    )?;
    std::fs::write(file, text).map_err(|e| format!("{}: {e}", file.display()))?;
    println!("wrote {}", file.display());
    Ok(())
}

/// Number of point and of segment queries per check scene.
const CHECK_QUERIES: usize = 20_000;

/// A scene with what the paper scene lacks: yawed boxes, walls, cylinders on the ground and
/// floating, a box touching the ceiling.
fn mixed_scene() -> Result<World, Box<dyn Error>> {
    let obstacles = vec![
        Obstacle::cuboid(
            "yawed",
            DVec3::new(6.0, 6.0, -6.0),
            DVec3::new(2.5, 0.8, 1.5),
            0.7,
        ),
        Obstacle::cuboid(
            "flat-yawed",
            DVec3::new(15.0, 6.0, -10.0),
            DVec3::new(3.0, 2.0, 0.2),
            -1.1,
        ),
        Obstacle::wall(
            "wall",
            DVec3::new(2.0, 14.0, 0.0),
            DVec3::new(9.0, 19.0, 0.0),
            7.0,
            0.15,
        )?,
        Obstacle::cylinder("pole", DVec3::new(12.0, 12.0, 0.0), 0.3, 15.0),
        Obstacle::cylinder("tank", DVec3::new(17.0, 16.0, 0.0), 2.2, 4.0),
        Obstacle {
            name: "floating-drum".into(),
            shape: Shape::Cylinder {
                radius_m: 1.2,
                half_height_m: 0.7,
            },
            center_ned: DVec3::new(9.0, 3.0, -12.0),
            yaw_rad: 0.0,
        },
        Obstacle::aabb(
            "ceiling-block",
            DVec3::new(14.0, 14.0, -22.5),
            DVec3::new(18.0, 18.0, -19.0),
        ),
    ];
    Ok(World::new(Bounds::default(), obstacles, Vec::new())?)
}

/// A point near the world: mostly inside the bounds grown by 1 m; a third of them close to an
/// obstacle (in its box grown by clearance + 0.3 m), where the answers are close calls.
fn query_point(world: &World, clearance_m: f64, rng: &mut ChaCha8Rng) -> DVec3 {
    let b = world.bounds();
    let uniform = |rng: &mut ChaCha8Rng| {
        let lo = b.min_ned - DVec3::ONE;
        let e = b.extent() + DVec3::splat(2.0);
        lo + DVec3::new(
            rng.random::<f64>() * e.x,
            rng.random::<f64>() * e.y,
            rng.random::<f64>() * e.z,
        )
    };
    let obstacles = world.obstacles();
    if obstacles.is_empty() || rng.random::<f64>() < 0.6 {
        return uniform(rng);
    }
    let o = &obstacles[rng.random_range(0..obstacles.len())];
    let reach = match o.shape {
        Shape::Cuboid { half_extents } => half_extents.length(),
        Shape::Cylinder {
            radius_m,
            half_height_m,
        } => radius_m.hypot(half_height_m),
    } + clearance_m
        + 0.3;
    o.center_ned
        + DVec3::new(
            rng.random_range(-reach..reach),
            rng.random_range(-reach..reach),
            rng.random_range(-reach..reach),
        )
}

/// Close-call point pairs (and segment pairs) per obstacle in a check scene.
const CLOSE_CALLS_PER_OBSTACLE: usize = 200;

/// For `free(0) == true` and `free(1) == false`: the last free and first blocked parameters of
/// the boundary between them, 1e-12 apart.
fn bisect(free: impl Fn(f64) -> bool) -> (f64, f64) {
    let (mut lo, mut hi) = (0.0, 1.0);
    while hi - lo > 1e-12 {
        let mid = 0.5 * (lo + hi);
        if free(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo, hi)
}

/// Writes `NAME.txt` (scene) and `NAME_queries.txt` (queries with skyrelay's answers).
fn export_check_scene(
    dir: &Path,
    name: &str,
    world: &World,
    seed: u64,
) -> Result<(), Box<dyn Error>> {
    let config = PlannerConfig::default();
    let r = config.clearance_m;
    let scene = ompl_scene_text(
        &format!(
            "check scene {name}, from `cargo run --release --example plan_bench -- --export-checks`"
        ),
        world,
        &config,
        &[],
    )?;
    let scene_file = dir.join(format!("{name}.txt"));
    std::fs::write(&scene_file, scene).map_err(|e| format!("{}: {e}", scene_file.display()))?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let points: Vec<DVec3> = (0..CHECK_QUERIES)
        .map(|_| query_point(world, r, &mut rng))
        .collect();
    let segments: Vec<(DVec3, DVec3)> = (0..CHECK_QUERIES)
        .map(|k| {
            let a = query_point(world, r, &mut rng);
            // Half short (up to 2 delta, the planner's edges), half anywhere.
            let b = if k % 2 == 0 {
                let d = DVec3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                );
                a + d * (2.0 * config.delta_m)
            } else {
                query_point(world, r, &mut rng)
            };
            (a, b)
        })
        .collect();
    // Close calls: pairs straddling the boundary of the free set by 1 µm, found by bisection
    // with skyrelay's own test (a point moved towards an obstacle's centre; a segment
    // translated towards it), so the two sides must agree to within that margin.
    let mut points = points;
    let mut segments = segments;
    for o in world.obstacles() {
        for _ in 0..CLOSE_CALLS_PER_OBSTACLE {
            let free_point = loop {
                let p = query_point(world, r, &mut rng);
                if world.is_point_free(p, r)
                    && p.distance(o.center_ned) < 2.0 * o.shape.half_height_m() + 3.0
                {
                    break p;
                }
            };
            let (t_free, t_hit) =
                bisect(|t| world.is_point_free(free_point.lerp(o.center_ned, t), r));
            let len = free_point.distance(o.center_ned);
            let margin = 1e-6 / len;
            points.push(free_point.lerp(o.center_ned, t_free - margin));
            points.push(free_point.lerp(o.center_ned, t_hit + margin));
            // A short segment through the free point, translated until its midpoint is the centre.
            let d = DVec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ) * config.delta_m;
            let (a0, b0) = (free_point - d * 0.5, free_point + d * 0.5);
            let shift = o.center_ned - free_point;
            if !world.is_segment_free(a0, b0, r) || world.is_segment_free(a0 + shift, b0 + shift, r)
            {
                continue;
            }
            let (s_free, s_hit) =
                bisect(|s| world.is_segment_free(a0 + shift * s, b0 + shift * s, r));
            let margin = 1e-6 / shift.length();
            for s in [s_free - margin, s_hit + margin] {
                segments.push((a0 + shift * s, b0 + shift * s));
            }
        }
    }
    let t0 = Instant::now();
    let point_answers: Vec<bool> = points.iter().map(|&p| world.is_point_free(p, r)).collect();
    let point_us = t0.elapsed().as_secs_f64() * 1e6 / points.len() as f64;
    let t0 = Instant::now();
    let segment_answers: Vec<bool> = segments
        .iter()
        .map(|&(a, b)| world.is_segment_free(a, b, r))
        .collect();
    let segment_us = t0.elapsed().as_secs_f64() * 1e6 / segments.len() as f64;
    let mut out = String::new();
    writeln!(
        out,
        "# clearance {r}; last field: skyrelay's answer (1 free, 0 not)"
    )?;
    for (p, free) in points.iter().zip(&point_answers) {
        writeln!(out, "point {} {} {} {}", p.x, p.y, p.z, u8::from(*free))?;
    }
    for ((a, b), free) in segments.iter().zip(&segment_answers) {
        writeln!(
            out,
            "segment {} {} {} {} {} {} {}",
            a.x,
            a.y,
            a.z,
            b.x,
            b.y,
            b.z,
            u8::from(*free)
        )?;
    }
    let query_file = dir.join(format!("{name}_queries.txt"));
    std::fs::write(&query_file, out).map_err(|e| format!("{}: {e}", query_file.display()))?;
    let free_points = point_answers.iter().filter(|f| **f).count();
    let free_segments = segment_answers.iter().filter(|f| **f).count();
    println!(
        "{name}: {} points ({free_points} free, {point_us:.3} us each), {} segments ({free_segments} free, {segment_us:.3} us each) -> {}",
        points.len(),
        segments.len(),
        query_file.display()
    );
    Ok(())
}

fn export_checks(dir: &Path) -> Result<(), Box<dyn Error>> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    export_check_scene(dir, "paper", &World::paper_scene(), 1)?;
    export_check_scene(dir, "mixed", &mixed_scene()?, 2)?;
    Ok(())
}
