//! Safe-interval path planning (Phillips & Likhachev, ICRA 2011) on a 3D roadmap, against the
//! space-time query ([`SpaceTime`]): the path and its timing planned together.
//!
//! States are (roadmap vertex, arrival time). Every edge is flown rest to rest with the
//! report's septic law in the time the caller's `segment_time` gives it (the same law and
//! timing the UAV then flies), so an edge stays on its straight segment and its timed check
//! is exact up to [`SpaceTime`]'s conservative chords. A UAV may wait at a vertex (a
//! zero-velocity edge) for as long as the vertex stays free; from a state, each neighbour is
//! tried at the earliest departure whose wait and flight are free (waits in steps of
//! [`WAIT_STEP_S`] up to `planner.max_wait_s`, the first free one refined by bisection to
//! [`WAIT_RESOLUTION_S`]), and once more at the earliest arrival after the neighbour has
//! been occupied again (its next safe interval). An arrival at a vertex is dropped when an
//! earlier one could have waited there until it (the safe-interval dominance, tested with the
//! query itself rather than precomputed intervals). A* on arrival time, with the straight
//! line's flight time to the approach point plus the forced tail as the heuristic
//! (admissible when `segment_time` is subadditive, as the septic time at a mean speed and the
//! limits is).
//!
//! Deterministic: the roadmap comes from the seeded RNG, ties in the open list break by
//! insertion order, and the search is capped at `planner.max_iterations` expansions.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use glam::DVec3;

use super::Problem;
use super::roadmap::{Layout, Roadmap};
use crate::spacetime::SpaceTime;
use crate::trajectory::Trajectory;
use crate::trajectory::septic::Hold;

/// Coarse step of the departure search at a vertex [s].
pub const WAIT_STEP_S: f64 = 0.25;

/// Resolution of the earliest departure after the coarse step found one [s].
pub const WAIT_RESOLUTION_S: f64 = WAIT_STEP_S / 32.0;

/// Departures tried per edge and state: the earliest, and the first after the edge was
/// blocked again.
const SUCCESSORS_PER_EDGE: usize = 2;

/// The time side of a search: `None` plans in space only (cost = length, no waits).
pub(crate) struct Timing<'a> {
    /// Movers and other UAVs (static obstacles are the roadmap's).
    pub space: &'a SpaceTime<'a>,
    /// When the UAV leaves the first vertex at the earliest [s].
    pub depart_s: f64,
    /// The UAV's sphere [m].
    pub radius_m: f64,
    /// Flight time of a segment, rest to rest [s].
    pub segment_time: &'a dyn Fn(DVec3, DVec3) -> f64,
    /// Longest wait at one vertex in one go [s].
    pub max_wait_s: f64,
}

/// A search's result: vertices with the wait before and the flight time of each segment.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Found {
    pub path: Vec<DVec3>,
    pub waits_s: Vec<f64>,
    pub durations_s: Vec<f64>,
    pub expansions: usize,
}

#[derive(Debug, Clone, Copy)]
struct State {
    vertex: u32,
    arrive_s: f64,
    parent: u32,
    /// Wait at the parent before the flight here [s].
    wait_s: f64,
    /// Flight time from the parent [s].
    flight_s: f64,
}

const NO_PARENT: u32 = u32::MAX;

#[derive(Debug, Clone, Copy)]
struct Open {
    f: f64,
    seq: u64,
    state: u32,
}

impl PartialEq for Open {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Open {}
impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Open {
    /// Reversed (the heap is a max-heap): the smallest `f`, then the earliest pushed.
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .f
            .total_cmp(&self.f)
            .then_with(|| other.seq.cmp(&self.seq))
    }
}

/// One edge of the search, timed.
struct Flight {
    from: DVec3,
    to: DVec3,
    flight_s: f64,
}

impl Timing<'_> {
    fn stand_free(&self, p: DVec3, t0_s: f64, t1_s: f64) -> bool {
        self.space
            .segment_conflict(p, t0_s, p, t1_s, self.radius_m)
            .is_none()
    }

    /// No instant in `[from_s, from_s + max_wait_s]` at which `p` is free.
    fn never_free(&self, p: DVec3, from_s: f64) -> bool {
        self.space
            .earliest_free_s(p, from_s, 0.0, from_s + self.max_wait_s, self.radius_m)
            .is_none()
    }

    fn fly_free(&self, f: &Flight, depart_s: f64) -> bool {
        match Trajectory::septic(&[f.from, f.to], &[f.flight_s], depart_s) {
            Ok(t) => self
                .space
                .trajectory_conflict(&t, depart_s, self.radius_m)
                .is_none(),
            Err(_) => false,
        }
    }

    /// Departures from `f.from` (reached at `arrive_s`) along `f`: the earliest whose wait
    /// and flight are free, and the earliest whose arrival falls after the neighbour has been
    /// occupied again (its next safe interval; none if it stays free over the waits allowed),
    /// each within [`WAIT_RESOLUTION_S`] of the earliest free one on the coarse grid.
    fn departures(&self, f: &Flight, arrive_s: f64) -> Vec<f64> {
        let mut out = Vec::new();
        let last_depart_s = arrive_s + self.max_wait_s;
        // The wait at `f.from` is checked free over [arrive_s, stood_until].
        let mut stood_until = arrive_s;
        // A later successor must arrive after this (the neighbour occupied then).
        let mut arrive_after_s = f64::NEG_INFINITY;
        let mut lo: Option<f64> = None;
        let mut t = arrive_s;
        while t <= last_depart_s + 1e-12 {
            if t > stood_until {
                if !self.stand_free(f.from, stood_until, t) {
                    break;
                }
                stood_until = t;
            }
            if t + f.flight_s > arrive_after_s && self.fly_free(f, t) {
                let depart = match lo {
                    Some(lo) => self.earliest_between(f, lo, t),
                    None => t,
                };
                out.push(depart);
                if out.len() == SUCCESSORS_PER_EDGE {
                    break;
                }
                let arrival = depart + f.flight_s;
                let Some(c) = self.space.segment_conflict(
                    f.to,
                    arrival,
                    f.to,
                    last_depart_s + f.flight_s,
                    self.radius_m,
                ) else {
                    break;
                };
                // Skip to the first grid departure that arrives after the neighbour is
                // occupied; the bisection below it starts there.
                arrive_after_s = c.time_s;
                let skip = ((c.time_s - f.flight_s - arrive_s) / WAIT_STEP_S).ceil();
                let next = arrive_s + skip.max(0.0) * WAIT_STEP_S;
                lo = Some((c.time_s - f.flight_s).max(depart));
                t = if next > t { next } else { t + WAIT_STEP_S };
                continue;
            }
            if t == arrive_s && out.is_empty() && self.never_free(f.to, t + f.flight_s) {
                // A neighbour occupied at every instant it could be reached is not tried on.
                break;
            }
            lo = Some(t);
            t += WAIT_STEP_S;
        }
        out
    }

    /// The earliest departure in `(lo, hi]` whose flight is free, to [`WAIT_RESOLUTION_S`],
    /// given that `hi`'s is (every answer is checked; `lo` is taken as blocked).
    fn earliest_between(&self, f: &Flight, lo: f64, hi: f64) -> f64 {
        let (mut lo, mut hi) = (lo, hi);
        while hi - lo > WAIT_RESOLUTION_S {
            let mid = 0.5 * (lo + hi);
            if self.fly_free(f, mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        hi
    }
}

/// Searches `map` from vertex 0 (the forced head's first point, or the start) to
/// `layout.target`.
/// `None` when the expansion cap is reached or nothing reaches the target.
pub(crate) fn search(
    problem: &Problem<'_>,
    map: &mut Roadmap,
    layout: Layout,
    timing: Option<&Timing<'_>>,
    max_expansions: usize,
) -> Result<Found, usize> {
    let time_of = |a: DVec3, b: DVec3| match timing {
        Some(t) => (t.segment_time)(a, b),
        None => a.distance(b),
    };
    let target = layout.target as usize;
    // The forced tail's flight time, added to every vertex's heuristic before it.
    let tail_s: f64 = (layout.approach as usize..target)
        .map(|i| time_of(map.points[i], map.points[i + 1]))
        .sum();
    let approach_ned = map.points[layout.approach as usize];
    // Flight time still needed from each vertex: the straight line to the approach point and
    // the tail, or what is left of the tail.
    let mut heuristic: Vec<f64> = map
        .points
        .iter()
        .map(|&p| time_of(p, approach_ned) + tail_s)
        .collect();
    let mut left_s = 0.0;
    for i in (layout.approach as usize..target).rev() {
        left_s += time_of(map.points[i], map.points[i + 1]);
        heuristic[i] = left_s;
    }
    heuristic[target] = 0.0;
    let depart_s = timing.map_or(0.0, |t| t.depart_s);
    let mut states: Vec<State> = vec![State {
        vertex: 0,
        arrive_s: depart_s,
        parent: NO_PARENT,
        wait_s: 0.0,
        flight_s: 0.0,
    }];
    let mut open = BinaryHeap::new();
    let mut seq = 0_u64;
    open.push(Open {
        f: depart_s + heuristic[0],
        seq,
        state: 0,
    });
    let mut expanded: Vec<Vec<f64>> = vec![Vec::new(); map.len()];
    let mut expansions = 0;
    while let Some(Open { state, .. }) = open.pop() {
        let s = states[state as usize];
        let v = s.vertex as usize;
        let p = map.points[v];
        // Dominated: an earlier arrival here could have waited until this one.
        let dominated = expanded[v]
            .iter()
            .any(|&t| t <= s.arrive_s && timing.is_none_or(|tm| tm.stand_free(p, t, s.arrive_s)));
        if dominated {
            continue;
        }
        if v == target {
            return Ok(reconstruct(map, &states, state, expansions));
        }
        if expansions >= max_expansions {
            return Err(expansions);
        }
        expansions += 1;
        expanded[v].push(s.arrive_s);
        let out = map.out[v].clone();
        for (u, e) in out {
            if !map.edge_free(problem, e) {
                continue;
            }
            let q = map.points[u as usize];
            let flight_s = time_of(p, q);
            let departures = match timing {
                Some(tm) => tm.departures(
                    &Flight {
                        from: p,
                        to: q,
                        flight_s,
                    },
                    s.arrive_s,
                ),
                None => vec![s.arrive_s],
            };
            for depart in departures {
                let arrive_s = depart + flight_s;
                states.push(State {
                    vertex: u,
                    arrive_s,
                    parent: state,
                    wait_s: depart - s.arrive_s,
                    flight_s,
                });
                seq += 1;
                open.push(Open {
                    f: arrive_s + heuristic[u as usize],
                    seq,
                    state: states.len() as u32 - 1,
                });
            }
        }
    }
    Err(expansions)
}

fn reconstruct(map: &Roadmap, states: &[State], last: u32, expansions: usize) -> Found {
    let mut chain = Vec::new();
    let mut i = last;
    while i != NO_PARENT {
        chain.push(states[i as usize]);
        i = states[i as usize].parent;
    }
    chain.reverse();
    let path = chain
        .iter()
        .map(|s| map.points[s.vertex as usize])
        .collect();
    let waits_s = chain.iter().skip(1).map(|s| s.wait_s).collect();
    let durations_s = chain.iter().skip(1).map(|s| s.flight_s).collect();
    Found {
        path,
        waits_s,
        durations_s,
        expansions,
    }
}

/// The holds of a timed path: the wait at waypoint `i` before segment `i`.
pub(crate) fn holds(waits_s: &[f64]) -> Vec<Hold> {
    waits_s
        .iter()
        .enumerate()
        .filter(|(_, w)| **w > 0.0)
        .map(|(i, &w)| Hold {
            at_waypoint: i,
            duration_s: w,
        })
        .collect()
}
