//! Space-time queries for planning: is a point, a timed segment or a whole trajectory free at
//! the times it is flown, of the movers (their exact motion laws, not samples) and of other
//! UAVs' committed trajectories?
//!
//! # Guarantee: never a false "free"
//! Every moving thing is replaced, over short time pieces, by the chord between its positions
//! at the piece's ends plus a rigorous bound of how far the truth strays from that chord:
//! - a mover's linear and waypoint motion is piecewise linear, so its pieces end at waypoint
//!   arrivals and stray by 0; a circle is cut into arcs of at most
//!   [`crate::world::CIRCULAR_CHORD_TOLERANCE_M`] chord error (`Motion::linear_pieces`);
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

mod path;

pub use path::{Chord, TRAJECTORY_CHORD_TOLERANCE_M, TimedPath};

use glam::DVec3;

use crate::trajectory::Trajectory;
use crate::world::World;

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
        if let Some(i) = (0..self.world.moving().len())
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
                    deficit / self.world.moving()[i].motion.max_speed_m_s()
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
        if self.statics
            && !self
                .world
                .is_segment_free(chord.p0_ned, chord.p1_ned, clearance)
        {
            note(chord.t0_s, Occupant::Static);
        }
        for i in 0..self.world.moving().len() {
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

#[cfg(test)]
mod tests;
