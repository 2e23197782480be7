//! The world the UAVs fly in: bounds, static and moving obstacles, collision queries.
//!
//! Frame: NED (x north, y east, z down), metres; see [`crate::frames`].
//!
//! # Collision model
//! The UAV is a sphere of radius `clearance_m` (the report's `dim`, the `collisionSphere`
//! of its `controlloCollisione`). A point is *free* when
//! - its centre lies inside the [`Bounds`] (the report samples centres in `[0, 22]³`; only the
//!   centre is bounded, because the report's home points `[0, 0, 0.5]` sit on the side of the
//!   cube where a sphere would stick out),
//! - the sphere stays above the ground plane `z_ned = 0` (altitude `> clearance_m`), and
//! - the sphere does not touch any obstacle (touching counts as a collision).
//!
//! A straight segment is free when the swept sphere (a capsule) is: [`World::is_segment_free`]
//! is exact (parry's GJK on the capsule), [`World::is_segment_free_sampled`] is the report's
//! `check_line` test (spheres at a few points, which can miss thin obstacles between them).
//! Because the bounds box and the half-space above `z = clearance` are convex, a segment
//! whose end points are free never leaves them, so only obstacles need the capsule test.
//!
//! Static obstacles live in a parry [`Bvh`] over their bounding boxes: a query visits only the
//! obstacles whose box meets the query's box, so a scene of hundreds of obstacles stays fast.
//! Moving obstacles are few and checked one by one.

mod motion;
mod paper;
mod shape;

pub use motion::{Motion, MovingObstacle, WaypointMode};
pub use paper::{PAPER_BLOCK_CENTERS_ENU, PAPER_BLOCK_WIDTH_M, PaperLeg, PaperMission};
pub use shape::{Obstacle, Shape};

use glam::DVec3;
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::math::Pose;
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy};
use parry3d_f64::query::{self, Ray, RayCast, ShapeCastOptions};
use parry3d_f64::shape::{Ball, Capsule};
use rand::Rng;
use serde::{Deserialize, Serialize};
use shape::ParryShape;
use thiserror::Error;

/// Largest distance [m] between a circular mover's true centre and the chords that the timed
/// segment test replaces its arc with (the UAV sphere is inflated by the actual bound).
pub const CIRCULAR_CHORD_TOLERANCE_M: f64 = 0.01;

/// A bad world description: which field, and what is wrong with it.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum WorldError {
    /// A field has an invalid value.
    #[error("{field}: {problem}")]
    Invalid {
        /// Path of the field, e.g. `obstacles[3].shape.radius_m`.
        field: String,
        /// What is wrong with it.
        problem: String,
    },
}

impl WorldError {
    pub(crate) fn invalid(field: impl Into<String>, problem: impl Into<String>) -> WorldError {
        WorldError::Invalid {
            field: field.into(),
            problem: problem.into(),
        }
    }
}

/// The box a UAV centre must stay in, NED [m].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    /// Smallest corner, NED [m].
    pub min_ned: DVec3,
    /// Largest corner, NED [m].
    pub max_ned: DVec3,
}

impl Default for Bounds {
    /// The report's cube `[0, 22]³` in ENU: x, y ∈ [0, 22] and z_ned ∈ [−22, 0] (altitude 0–22 m).
    fn default() -> Self {
        Bounds {
            min_ned: DVec3::new(0.0, 0.0, -22.0),
            max_ned: DVec3::new(22.0, 22.0, 0.0),
        }
    }
}

impl Bounds {
    /// Checked constructor: every `min_ned` component must be finite and below `max_ned`'s.
    pub fn new(min_ned: DVec3, max_ned: DVec3) -> Result<Bounds, WorldError> {
        let b = Bounds { min_ned, max_ned };
        b.validate()?;
        Ok(b)
    }

    /// Checks that the box is finite and has positive size along every axis.
    pub fn validate(&self) -> Result<(), WorldError> {
        for (axis, lo, hi) in [
            ("x", self.min_ned.x, self.max_ned.x),
            ("y", self.min_ned.y, self.max_ned.y),
            ("z", self.min_ned.z, self.max_ned.z),
        ] {
            if !lo.is_finite() || !hi.is_finite() {
                return Err(WorldError::invalid(
                    format!("bounds.min_ned.{axis}"),
                    "bounds must be finite",
                ));
            }
            if lo >= hi {
                return Err(WorldError::invalid(
                    format!("bounds.min_ned.{axis}"),
                    format!("must be below bounds.max_ned.{axis} ({lo} >= {hi})"),
                ));
            }
        }
        Ok(())
    }

    /// True if `p_ned` lies in the closed box.
    pub fn contains(&self, p_ned: DVec3) -> bool {
        p_ned.cmpge(self.min_ned).all() && p_ned.cmple(self.max_ned).all()
    }

    /// Size of the box along each axis [m].
    pub fn extent(&self) -> DVec3 {
        self.max_ned - self.min_ned
    }

    /// A point drawn uniformly in the box (the report's `q_rand`).
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> DVec3 {
        let e = self.extent();
        self.min_ned
            + DVec3::new(
                rng.random::<f64>() * e.x,
                rng.random::<f64>() * e.y,
                rng.random::<f64>() * e.z,
            )
    }
}

/// Bounds, static and moving obstacles, and the collision queries on them.
#[derive(Debug, Clone)]
pub struct World {
    bounds: Bounds,
    obstacles: Vec<Obstacle>,
    moving: Vec<MovingObstacle>,
    /// Parry pose and shape of each static obstacle, same index as `obstacles`.
    parts: Vec<(Pose, ParryShape)>,
    /// Bounding box of each part, same index as `parts`.
    aabbs: Vec<Aabb>,
    /// BVH over `aabbs` (leaf data = index in `parts`).
    bvh: Bvh,
    /// Parry pose (at the origin) and shape of each mover, same index as `moving`.
    movers: Vec<ParryShape>,
}

impl Default for World {
    /// The report's bounds with no obstacles.
    fn default() -> Self {
        World {
            bounds: Bounds::default(),
            obstacles: Vec::new(),
            moving: Vec::new(),
            parts: Vec::new(),
            aabbs: Vec::new(),
            bvh: Bvh::new(),
            movers: Vec::new(),
        }
    }
}

impl World {
    /// Builds a world after checking every field (bounds, shapes, motions).
    pub fn new(
        bounds: Bounds,
        obstacles: Vec<Obstacle>,
        moving: Vec<MovingObstacle>,
    ) -> Result<World, WorldError> {
        bounds.validate()?;
        for (i, o) in obstacles.iter().enumerate() {
            o.validate(&format!("obstacles[{i}]"))
                .map_err(|e| with_name(e, &o.name))?;
        }
        for (i, m) in moving.iter().enumerate() {
            m.validate(&format!("moving[{i}]"))
                .map_err(|e| with_name(e, &m.name))?;
        }
        let parts: Vec<(Pose, ParryShape)> = obstacles
            .iter()
            .map(|o| (o.pose(), o.shape.to_parry()))
            .collect();
        let aabbs: Vec<Aabb> = parts
            .iter()
            .map(|(pose, s)| s.as_dyn().compute_aabb(pose))
            .collect();
        let bvh = Bvh::from_leaves(BvhBuildStrategy::default(), &aabbs);
        let movers = moving.iter().map(|m| m.shape.to_parry()).collect();
        Ok(World {
            bounds,
            obstacles,
            moving,
            parts,
            aabbs,
            bvh,
            movers,
        })
    }

    /// The box UAV centres must stay in.
    pub fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    /// Static obstacles, in the order given.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// Moving obstacles, in the order given.
    pub fn moving(&self) -> &[MovingObstacle] {
        &self.moving
    }

    /// True if `p_ned` lies inside the bounds (closed box).
    pub fn in_bounds(&self, p_ned: DVec3) -> bool {
        self.bounds.contains(p_ned)
    }

    /// Indices of static obstacles whose bounding box meets `aabb`.
    fn candidates<'a>(&'a self, aabb: &'a Aabb) -> impl Iterator<Item = usize> + 'a {
        let empty = self.parts.is_empty();
        self.bvh
            .intersect_aabb(aabb)
            .filter(move |_| !empty)
            .map(|i| i as usize)
    }

    /// True if the sphere of radius `clearance_m` at `p_ned` is free of static obstacles and the
    /// ground, and its centre is in bounds (the report's `controlloCollisione`).
    pub fn is_point_free(&self, p_ned: DVec3, clearance_m: f64) -> bool {
        if !self.in_bounds(p_ned) || -p_ned.z <= clearance_m {
            return false;
        }
        let r = DVec3::splat(clearance_m);
        let aabb = Aabb::new(p_ned - r, p_ned + r);
        self.candidates(&aabb).all(|i| {
            let (pose, s) = &self.parts[i];
            s.as_dyn().distance_to_point(pose, p_ned, true) > clearance_m
        })
    }

    /// Exact swept-sphere test: true if the capsule of radius `clearance_m` around the segment
    /// `a_ned`–`b_ned` touches no static obstacle nor the ground, and both ends are in bounds.
    pub fn is_segment_free(&self, a_ned: DVec3, b_ned: DVec3, clearance_m: f64) -> bool {
        if !self.in_bounds(a_ned) || !self.in_bounds(b_ned) {
            return false;
        }
        // The lowest point of a segment is one of its ends.
        if -a_ned.z <= clearance_m || -b_ned.z <= clearance_m {
            return false;
        }
        if a_ned == b_ned {
            return self.is_point_free(a_ned, clearance_m);
        }
        let capsule = Capsule::new(a_ned, b_ned, clearance_m);
        let r = DVec3::splat(clearance_m);
        let aabb = Aabb::new(a_ned.min(b_ned) - r, a_ned.max(b_ned) + r);
        let ray = Ray::new(a_ned, b_ned - a_ned);
        self.candidates(&aabb).all(|i| {
            // Cheap exact pre-test: if the segment misses the obstacle's box grown by the
            // clearance, the capsule misses the obstacle (most candidates of a long segment).
            if !self.aabbs[i]
                .loosened(clearance_m)
                .intersects_local_ray(&ray, 1.0)
            {
                return true;
            }
            let (pose, s) = &self.parts[i];
            // An unsupported pair would be a bug; treat it as a collision (conservative).
            query::intersection_test(&Pose::IDENTITY, &capsule, pose, s.as_dyn())
                .map(|hit| !hit.intersecting)
                .unwrap_or(false)
        })
    }

    /// The report's `check_line` test: spheres at `samples` evenly spaced points of the segment,
    /// both ends included (at least the two ends). It can miss an obstacle thinner than the
    /// sample spacing minus twice the clearance; [`World::is_segment_free`] cannot.
    pub fn is_segment_free_sampled(
        &self,
        a_ned: DVec3,
        b_ned: DVec3,
        clearance_m: f64,
        samples: usize,
    ) -> bool {
        let n = samples.max(2);
        (0..n)
            .all(|k| self.is_point_free(a_ned.lerp(b_ned, k as f64 / (n - 1) as f64), clearance_m))
    }

    /// Distance [m] from `p_ned` to the nearest static obstacle or the ground (0 inside one).
    pub fn distance_to_nearest(&self, p_ned: DVec3) -> f64 {
        let ground = (-p_ned.z).max(0.0);
        self.nearest_obstacle(p_ned)
            .map_or(ground, |(_, d)| d.min(ground))
    }

    /// The static obstacle nearest to `p_ned` and the distance to its surface [m] (0 inside
    /// it); `None` without static obstacles. The ground is not an obstacle here.
    pub fn nearest_obstacle(&self, p_ned: DVec3) -> Option<(usize, f64)> {
        if self.parts.is_empty() {
            return None;
        }
        self.bvh
            .project_point(p_ned, f64::MAX, |i, _| {
                let (pose, s) = &self.parts[i as usize];
                Some(s.as_dyn().project_point(pose, p_ned, true))
            })
            .map(|(i, (d, _))| (i as usize, d))
    }

    /// Distance [m] from `p_ned` to the surface of moving obstacle `index` at time `t_s`
    /// (0 inside it).
    pub fn distance_to_mover_at(&self, index: usize, p_ned: DVec3, t_s: f64) -> f64 {
        let m = &self.moving[index];
        let pose = m.shape.pose(m.center_at(t_s), m.yaw_rad);
        self.movers[index]
            .as_dyn()
            .distance_to_point(&pose, p_ned, true)
    }

    /// Like [`World::is_point_free`], and also clear of every moving obstacle at time `t_s`.
    pub fn is_point_free_at(&self, p_ned: DVec3, clearance_m: f64, t_s: f64) -> bool {
        self.is_point_free(p_ned, clearance_m)
            && (0..self.moving.len())
                .all(|i| self.distance_to_mover_at(i, p_ned, t_s) > clearance_m)
    }

    /// Timed segment test: the UAV sphere moves at constant velocity from `a_ned` at `t0_s` to
    /// `b_ned` at `t1_s`; true if it touches neither a static obstacle (exact capsule test) nor
    /// any moving obstacle at the same instant.
    ///
    /// Guarantee: the time interval is cut where a mover's motion stops being linear (waypoint
    /// arrivals; chords of at most [`CIRCULAR_CHORD_TOLERANCE_M`] error on a circle). On each
    /// piece the UAV and the mover both translate linearly, and parry's `cast_shapes` finds the
    /// first contact of the relative motion exactly (up to its root-finding tolerance). For
    /// circular motion the UAV sphere is inflated by the piece's chord-error bound, so the test
    /// is conservative: it never reports *free* when the true motions touch, and it may report a
    /// collision for a gap narrower than 1 cm. `t1_s <= t0_s` is treated as an instantaneous
    /// jump: the whole segment is checked against the movers frozen at `t0_s`.
    pub fn is_timed_segment_free(
        &self,
        a_ned: DVec3,
        t0_s: f64,
        b_ned: DVec3,
        t1_s: f64,
        clearance_m: f64,
    ) -> bool {
        if !self.is_segment_free(a_ned, b_ned, clearance_m) {
            return false;
        }
        let duration = t1_s - t0_s;
        for (m, s) in self.moving.iter().zip(&self.movers) {
            if duration.is_nan() || duration <= 0.0 {
                let pose = m.shape.pose(m.center_at(t0_s), m.yaw_rad);
                let hit = if a_ned == b_ned {
                    s.as_dyn().distance_to_point(&pose, a_ned, true) <= clearance_m
                } else {
                    let capsule = Capsule::new(a_ned, b_ned, clearance_m);
                    query::intersection_test(&Pose::IDENTITY, &capsule, &pose, s.as_dyn())
                        .map(|h| h.intersecting)
                        .unwrap_or(true)
                };
                if hit {
                    return false;
                }
                continue;
            }
            let v_uav = (b_ned - a_ned) / duration;
            for (ta, tb, chord_err) in
                m.motion
                    .linear_pieces(t0_s, t1_s, CIRCULAR_CHORD_TOLERANCE_M)
            {
                let c0 = m.center_at(ta);
                let dt = tb - ta;
                let v_obs = if dt > 0.0 {
                    (m.center_at(tb) - c0) / dt
                } else {
                    DVec3::ZERO
                };
                let uav_pose = Pose::from_translation(a_ned + v_uav * (ta - t0_s));
                let ball = Ball::new(clearance_m + chord_err);
                let options = ShapeCastOptions {
                    max_time_of_impact: dt.max(0.0),
                    target_distance: 0.0,
                    stop_at_penetration: true,
                    compute_impact_geometry_on_penetration: false,
                };
                let hit = query::cast_shapes(
                    &uav_pose,
                    v_uav,
                    &ball,
                    &m.shape.pose(c0, m.yaw_rad),
                    v_obs,
                    s.as_dyn(),
                    options,
                );
                match hit {
                    Ok(None) => {}
                    Ok(Some(_)) | Err(_) => return false,
                }
            }
        }
        true
    }

    /// Height z_ned [m] of the first surface below `p_ned` (the top of a static obstacle or the
    /// ground `z = 0`), for a falling payload; `None` if `p_ned` is already below the ground.
    /// A point inside an obstacle is supported where it is.
    pub fn support_height_below(&self, p_ned: DVec3) -> Option<f64> {
        if p_ned.z > 0.0 {
            return None;
        }
        let to_ground = -p_ned.z;
        if self.parts.is_empty() {
            return Some(0.0);
        }
        let ray = Ray::new(p_ned, DVec3::Z);
        let hit = self.bvh.cast_ray(&ray, to_ground, |i, best| {
            let (pose, s) = &self.parts[i as usize];
            s.as_dyn().cast_ray(pose, &ray, best, true)
        });
        Some(hit.map_or(0.0, |(_, toi)| p_ned.z + toi.min(to_ground)))
    }
}

fn with_name(e: WorldError, name: &str) -> WorldError {
    match e {
        WorldError::Invalid { field, problem } => WorldError::Invalid {
            field,
            problem: format!("{problem} (obstacle \"{name}\")"),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn one_box() -> World {
        // Box from altitude 2 to 6 m, x 4..6, y 4..6.
        let b = Obstacle::aabb("b", DVec3::new(4.0, 4.0, -6.0), DVec3::new(6.0, 6.0, -2.0));
        World::new(Bounds::default(), vec![b], vec![]).expect("valid world")
    }

    #[test]
    fn default_bounds_are_the_report_cube_in_ned() {
        let w = World::default();
        assert!(w.in_bounds(DVec3::new(0.0, 0.0, -0.5)));
        assert!(w.in_bounds(DVec3::new(22.0, 22.0, -22.0)));
        assert!(!w.in_bounds(DVec3::new(5.0, 5.0, 0.5)), "below ground");
        assert!(
            !w.in_bounds(DVec3::new(5.0, 5.0, -22.5)),
            "above the ceiling"
        );
        assert!(!w.in_bounds(DVec3::new(-0.1, 5.0, -1.0)));
    }

    #[test]
    fn clearance_sphere_must_clear_obstacles_and_ground() {
        let w = one_box();
        assert!(
            w.is_point_free(DVec3::new(5.0, 5.0, -6.5), 0.4),
            "0.5 m above the top"
        );
        assert!(
            !w.is_point_free(DVec3::new(5.0, 5.0, -6.3), 0.4),
            "0.3 m above the top"
        );
        assert!(!w.is_point_free(DVec3::new(5.0, 5.0, -4.0), 0.0), "inside");
        assert!(w.is_point_free(DVec3::new(1.0, 1.0, -0.5), 0.4));
        assert!(
            !w.is_point_free(DVec3::new(1.0, 1.0, -0.3), 0.4),
            "sphere touches the ground"
        );
        assert!(
            !w.is_point_free(DVec3::new(-1.0, 1.0, -3.0), 0.4),
            "out of bounds"
        );
    }

    #[test]
    fn exact_segment_test_catches_what_check_line_misses() {
        // A thin wall (0.1 m) across x = 10.
        let wall = Obstacle::wall(
            "w",
            DVec3::new(10.0, 0.0, 0.0),
            DVec3::new(10.0, 22.0, 0.0),
            20.0,
            0.1,
        )
        .expect("valid wall");
        let w = World::new(Bounds::default(), vec![wall], vec![]).expect("world");
        let a = DVec3::new(5.0, 5.0, -5.0);
        let b = DVec3::new(15.0, 5.0, -5.0);
        // Samples at x = 5, 7.5, 10, ... would hit; 4 samples at x = 5, 8.33, 11.67, 15 miss.
        assert!(w.is_segment_free_sampled(a, b, 0.4, 4));
        assert!(!w.is_segment_free(a, b, 0.4));
        // Grazing the wall top: altitude 20.3 with clearance 0.4 touches, 20.5 clears.
        assert!(!w.is_segment_free(
            DVec3::new(5.0, 5.0, -20.3),
            DVec3::new(15.0, 5.0, -20.3),
            0.4
        ));
        assert!(w.is_segment_free(
            DVec3::new(5.0, 5.0, -20.5),
            DVec3::new(15.0, 5.0, -20.5),
            0.4
        ));
    }

    #[test]
    fn segment_past_a_corner_uses_the_swept_sphere() {
        let w = one_box();
        // Diagonal passing the vertical edge at (6, 4): distance from the edge is d.
        let d = 0.5;
        let off = d / std::f64::consts::SQRT_2;
        let a = DVec3::new(6.0 + off - 3.0, 4.0 - off - 3.0, -4.0);
        let b = DVec3::new(6.0 + off + 3.0, 4.0 - off + 3.0, -4.0);
        assert!(w.is_segment_free(a, b, 0.45));
        assert!(!w.is_segment_free(a, b, 0.55));
    }

    #[test]
    fn distance_to_nearest_counts_obstacles_and_ground() {
        let w = one_box();
        assert!((w.distance_to_nearest(DVec3::new(5.0, 5.0, -8.0)) - 2.0).abs() < 1e-9);
        assert!((w.distance_to_nearest(DVec3::new(1.0, 1.0, -1.5)) - 1.5).abs() < 1e-9);
        assert_eq!(w.distance_to_nearest(DVec3::new(5.0, 5.0, -4.0)), 0.0);
        assert!(
            (World::default().distance_to_nearest(DVec3::new(3.0, 3.0, -7.0)) - 7.0).abs() < 1e-12
        );
    }

    #[test]
    fn support_height_is_the_top_below_or_the_floor() {
        let w = one_box();
        assert_eq!(
            w.support_height_below(DVec3::new(5.0, 5.0, -10.0)),
            Some(-6.0)
        );
        assert_eq!(
            w.support_height_below(DVec3::new(1.0, 1.0, -10.0)),
            Some(0.0)
        );
        assert_eq!(
            w.support_height_below(DVec3::new(5.0, 5.0, -1.0)),
            Some(0.0),
            "under the block"
        );
        assert_eq!(w.support_height_below(DVec3::new(5.0, 5.0, 0.5)), None);
        let top = w
            .support_height_below(DVec3::new(5.0, 5.0, -6.0))
            .expect("some");
        assert!((top + 6.0).abs() < 1e-9);
    }

    #[test]
    fn config_errors_name_the_field() {
        let e = Bounds::new(DVec3::ZERO, DVec3::new(1.0, 0.0, 1.0)).expect_err("flat");
        assert!(e.to_string().starts_with("bounds.min_ned.y"), "{e}");
        let bad = Obstacle::cylinder("pole", DVec3::new(3.0, 3.0, 0.0), -0.2, 4.0);
        let e = World::new(
            Bounds::default(),
            vec![one_box().obstacles()[0].clone(), bad],
            vec![],
        )
        .expect_err("negative radius");
        assert!(e.to_string().contains("obstacles[1].shape.radius_m"), "{e}");
        assert!(e.to_string().contains("pole"), "{e}");
        let flat = Obstacle::aabb("slab", DVec3::ZERO, DVec3::new(1.0, 1.0, 0.0));
        let e = World::new(Bounds::default(), vec![flat], vec![]).expect_err("zero extent");
        assert!(
            e.to_string().contains("obstacles[0].shape.half_extents.z"),
            "{e}"
        );
    }

    fn random_world(n: usize, seed: u64) -> World {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let bounds = Bounds::default();
        let obstacles = (0..n)
            .map(|i| {
                let c = bounds.sample(&mut rng);
                match i % 3 {
                    0 => Obstacle::cuboid(
                        format!("b{i}"),
                        c,
                        DVec3::new(
                            rng.random_range(0.05..0.8),
                            rng.random_range(0.05..0.8),
                            rng.random_range(0.05..0.8),
                        ),
                        0.0,
                    ),
                    1 => Obstacle::cuboid(
                        format!("r{i}"),
                        c,
                        DVec3::new(
                            rng.random_range(0.05..1.0),
                            0.05,
                            rng.random_range(0.1..0.8),
                        ),
                        rng.random_range(-3.0..3.0),
                    ),
                    _ => Obstacle {
                        name: format!("c{i}"),
                        shape: Shape::Cylinder {
                            radius_m: rng.random_range(0.05..0.6),
                            half_height_m: rng.random_range(0.1..1.0),
                        },
                        center_ned: c,
                        yaw_rad: 0.0,
                    },
                }
            })
            .collect();
        World::new(bounds, obstacles, vec![]).expect("valid")
    }

    #[test]
    fn bvh_answers_match_brute_force_on_hundreds_of_obstacles() {
        let w = random_world(300, 7);
        let mut rng = ChaCha8Rng::seed_from_u64(99);
        let brute_point = |p: DVec3, r: f64| {
            w.in_bounds(p)
                && -p.z > r
                && w.parts
                    .iter()
                    .all(|(pose, s)| s.as_dyn().distance_to_point(pose, p, true) > r)
        };
        let brute_segment = |a: DVec3, b: DVec3, r: f64| {
            let cap = Capsule::new(a, b, r);
            w.in_bounds(a)
                && w.in_bounds(b)
                && -a.z > r
                && -b.z > r
                && w.parts.iter().all(|(pose, s)| {
                    !query::intersection_test(&Pose::IDENTITY, &cap, pose, s.as_dyn())
                        .expect("supported")
                        .intersecting
                })
        };
        let brute_distance = |p: DVec3| {
            w.parts
                .iter()
                .map(|(pose, s)| s.as_dyn().distance_to_point(pose, p, true))
                .fold((-p.z).max(0.0), f64::min)
        };
        let (mut free_points, mut free_segments) = (0, 0);
        for _ in 0..2000 {
            let p = w.bounds().sample(&mut rng);
            let r = rng.random_range(0.0..0.6);
            assert_eq!(w.is_point_free(p, r), brute_point(p, r), "point {p}");
            free_points += usize::from(brute_point(p, r));
            let q = p + DVec3::new(
                rng.random_range(-4.0..4.0),
                rng.random_range(-4.0..4.0),
                rng.random_range(-4.0..4.0),
            );
            assert_eq!(
                w.is_segment_free(p, q, r),
                brute_segment(p, q, r),
                "segment {p} {q}"
            );
            free_segments += usize::from(brute_segment(p, q, r));
            assert!((w.distance_to_nearest(p) - brute_distance(p)).abs() < 1e-9);
        }
        // The comparison must have seen both answers.
        assert!(free_points > 200 && free_points < 1900, "{free_points}");
        assert!(
            free_segments > 100 && free_segments < 1900,
            "{free_segments}"
        );
    }

    fn crossing_mover(speed: f64) -> World {
        // A 1 m cube sliding along +y through (10, y, -5) at `speed`, at y = 0 when t = 0.
        let m = MovingObstacle {
            name: "slider".into(),
            shape: Shape::Cuboid {
                half_extents: DVec3::splat(0.5),
            },
            motion: Motion::Linear {
                start_ned: DVec3::new(10.0, 0.0, -5.0),
                velocity_ned: DVec3::new(0.0, speed, 0.0),
            },
            yaw_rad: 0.0,
        };
        World::new(Bounds::default(), vec![], vec![m]).expect("world")
    }

    #[test]
    fn timed_segment_sees_a_fast_mover_between_samples() {
        // The UAV crosses x = 10 at y = 11 at t = 1 s, exactly when the mover is there.
        let w = crossing_mover(11.0);
        let a = DVec3::new(5.0, 11.0, -5.0);
        let b = DVec3::new(15.0, 11.0, -5.0);
        assert!(!w.is_timed_segment_free(a, 0.0, b, 2.0, 0.3));
        // Sampling at 0, 0.5 s, 1.5 s, 2 s misses it.
        for t in [0.0, 0.5, 1.5, 2.0] {
            assert!(w.is_point_free_at(a.lerp(b, t / 2.0), 0.3, t));
        }
        // Crossing 3 s later, the mover is far away: free even though the paths cross.
        assert!(w.is_timed_segment_free(a, 3.0, b, 5.0, 0.3));
    }

    #[test]
    fn timed_segment_is_never_free_when_dense_sampling_collides() {
        let circler = MovingObstacle {
            name: "circler".into(),
            shape: Shape::Cylinder {
                radius_m: 0.6,
                half_height_m: 2.0,
            },
            motion: Motion::Circular {
                center_ned: DVec3::new(11.0, 11.0, -6.0),
                radius_m: 5.0,
                angular_speed_rad_s: 0.9,
                phase_rad: 0.0,
            },
            yaw_rad: 0.0,
        };
        let patrol = MovingObstacle {
            name: "patrol".into(),
            shape: Shape::Cuboid {
                half_extents: DVec3::new(0.4, 0.8, 1.0),
            },
            motion: Motion::Waypoints {
                points_ned: vec![
                    DVec3::new(4.0, 4.0, -6.0),
                    DVec3::new(18.0, 4.0, -6.0),
                    DVec3::new(18.0, 18.0, -6.0),
                ],
                speed_m_s: 3.0,
                mode: WaypointMode::PingPong,
            },
            yaw_rad: 0.3,
        };
        let w = World::new(Bounds::default(), vec![], vec![circler, patrol]).expect("world");
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (mut free, mut blocked) = (0, 0);
        for _ in 0..300 {
            let a = DVec3::new(
                rng.random_range(1.0..21.0),
                rng.random_range(1.0..21.0),
                rng.random_range(-9.0..-3.0),
            );
            let b = DVec3::new(
                rng.random_range(1.0..21.0),
                rng.random_range(1.0..21.0),
                rng.random_range(-9.0..-3.0),
            );
            let t0 = rng.random_range(0.0..20.0);
            let t1 = t0 + rng.random_range(0.5..6.0);
            let exact = w.is_timed_segment_free(a, t0, b, t1, 0.4);
            let sampled = (0..=2000).all(|k| {
                let f = k as f64 / 2000.0;
                w.is_point_free_at(a.lerp(b, f), 0.4, t0 + (t1 - t0) * f)
            });
            if exact {
                assert!(
                    sampled,
                    "timed test said free but a sample collides: {a} {t0} {b} {t1}"
                );
                free += 1;
            } else {
                blocked += 1;
            }
        }
        assert!(free > 30 && blocked > 30, "free {free} blocked {blocked}");
    }
}
