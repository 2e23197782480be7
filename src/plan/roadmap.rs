//! The roadmap the safe-interval planner ([`super::sipp`]) searches: fixed vertices (the
//! start, the approach point, a space-only path's corners, forced chains before and after),
//! seeded uniform samples, each free vertex joined to its nearest neighbours, every edge's
//! static check done lazily (only for edges the search tries) and remembered.

use std::collections::BTreeSet;

use glam::DVec3;
use rand_chacha::ChaCha8Rng;

use super::Problem;

/// Neighbours each free vertex is joined to (the k nearest; the union is kept, so a vertex
/// may have more).
pub(crate) const NEIGHBOURS: usize = 10;

/// Sample draws per requested roadmap node before giving up on filling it (samples inside
/// obstacles are dropped).
const DRAWS_PER_NODE: usize = 8;

/// A directed graph over points; an edge's static check is lazy and shared by both
/// directions.
#[derive(Debug)]
pub(crate) struct Roadmap {
    /// Vertex positions, NED [m].
    pub points: Vec<DVec3>,
    /// Per vertex: `(neighbour, edge index)` it may be left for.
    pub out: Vec<Vec<(u32, u32)>>,
    /// Per edge: its ends, and whether the static world leaves it free (`None`: not checked).
    edges: Vec<(u32, u32, Option<bool>)>,
    /// Samples drawn.
    pub draws: usize,
}

/// Where the fixed vertices of a query are in a [`Roadmap`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Layout {
    /// Index of the approach point.
    pub approach: u32,
    /// Index of the last vertex (the search target).
    pub target: u32,
}

impl Roadmap {
    /// A roadmap for `problem`: `head` (points flown in order before the start, forced),
    /// the start, the approach point, `tail` (points flown in order after the approach point,
    /// forced), the interior corners of `seed` (a free path start .. approach point, its
    /// edges known free), and up to `samples` free uniform samples. The free vertices (start,
    /// approach point, corners, samples) are joined to their [`NEIGHBOURS`] nearest; the
    /// approach point is left only along the tail, and every free vertex may try the straight
    /// line to it.
    pub fn build(
        problem: &Problem<'_>,
        head: &[DVec3],
        tail: &[DVec3],
        seed: &[DVec3],
        samples: usize,
        rng: &mut ChaCha8Rng,
    ) -> (Roadmap, Layout) {
        let mut points: Vec<DVec3> = head.to_vec();
        let start = points.len() as u32;
        points.push(problem.start_ned);
        let approach = points.len() as u32;
        points.push(problem.approach_ned);
        points.extend_from_slice(tail);
        let target = points.len() as u32 - 1;
        let first_free_extra = points.len();
        let corners = seed.len().saturating_sub(2);
        points.extend(seed.iter().skip(1).take(corners));
        let mut draws = 0;
        let bounds = problem.world.bounds();
        let mut kept = 0;
        while kept < samples && draws < samples * DRAWS_PER_NODE {
            draws += 1;
            let q = bounds.sample(rng);
            if problem.point_free(q) {
                points.push(q);
                kept += 1;
            }
        }
        let mut map = Roadmap {
            out: vec![Vec::new(); points.len()],
            points,
            edges: Vec::new(),
            draws,
        };
        // Forced chains: head .. start, fixed by the caller and checked where it was made (a
        // carrier's climb is the vertical it came down; a relay's move out is checked with its
        // handover geometry), so taken as free in space; approach .. tail checked as any edge.
        for i in 0..start {
            map.add_directed(i, i + 1, Some(true));
        }
        for i in approach..target {
            map.add_directed(i, i + 1, None);
        }
        // The seed path's edges are known free.
        let mut seed_ids: Vec<u32> = vec![start];
        seed_ids.extend((0..corners).map(|j| (first_free_extra + j) as u32));
        seed_ids.push(approach);
        let mut pairs: BTreeSet<(u32, u32)> = BTreeSet::new();
        for w in seed_ids.windows(2) {
            if w[0] != w[1] && map.points[w[0] as usize] != map.points[w[1] as usize] {
                pairs.insert((w[0].min(w[1]), w[0].max(w[1])));
            }
        }
        let seed_pairs = pairs.clone();
        let free: Vec<u32> = [start, approach]
            .into_iter()
            .chain((first_free_extra..map.points.len()).map(|i| i as u32))
            .collect();
        let mut near: Vec<(f64, u32)> = Vec::with_capacity(free.len());
        for &a in &free {
            near.clear();
            let pa = map.points[a as usize];
            near.extend(
                free.iter()
                    .filter(|&&b| b != a)
                    .map(|&b| (pa.distance_squared(map.points[b as usize]), b)),
            );
            // The NEIGHBOURS nearest, ties to the lower index: the same roadmap on every run
            // (a strict total order, so the set is unique; selected, not sorted: the pairs
            // go into an ordered set).
            let order = |x: &(f64, u32), y: &(f64, u32)| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1));
            if near.len() > NEIGHBOURS {
                near.select_nth_unstable_by(NEIGHBOURS, order);
                near.truncate(NEIGHBOURS);
            }
            for &(d2, b) in &near {
                if d2 > 0.0 {
                    pairs.insert((a.min(b), a.max(b)));
                }
            }
        }
        // Every vertex may also try the straight line to the approach point (checked only if
        // the search tries it), as the trees' planners try to reach their goal.
        for &a in &free {
            if a != approach && map.points[a as usize] != map.points[approach as usize] {
                pairs.insert((a.min(approach), a.max(approach)));
            }
        }
        for (a, b) in pairs {
            let known = seed_pairs.contains(&(a, b)).then_some(true);
            let e = map.edges.len() as u32;
            map.edges.push((a, b, known));
            if a != approach {
                map.out[a as usize].push((b, e));
            }
            if b != approach {
                map.out[b as usize].push((a, e));
            }
        }
        (map, Layout { approach, target })
    }

    fn add_directed(&mut self, a: u32, b: u32, known: Option<bool>) {
        let e = self.edges.len() as u32;
        self.edges.push((a, b, known));
        self.out[a as usize].push((b, e));
    }

    /// Whether edge `e` is free of the static world (checked once, then remembered).
    pub fn edge_free(&mut self, problem: &Problem<'_>, e: u32) -> bool {
        let (a, b, known) = self.edges[e as usize];
        if let Some(free) = known {
            return free;
        }
        let free = problem.edge_free(self.points[a as usize], self.points[b as usize]);
        self.edges[e as usize].2 = Some(free);
        free
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Every edge, for drawing.
    pub fn edge_lines(&self) -> Vec<(DVec3, DVec3)> {
        self.edges
            .iter()
            .filter(|e| e.2 != Some(false))
            .map(|&(a, b, _)| (self.points[a as usize], self.points[b as usize]))
            .collect()
    }
}
