//! The benchmark's three missions: the paper's, a dense random field and a narrow passage.
//! Each is a [`MissionSetup`] whose legs come from [`MissionPlanner::leg_query`], so both
//! planners get exactly the queries the mission plans (approach points 5 m above the goals,
//! the goal region, a relay receiver's standoff, a giver's exit and keep-out box).

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use skyrelay::frames::enu_to_ned;
use skyrelay::mission::{MissionPlanner, MissionSetup};
use skyrelay::world::{Bounds, Obstacle, World};

/// One planning query of a mission.
pub struct Leg {
    pub world: World,
    pub start_ned: DVec3,
    pub goal_ned: DVec3,
}

pub struct Scene {
    pub name: &'static str,
    pub legs: Vec<Leg>,
}

fn enu(x: f64, y: f64, z: f64) -> DVec3 {
    enu_to_ned(DVec3::new(x, y, z))
}

fn legs_of(setup: &MissionSetup) -> Result<Vec<Leg>, String> {
    let planner = MissionPlanner::new(setup).map_err(|e| format!("{}: {e}", setup.name))?;
    Ok(planner
        .legs()
        .into_iter()
        .map(|id| {
            let (world, start_ned, goal_ned) = planner.leg_query(id);
            Leg {
                world,
                start_ned,
                goal_ned,
            }
        })
        .collect())
}

/// The report's mission (test 1) in the reconstructed nine-block scene: 6 legs.
pub fn paper() -> Result<Scene, String> {
    Ok(Scene {
        name: "paper scene",
        legs: legs_of(&MissionSetup::paper())?,
    })
}

/// The paper mission's settings with other points in another world.
fn mission_in(
    world: World,
    homes: [DVec3; 2],
    pickup: DVec3,
    handover: DVec3,
    drop: DVec3,
) -> MissionSetup {
    let mut setup = MissionSetup::paper();
    setup.world = world;
    setup.uavs[0].home_ned = homes[0];
    setup.uavs[1].home_ned = homes[1];
    setup.pickup_ned = pickup;
    setup.handover.points_ned = vec![handover];
    setup.drop_ned = drop;
    setup
}

/// Distance from `p` to the box `[lo, hi]` [m].
fn box_distance(p: DVec3, lo: DVec3, hi: DVec3) -> f64 {
    (lo - p).max(p - hi).max(DVec3::ZERO).length()
}

/// A 40 m cube (altitude 0–40 m) with `n` random axis-aligned boxes (sides 1–5 m, centres
/// uniform in the cube, most of them floating), none within 2 m of the mission's points and
/// the 7 m above them, nor within 4 m of the handover point's (its standoff and exit).
pub fn dense(n: usize, seed: u64) -> Result<Scene, String> {
    let bounds = Bounds::new(DVec3::new(0.0, 0.0, -40.0), DVec3::new(40.0, 40.0, 0.0))
        .map_err(|e| e.to_string())?;
    let homes = [enu(2.0, 2.0, 0.5), enu(2.0, 38.0, 0.5)];
    let pickup = enu(37.0, 30.0, 8.5);
    let handover = enu(20.0, 20.0, 20.5);
    let drop = enu(36.0, 4.0, 30.5);
    let up = DVec3::new(0.0, 0.0, -7.0);
    let keep: Vec<(DVec3, DVec3, f64)> = [homes[0], homes[1], pickup, drop]
        .into_iter()
        .map(|p| (p, p + up, 2.0))
        .chain([(handover, handover + up, 4.0)])
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut obstacles = Vec::new();
    while obstacles.len() < n {
        let size = DVec3::new(
            rng.random_range(1.0..5.0),
            rng.random_range(1.0..5.0),
            rng.random_range(1.0..5.0),
        );
        let lo = bounds.sample(&mut rng) - size * 0.5;
        let hi = lo + size;
        // Keep the box clear of the mission's points: its distance to points 0.25 m apart on
        // each kept segment.
        let blocked = keep.iter().any(|&(a, b, margin)| {
            (0..=28).any(|k| box_distance(a.lerp(b, k as f64 / 28.0), lo, hi) < margin)
        });
        if !blocked {
            obstacles.push(Obstacle::aabb(format!("box{}", obstacles.len()), lo, hi));
        }
    }
    let world = World::new(bounds, obstacles, Vec::new()).map_err(|e| e.to_string())?;
    Ok(Scene {
        name: "dense field",
        legs: legs_of(&mission_in(world, homes, pickup, handover, drop))?,
    })
}

/// A 30 × 30 m, 20 m high world cut in two by a 0.5 m wall with one square window of side
/// `window_m` (centre at altitude 10 m); homes and the handover on one side, pickup and drop
/// on the other, so four of the six legs go through the window.
pub fn passage(window_m: f64) -> Result<Scene, String> {
    let bounds = Bounds::new(DVec3::new(0.0, 0.0, -20.0), DVec3::new(30.0, 30.0, 0.0))
        .map_err(|e| e.to_string())?;
    // The wall is the plane ENU x = 15 (NED y = 15), 0.5 m thick.
    let (t0, t1) = (14.75, 15.25);
    let (w0, w1) = (15.0 - 0.5 * window_m, 15.0 + 0.5 * window_m);
    let (a0, a1) = (10.0 - 0.5 * window_m, 10.0 + 0.5 * window_m);
    let part = |name: &str, n0: f64, n1: f64, alt0: f64, alt1: f64| {
        // ENU (x, y, alt) -> NED (north = y, east = x, down = -alt).
        Obstacle::aabb(name, DVec3::new(n0, t0, -alt1), DVec3::new(n1, t1, -alt0))
    };
    let obstacles = vec![
        part("wall-below", 0.0, 30.0, 0.0, a0),
        part("wall-above", 0.0, 30.0, a1, 20.0),
        part("wall-left", 0.0, w0, a0, a1),
        part("wall-right", w1, 30.0, a0, a1),
    ];
    let world = World::new(bounds, obstacles, Vec::new()).map_err(|e| e.to_string())?;
    let homes = [enu(3.0, 5.0, 0.5), enu(3.0, 25.0, 0.5)];
    let pickup = enu(26.0, 15.0, 0.5);
    let handover = enu(8.0, 15.0, 0.5);
    let drop = enu(26.0, 25.0, 0.5);
    Ok(Scene {
        name: "narrow passage",
        legs: legs_of(&mission_in(world, homes, pickup, handover, drop))?,
    })
}
