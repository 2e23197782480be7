//! The benchmark's missions: the paper's, a dense random field, a narrow passage, and the
//! crowded scenes (random boxes, cylinders and walls at 10 to 1000 obstacles, a forest of
//! cylinders, corridors).
//! Each is a [`MissionSetup`] whose legs come from [`MissionPlanner::leg_query`], so both
//! planners get exactly the queries the mission plans (approach points 5 m above the goals,
//! the goal region, a relay receiver's standoff, a giver's exit and keep-out box).

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use skyrelay::frames::enu_to_ned;
use skyrelay::mission::{MissionPlanner, MissionSetup};
use skyrelay::world::{Bounds, Obstacle, Shape, World};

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

/// The axis-aligned box around an obstacle [m] (yawed boxes by their rotated half extents).
fn obstacle_box(o: &Obstacle) -> (DVec3, DVec3) {
    let half = match o.shape {
        Shape::Cuboid { half_extents: h } => {
            let (s, c) = o.yaw_rad.sin_cos();
            DVec3::new(
                c.abs() * h.x + s.abs() * h.y,
                s.abs() * h.x + c.abs() * h.y,
                h.z,
            )
        }
        Shape::Cylinder {
            radius_m,
            half_height_m,
        } => DVec3::new(radius_m, radius_m, half_height_m),
    };
    (o.center_ned - half, o.center_ned + half)
}

/// The mission's points in a cube of side `side` (altitude 0..side): homes in two corners,
/// pickup, handover and drop spread over the cube; and what obstacles must keep clear of
/// (each point and the 7 m above it by 2 m, the handover's by 4 m).
#[allow(clippy::type_complexity)]
fn points_in(side: f64) -> ([DVec3; 2], DVec3, DVec3, DVec3, Vec<(DVec3, DVec3, f64)>) {
    let f = side / 40.0;
    let homes = [enu(2.0, 2.0, 0.5), enu(2.0, side - 2.0, 0.5)];
    let pickup = enu(37.0 * f, 30.0 * f, 8.5);
    let handover = enu(20.0 * f, 20.0 * f, 20.5 * f);
    let drop = enu(36.0 * f, 4.0 * f, 30.5 * f);
    let up = DVec3::new(0.0, 0.0, -7.0);
    let keep = [homes[0], homes[1], pickup, drop]
        .into_iter()
        .map(|p| (p, p + up, 2.0))
        .chain([(handover, handover + up, 4.0)])
        .collect();
    (homes, pickup, handover, drop, keep)
}

fn clear_of(keep: &[(DVec3, DVec3, f64)], o: &Obstacle) -> bool {
    let (lo, hi) = obstacle_box(o);
    !keep.iter().any(|&(a, b, margin)| {
        (0..=28).any(|k| box_distance(a.lerp(b, k as f64 / 28.0), lo, hi) < margin)
    })
}

/// A 50 m cube with `n` random obstacles from `seed`, in turn: a box (sides 1–4 m, floating
/// anywhere), a vertical cylinder standing on the ground (radius 0.3–1.5 m, 3–25 m tall), a
/// thin wall standing on the ground (0.3 m thick, 3–12 m long, 3–20 m tall, any yaw); none
/// within 2 m of the mission's points and the 7 m above them (4 m at the handover point).
pub fn clutter(n: usize, seed: u64) -> Result<Scene, String> {
    Ok(Scene {
        name: "clutter",
        legs: legs_of(&clutter_mission(n, seed)?)?,
    })
}

/// The mission of [`clutter`]: the paper mission's settings in the cluttered 50 m cube.
pub fn clutter_mission(n: usize, seed: u64) -> Result<MissionSetup, String> {
    let side = 50.0;
    let bounds = Bounds::new(DVec3::new(0.0, 0.0, -side), DVec3::new(side, side, 0.0))
        .map_err(|e| e.to_string())?;
    let (homes, pickup, handover, drop, keep) = points_in(side);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut obstacles = Vec::new();
    let mut k = 0usize;
    while obstacles.len() < n {
        let c = bounds.sample(&mut rng);
        let o = match k % 3 {
            0 => Obstacle::cuboid(
                format!("box{k}"),
                c,
                DVec3::new(
                    rng.random_range(0.5..2.0),
                    rng.random_range(0.5..2.0),
                    rng.random_range(0.5..2.0),
                ),
                0.0,
            ),
            1 => Obstacle::cylinder(
                format!("pole{k}"),
                c,
                rng.random_range(0.3..1.5),
                rng.random_range(3.0..25.0),
            ),
            _ => {
                let yaw: f64 = rng.random_range(0.0..std::f64::consts::PI);
                let half = 0.5 * rng.random_range(3.0..12.0);
                let d = DVec3::new(yaw.cos(), yaw.sin(), 0.0) * half;
                Obstacle::wall(
                    format!("wall{k}"),
                    c - d,
                    c + d,
                    rng.random_range(3.0..20.0),
                    0.3,
                )
                .map_err(|e| e.to_string())?
            }
        };
        k += 1;
        if clear_of(&keep, &o) {
            obstacles.push(o);
        }
    }
    let world = World::new(bounds, obstacles, Vec::new()).map_err(|e| e.to_string())?;
    Ok(mission_in(world, homes, pickup, handover, drop))
}

/// A 40 m cube over a forest of `n` trunks (vertical cylinders on the ground, radius
/// 0.2–0.6 m, 25–40 m tall, so most of the height is forest), from `seed`; mission points as in
/// [`dense`].
pub fn forest(n: usize, seed: u64) -> Result<Scene, String> {
    let side = 40.0;
    let bounds = Bounds::new(DVec3::new(0.0, 0.0, -side), DVec3::new(side, side, 0.0))
        .map_err(|e| e.to_string())?;
    let (homes, pickup, handover, drop, keep) = points_in(side);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut obstacles = Vec::new();
    while obstacles.len() < n {
        let o = Obstacle::cylinder(
            format!("tree{}", obstacles.len()),
            bounds.sample(&mut rng),
            rng.random_range(0.2..0.6),
            rng.random_range(25.0..40.0),
        );
        if clear_of(&keep, &o) {
            obstacles.push(o);
        }
    }
    let world = World::new(bounds, obstacles, Vec::new()).map_err(|e| e.to_string())?;
    Ok(Scene {
        name: "forest",
        legs: legs_of(&mission_in(world, homes, pickup, handover, drop))?,
    })
}

/// A 40 × 40 m, 12 m high maze of corridors: five walls across the world (NED x = 7, 14, 21,
/// 28, 35; 0.4 m thick, floor to ceiling), each with one 3 m wide door at alternate ends, so a
/// leg from one side to the other zig-zags through up to five doors; homes and the handover on
/// the first side, pickup and drop on the last.
pub fn corridors() -> Result<Scene, String> {
    let (side, height) = (40.0, 12.0);
    let bounds = Bounds::new(DVec3::new(0.0, 0.0, -height), DVec3::new(side, side, 0.0))
        .map_err(|e| e.to_string())?;
    let mut obstacles = Vec::new();
    for (k, x) in [7.0, 14.0, 21.0, 28.0, 35.0].into_iter().enumerate() {
        // Door 3 m wide at y in [1, 4] or [36, 39].
        let (door0, door1) = if k % 2 == 0 { (36.0, 39.0) } else { (1.0, 4.0) };
        for (y0, y1) in [(0.0, door0), (door1, side)] {
            obstacles.push(Obstacle::aabb(
                format!("wall{k}-{y0}"),
                DVec3::new(x - 0.2, y0, -height),
                DVec3::new(x + 0.2, y1, 0.0),
            ));
        }
    }
    let world = World::new(bounds, obstacles, Vec::new()).map_err(|e| e.to_string())?;
    // ENU (east = NED y, north = NED x).
    let homes = [enu(5.0, 2.0, 0.5), enu(35.0, 2.0, 0.5)];
    let handover = enu(20.0, 4.0, 0.5);
    let pickup = enu(10.0, 38.0, 0.5);
    let drop = enu(30.0, 38.0, 0.5);
    Ok(Scene {
        name: "corridors",
        legs: legs_of(&mission_in(world, homes, pickup, handover, drop))?,
    })
}
