//! Space-time queries for planning: is a point, a timed segment or a whole trajectory free at
//! the times it is flown, of the movers (their exact motion laws, not samples) and of other
//! UAVs' committed trajectories?
//!
//! # Guarantee: never a false "free"
//! Every moving thing is replaced, over short time pieces, by the chord between its positions
//! at the piece's ends plus a rigorous bound of how far the truth strays from that chord:
//! - a mover's linear and waypoint motion is piecewise linear, so its pieces end at waypoint
//!   arrivals and stray by 0; a circle is cut into arcs of at most
//!   [`super::CIRCULAR_CHORD_TOLERANCE_M`] chord error ([`super::Motion::linear_pieces`]);
//! - a trajectory (the asker's own, or another UAV's) is cut so that `A·dt²/8 ≤`
//!   [`TRAJECTORY_CHORD_TOLERANCE_M`], where `A` bounds the acceleration over the piece: the
//!   largest Bernstein coefficient of the polynomial's second derivative (the convex-hull
//!   property), and `A·dt²/8` bounds a C² curve's distance from its chord;
//! - a sampled intent (an ideal broadcast's samples) is taken as what it says: straight lines
//!   at constant speed between its samples, at rest at its ends.
//!
//! On each piece both sides translate linearly, so the question is exact: parry's
//! `cast_shapes` for a UAV sphere against a mover's shape (relative translation), a quadratic
//! for two spheres. The sphere is grown by both chord errors. So the answer is conservative:
//! it never says free when the true motions come closer than the clearance, and may say
//! "conflict" for a gap narrower than the chord tolerances (about 3 cm). A conflict's time is
//! the first touch of the grown spheres: at or before the true first touch.
//!
//! Clearance: a mover's or a static obstacle's surface must stay more than `radius + margin`
//! from the asker's centre; another UAV's centre more than `radius + its radius + margin`.

use glam::DVec3;
use parry3d_f64::math::Pose;
use parry3d_f64::query::{self, PointQuery, ShapeCastOptions};
use parry3d_f64::shape::{Ball, Capsule, Segment};

use super::{CIRCULAR_CHORD_TOLERANCE_M, World};
use crate::trajectory::{Piece, Trajectory};

/// Largest distance [m] between a trajectory and the chords it is replaced with.
pub const TRAJECTORY_CHORD_TOLERANCE_M: f64 = 0.01;

/// Most chords one trajectory piece is cut into; past it, the chords' error grows instead
/// (still a rigorous bound).
const MAX_CHORDS_PER_PIECE: f64 = 4096.0;

/// How another UAV will move, as the asker knows it, world time [s] and NED [m].
#[derive(Debug, Clone, PartialEq)]
pub enum TimedPath {
    /// Positions at `start_s + j · step_s`; straight lines at constant speed between, at rest
    /// at the first before `start_s` and at the last after the last sample.
    Samples {
        /// Time of the first sample [s].
        start_s: f64,
        /// Time between samples [s] (> 0).
        step_s: f64,
        /// The samples, NED [m] (at least one).
        points_ned: Vec<DVec3>,
    },
    /// A trajectory whose own time `trajectory.start_time_s()` is world time `start_s`; at
    /// rest at its ends outside its span.
    Trajectory {
        /// The trajectory.
        trajectory: Trajectory,
        /// World time of its start [s].
        start_s: f64,
    },
}

/// One straight piece of a [`TimedPath`]: from `p0` at `t0` to `p1` at `t1`, within `err_m`
/// of the truth at every instant in between.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chord {
    /// Start time [s].
    pub t0_s: f64,
    /// End time [s].
    pub t1_s: f64,
    /// Position at `t0_s`, NED [m].
    pub p0_ned: DVec3,
    /// Position at `t1_s`, NED [m].
    pub p1_ned: DVec3,
    /// Largest distance between the chord and the true path over the piece [m].
    pub err_m: f64,
}

impl Chord {
    /// The chord's position at `t_s` (linear in time).
    pub fn at(&self, t_s: f64) -> DVec3 {
        let dt = self.t1_s - self.t0_s;
        if dt <= 0.0 {
            return self.p0_ned;
        }
        self.p0_ned
            .lerp(self.p1_ned, ((t_s - self.t0_s) / dt).clamp(0.0, 1.0))
    }
}

impl TimedPath {
    /// Position at world time `t_s`, NED [m].
    pub fn at(&self, t_s: f64) -> DVec3 {
        match self {
            TimedPath::Samples {
                start_s,
                step_s,
                points_ned,
            } => {
                let Some(&last) = points_ned.last() else {
                    return DVec3::ZERO;
                };
                let u = (t_s - start_s) / step_s;
                if u.is_nan() || u <= 0.0 {
                    return points_ned[0];
                }
                let j = u.floor() as usize;
                if j + 1 >= points_ned.len() {
                    return last;
                }
                points_ned[j].lerp(points_ned[j + 1], u - j as f64)
            }
            TimedPath::Trajectory {
                trajectory,
                start_s,
            } => {
                trajectory
                    .at(t_s - start_s + trajectory.start_time_s())
                    .position_ned
            }
        }
    }

    /// Upper bound of the speed over all time [m/s].
    pub fn max_speed_m_s(&self) -> f64 {
        match self {
            TimedPath::Samples {
                step_s, points_ned, ..
            } => points_ned
                .windows(2)
                .map(|w| w[0].distance(w[1]) / step_s)
                .fold(0.0, f64::max),
            TimedPath::Trajectory { trajectory, .. } => trajectory
                .pieces()
                .iter()
                .map(|p| derivative_bound(p, 1))
                .fold(0.0, f64::max),
        }
    }

    /// The chords covering `[t0_s, t1_s]` in order, each within its `err_m` of the truth
    /// (trajectories within about [`TRAJECTORY_CHORD_TOLERANCE_M`]).
    pub fn chords(&self, t0_s: f64, t1_s: f64) -> Vec<Chord> {
        // The end time of each chord and its error, in order.
        let mut ends: Vec<(f64, f64)> = Vec::new();
        match self {
            TimedPath::Samples {
                start_s,
                step_s,
                points_ned,
            } => {
                for j in 0..points_ned.len() {
                    let t = start_s + j as f64 * step_s;
                    if t > t0_s && t < t1_s {
                        ends.push((t, 0.0));
                    }
                }
            }
            TimedPath::Trajectory {
                trajectory,
                start_s,
            } => {
                let offset = start_s - trajectory.start_time_s();
                for piece in trajectory.pieces() {
                    let (a, b) = (piece.start_time_s + offset, piece.end_time_s() + offset);
                    if b.min(t1_s) <= a.max(t0_s) {
                        continue;
                    }
                    // Each of the piece's spans cut by its own acceleration bound; before
                    // the first, at rest: one exact chord up to it.
                    for k in 0..BOUND_SPANS {
                        let n = BOUND_SPANS as f64;
                        let (u0, u1) = (k as f64 / n, (k + 1) as f64 / n);
                        let (sa, sb) = (
                            a + u0 * piece.duration_s,
                            if k + 1 == BOUND_SPANS { b } else { a + u1 * piece.duration_s },
                        );
                        let (lo, hi) = (sa.max(t0_s), sb.min(t1_s));
                        if hi <= lo {
                            continue;
                        }
                        if lo > ends.last().map_or(t0_s, |e| e.0) {
                            ends.push((lo, 0.0));
                        }
                        let accel = span_derivative_bound(piece, 2, u0, u1);
                        let span = hi - lo;
                        let m = (span * (accel / (8.0 * TRAJECTORY_CHORD_TOLERANCE_M)).sqrt())
                            .ceil()
                            .clamp(1.0, MAX_CHORDS_PER_PIECE) as usize;
                        let dt = span / m as f64;
                        let err = accel * dt * dt / 8.0;
                        ends.extend((1..=m).map(|j| {
                            let t = if j == m { hi } else { lo + dt * j as f64 };
                            (t, err)
                        }));
                    }
                }
            }
        }
        if ends.last().is_none_or(|e| e.0 < t1_s) {
            ends.push((t1_s, 0.0));
        }
        let mut out = Vec::with_capacity(ends.len());
        let (mut t, mut p) = (t0_s, self.at(t0_s));
        for (tc, err) in ends {
            if tc <= t {
                continue;
            }
            let q = self.at(tc);
            out.push(Chord {
                t0_s: t,
                t1_s: tc,
                p0_ned: p,
                p1_ned: q,
                err_m: err,
            });
            (t, p) = (tc, q);
        }
        if out.is_empty() {
            out.push(Chord {
                t0_s,
                t1_s,
                p0_ned: p,
                p1_ned: p,
                err_m: 0.0,
            });
        }
        out
    }
}

/// Sub-spans of a piece with their own derivative bounds: the Bernstein bound of a short span
/// is close to the true peak (about 1.3 times for the septic's acceleration at 8 spans,
/// against 5.6 times over the whole piece).
const BOUND_SPANS: usize = 8;

/// Upper bound of the norm of a piece's `order`-th time derivative over the whole piece.
pub(crate) fn derivative_bound(piece: &Piece, order: usize) -> f64 {
    (0..BOUND_SPANS)
        .map(|k| {
            let n = BOUND_SPANS as f64;
            span_derivative_bound(piece, order, k as f64 / n, (k + 1) as f64 / n)
        })
        .fold(0.0, f64::max)
}

/// Upper bound of the norm of a piece's `order`-th time derivative for normalised time in
/// `[u0, u1]`: the polynomial re-expanded on the span (`τ = u0 + h s`), differentiated in
/// `s`, and the largest norm of its Bernstein coefficients (it is a convex combination of
/// them), divided by `(h T)^order`.
pub(crate) fn span_derivative_bound(piece: &Piece, order: usize, u0: f64, u1: f64) -> f64 {
    let c = &piece.coeffs;
    let n = c.len() - 1;
    let h = u1 - u0;
    let binom = |n: usize, k: usize| -> f64 {
        (0..k).map(|i| (n - i) as f64 / (i + 1) as f64).product()
    };
    // Coefficients in s of p(u0 + h s).
    let shifted: Vec<DVec3> = (0..=n)
        .map(|j| {
            (j..=n)
                .map(|k| c[k] * (binom(k, j) * u0.powi((k - j) as i32) * h.powi(j as i32)))
                .sum()
        })
        .collect();
    let degree = n - order;
    // Power-basis coefficients of the derivative in s.
    let a: Vec<DVec3> = (0..=degree)
        .map(|m| {
            let k = m + order;
            let factor: f64 = (m + 1..=k).map(|i| i as f64).product();
            shifted[k] * factor
        })
        .collect();
    let mut best: f64 = 0.0;
    for i in 0..=degree {
        let b: DVec3 = (0..=i)
            .map(|m| a[m] * (binom(i, m) / binom(degree, m)))
            .sum();
        best = best.max(b.length());
    }
    best / (h * piece.duration_s).powi(order as i32)
}

/// What a conflict is with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Occupant {
    /// A static obstacle, the ground or the bounds.
    Static,
    /// The world's moving obstacle of this index.
    Mover(usize),
    /// The UAV of this index (a committed trajectory).
    Uav(usize),
}

/// The first place and time a query's motion comes too close to something.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conflict {
    /// When [s] (at or before the true first touch; for a static obstacle, the start of the
    /// piece that touches it).
    pub time_s: f64,
    /// Where the asker is then, NED [m].
    pub position_ned: DVec3,
    /// What with.
    pub with: Occupant,
}

/// Another UAV's committed motion, as the asker knows it.
#[derive(Debug, Clone, PartialEq)]
pub struct Committed {
    /// Its index.
    pub uav: usize,
    /// Its sphere's radius [m].
    pub radius_m: f64,
    /// How it will move.
    pub path: TimedPath,
}

/// The space-time query: a world's static obstacles and movers, and other UAVs' committed
/// motions. See the module's guarantee.
#[derive(Debug, Clone)]
pub struct SpaceTime<'w> {
    world: &'w World,
    others: Vec<Committed>,
    margin_m: f64,
    statics: bool,
}

impl<'w> SpaceTime<'w> {
    /// The movers and static obstacles of `world`, kept `margin_m` [m] beyond touching.
    pub fn new(world: &'w World, margin_m: f64) -> SpaceTime<'w> {
        SpaceTime {
            world,
            others: Vec::new(),
            margin_m,
            statics: true,
        }
    }

    /// With other UAVs' committed motions.
    pub fn with_committed(mut self, others: Vec<Committed>) -> SpaceTime<'w> {
        self.others = others;
        self
    }

    /// Movers and UAVs only: for a path already checked against the static world (whose
    /// exact queries know its curve lies on its segments).
    pub fn without_statics(mut self) -> SpaceTime<'w> {
        self.statics = false;
        self
    }

    /// The committed motions asked against.
    pub fn committed(&self) -> &[Committed] {
        &self.others
    }

    /// The first conflict of a sphere of `radius_m` at `p_ned` at the instant `t_s`.
    pub fn point_conflict(&self, p_ned: DVec3, t_s: f64, radius_m: f64) -> Option<Conflict> {
        let c = radius_m + self.margin_m;
        let at = |with| Conflict {
            time_s: t_s,
            position_ned: p_ned,
            with,
        };
        if self.statics && !self.world.is_point_free(p_ned, c) {
            return Some(at(Occupant::Static));
        }
        if let Some(i) = (0..self.world.moving.len())
            .find(|&i| self.world.distance_to_mover_at(i, p_ned, t_s) <= c)
        {
            return Some(at(Occupant::Mover(i)));
        }
        self.others
            .iter()
            .find(|o| o.path.at(t_s).distance(p_ned) <= c + o.radius_m)
            .map(|o| at(Occupant::Uav(o.uav)))
    }

    /// True if the sphere at `p_ned` is free at the instant `t_s`.
    pub fn is_point_free_at(&self, p_ned: DVec3, t_s: f64, radius_m: f64) -> bool {
        self.point_conflict(p_ned, t_s, radius_m).is_none()
    }

    /// The first conflict of a sphere flown at constant velocity from `p0_ned` at `t0_s` to
    /// `p1_ned` at `t1_s` (`t1_s > t0_s`; otherwise an instantaneous jump at `t0_s`).
    pub fn segment_conflict(
        &self,
        p0_ned: DVec3,
        t0_s: f64,
        p1_ned: DVec3,
        t1_s: f64,
        radius_m: f64,
    ) -> Option<Conflict> {
        let chord = Chord {
            t0_s,
            t1_s,
            p0_ned,
            p1_ned,
            err_m: 0.0,
        };
        self.chord_conflict(&chord, radius_m)
    }

    /// True if the timed segment is free (see [`SpaceTime::segment_conflict`]).
    pub fn is_segment_free(
        &self,
        p0_ned: DVec3,
        t0_s: f64,
        p1_ned: DVec3,
        t1_s: f64,
        radius_m: f64,
    ) -> bool {
        self.segment_conflict(p0_ned, t0_s, p1_ned, t1_s, radius_m)
            .is_none()
    }

    /// The first conflict of `path` over `[from_s, to_s]`.
    pub fn path_conflict(
        &self,
        path: &TimedPath,
        from_s: f64,
        to_s: f64,
        radius_m: f64,
    ) -> Option<Conflict> {
        path.chords(from_s, to_s)
            .iter()
            .find_map(|c| self.chord_conflict(c, radius_m))
    }

    /// The first conflict of `trajectory` flown from world time `start_s` over its duration.
    pub fn trajectory_conflict(
        &self,
        trajectory: &Trajectory,
        start_s: f64,
        radius_m: f64,
    ) -> Option<Conflict> {
        let path = TimedPath::Trajectory {
            trajectory: trajectory.clone(),
            start_s,
        };
        self.path_conflict(&path, start_s, start_s + trajectory.duration_s(), radius_m)
    }

    /// The earliest time in `[from_s, until_s]` from which a sphere standing at `p_ned` is
    /// free for `stay_s` [s], or `None` (a static obstacle there, or no such time). Found by
    /// stepping past each conflict by how long it must at least last (the deficit over the
    /// occupant's speed bound, at least `min_step_s`), so the answer is the earliest within
    /// `min_step_s`, and always checked free.
    pub fn earliest_free_s(
        &self,
        p_ned: DVec3,
        from_s: f64,
        stay_s: f64,
        until_s: f64,
        radius_m: f64,
    ) -> Option<f64> {
        const MIN_STEP_S: f64 = 0.01;
        const MAX_STEPS: usize = 100_000;
        let c = radius_m + self.margin_m;
        let mut t = from_s;
        for _ in 0..MAX_STEPS {
            if t > until_s {
                return None;
            }
            let Some(conflict) = self.segment_conflict(p_ned, t, p_ned, t + stay_s, radius_m)
            else {
                return Some(t);
            };
            let tc = conflict.time_s.max(t);
            let skip = match conflict.with {
                Occupant::Static => return None,
                Occupant::Mover(i) => {
                    let deficit = c - self.world.distance_to_mover_at(i, p_ned, tc);
                    deficit / self.world.moving[i].motion.max_speed_m_s()
                }
                Occupant::Uav(j) => self
                    .others
                    .iter()
                    .filter(|o| o.uav == j)
                    .map(|o| {
                        let deficit = c + o.radius_m - o.path.at(tc).distance(p_ned);
                        deficit / o.path.max_speed_m_s()
                    })
                    .fold(0.0, f64::max),
            };
            t = tc + skip.max(MIN_STEP_S);
        }
        None
    }

    /// The first conflict of one chord of the asker's motion.
    fn chord_conflict(&self, chord: &Chord, radius_m: f64) -> Option<Conflict> {
        let clearance = radius_m + self.margin_m + chord.err_m;
        let mut first: Option<Conflict> = None;
        let mut note = |time_s: f64, with| {
            if first.is_none_or(|f| time_s < f.time_s) {
                first = Some(Conflict {
                    time_s,
                    position_ned: chord.at(time_s),
                    with,
                });
            }
        };
        if self.statics && !self.world.is_segment_free(chord.p0_ned, chord.p1_ned, clearance) {
            note(chord.t0_s, Occupant::Static);
        }
        for i in 0..self.world.moving.len() {
            if let Some(t) = self.world.first_mover_contact(
                i,
                chord.p0_ned,
                chord.t0_s,
                chord.p1_ned,
                chord.t1_s,
                clearance,
            ) {
                note(t, Occupant::Mover(i));
            }
        }
        for o in &self.others {
            for theirs in o.path.chords(chord.t0_s, chord.t1_s.max(chord.t0_s)) {
                let reach = clearance + o.radius_m + theirs.err_m;
                let (a, b) = (theirs.t0_s, theirs.t1_s);
                let d0 = chord.at(a) - theirs.p0_ned;
                let d1 = chord.at(b) - theirs.p1_ned;
                if let Some(s) = first_within(d0, d1, reach) {
                    note(a + s * (b - a), Occupant::Uav(o.uav));
                    break;
                }
            }
        }
        first
    }
}

/// The smallest `s ∈ [0, 1]` with `|d0 + s (d1 − d0)| ≤ reach`, if any (closed form).
fn first_within(d0: DVec3, d1: DVec3, reach: f64) -> Option<f64> {
    let r2 = reach * reach;
    let c = d0.length_squared() - r2;
    if c <= 0.0 {
        return Some(0.0);
    }
    let v = d1 - d0;
    let a = v.length_squared();
    let b = d0.dot(v);
    if a <= 0.0 || b >= 0.0 {
        return None;
    }
    let disc = b * b - a * c;
    if disc < 0.0 {
        return None;
    }
    let s = (-b - disc.sqrt()) / a;
    (s <= 1.0).then_some(s.max(0.0))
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

#[cfg(test)]
#[path = "spacetime_tests.rs"]
mod tests;
