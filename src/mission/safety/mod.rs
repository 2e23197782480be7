//! Safety monitor: every contact of a UAV with an obstacle, a moving obstacle, the ground,
//! another UAV or the edge of the bounds, at physics-step resolution.
//!
//! The referee checks the mission once per tick, but a contact can be shorter than a tick (a
//! 50 ms tick is about 15 cm of flight at the paper's speeds). So each UAV reports the position
//! after every physics step of its tick ([`super::uav::UavTickReport::path_ned`]) and the
//! monitor tests each of them. Most ticks need no per-step work: with `d` the distance at the
//! tick's end and `e` the largest distance of any of the tick's positions from the end
//! position, nothing can be closer than `d − e` during the tick, and the per-step test runs
//! only when `d − e` is below the contact distance (movers add their own motion bound, a pair
//! of UAVs both excursions).
//!
//! A contact is an *episode*: from the first physics step in contact to the last, with its
//! deepest penetration. What counts as a contact:
//! * an obstacle: the UAV's sphere (`sim.uav_radius_m`) overlaps it (named after it; where two
//!   obstacles are within reach, the nearer one);
//! * the ground: the sphere dips below altitude 0;
//! * the bounds: the UAV's centre leaves the bounds box (the box centres must stay in) by more
//!   than [`BOUNDS_TOLERANCE_M`];
//! * another UAV: the two spheres overlap; for a mid-air giver and receiver while both are in
//!   the handover zone, their centres come closer than `handover.min_separation_m` (they are
//!   meant to be within the transfer distance of each other there).

use std::collections::BTreeMap;

use glam::DVec3;
use serde::Serialize;

use crate::frames::ned_to_enu;
use crate::mission::vehicle::SlingTrace;
use crate::world::World;

mod sling;
pub use sling::Part;

/// How far a UAV's centre may stray outside the bounds before it has left them [m]. The
/// report's homes lie on the edge of its box (`[0, 0, 0.5]` on the x = 0 and y = 0 faces), and
/// a UAV holding such a point wanders around it by millimetres; a UAV that leaves the box goes
/// much further.
pub const BOUNDS_TOLERANCE_M: f64 = 0.05;

/// What a UAV touched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum ContactWith {
    /// Static obstacle, index in `World::obstacles`.
    Obstacle(usize),
    /// Moving obstacle, index in `World::moving`.
    Mover(usize),
    /// The ground (altitude 0).
    Ground,
    /// The edge of the bounds box.
    Bounds,
    /// Another UAV, by index (always the higher index of the pair).
    Uav(usize),
}

/// One contact episode, for the summary (positions ENU, like the scenario files).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContactSummary {
    /// The UAV (for a pair of UAVs, the one first in relay order).
    pub uav: String,
    /// `obstacle`, `moving-obstacle`, `ground`, `bounds` or `uav`.
    pub kind: &'static str,
    /// What it touched: the obstacle's or the other UAV's name, `ground` or `bounds`.
    pub with: String,
    /// First physics step in contact [s].
    pub start_s: f64,
    /// Last physics step in contact [s].
    pub end_s: f64,
    /// `end_s − start_s` plus one physics step [s].
    pub duration_s: f64,
    /// Deepest penetration: how far inside the contact distance the UAV came (sphere into an
    /// obstacle or the ground, centre outside the bounds, spheres or centres closer than
    /// allowed) [m].
    pub max_depth_m: f64,
    /// Where the UAV's centre (its load's, a point of its cable) was at the deepest point,
    /// ENU [m].
    pub at_enu: [f64; 3],
    /// `payload` or `cable` when the UAV's hooked load or its cable touched (absent for the
    /// UAV itself).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub body: Option<&'static str>,
}

#[derive(Debug, Clone)]
struct Episode {
    start_s: f64,
    end_s: f64,
    max_depth_m: f64,
    at_ned: DVec3,
    seen_tick: u64,
}

/// A pair of UAVs that meet on purpose: a mid-air giver and receiver near their point.
#[derive(Debug, Clone, Copy)]
struct MeetingPair {
    giver: usize,
    receiver: usize,
    point_ned: DVec3,
    zone_radius_m: f64,
}

/// One UAV's motion over a tick, as the monitor sees it.
#[derive(Debug, Clone, Copy)]
pub struct TickPath<'a> {
    /// Position at the end of the previous tick, NED [m].
    pub start_ned: DVec3,
    /// Positions after each physics step, NED [m]; empty if the UAV stood at `start_ned`.
    pub steps_ned: &'a [DVec3],
}

impl TickPath<'_> {
    fn end(&self) -> DVec3 {
        self.steps_ned.last().copied().unwrap_or(self.start_ned)
    }

    /// Position after physics step `j` (1-based; 0 is the start).
    fn at(&self, j: usize) -> DVec3 {
        if j == 0 || self.steps_ned.is_empty() {
            self.start_ned
        } else {
            self.steps_ned[(j - 1).min(self.steps_ned.len() - 1)]
        }
    }

    /// Largest distance of any position of the tick from the end position [m].
    fn excursion(&self) -> f64 {
        let end = self.end();
        self.steps_ned
            .iter()
            .fold(self.start_ned.distance(end), |m, p| m.max(p.distance(end)))
    }
}

/// The safety monitor.
#[derive(Debug, Clone)]
pub struct SafetyMonitor {
    names: Vec<String>,
    world: World,
    radius_m: f64,
    meeting_min_separation_m: f64,
    meeting_pairs: Vec<MeetingPair>,
    steps_per_tick: usize,
    dt_s: f64,
    open: BTreeMap<(usize, Part, ContactWith), Episode>,
    closed: Vec<((usize, Part, ContactWith), Episode)>,
    min_separation_m: Option<f64>,
}

impl SafetyMonitor {
    /// A monitor for UAVs `names` of radius `radius_m` in `world`, checked every `dt_s` over
    /// `steps_per_tick` steps a tick. `meeting` lists, for each mid-air handover, the giver's
    /// and the receiver's index, the handover point (NED) and the zone radius; the pair
    /// meeting there may come as close as `meeting_min_separation_m`.
    pub fn new(
        names: Vec<String>,
        world: World,
        radius_m: f64,
        dt_s: f64,
        steps_per_tick: usize,
        meeting: &[(usize, usize, DVec3, f64)],
        meeting_min_separation_m: f64,
    ) -> SafetyMonitor {
        SafetyMonitor {
            names,
            world,
            radius_m,
            meeting_min_separation_m,
            meeting_pairs: meeting
                .iter()
                .map(|&(giver, receiver, point_ned, zone_radius_m)| MeetingPair {
                    giver,
                    receiver,
                    point_ned,
                    zone_radius_m,
                })
                .collect(),
            steps_per_tick: steps_per_tick.max(1),
            dt_s,
            open: BTreeMap::new(),
            closed: Vec::new(),
            min_separation_m: None,
        }
    }

    /// Checks tick `k`, which ended at `t_end_s`, given every UAV's path over it (by index).
    pub fn check_tick(&mut self, k: u64, t_end_s: f64, paths: &[TickPath<'_>]) {
        self.check_tick_with_sling(k, t_end_s, paths, &[]);
    }

    /// [`SafetyMonitor::check_tick`], and each hooked load and its cable over the tick
    /// ([`sling`]; `slings`: the one-cable sling's trace, and a team's, one per member).
    pub fn check_tick_with_sling(
        &mut self,
        k: u64,
        t_end_s: f64,
        paths: &[TickPath<'_>],
        slings: &[SlingTrace],
    ) {
        let n = self.steps_per_tick;
        let time_of = |j: usize| t_end_s - (n - j) as f64 * self.dt_s;
        let r = self.radius_m;
        let mut hits: Vec<(usize, ContactWith, f64, f64, DVec3)> = Vec::new();
        for (i, path) in paths.iter().enumerate() {
            let end = path.end();
            let e = path.excursion();
            let steps = || (1..=n).map(|j| (j, path.at(j)));
            // Static obstacles.
            if let Some((_, d)) = self.world.nearest_obstacle(end)
                && d - e < r
            {
                for (j, p) in steps() {
                    if let Some((o, d)) = self.world.nearest_obstacle(p)
                        && d < r
                    {
                        hits.push((i, ContactWith::Obstacle(o), time_of(j), r - d, p));
                    }
                }
            }
            // The ground and the bounds: the extremes of the tick's positions.
            let b = self.world.bounds();
            if -end.z - e < r || !inside_by(b.min_ned, b.max_ned, end, e - BOUNDS_TOLERANCE_M) {
                for (j, p) in steps() {
                    if -p.z < r {
                        hits.push((i, ContactWith::Ground, time_of(j), r + p.z, p));
                    }
                    let outside = outside_distance(b.min_ned, b.max_ned, p);
                    if outside > BOUNDS_TOLERANCE_M {
                        let depth = outside - BOUNDS_TOLERANCE_M;
                        hits.push((i, ContactWith::Bounds, time_of(j), depth, p));
                    }
                }
            }
            // Moving obstacles.
            let tick_s = n as f64 * self.dt_s;
            for (m, mover) in self.world.moving().iter().enumerate() {
                let d = self.world.distance_to_mover_at(m, end, t_end_s);
                if d - e - mover.motion.max_speed_m_s() * tick_s < r {
                    for (j, p) in steps() {
                        let d = self.world.distance_to_mover_at(m, p, time_of(j));
                        if d < r {
                            hits.push((i, ContactWith::Mover(m), time_of(j), r - d, p));
                        }
                    }
                }
            }
        }
        // Pairs of UAVs.
        for a in 0..paths.len() {
            for b in a + 1..paths.len() {
                let (pa, pb) = (&paths[a], &paths[b]);
                let d_end = pa.end().distance(pb.end());
                let bound = d_end - pa.excursion() - pb.excursion();
                let widest = self
                    .min_separation_m
                    .map_or(f64::INFINITY, |m| m.max(2.0 * r));
                if bound >= widest {
                    continue;
                }
                for j in 0..=n {
                    let (xa, xb) = (pa.at(j), pb.at(j));
                    let d = xa.distance(xb);
                    self.min_separation_m = Some(self.min_separation_m.map_or(d, |m| m.min(d)));
                    let allowed = if self.meeting(a, b, xa, xb) {
                        self.meeting_min_separation_m
                    } else {
                        2.0 * r
                    };
                    if j > 0 && d < allowed {
                        hits.push((a, ContactWith::Uav(b), time_of(j), allowed - d, xa));
                    }
                }
            }
        }
        let mut all: Vec<(usize, Part, ContactWith, f64, f64, DVec3)> = hits
            .into_iter()
            .map(|(u, w, t, d, at)| (u, Part::Uav, w, t, d, at))
            .collect();
        for trace in slings {
            self.sling_hits(t_end_s, paths, trace, &mut all);
        }
        self.record(k, all.into_iter());
    }

    /// Opens or extends the episodes of `hits` (`(uav, part, with, time, depth, at)`) seen
    /// at tick `k`, and closes those not seen.
    fn record(
        &mut self,
        k: u64,
        hits: impl Iterator<Item = (usize, Part, ContactWith, f64, f64, DVec3)>,
    ) {
        for (uav, part, with, t, depth, at) in hits {
            let e = self.open.entry((uav, part, with)).or_insert(Episode {
                start_s: t,
                end_s: t,
                max_depth_m: depth,
                at_ned: at,
                seen_tick: k,
            });
            e.end_s = e.end_s.max(t);
            e.seen_tick = k;
            if depth > e.max_depth_m {
                e.max_depth_m = depth;
                e.at_ned = at;
            }
        }
        let ended: Vec<(usize, Part, ContactWith)> = self
            .open
            .iter()
            .filter(|(_, e)| e.seen_tick != k)
            .map(|(key, _)| *key)
            .collect();
        for key in ended {
            if let Some(e) = self.open.remove(&key) {
                self.closed.push((key, e));
            }
        }
    }

    fn meeting(&self, a: usize, b: usize, xa: DVec3, xb: DVec3) -> bool {
        self.meeting_pairs.iter().any(|m| {
            ((m.giver, m.receiver) == (a, b) || (m.giver, m.receiver) == (b, a))
                && xa.distance(m.point_ned) <= m.zone_radius_m
                && xb.distance(m.point_ned) <= m.zone_radius_m
        })
    }

    /// Smallest distance between two UAV centres so far, on the pads or in the air [m]
    /// (exact at physics-step resolution whenever it could be the smallest).
    pub fn min_separation_m(&self) -> Option<f64> {
        self.min_separation_m
    }

    /// True if any contact has happened.
    pub fn any_contact(&self) -> bool {
        !self.open.is_empty() || !self.closed.is_empty()
    }

    /// Every contact so far (closed and still open), in order of their start.
    pub fn contacts(&self) -> Vec<ContactSummary> {
        let mut all: Vec<(&(usize, Part, ContactWith), &Episode)> = self
            .closed
            .iter()
            .map(|(k, e)| (k, e))
            .chain(self.open.iter())
            .collect();
        all.sort_by(|x, y| {
            x.1.start_s
                .total_cmp(&y.1.start_s)
                .then_with(|| x.0.cmp(y.0))
        });
        all.into_iter()
            .map(|(&(uav, part, with), e)| {
                let (kind, name) = self.describe(with);
                let at = ned_to_enu(e.at_ned);
                ContactSummary {
                    uav: self.names[uav].clone(),
                    kind,
                    with: name,
                    start_s: e.start_s,
                    end_s: e.end_s,
                    duration_s: e.end_s - e.start_s + self.dt_s,
                    max_depth_m: e.max_depth_m,
                    at_enu: [at.x, at.y, at.z],
                    body: match part {
                        Part::Uav => None,
                        Part::Load => Some("payload"),
                        Part::Cable => Some("cable"),
                    },
                }
            })
            .collect()
    }

    fn describe(&self, with: ContactWith) -> (&'static str, String) {
        match with {
            ContactWith::Obstacle(o) => ("obstacle", self.world.obstacles()[o].name.clone()),
            ContactWith::Mover(m) => ("moving-obstacle", self.world.moving()[m].name.clone()),
            ContactWith::Ground => ("ground", "ground".into()),
            ContactWith::Bounds => ("bounds", "bounds".into()),
            ContactWith::Uav(u) => ("uav", self.names[u].clone()),
        }
    }
}

/// One contact as a phrase: "uav1 touched block7 at t = 71.70 s (8.9 cm deep, for 1.45 s)".
pub fn describe_contact(c: &ContactSummary) -> String {
    let who = match c.body {
        Some(body) => format!("{}'s {body}", c.uav),
        None => c.uav.clone(),
    };
    let what = match c.kind {
        "obstacle" => format!("touched obstacle {}", c.with),
        "moving-obstacle" => format!("touched moving obstacle {}", c.with),
        "ground" => "touched the ground".to_string(),
        "bounds" => "left the bounds".to_string(),
        _ => format!("came too close to {}", c.with),
    };
    format!(
        "{who} {what} at t = {:.3} s ({:.1} cm deep, for {:.3} s)",
        c.start_s,
        c.max_depth_m * 100.0,
        c.duration_s
    )
}

/// True if every point within `margin` of `p` is inside the box.
fn inside_by(min: DVec3, max: DVec3, p: DVec3, margin: f64) -> bool {
    (p - min).min_element() > margin && (max - p).min_element() > margin
}

/// How far `p` lies outside the box (0 inside or on it) [m].
fn outside_distance(min: DVec3, max: DVec3, p: DVec3) -> f64 {
    let below = (min - p).max(DVec3::ZERO);
    let above = (p - max).max(DVec3::ZERO);
    (below + above).length()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{Bounds, Obstacle};

    fn world_with_block() -> World {
        // A 2 m cube centred 10 m up at (10, 10): its top is at altitude 11 m.
        let block = Obstacle::aabb(
            "block",
            DVec3::new(9.0, 9.0, -11.0),
            DVec3::new(11.0, 11.0, -9.0),
        );
        World::new(Bounds::default(), vec![block], Vec::new()).expect("world")
    }

    fn monitor(world: World) -> SafetyMonitor {
        SafetyMonitor::new(
            vec!["uav1".into(), "uav2".into()],
            world,
            0.2,
            0.001,
            50,
            &[],
            0.3,
        )
    }

    /// A straight path over one tick, from `a` to `b`, one point per physics step.
    fn line(a: DVec3, b: DVec3) -> Vec<DVec3> {
        (1..=50).map(|j| a.lerp(b, j as f64 / 50.0)).collect()
    }

    #[test]
    fn a_graze_between_two_tick_ends_is_seen_with_its_depth_and_duration() {
        let mut m = monitor(world_with_block());
        // Over the block's top, 11.25 m up at both tick ends (5 cm clear), dipping to 11.1 m
        // for 10 ms in the middle of the tick: 10 cm into the sphere's reach.
        let top = |alt: f64| DVec3::new(10.0, 10.0, -alt);
        let steps: Vec<DVec3> = (1..=50)
            .map(|j| top(if (20..30).contains(&j) { 11.1 } else { 11.25 }))
            .collect();
        let far = TickPath {
            start_ned: DVec3::new(1.0, 1.0, -5.0),
            steps_ned: &[],
        };
        let path = TickPath {
            start_ned: top(11.25),
            steps_ned: &steps,
        };
        m.check_tick(0, 0.05, &[path, far]);
        let c = m.contacts();
        assert_eq!(c.len(), 1, "{c:?}");
        assert_eq!(c[0].with, "block");
        assert!((c[0].max_depth_m - 0.1).abs() < 1e-9, "{c:?}");
        assert!((c[0].duration_s - 0.010).abs() < 1e-9, "{c:?}");
        assert!((c[0].start_s - 0.020).abs() < 1e-9, "{c:?}");
        // Both tick ends were clear: a tick-end check would have seen nothing.
        assert!(m.world.nearest_obstacle(top(11.25)).expect("block").1 > 0.2);
    }

    #[test]
    fn two_uavs_crossing_mid_tick_touch_and_the_separation_is_their_closest() {
        let mut m = monitor(World::new(Bounds::default(), vec![], vec![]).expect("world"));
        // They cross at the tick's midpoint, 0.1 m apart vertically.
        let a = line(DVec3::new(5.0, 4.0, -5.0), DVec3::new(5.0, 6.0, -5.0));
        let b = line(DVec3::new(4.0, 5.0, -5.1), DVec3::new(6.0, 5.0, -5.1));
        m.check_tick(
            0,
            0.05,
            &[
                TickPath {
                    start_ned: DVec3::new(5.0, 4.0, -5.0),
                    steps_ned: &a,
                },
                TickPath {
                    start_ned: DVec3::new(4.0, 5.0, -5.1),
                    steps_ned: &b,
                },
            ],
        );
        let c = m.contacts();
        assert_eq!(c.len(), 1, "{c:?}");
        assert_eq!((c[0].uav.as_str(), c[0].with.as_str()), ("uav1", "uav2"));
        assert!((c[0].max_depth_m - 0.3).abs() < 1e-9, "{c:?}");
        assert!((m.min_separation_m().expect("pair") - 0.1).abs() < 1e-9);
    }

    #[test]
    fn an_episode_spans_ticks_and_ends_when_contact_ends() {
        let mut m = monitor(World::new(Bounds::default(), vec![], vec![]).expect("world"));
        let low = DVec3::new(5.0, 5.0, -0.15);
        let high = DVec3::new(5.0, 5.0, -1.0);
        let far = TickPath {
            start_ned: DVec3::new(15.0, 15.0, -5.0),
            steps_ned: &[],
        };
        for k in 0..3 {
            let p = TickPath {
                start_ned: low,
                steps_ned: &[],
            };
            m.check_tick(k, 0.05 * (k + 1) as f64, &[p, far]);
        }
        let p = TickPath {
            start_ned: high,
            steps_ned: &[],
        };
        m.check_tick(3, 0.2, &[p, far]);
        let c = m.contacts();
        assert_eq!(c.len(), 1, "{c:?}");
        assert_eq!(c[0].kind, "ground");
        assert!((c[0].start_s - 0.001).abs() < 1e-9 && (c[0].end_s - 0.15).abs() < 1e-9);
        assert!((c[0].max_depth_m - 0.05).abs() < 1e-9);
    }

    #[test]
    fn leaving_the_bounds_is_a_contact_and_the_boundary_itself_is_not() {
        let mut m = monitor(World::new(Bounds::default(), vec![], vec![]).expect("world"));
        let on_edge = TickPath {
            start_ned: DVec3::new(0.0, 0.0, -0.5),
            steps_ned: &[],
        };
        let far = TickPath {
            start_ned: DVec3::new(15.0, 15.0, -5.0),
            steps_ned: &[],
        };
        m.check_tick(0, 0.05, &[on_edge, far]);
        assert!(!m.any_contact());
        let wander = TickPath {
            start_ned: DVec3::new(-0.02, 0.0, -0.5),
            steps_ned: &[],
        };
        m.check_tick(1, 0.1, &[wander, far]);
        assert!(!m.any_contact(), "within the tolerance");
        let out = TickPath {
            start_ned: DVec3::new(-0.07, 0.0, -0.5),
            steps_ned: &[],
        };
        m.check_tick(2, 0.15, &[out, far]);
        let c = m.contacts();
        assert_eq!(c[0].kind, "bounds");
        assert!((c[0].max_depth_m - 0.02).abs() < 1e-12, "{c:?}");
    }

    #[test]
    fn a_mid_air_pair_in_the_zone_may_come_closer_than_touching_spheres() {
        let point = DVec3::new(10.0, 10.0, -10.0);
        let mut m = SafetyMonitor::new(
            vec!["uav1".into(), "uav2".into()],
            World::new(Bounds::default(), vec![], vec![]).expect("world"),
            0.2,
            0.001,
            50,
            &[(0, 1, point, 1.0)],
            0.3,
        );
        let at = |p: DVec3| TickPath {
            start_ned: p,
            steps_ned: &[],
        };
        // 0.35 m apart in the zone: allowed (spheres would overlap elsewhere).
        m.check_tick(0, 0.05, &[at(point), at(point + DVec3::X * 0.35)]);
        assert!(!m.any_contact());
        // 0.25 m: closer than the handover minimum.
        m.check_tick(1, 0.1, &[at(point), at(point + DVec3::X * 0.25)]);
        assert!(m.any_contact());
        // 0.35 m apart far from the zone: the spheres touch.
        let mut m2 = monitor(World::new(Bounds::default(), vec![], vec![]).expect("world"));
        let q = DVec3::new(3.0, 3.0, -3.0);
        m2.check_tick(0, 0.05, &[at(q), at(q + DVec3::X * 0.35)]);
        assert!(m2.any_contact());
    }
}
