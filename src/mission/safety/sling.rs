//! A hooked load and its cable as bodies the monitor checks (`payload.attach = "cable"`).
//!
//! While a hook holds the load, after every physics step: the load's sphere
//! (`payload.radius_m`) against the static obstacles, the movers, the ground and every other
//! UAV's sphere, and the cable, the straight segment from the holder's centre to the load
//! (a slack cable is shorter than this, hanging below it: the check is of the chord), as a
//! thread of [`CABLE_RADIUS_M`] sampled every [`CABLE_SAMPLE_M`] along it, against the same.
//! A load resting on a surface is not in contact with it (it is put there on purpose). Each
//! contact is an episode of its UAV's `payload` or `cable` ([`super::Part`]); any contact
//! fails the run, as for the UAVs. As for the UAVs, most ticks need no per-step work: the
//! tick's sling is tested at once, as capsules grown by how far its ends moved.

use glam::DVec3;

use super::{ContactWith, SafetyMonitor, TickPath};
use crate::mission::vehicle::SlingTrace;

/// A load's depth into the ground below this is the rounding of its height, not a contact
/// [m]: a load resting on the ground sits `radius` above it, and its centre's height computed
/// through a body set's steps lands within ~1e-17 m of that (measured: 2.1e-17 m at a team's
/// lift-off).
const ROUND_OFF_M: f64 = 1e-9;

/// Thickness of the cable in contact checks (radius) [m].
pub const CABLE_RADIUS_M: f64 = 0.005;
/// Spacing of the points at which the cable is checked [m] (a corner can slip between two by
/// less than [`CABLE_RADIUS_M`]).
pub const CABLE_SAMPLE_M: f64 = 0.01;

/// Which body of a UAV touched: the UAV itself, or the load hanging from it on a cable, or
/// the cable (this module's checks).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub enum Part {
    /// The UAV's sphere.
    #[default]
    Uav,
    /// Its hooked load's sphere (`payload.radius_m`).
    Load,
    /// Its cable, the segment from its centre to the load.
    Cable,
}

type Hit = (usize, Part, ContactWith, f64, f64, DVec3);

impl SafetyMonitor {
    /// The contacts of `trace`'s load and cable over the tick that ended at `t_end_s`
    /// (`paths`: every UAV's, for the other UAVs' spheres) into `hits`.
    pub(super) fn sling_hits(
        &self,
        t_end_s: f64,
        paths: &[TickPath<'_>],
        trace: &SlingTrace,
        hits: &mut Vec<Hit>,
    ) {
        let Some(holder) = trace.holder else {
            return;
        };
        let (Some(first), Some(last)) = (trace.samples.first(), trace.samples.last()) else {
            return;
        };
        let n = self.steps_per_tick;
        let time_of = |j: u32| t_end_s - (n as f64 - f64::from(j)) * self.dt_s;
        let r_load = trace.load_radius_m;
        // How far either end of the sling moved over the tick, from its end.
        let excursion = trace.samples.iter().fold(0.0_f64, |m, s| {
            m.max(s.load_ned.distance(last.load_ned))
                .max(s.holder_ned.distance(last.holder_ned))
        });
        let _ = first;
        let reach = r_load.max(CABLE_RADIUS_M) + excursion;
        // The load's sphere and the bare cable between the two spheres, each grown by the
        // tick's excursion: far from everything, no per-step work.
        let near_load = !self.world.is_point_free(last.load_ned, r_load + excursion);
        let (bare_from, bare_to) =
            bare_cable(last.holder_ned, last.load_ned, self.radius_m, r_load);
        let near_cable =
            !self
                .world
                .is_segment_free(bare_from, bare_to, CABLE_RADIUS_M + excursion);
        let tick_s = n as f64 * self.dt_s;
        let near_mover = self.world.moving().iter().enumerate().any(|(m, mover)| {
            let d = self
                .world
                .distance_to_mover_at(m, last.load_ned, t_end_s)
                .min(self.world.distance_to_mover_at(m, last.holder_ned, t_end_s));
            d - excursion
                - last.holder_ned.distance(last.load_ned)
                - mover.motion.max_speed_m_s() * tick_s
                < reach
        });
        for s in &trace.samples {
            let t = time_of(s.step);
            // The load's sphere (not against the surface it rests on; a team's load with its
            // first member's cable only).
            let judge_load = !trace.load_judged_elsewhere;
            if judge_load && !s.resting && (near_load || -s.load_ned.z < reach) {
                if let Some((o, d)) = self.world.nearest_obstacle(s.load_ned)
                    && d < r_load
                {
                    hits.push((
                        holder,
                        Part::Load,
                        ContactWith::Obstacle(o),
                        t,
                        r_load - d,
                        s.load_ned,
                    ));
                }
                if -s.load_ned.z < r_load - ROUND_OFF_M {
                    let depth = r_load + s.load_ned.z;
                    hits.push((
                        holder,
                        Part::Load,
                        ContactWith::Ground,
                        t,
                        depth,
                        s.load_ned,
                    ));
                }
            }
            if judge_load && near_mover {
                for m in 0..self.world.moving().len() {
                    let d = self.world.distance_to_mover_at(m, s.load_ned, t);
                    if d < r_load {
                        hits.push((
                            holder,
                            Part::Load,
                            ContactWith::Mover(m),
                            t,
                            r_load - d,
                            s.load_ned,
                        ));
                    }
                }
            }
            // The other UAVs' spheres against the load and the cable.
            for (other, path) in paths.iter().enumerate() {
                if other == holder {
                    continue;
                }
                let x = path.at(s.step as usize);
                let d_load = x.distance(s.load_ned);
                let allowed = self.radius_m + r_load;
                if judge_load && d_load < allowed {
                    hits.push((
                        holder,
                        Part::Load,
                        ContactWith::Uav(other),
                        t,
                        allowed - d_load,
                        s.load_ned,
                    ));
                }
                let (d_cable, at) = segment_distance(s.holder_ned, s.load_ned, x);
                let allowed = self.radius_m + CABLE_RADIUS_M;
                if d_cable < allowed {
                    hits.push((
                        holder,
                        Part::Cable,
                        ContactWith::Uav(other),
                        t,
                        allowed - d_cable,
                        at,
                    ));
                }
            }
            // The cable's thread, from just below the holder's sphere to the load's.
            if near_cable || near_mover {
                self.cable_hits(
                    holder,
                    s.holder_ned,
                    s.load_ned,
                    r_load,
                    t,
                    near_mover,
                    hits,
                );
            }
        }
    }

    /// The cable's sampled points between the holder's sphere and the load's sphere.
    #[allow(clippy::too_many_arguments)]
    fn cable_hits(
        &self,
        holder: usize,
        from_ned: DVec3,
        to_ned: DVec3,
        r_load: f64,
        t: f64,
        movers: bool,
        hits: &mut Vec<Hit>,
    ) {
        let length = from_ned.distance(to_ned);
        let bare = length - self.radius_m - r_load;
        if bare <= 0.0 {
            return;
        }
        let dir = (to_ned - from_ned) / length;
        let count = (bare / CABLE_SAMPLE_M).ceil() as usize;
        // The deepest point of each thing touched at this step.
        let mut deepest: Vec<(ContactWith, f64, DVec3)> = Vec::new();
        for q in 0..=count {
            let along = self.radius_m + bare * q as f64 / count as f64;
            let p = from_ned + dir * along;
            let mut touch = |with: ContactWith, d: f64| {
                if d < CABLE_RADIUS_M {
                    let depth = CABLE_RADIUS_M - d;
                    match deepest.iter_mut().find(|(w, _, _)| *w == with) {
                        Some(e) if depth > e.1 => *e = (with, depth, p),
                        Some(_) => {}
                        None => deepest.push((with, depth, p)),
                    }
                }
            };
            if let Some((o, d)) = self.world.nearest_obstacle(p) {
                touch(ContactWith::Obstacle(o), d);
            }
            touch(ContactWith::Ground, -p.z);
            if movers {
                for m in 0..self.world.moving().len() {
                    touch(
                        ContactWith::Mover(m),
                        self.world.distance_to_mover_at(m, p, t),
                    );
                }
            }
        }
        for (with, depth, at) in deepest {
            hits.push((holder, Part::Cable, with, t, depth, at));
        }
    }
}

/// The cable between the holder's sphere (radius `r_uav`) and the load's (`r_load`): its two
/// ends, NED [m] (the load's centre twice when the spheres overlap).
fn bare_cable(holder_ned: DVec3, load_ned: DVec3, r_uav: f64, r_load: f64) -> (DVec3, DVec3) {
    let length = holder_ned.distance(load_ned);
    if length <= r_uav + r_load {
        return (load_ned, load_ned);
    }
    let dir = (load_ned - holder_ned) / length;
    (holder_ned + dir * r_uav, load_ned - dir * r_load)
}

/// Distance from `p` to the segment `a`–`b`, and the segment's nearest point.
fn segment_distance(a: DVec3, b: DVec3, p: DVec3) -> (f64, DVec3) {
    let ab = b - a;
    let s = ((p - a).dot(ab) / ab.length_squared().max(1e-300)).clamp(0.0, 1.0);
    let q = a + ab * s;
    (p.distance(q), q)
}
