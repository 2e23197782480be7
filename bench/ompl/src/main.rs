//! skyrelay's planners against OMPL 1.5 on the legs the mission plans, in one process.
//!
//! For every scene (the paper's mission, a dense random field, a narrow passage; see
//! `scenes.rs`), every row and every seed, each leg is planned by skyrelay (`plan::plan`, or
//! `plan::plan_to_length` for RRT*) and by OMPL (`ompl_bridge.cpp`) one after the other, the
//! order alternating, so the two sides share the machine's state at that moment. Both use
//! skyrelay's collision code (OMPL's checkers call back into `World`). Times are wall times of
//! setup + solve on each side; a seed's figure is the sum over the scene's legs; rows print
//! medians over the seeds.
//!
//! Usage: `cargo run --release --manifest-path bench/ompl/Cargo.toml -- [--seeds N]
//! [--scenes paper,dense,passage,forest,corridors,clutter-N] [--rows first,star] [--cap S]
//! [--simplify both|none] [--clock cpu|wall] [--svg PATH]`.
//!
//! `--clock cpu` (the default): each side's time is its thread's CPU time over the leg
//! (`CLOCK_THREAD_CPUTIME_ID` on both sides), so time the scheduler gave other processes on a
//! shared machine is not counted; `wall`: monotonic wall time. `--svg`: the clutter scenes'
//! time per leg and per iteration against the obstacle count, as a picture and a table.
//!
//! `--simplify both` (the default): skyrelay plans with its default `shortcut = true` (the
//! path is shortened inside `plan()`), OMPL's path is simplified with
//! `SimpleSetup::simplifySolution()` inside its timing; `none`: neither side simplifies.

mod bridge;
mod plot;
mod scenes;

use std::ffi::{c_int, c_void};
use std::process::ExitCode;
use std::time::Instant;

use glam::DVec3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use skyrelay::frames::DOWN;
use skyrelay::plan::{PlanError, PlannerConfig, PlannerKind, path_length, plan, plan_to_length};
use skyrelay::world::World;

use bridge::{Checker, OmplLeg, PointFree, SegmentFree, point_free, segment_free, thread_cpu_ms};
use scenes::{Leg, Scene};

#[repr(C)]
struct OmplRequest {
    planner: c_int,
    goal_bias: f64,
    seed: u32,
    max_iterations: u64,
    target_cost: f64,
    time_cap_s: f64,
    simplify: c_int,
    thread_cpu: c_int,
}

#[repr(C)]
#[derive(Default)]
struct OmplResult {
    solved: c_int,
    reached: c_int,
    ms: f64,
    ptc_calls: u64,
    points: c_int,
}

unsafe extern "C" {
    fn ompl_bridge_plan(
        leg: *const OmplLeg,
        request: *const OmplRequest,
        ctx: *const c_void,
        point_free: PointFree,
        segment_free: SegmentFree,
        out: *mut OmplResult,
        path: *mut f64,
        path_capacity: c_int,
    ) -> c_int;
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Ompl {
    Rrt,
    RrtConnect,
    RrtStar,
    BitStar,
    AbitStar,
}

impl Ompl {
    fn id(self) -> c_int {
        match self {
            Ompl::Rrt => 0,
            Ompl::RrtConnect => 1,
            Ompl::RrtStar => 2,
            Ompl::BitStar => 3,
            Ompl::AbitStar => 4,
        }
    }
    fn name(self) -> &'static str {
        match self {
            Ompl::Rrt => "RRT",
            Ompl::RrtConnect => "RRTConnect",
            Ompl::RrtStar => "RRTstar",
            Ompl::BitStar => "BITstar",
            Ompl::AbitStar => "ABITstar",
        }
    }
}

/// One planned leg: wall time [ms], length start → approach → goal [m] (if solved), reached
/// the target length (optimal planners), collision-free by skyrelay's check.
#[derive(Debug, Clone, Copy)]
struct Outcome {
    ms: f64,
    /// Samples drawn (skyrelay's `Plan::iterations`; OMPL's termination-condition
    /// evaluations, capped at `max_iterations`).
    iterations: u64,
    length_m: Option<f64>,
    reached: bool,
    valid: bool,
}

struct Bench {
    config: PlannerConfig,
    seeds: u64,
    cap_s: f64,
    /// Both sides simplify inside their timing (skyrelay's `shortcut`, OMPL's
    /// `simplifySolution()`), or neither does.
    simplify: bool,
    /// Time each side by its thread's CPU time (the default), not wall time.
    thread_cpu: bool,
}

impl Bench {
    fn sky(&self, config: &PlannerConfig, leg: &Leg, seed: u64, target: Option<f64>) -> Outcome {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let t0 = Instant::now();
        let cpu0 = thread_cpu_ms();
        let result = match target {
            Some(t) => plan_to_length(config, &leg.world, leg.start_ned, leg.goal_ned, t, &mut rng),
            None => plan(config, &leg.world, leg.start_ned, leg.goal_ned, &mut rng),
        };
        let ms = if self.thread_cpu {
            thread_cpu_ms() - cpu0
        } else {
            t0.elapsed().as_secs_f64() * 1e3
        };
        match result {
            Ok(p) => {
                let length = p.length_m();
                Outcome {
                    ms,
                    iterations: p.iterations as u64,
                    length_m: Some(length),
                    reached: target.is_some_and(|t| length <= t),
                    valid: segments_free(&leg.world, &p.waypoints_ned, config.clearance_m),
                }
            }
            Err(e) => Outcome {
                ms,
                iterations: match e {
                    PlanError::NoPath { iterations } => iterations as u64,
                    _ => 0,
                },
                length_m: None,
                reached: false,
                valid: true,
            },
        }
    }

    fn ompl(
        &self,
        planner: Ompl,
        goal_bias: f64,
        leg: &Leg,
        seed: u64,
        target: Option<f64>,
    ) -> Outcome {
        let c = &self.config;
        let b = leg.world.bounds();
        let approach = leg.goal_ned - DOWN * c.approach_height_m;
        let descent = approach.distance(leg.goal_ned);
        let ompl_leg = OmplLeg {
            lo: b.min_ned.to_array(),
            hi: b.max_ned.to_array(),
            start: leg.start_ned.to_array(),
            approach: approach.to_array(),
            range_goal: c.range_goal_m,
            delta: c.delta_m,
        };
        let request = OmplRequest {
            planner: planner.id(),
            goal_bias,
            seed: (seed as u32).wrapping_mul(7919).wrapping_add(1),
            max_iterations: c.max_iterations as u64,
            target_cost: target.map_or(0.0, |t| t - descent),
            time_cap_s: self.cap_s,
            simplify: c_int::from(self.simplify),
            thread_cpu: c_int::from(self.thread_cpu),
        };
        let checker = Checker::new(&leg.world, c.clearance_m);
        let mut out = OmplResult::default();
        const CAPACITY: usize = 4096;
        let mut path = vec![0.0f64; 3 * CAPACITY];
        // SAFETY: every pointer is valid for the call; the bridge writes at most CAPACITY points.
        let status = unsafe {
            ompl_bridge_plan(
                &ompl_leg,
                &request,
                checker.as_ctx(),
                point_free,
                segment_free,
                &mut out,
                path.as_mut_ptr(),
                CAPACITY as c_int,
            )
        };
        assert_eq!(status, 0, "bridge rejected planner {}", planner.name());
        let iterations = out.ptc_calls.min(c.max_iterations as u64);
        if out.solved == 0 {
            return Outcome {
                ms: out.ms,
                iterations,
                length_m: None,
                reached: false,
                valid: true,
            };
        }
        let mut points: Vec<DVec3> = path[..3 * out.points as usize]
            .chunks(3)
            .map(|p| DVec3::new(p[0], p[1], p[2]))
            .collect();
        points.push(leg.goal_ned);
        let length = path_length(&points);
        Outcome {
            ms: out.ms,
            iterations,
            length_m: Some(length),
            reached: target.is_some_and(|t| length <= t + 1e-9),
            valid: segments_free(&leg.world, &points, c.clearance_m),
        }
    }
}

fn segments_free(world: &World, points: &[DVec3], clearance_m: f64) -> bool {
    // The planners accepted these edges at exactly the clearance; parry's capsule test is not
    // monotone in the radius at the 1e-9 m level (a segment free at 0.4 m can be reported
    // touching at 0.4 m - 1e-9 m), so an edge passes at either radius.
    points.windows(2).all(|w| {
        world.is_segment_free(w[0], w[1], clearance_m)
            || world.is_segment_free(w[0], w[1], clearance_m - 1e-9)
    })
}

/// Per-seed totals of one planner on one scene.
#[derive(Default)]
struct Column {
    times_ms: Vec<f64>,
    /// Per seed: samples drawn over the legs.
    iterations: Vec<f64>,
    /// Per seed: time over the legs / samples over the legs [µs].
    us_per_iteration: Vec<f64>,
    lengths_m: Vec<f64>,
    legs: usize,
    solved: usize,
    reached: usize,
    invalid: usize,
}

impl Column {
    fn add_seed(&mut self, outcomes: &[Outcome]) {
        let ms: f64 = outcomes.iter().map(|o| o.ms).sum();
        let iterations: u64 = outcomes.iter().map(|o| o.iterations).sum();
        self.times_ms.push(ms);
        self.iterations.push(iterations as f64);
        self.us_per_iteration
            .push(1e3 * ms / iterations.max(1) as f64);
        self.legs += outcomes.len();
        self.solved += outcomes.iter().filter(|o| o.length_m.is_some()).count();
        self.reached += outcomes.iter().filter(|o| o.reached).count();
        self.invalid += outcomes.iter().filter(|o| !o.valid).count();
        if outcomes.iter().all(|o| o.length_m.is_some()) {
            self.lengths_m
                .push(outcomes.iter().filter_map(|o| o.length_m).sum());
        }
    }
    fn median_ms(&self) -> f64 {
        median(&self.times_ms)
    }
    fn median_m(&self) -> f64 {
        median(&self.lengths_m)
    }
    fn median_iterations(&self) -> f64 {
        median(&self.iterations)
    }
    fn median_us_per_iteration(&self) -> f64 {
        median(&self.us_per_iteration)
    }
}

fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

/// A planner on one side of a row.
#[derive(Clone)]
enum Side {
    Sky(PlannerConfig),
    Ompl(Ompl, f64),
}

fn run_row(bench: &Bench, scene: &Scene, sides: &[Side], targets: Option<&[f64]>) -> Vec<Column> {
    let mut columns: Vec<Column> = sides.iter().map(|_| Column::default()).collect();
    // Warm-up seed, not counted.
    for seed in 0..=bench.seeds {
        let mut per_side: Vec<Vec<Outcome>> = vec![Vec::new(); sides.len()];
        for (l, leg) in scene.legs.iter().enumerate() {
            let target = targets.map(|t| t[l]);
            let leg_seed = 1000 * seed + l as u64;
            // Rotate which side goes first.
            for k in 0..sides.len() {
                let s = (k + seed as usize + l) % sides.len();
                let o = match &sides[s] {
                    Side::Sky(c) => bench.sky(c, leg, leg_seed, target),
                    Side::Ompl(p, bias) => bench.ompl(*p, *bias, leg, leg_seed, target),
                };
                per_side[s].push(o);
            }
        }
        if seed == 0 {
            continue;
        }
        for (c, o) in columns.iter_mut().zip(&per_side) {
            c.add_seed(o);
        }
    }
    columns
}

/// Best-known length of each leg [m]: the shortest of long skyrelay RRT* runs with
/// shortcutting over a few seeds (the bench prints it beside the shortest any row found).
fn reference_lengths(bench: &Bench, scene: &Scene) -> Vec<f64> {
    let c = PlannerConfig {
        kind: PlannerKind::RrtStar,
        star_iterations: 20_000,
        max_iterations: 40_000,
        shortcut: true,
        shortcut_iterations: 500,
        ..bench.config.clone()
    };
    scene
        .legs
        .iter()
        .map(|leg| {
            (0..4u64)
                .filter_map(|s| {
                    let mut rng = ChaCha8Rng::seed_from_u64(9_000_000 + s);
                    plan(&c, &leg.world, leg.start_ned, leg.goal_ned, &mut rng).ok()
                })
                .map(|p| p.length_m())
                .fold(f64::INFINITY, f64::min)
        })
        .collect()
}

fn print_column(label: &str, c: &Column) {
    println!(
        "  {label:<34} {:>9.3} ms {:>9.2} m  iterations {:>8.0} ({:>7.2} us each)  solved {:>4}/{:<4} reached {:>4}  invalid {}",
        c.median_ms(),
        c.median_m(),
        c.median_iterations(),
        c.median_us_per_iteration(),
        c.solved,
        c.legs,
        c.reached,
        c.invalid
    );
}

fn main() -> ExitCode {
    let mut seeds = 50u64;
    let mut scene_names = vec!["paper".to_owned(), "dense".into(), "passage".into()];
    let mut rows = vec!["first".to_owned(), "star".into()];
    let mut cap_s = 1.0;
    let mut simplify = true;
    let mut svg: Option<String> = None;
    let mut thread_cpu = true;
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    while i < args.len() {
        let value = args.get(i + 1).cloned().unwrap_or_default();
        match args[i].as_str() {
            "--seeds" => seeds = value.parse().unwrap_or(0),
            "--scenes" => scene_names = value.split(',').map(str::to_owned).collect(),
            "--rows" => rows = value.split(',').map(str::to_owned).collect(),
            "--cap" => cap_s = value.parse().unwrap_or(0.0),
            "--svg" => svg = Some(value),
            "--clock" => match value.as_str() {
                "cpu" => thread_cpu = true,
                "wall" => thread_cpu = false,
                other => {
                    eprintln!("--clock takes cpu or wall, not {other}");
                    return ExitCode::from(2);
                }
            },
            "--simplify" => match value.as_str() {
                "both" => simplify = true,
                "none" => simplify = false,
                other => {
                    eprintln!("--simplify takes both or none, not {other}");
                    return ExitCode::from(2);
                }
            },
            other => {
                eprintln!("unknown argument {other}");
                return ExitCode::from(2);
            }
        }
        i += 2;
    }
    if seeds == 0 || cap_s <= 0.0 {
        eprintln!("--seeds and --cap must be > 0");
        return ExitCode::from(2);
    }
    let bench = Bench {
        config: PlannerConfig {
            shortcut: simplify,
            ..PlannerConfig::default()
        },
        seeds,
        cap_s,
        simplify,
        thread_cpu,
    };
    let mut scenes = Vec::new();
    for name in &scene_names {
        let scene = match name.as_str() {
            "paper" => scenes::paper(),
            "dense" => scenes::dense(120, 7),
            "passage" => scenes::passage(2.5),
            "forest" => scenes::forest(300, 5),
            "corridors" => scenes::corridors(),
            other => match other.strip_prefix("clutter-").map(str::parse::<usize>) {
                Some(Ok(n)) => scenes::clutter(n, 11),
                _ => Err(format!("unknown scene {other}")),
            },
        };
        match scene {
            Ok(s) => scenes.push(s),
            Err(e) => {
                eprintln!("{e}");
                return ExitCode::from(2);
            }
        }
    }
    let base = &bench.config;
    let sky = |kind, goal_bias| {
        Side::Sky(PlannerConfig {
            kind,
            goal_bias,
            ..base.clone()
        })
    };
    println!(
        "OMPL 1.5 vs skyrelay, {seeds} seeds, {} times = setup + solve{} summed over a scene's legs, medians over seeds",
        if thread_cpu { "thread CPU" } else { "wall" },
        if simplify {
            " + simplification (skyrelay: shortcut in plan(); OMPL: simplifySolution())"
        } else {
            " (no simplification on either side)"
        }
    );
    let mut points: Vec<plot::Point> = Vec::new();
    for scene in &scenes {
        let obstacles = scene.legs.first().map_or(0, |l| l.world.obstacles().len());
        println!(
            "\n## {} ({} legs, {} obstacles)",
            scene.name,
            scene.legs.len(),
            obstacles
        );
        if rows.iter().any(|r| r == "first") {
            for (label, sides) in [
                (
                    "RRT, goal bias 0",
                    [sky(PlannerKind::Rrt, 0.0), Side::Ompl(Ompl::Rrt, 0.0)],
                ),
                (
                    "RRT, goal bias 0.05",
                    [sky(PlannerKind::Rrt, 0.05), Side::Ompl(Ompl::Rrt, 0.05)],
                ),
                (
                    "RRT-Connect",
                    [
                        sky(PlannerKind::RrtConnect, 0.0),
                        Side::Ompl(Ompl::RrtConnect, -1.0),
                    ],
                ),
            ] {
                let cols = run_row(&bench, scene, &sides, None);
                println!(
                    "{label}: ratio skyrelay/OMPL {:.2}",
                    cols[0].median_ms() / cols[1].median_ms()
                );
                print_column("skyrelay", &cols[0]);
                print_column("OMPL", &cols[1]);
                let planner = match label {
                    "RRT, goal bias 0.05" => Some("RRT"),
                    "RRT-Connect" => Some("RRT-Connect"),
                    _ => None,
                };
                if let Some(planner) = planner
                    && scene.name == "clutter"
                {
                    for (side, col) in ["skyrelay", "OMPL"].into_iter().zip(&cols) {
                        points.push(plot::Point {
                            obstacles,
                            series: format!("{side} {planner}"),
                            ms_per_leg: col.median_ms() / scene.legs.len() as f64,
                            us_per_iteration: col.median_us_per_iteration(),
                        });
                    }
                }
            }
        }
        if rows.iter().any(|r| r == "star") {
            let reference = reference_lengths(&bench, scene);
            let targets: Vec<f64> = reference.iter().map(|r| r * 1.05).collect();
            let sides = [
                sky(PlannerKind::RrtStar, 0.05),
                Side::Ompl(Ompl::RrtStar, -1.0),
                Side::Ompl(Ompl::BitStar, -1.0),
                Side::Ompl(Ompl::AbitStar, -1.0),
            ];
            let cols = run_row(&bench, scene, &sides, Some(&targets));
            let best_ompl = cols[1..]
                .iter()
                .map(Column::median_ms)
                .fold(f64::INFINITY, f64::min);
            println!(
                "RRT* to within 5 % of the best-known length ({:.2} m over the legs; cap {cap_s} s per leg for OMPL, {} iterations for skyrelay): ratio skyrelay/best OMPL {:.2}",
                reference.iter().sum::<f64>(),
                base.max_iterations,
                cols[0].median_ms() / best_ompl
            );
            print_column("skyrelay RRT* (informed)", &cols[0]);
            for (side, col) in sides[1..].iter().zip(&cols[1..]) {
                if let Side::Ompl(p, _) = side {
                    print_column(p.name(), col);
                }
            }
        }
    }
    if let Some(path) = svg {
        points.sort_by(|a, b| a.series.cmp(&b.series).then(a.obstacles.cmp(&b.obstacles)));
        println!("\n| obstacles | planner | side | ms per leg | µs per iteration |");
        println!("|---:|---|---|---:|---:|");
        for p in &points {
            let (side, planner) = p.series.split_once(' ').unwrap_or(("", &p.series));
            println!(
                "| {} | {planner} | {side} | {:.3} | {:.2} |",
                p.obstacles, p.ms_per_leg, p.us_per_iteration
            );
        }
        let title = format!(
            "clutter scenes (50 m cube, 6 legs), {seeds} seeds, medians; {}",
            if simplify {
                "setup + solve + simplification"
            } else {
                "setup + solve, no simplification"
            }
        );
        match plot::render(&points, &title)
            .and_then(|s| std::fs::write(&path, s).map_err(|e| e.to_string()))
        {
            Ok(()) => println!("wrote {path}"),
            Err(e) => {
                eprintln!("writing {path}: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    ExitCode::SUCCESS
}
