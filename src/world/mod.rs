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
//! is exact (closed forms where the capsule is clearly clear of an obstacle or into it, parry's
//! GJK on the capsule within 10 µm of touching: `narrow.rs`), [`World::is_segment_free_sampled`] is the report's
//! `check_line` test (spheres at a few points, which can miss thin obstacles between them).
//! Because the bounds box and the half-space above `z = clearance` are convex, a segment
//! whose end points are free never leaves them, so only obstacles need the capsule test.
//!
//! Static obstacles live in a parry [`Bvh`] over their bounding boxes: a point query visits only
//! the obstacles whose box meets the sphere's box, a segment query only the subtrees whose box
//! (grown by the clearance) the segment crosses, so the cost of a query follows the obstacles
//! near it, not their number (`bench/ompl`'s `query_scaling`: 10 to 3000 obstacles).
//! Moving obstacles are few and checked one by one.

mod blockers;
mod motion;
mod narrow;
mod paper;
mod shape;

pub use blockers::BlockerMemory;
pub use motion::{Motion, MovingObstacle, WaypointMode};
pub use paper::{PAPER_BLOCK_CENTERS_ENU, PAPER_BLOCK_WIDTH_M, PaperLeg, PaperMission};
pub use shape::{Obstacle, Shape};

use glam::DVec3;
use narrow::{SegmentSlab, Verdict};
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::math::Pose;
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy, BvhNode};
use parry3d_f64::query::{self, PointQuery, Ray, ShapeCastOptions};
use parry3d_f64::shape::{Ball, Capsule, Segment};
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

/// A segment query's capsule and broad-phase tests ([`World::is_segment_free`]).
struct SegmentQuery {
    capsule: Capsule,
    /// The capsule's bounding box.
    capsule_box: Aabb,
    slab: SegmentSlab,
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

    /// This world with the static obstacles `extra` after its own (their indices follow), for
    /// a leg's keep-out boxes or a replan's movers: the obstacles already there are not
    /// checked or converted again, and the BVH is cloned and grown by the new leaves instead of
    /// rebuilt. It answers every query as `World::new` on all the obstacles would (the tree's
    /// shape differs, the set of obstacles a query tests does not), except that of obstacles
    /// at exactly the same distance [`World::nearest_obstacle`] may name another.
    pub fn with_obstacles(&self, extra: Vec<Obstacle>) -> Result<World, WorldError> {
        let first = self.obstacles.len();
        for (i, o) in extra.iter().enumerate() {
            o.validate(&format!("obstacles[{}]", first + i))
                .map_err(|e| with_name(e, &o.name))?;
        }
        let mut world = self.clone();
        for (i, o) in extra.into_iter().enumerate() {
            let part = (o.pose(), o.shape.to_parry());
            let aabb = part.1.as_dyn().compute_aabb(&part.0);
            world.bvh.insert(aabb, (first + i) as u32);
            world.parts.push(part);
            world.aabbs.push(aabb);
            world.obstacles.push(o);
        }
        Ok(world)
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
        match self.segment_query(a_ned, b_ned, clearance_m) {
            Err(decided) => decided,
            Ok(query) => self.first_blocker(&query).is_none(),
        }
    }

    /// The capsule of a segment query and its broad-phase tests, or the answer when no
    /// obstacle's shape is needed (out of bounds, into the ground, a point, no obstacles).
    fn segment_query(
        &self,
        a_ned: DVec3,
        b_ned: DVec3,
        clearance_m: f64,
    ) -> Result<SegmentQuery, bool> {
        if let Some(answer) = self.segment_decided_without_obstacles(a_ned, b_ned, clearance_m) {
            return Err(answer);
        }
        if self.parts.is_empty() {
            return Err(true);
        }
        let r = DVec3::splat(clearance_m);
        Ok(SegmentQuery {
            capsule: Capsule::new(a_ned, b_ned, clearance_m),
            capsule_box: Aabb::new(a_ned.min(b_ned) - r, a_ned.max(b_ned) + r),
            slab: SegmentSlab::new(a_ned, b_ned, clearance_m),
        })
    }

    /// The first obstacle the query's capsule touches, in the BVH's order.
    fn first_blocker(&self, q: &SegmentQuery) -> Option<u32> {
        let query = BvhNode::leaf(q.capsule_box, 0);
        // Broad phase: only the subtrees whose box meets the capsule's box *and* whose box
        // grown by the clearance the segment crosses. A node's box contains its children's
        // and both tests can only pass for a larger box (in floating point too), so every
        // leaf the flat filter below would keep is reached: the narrow phase sees the same
        // obstacles as before, and the answer is the same, while a long diagonal segment
        // visits the obstacles along it instead of every one in its bounding box.
        self.bvh
            .leaves(|node| node.intersects(&query) && q.slab.hits(node.mins(), node.maxs()))
            .find(|&i| !self.capsule_misses(i as usize, &q.capsule, &q.slab))
    }

    /// What both segment queries decide before any obstacle's shape: `Some(false)` for an end
    /// out of bounds or a capsule into the ground, the point query for a zero-length
    /// segment, `None` when the obstacles must be asked.
    fn segment_decided_without_obstacles(
        &self,
        a_ned: DVec3,
        b_ned: DVec3,
        clearance_m: f64,
    ) -> Option<bool> {
        if !self.in_bounds(a_ned) || !self.in_bounds(b_ned) {
            return Some(false);
        }
        // The lowest point of a segment is one of its ends.
        if -a_ned.z <= clearance_m || -b_ned.z <= clearance_m {
            return Some(false);
        }
        (a_ned == b_ned).then(|| self.is_point_free(a_ned, clearance_m))
    }

    /// The narrow phase of [`World::is_segment_free`] for obstacle `i`: true if `capsule`
    /// misses it.
    fn capsule_misses(&self, i: usize, capsule: &Capsule, slab: &SegmentSlab) -> bool {
        // Cheap exact pre-test: if the segment misses the obstacle's box grown by the
        // clearance, the capsule misses the obstacle.
        let b = &self.aabbs[i];
        if !slab.hits(b.mins, b.maxs) {
            return true;
        }
        // Closed form where the capsule is clearly (by more than 10 µm) clear of the
        // obstacle or into it: GJK gives the same answer there, only slower.
        match narrow::decide(
            &self.obstacles[i],
            capsule.segment.a,
            capsule.segment.b,
            capsule.radius,
        ) {
            Verdict::Hit => return false,
            Verdict::Miss => return true,
            Verdict::Unsure => {}
        }
        let (pose, s) = &self.parts[i];
        // An unsupported pair would be a bug; treat it as a collision (conservative).
        query::intersection_test(&Pose::IDENTITY, capsule, pose, s.as_dyn())
            .map(|hit| !hit.intersecting)
            .unwrap_or(false)
    }

    /// [`World::is_segment_free`] with the previous broad phase (every obstacle whose box
    /// meets the capsule's box, then the slab pre-test): the reference the BVH descent is
    /// tested against and timed against (`bench/ompl`'s `query_scaling`). Same answers.
    #[doc(hidden)]
    pub fn is_segment_free_flat(&self, a_ned: DVec3, b_ned: DVec3, clearance_m: f64) -> bool {
        use parry3d_f64::bounding_volume::BoundingVolume;
        use parry3d_f64::query::RayCast;
        if let Some(answer) = self.segment_decided_without_obstacles(a_ned, b_ned, clearance_m) {
            return answer;
        }
        let capsule = Capsule::new(a_ned, b_ned, clearance_m);
        let r = DVec3::splat(clearance_m);
        let aabb = Aabb::new(a_ned.min(b_ned) - r, a_ned.max(b_ned) + r);
        let ray = Ray::new(a_ned, b_ned - a_ned);
        self.candidates(&aabb).all(|i| {
            if !self.aabbs[i]
                .loosened(clearance_m)
                .intersects_local_ray(&ray, 1.0)
            {
                return true;
            }
            let (pose, s) = &self.parts[i];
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
        (0..self.moving.len()).all(|i| {
            self.first_mover_contact(i, a_ned, t0_s, b_ned, t1_s, clearance_m)
                .is_none()
        })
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

impl World {
    /// The first time [s] a sphere of `clearance_m` flown at constant velocity from `a_ned` at
    /// `t0_s` to `b_ned` at `t1_s` touches mover `index` (the guarantee of
    /// [`World::is_timed_segment_free`]); `t1_s <= t0_s`: the segment against the mover
    /// frozen at `t0_s`.
    pub(crate) fn first_mover_contact(
        &self,
        index: usize,
        a_ned: DVec3,
        t0_s: f64,
        b_ned: DVec3,
        t1_s: f64,
        clearance_m: f64,
    ) -> Option<f64> {
        let (m, s) = (&self.moving[index], &self.movers[index]);
        let duration = t1_s - t0_s;
        // Cheap exact pre-test: the mover stays within its reach of where it starts, so a
        // segment farther than that, its bounding radius and the clearance is clear of it.
        let reach = m.motion.reach_within_m(duration) + m.shape.bounding_radius_m();
        if Segment::new(a_ned, b_ned).distance_to_local_point(m.center_at(t0_s), true)
            > reach + clearance_m
        {
            return None;
        }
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
            return hit.then_some(t0_s);
        }
        let v_uav = (b_ned - a_ned) / duration;
        for (ta, tb, chord_err) in m
            .motion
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
                Ok(Some(h)) => return Some(ta + h.time_of_impact.clamp(0.0, dt.max(0.0))),
                Err(_) => return Some(ta),
            }
        }
        None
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
mod tests;
