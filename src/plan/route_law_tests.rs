//! Both time laws on the report's real routes: the paper scene, RRT paths, 180 s per route
//! (here, not in `trajectory`, because the routes come from the planner and the planner
//! already uses the time laws: the tests must not make `trajectory` import `plan`).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use glam::DVec3;

use crate::plan::{PlannerConfig, plan};
use crate::trajectory::{TimeLaw, Trajectory, TrajectoryConfig};
use crate::world::{PaperMission, World};

fn legs_for(seed: u64, world: &World, config: &PlannerConfig) -> Vec<Vec<Vec<DVec3>>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let m = PaperMission::default();
    let routes = [
        [m.home1_ned, m.take_ned, m.put_ned, m.home1_ned],
        [m.home2_ned, m.put_ned, m.put2_ned, m.home2_ned],
    ];
    routes
        .iter()
        .map(|r| {
            r.windows(2)
                .map(|w| {
                    plan(config, world, w[0], w[1], &mut rng)
                        .expect("paper legs are solvable")
                        .waypoints_ned
                })
                .collect()
        })
        .collect()
}

#[test]
fn both_laws_fly_the_paper_routes_collision_free_within_the_limits() {
    let world = World::paper_scene();
    let planner = PlannerConfig::default();
    let clearance = planner.clearance_m;
    let free = |a: DVec3, b: DVec3| world.is_segment_free(a, b, clearance);
    let mut refinements = 0;
    let mut straight = 0;
    let mut segments = 0;
    for seed in 0..6 {
        for legs in legs_for(seed, &world, &planner) {
            for law in [TimeLaw::Septic, TimeLaw::MinimumSnap] {
                let config = TrajectoryConfig {
                    law,
                    ..TrajectoryConfig::default()
                };
                let route = Trajectory::build_route(&config, &legs, 0.0, &free).expect("route");
                let t = &route.trajectory;
                assert!(t.duration_s() >= 180.0 - 1e-9);
                let (v, a) = t.peak_speed_and_acceleration(400);
                assert!(
                    v <= config.max_speed_m_s * 1.001 && a <= config.max_acceleration_m_s2 * 1.001,
                    "{v} {a}"
                );
                // Dense re-check, with 1 µm of tolerance on the bounds and the clearance:
                // the build's check is sampled (5 cm), and near a rest point on the cube's
                // face (the homes) the curve can leave the bounds by nanometres between samples.
                let b = world.bounds();
                let nudge = |p: DVec3| p.clamp(b.min_ned, b.max_ned);
                let dense_free = |a: DVec3, c: DVec3| {
                    a.distance(nudge(a)) < 1e-6
                        && c.distance(nudge(c)) < 1e-6
                        && world.is_segment_free(nudge(a), nudge(c), clearance - 1e-6)
                };
                let line = t.sample_polyline(20_000);
                if let Some(s) = line.windows(2).find(|s| !dense_free(s[0], s[1])) {
                    panic!(
                        "seed {seed} {law:?}: collides between {} and {} (nearest obstacle {:.4} m)",
                        s[0],
                        s[1],
                        world.distance_to_nearest(s[1])
                    );
                }
                refinements += t.refinements();
                if law == TimeLaw::MinimumSnap {
                    straight += t.straight_segments();
                    segments += t.waypoints().len() - 1;
                }
            }
        }
    }
    // Printed for the report (cargo test -- --nocapture).
    println!(
        "paper routes, 6 seeds x 2 UAVs x 3 legs: {refinements} refinement rounds, \
         {straight} of {segments} minimum-snap segments flown straight"
    );
}
