//! skyrelay's shortcutting against OMPL's PathSimplifier::simplifyMax on the same raw paths
//! (skyrelay's RRT / RRT-Connect paths without shortcutting, start .. approach point, on the
//! bench's three scenes, or the crowded ones): total length over a scene's legs and the time
//! (each side's thread CPU time), medians over seeds.
//! `cargo run --release --manifest-path bench/ompl/Cargo.toml --bin simplify_lab -- [seeds]`.
#[path = "../bridge.rs"]
mod bridge;
#[path = "../scenes.rs"]
mod scenes;

use std::ffi::{c_int, c_void};

use glam::DVec3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use skyrelay::frames::DOWN;
use skyrelay::world::BlockerMemory;
use skyrelay::plan::{PlannerConfig, PlannerKind, path_length, plan, shortcut_path};

use bridge::{Checker, OmplLeg, PointFree, SegmentFree, point_free, segment_free, thread_cpu_ms};

unsafe extern "C" {
    fn ompl_bridge_simplify(
        leg: *const OmplLeg,
        seed: u32,
        ctx: *const c_void,
        point_free: PointFree,
        segment_free: SegmentFree,
        in_path: *const f64,
        in_points: c_int,
        out_path: *mut f64,
        out_capacity: c_int,
        ms: *mut f64,
    ) -> c_int;
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn main() {
    let seeds: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(20);
    let iterations: usize = std::env::args()
        .nth(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(100);
    let base = PlannerConfig::default();
    // A third argument picks crowded scenes instead: "clutter" (300 and 1000 obstacles).
    let scenes = if std::env::args().nth(3).as_deref() == Some("clutter") {
        vec![
            scenes::clutter(300, 11),
            scenes::clutter(1000, 11),
            scenes::forest(300, 5),
        ]
    } else {
        vec![scenes::paper(), scenes::dense(120, 7), scenes::passage(2.5)]
    };
    println!(
        "raw / skyrelay / OMPL simplifyMax: six-leg length [m] and time [ms], medians of {seeds} seeds; checks per seed"
    );
    for scene in scenes {
        let scene = scene.expect("scene");
        for (label, kind, bias) in [
            ("RRT 0", PlannerKind::Rrt, 0.0),
            ("RRT 0.05", PlannerKind::Rrt, 0.05),
            ("RRT-Connect", PlannerKind::RrtConnect, 0.0),
        ] {
            let c = PlannerConfig {
                kind,
                goal_bias: bias,
                shortcut: false,
                ..base.clone()
            };
            let (mut raw_l, mut sky_l, mut om_l, mut sky_ms, mut om_ms, mut sky_n, mut om_n) =
                (vec![], vec![], vec![], vec![], vec![], vec![], vec![]);
            let mut worse = 0;
            let mut invalid = 0;
            for seed in 1..=seeds {
                let (mut rl, mut sl, mut ol, mut st, mut ot, mut sn, mut on) =
                    (0.0, 0.0, 0.0, 0.0, 0.0, 0u64, 0u64);
                let mut all = true;
                for (l, leg) in scene.legs.iter().enumerate() {
                    let mut rng = ChaCha8Rng::seed_from_u64(1000 * seed + l as u64);
                    let Ok(p) = plan(&c, &leg.world, leg.start_ned, leg.goal_ned, &mut rng) else {
                        all = false;
                        continue;
                    };
                    let approach = leg.goal_ned - DOWN * c.approach_height_m;
                    let descent = approach.distance(leg.goal_ned);
                    let raw: Vec<DVec3> = p.waypoints_ned[..p.waypoints_ned.len() - 1].to_vec();
                    assert_eq!(raw.last(), Some(&approach));
                    rl += path_length(&raw) + descent;
                    let checker = Checker::new(&leg.world, c.clearance_m);
                    let t0 = thread_cpu_ms();
                    // As `skyrelay::plan::plan` shortcuts: remembering the latest blockers.
                    let mut memory = BlockerMemory::default();
                    let s = shortcut_path(&raw, iterations, &mut rng, |a, b| {
                        checker.calls.set(checker.calls.get() + 1);
                        leg.world
                            .is_segment_free_remembering(a, b, c.clearance_m, &mut memory)
                    });
                    st += thread_cpu_ms() - t0;
                    sn += checker.calls.get();
                    checker.calls.set(0);
                    let sky_len = path_length(&s);
                    sl += sky_len + descent;
                    // As in the main bench: free at the clearance or 1e-9 m less (parry's
                    // capsule test is not monotone in the radius at that level).
                    if !s.windows(2).all(|w| {
                        leg.world.is_segment_free(w[0], w[1], c.clearance_m)
                            || leg.world.is_segment_free(w[0], w[1], c.clearance_m - 1e-9)
                    }) {
                        invalid += 1;
                    }
                    let b = leg.world.bounds();
                    let ol_leg = OmplLeg {
                        lo: b.min_ned.to_array(),
                        hi: b.max_ned.to_array(),
                        start: leg.start_ned.to_array(),
                        approach: approach.to_array(),
                        range_goal: c.range_goal_m,
                        delta: c.delta_m,
                    };
                    let flat: Vec<f64> = raw.iter().flat_map(|p| p.to_array()).collect();
                    let mut out = vec![0.0f64; 3 * 8192];
                    let mut ms = 0.0;
                    // SAFETY: valid pointers for the call; the bridge writes at most 8192 points.
                    let n = unsafe {
                        ompl_bridge_simplify(
                            &ol_leg,
                            (1000 * seed + l as u64) as u32,
                            checker.as_ctx(),
                            point_free,
                            segment_free,
                            flat.as_ptr(),
                            raw.len() as c_int,
                            out.as_mut_ptr(),
                            8192,
                            &mut ms,
                        )
                    };
                    let pts: Vec<DVec3> = out[..3 * n as usize]
                        .chunks(3)
                        .map(|q| DVec3::new(q[0], q[1], q[2]))
                        .collect();
                    let om_len = path_length(&pts);
                    if sky_len > om_len + 1e-9 {
                        worse += 1;
                    }
                    ol += om_len + descent;
                    ot += ms;
                    on += checker.calls.get();
                }
                if all {
                    raw_l.push(rl);
                    sky_l.push(sl);
                    om_l.push(ol);
                }
                sky_ms.push(st);
                om_ms.push(ot);
                sky_n.push(sn as f64);
                om_n.push(on as f64);
            }
            println!(
                "{:<12} {:<12} raw {:>7.1}  sky {:>7.1} m {:>7.3} ms {:>5.0} checks | OMPL {:>7.1} m {:>7.3} ms {:>5.0} checks | legs sky longer {worse}, invalid {invalid}",
                scene.name.split(' ').next().unwrap_or(""),
                label,
                median(&mut raw_l),
                median(&mut sky_l),
                median(&mut sky_ms),
                median(&mut sky_n),
                median(&mut om_l),
                median(&mut om_ms),
                median(&mut om_n),
            );
        }
    }
}
