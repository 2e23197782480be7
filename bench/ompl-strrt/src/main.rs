//! skyrelay's planning in time (`planner.kind = "sipp"`, `plan::plan_in_time`) beside OMPL
//! 2.0.1's ST-RRT*, on the legs of the bundled scenes with movers, interleaved in one process
//! (README.md here: what is compared, how, and the caveats).
//!
//! ```sh
//! cargo run --release --manifest-path bench/ompl-strrt/Cargo.toml -- [--seeds N] [--cap-ms C] [scenario.toml ...]
//! ```

use std::ffi::{c_int, c_void};

use anyhow::Context;
use glam::DVec3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use skyrelay::mission::planner::MissionPlanner;
use skyrelay::plan::{TimedQuery, plan_in_time};
use skyrelay::spacetime::SpaceTime;
use skyrelay::trajectory::timing::stretch_septic_durations;
use skyrelay::world::World;

/// Mirrors `StrrtRequest` in `strrt_bridge.cpp`.
#[repr(C)]
struct StrrtRequest {
    lo: [f64; 3],
    hi: [f64; 3],
    start: [f64; 3],
    depart_s: f64,
    approach: [f64; 3],
    v_max: f64,
    range: f64,
    seed: u32,
    target_arrival_s: f64,
    cpu_cap_ms: f64,
}

/// Mirrors `StrrtResult` in `strrt_bridge.cpp`.
#[repr(C)]
#[derive(Debug, Default, Clone, Copy)]
struct StrrtResult {
    solved: c_int,
    reached: c_int,
    ms: f64,
    first_ms: f64,
    first_arrival_s: f64,
    arrival_s: f64,
    ptc_calls: u64,
    points: c_int,
}

type PointFree = extern "C" fn(*const c_void, *const f64) -> c_int;
type SegmentFree = extern "C" fn(*const c_void, *const f64, *const f64) -> c_int;

unsafe extern "C" {
    fn strrt_bridge_plan(
        req: *const StrrtRequest,
        ctx: *const c_void,
        point_free: PointFree,
        segment_free: SegmentFree,
        out: *mut StrrtResult,
        path: *mut f64,
        path_capacity: c_int,
    ) -> c_int;
}

/// What OMPL's callbacks test: the statics with the planner's clearance, the movers with the
/// UAV's sphere plus the space's margin (the same two tests `plan_in_time` makes).
struct Checker<'a> {
    world: &'a World,
    space: &'a SpaceTime<'a>,
    clearance_m: f64,
    radius_m: f64,
    /// OMPL's time zero, world time [s]: ST-RRT* scales its time bounds from its start's
    /// time, which must therefore be 0.
    t0_s: f64,
}

impl Checker<'_> {
    fn point(&self, p: DVec3, t: f64) -> bool {
        self.world.is_point_free(p, self.clearance_m)
            && self.space.is_point_free_at(p, t, self.radius_m)
    }

    fn segment(&self, a: DVec3, ta: f64, b: DVec3, tb: f64) -> bool {
        self.world.is_segment_free(a, b, self.clearance_m)
            && self.space.is_segment_free(a, ta, b, tb, self.radius_m)
    }
}

fn xyzt(p: *const f64) -> (DVec3, f64) {
    // SAFETY: the bridge passes pointers to four doubles.
    unsafe { (DVec3::new(*p, *p.add(1), *p.add(2)), *p.add(3)) }
}

extern "C" fn point_free(ctx: *const c_void, p: *const f64) -> c_int {
    // SAFETY: ctx is the `Checker` passed to the bridge, alive for the call.
    let c = unsafe { &*(ctx as *const Checker<'_>) };
    let (p, t) = xyzt(p);
    c_int::from(c.point(p, c.t0_s + t))
}

extern "C" fn segment_free(ctx: *const c_void, a: *const f64, b: *const f64) -> c_int {
    // SAFETY: as in `point_free`.
    let c = unsafe { &*(ctx as *const Checker<'_>) };
    let ((a, ta), (b, tb)) = (xyzt(a), xyzt(b));
    c_int::from(c.segment(a, c.t0_s + ta, b, c.t0_s + tb))
}

/// This thread's CPU time [ms] (the clock the bridge reads too).
fn thread_cpu_ms() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid pointer to a timespec for the call.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 * 1e3 + ts.tv_nsec as f64 * 1e-6
}

/// One OMPL run on a leg, judged by skyrelay.
#[derive(Debug, Clone, Copy)]
struct OmplRun {
    result: StrrtResult,
    /// Its best path's arrival at the goal: at the approach point, then the vertical descent
    /// at its speed limit [s]; `None` when unsolved.
    arrival_s: Option<f64>,
    /// Every motion of its path (and the descent) free by skyrelay's checks.
    valid: bool,
}

#[allow(clippy::too_many_arguments)]
fn run_ompl(
    checker: &Checker<'_>,
    start: DVec3,
    depart_s: f64,
    approach: DVec3,
    goal: DVec3,
    v_max: f64,
    target_goal_s: f64,
    cap_ms: f64,
    seed: u32,
) -> OmplRun {
    let b = checker.world.bounds();
    let descent_s = approach.distance(goal) / v_max;
    let req = StrrtRequest {
        lo: b.min_ned.to_array(),
        hi: b.max_ned.to_array(),
        start: start.to_array(),
        depart_s: 0.0,
        approach: approach.to_array(),
        v_max,
        // ST-RRT*'s distance is space plus time (weighted 0.5 each); a few metres' extension.
        range: 4.0,
        seed,
        target_arrival_s: target_goal_s - descent_s - depart_s,
        cpu_cap_ms: cap_ms,
    };
    let mut out = StrrtResult::default();
    let mut path = vec![0.0; 4 * 4096];
    // SAFETY: the request, result and buffer are valid for the call; the callbacks take the
    // checker, alive for the call.
    let points = unsafe {
        strrt_bridge_plan(
            &req,
            (checker as *const Checker<'_>).cast(),
            point_free,
            segment_free,
            &mut out,
            path.as_mut_ptr(),
            4096,
        )
    };
    if out.solved == 0 {
        return OmplRun {
            result: out,
            arrival_s: None,
            valid: false,
        };
    }
    // Back to world time.
    out.first_arrival_s += depart_s;
    out.arrival_s += depart_s;
    let states: Vec<(DVec3, f64)> = (0..points as usize)
        .map(|i| xyzt(path[4 * i..].as_ptr()))
        .map(|(p, t)| (p, t + depart_s))
        .collect();
    let mut valid = states.windows(2).all(|w| {
        let ((a, ta), (b, tb)) = (w[0], w[1]);
        tb > ta
            && a.distance(b) <= v_max * (tb - ta) * (1.0 + 1e-9)
            && checker.segment(a, ta, b, tb)
    });
    let (end, t_end) = *states.last().expect("a solved path has states");
    valid &= end.distance(approach) < 1e-6 && states[0].0.distance(start) < 1e-9;
    valid &= checker.segment(approach, t_end, goal, t_end + descent_s);
    OmplRun {
        result: out,
        arrival_s: Some(t_end + descent_s),
        valid,
    }
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[derive(Default)]
struct Column {
    solved: usize,
    invalid: usize,
    reached: usize,
    first_ms: Vec<f64>,
    reach_ms: Vec<f64>,
    /// First solution's travel time over skyrelay's (arrival − departure).
    first_ratio: Vec<f64>,
    /// Best solution's travel time over skyrelay's.
    best_ratio: Vec<f64>,
}

impl Column {
    fn add(&mut self, run: &OmplRun, depart_s: f64, ours_s: f64) {
        let Some(arrival) = run.arrival_s else {
            return;
        };
        self.solved += 1;
        self.invalid += usize::from(!run.valid);
        let descent = arrival - run.result.arrival_s;
        self.first_ms.push(run.result.first_ms);
        self.first_ratio
            .push((run.result.first_arrival_s + descent - depart_s) / (ours_s - depart_s));
        self.best_ratio
            .push((arrival - depart_s) / (ours_s - depart_s));
        if run.result.reached != 0 {
            self.reached += 1;
            self.reach_ms.push(run.result.ms);
        }
    }
}

fn main() -> anyhow::Result<()> {
    let mut seeds = 20u64;
    let mut cap_ms = 2000.0;
    let mut files: Vec<String> = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--seeds" => seeds = args.next().context("--seeds N")?.parse()?,
            "--cap-ms" => cap_ms = args.next().context("--cap-ms C")?.parse()?,
            f => files.push(f.to_string()),
        }
    }
    if files.is_empty() {
        files = ["moving-obstacle", "mover-parks", "three-movers"]
            .iter()
            .map(|n| format!("{}/../../scenarios/{n}.toml", env!("CARGO_MANIFEST_DIR")))
            .collect();
    }
    println!(
        "legs planned in time, seeds 1..={seeds}; times are thread CPU [ms]; travel = arrival − departure, as a ratio to skyrelay's"
    );
    println!(
        "{:<17} {:<26} {:>5} {:>7} {:>8} {:>9} {:>9} {:>9} {:>8} {:>9} {:>8}",
        "scenario",
        "planner",
        "legs",
        "solved",
        "invalid",
        "first ms",
        "first tr",
        "best tr",
        "reached",
        "reach ms",
        "sky ms"
    );
    for file in &files {
        let base = skyrelay::scenario::load(file).with_context(|| file.clone())?;
        let mut sky_ms: Vec<f64> = Vec::new();
        let mut legs = 0;
        let mut columns = [Column::default(), Column::default()];
        let v_limit = base.trajectory.limits().max_speed_m_s;
        // The septic law flown rest to rest at the speed limit covers a long segment at
        // 16/35 of that speed: OMPL's second row gets that as its speed limit, so that a long
        // straight motion takes both planners the same time.
        let v_septic = v_limit * 16.0 / 35.0;
        for seed in 1..=seeds {
            let seed_text = seed.to_string();
            let setup = skyrelay::scenario::load_with_overrides(
                file,
                &[("planner.kind", "sipp"), ("seed", seed_text.as_str())],
            )?;
            let planner = MissionPlanner::new(&setup)?;
            let plans: Vec<_> = planner
                .legs()
                .into_iter()
                .map(|id| planner.plan_leg(id))
                .collect::<Result<_, _>>()?;
            let speeds = planner.route_split_speeds_m_s(&plans)?;
            let timed = planner.finish(plans)?;
            let departures = planner.planned_departures_s(&timed);
            let limits = setup.trajectory.limits();
            let margin = (setup.planner.clearance_m - setup.uav_radius_m).max(0.0);
            for (k, id) in planner.legs().into_iter().enumerate() {
                let (world, start, goal) = planner.leg_query(id);
                let space = SpaceTime::new(&world, margin).without_statics();
                // Planned at the limits (the mission's legs are timed slower, by
                // trajectory.total_time_s's split): as early as each planner can arrive.
                let _ = &speeds;
                let speed = v_limit;
                let depart = departures[id.uav][id.leg.index()];
                let segment_time = |a: DVec3, b: DVec3| {
                    stretch_septic_durations(&[a, b], &[a.distance(b) / speed], &limits)[0]
                };
                let query = TimedQuery {
                    head_ned: &[],
                    start_ned: start,
                    goal_ned: goal,
                    depart_s: depart,
                    radius_m: setup.uav_radius_m,
                    segment_time: &segment_time,
                };
                let checker = Checker {
                    world: &world,
                    space: &space,
                    clearance_m: setup.planner.clearance_m,
                    radius_m: setup.uav_radius_m,
                    t0_s: depart,
                };
                let approach = goal - DVec3::Z * setup.planner.approach_height_m;
                let ompl_seed = (seed * 100 + k as u64) as u32;
                let sky = || {
                    let mut rng = ChaCha8Rng::seed_from_u64(seed * 1000 + k as u64);
                    let t0 = thread_cpu_ms();
                    let plan = plan_in_time(&setup.planner, &world, &space, &query, &mut rng);
                    (plan, thread_cpu_ms() - t0)
                };
                // skyrelay's arrival is OMPL's target: found by an untimed run first (the same
                // seed gives the same plan), then both sides timed in an order that alternates
                // leg by leg.
                let Ok(plan) = sky().0 else {
                    continue;
                };
                let ours = plan.arrival_s();
                let ompl = |c: usize| {
                    let v = [v_limit, v_septic][c];
                    run_ompl(
                        &checker, start, depart, approach, goal, v, ours, cap_ms, ompl_seed,
                    )
                };
                let (ms, runs) = if k % 2 == 0 {
                    let ms = sky().1;
                    (ms, [ompl(0), ompl(1)])
                } else {
                    let runs = [ompl(0), ompl(1)];
                    (sky().1, runs)
                };
                legs += 1;
                sky_ms.push(ms);
                for (c, run) in runs.iter().enumerate() {
                    columns[c].add(run, depart, ours);
                }
            }
        }
        for (c, label) in [
            format!("ST-RRT* v {v_limit:.2} m/s"),
            format!("ST-RRT* v {v_septic:.2} m/s"),
        ]
        .iter()
        .enumerate()
        {
            let col = &mut columns[c];
            println!(
                "{:<17} {:<26} {:>5} {:>7} {:>8} {:>9.2} {:>9.2} {:>9.2} {:>8} {:>9.2} {:>8.2}",
                base.name,
                label,
                legs,
                col.solved,
                col.invalid,
                median(&mut col.first_ms),
                median(&mut col.first_ratio),
                median(&mut col.best_ratio),
                col.reached,
                median(&mut col.reach_ms),
                median(&mut sky_ms.clone()),
            );
        }
    }
    Ok(())
}
