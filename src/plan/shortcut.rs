//! Path shortcutting (seeded), in four steps; both ends stay where they are and every step
//! keeps the path collision-free and never makes it longer:
//!
//! 1. **vertex reduction**: from each kept vertex, jump to the farthest later vertex it sees
//!    (found by doubling the step, then bisecting: O(log n) edge checks per kept vertex);
//! 2. **random partial shortcuts** (Geraerts & Overmars 2007): `iterations` attempts to join
//!    two random points of the path, anywhere on its segments, by a straight piece;
//! 3. **corner cutting**: at every corner, the largest cut `v + t (a − v) → v + t (c − v)`
//!    (the same fraction `t` of both neighbouring segments, found by bisection) that is free
//!    replaces the corner; repeated over the path, this pulls it tight around the obstacles it
//!    bends at, the way a string pulled at both ends would lie (cuts that would gain less than
//!    [`MIN_CORNER_GAIN_M`] are not tried);
//! 4. vertex reduction again (cutting leaves vertices that now see past their neighbours).
//!
//! Why points on segments and not only vertices: an RRT path zig-zags by up to `delta`
//! around the straight line; joining two interior points of segments removes the corner
//! between them, which a vertex-to-vertex shortcut cannot do when the vertices themselves
//! do not see each other. New points lie on already-checked segments, so every kept piece
//! of the old path stays collision-free (a sub-segment of a free capsule is free).

use glam::DVec3;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Corner cutting stops at corners whose removal would gain less than this [m].
pub const MIN_CORNER_GAIN_M: f64 = 0.02;
/// Vertex subsequence: at most this many vertices are skipped by one jump.
const SUBSEQUENCE_WINDOW: usize = 64;
/// Rounds of corner cutting over the whole path (each round stops early once nothing changed).
const CORNER_ROUNDS: usize = 4;
/// Bisection steps for a corner's cut: the fraction is found to within 2^-steps.
const CORNER_BISECTIONS: usize = 4;

/// Shortens `path` (at least its two ends are kept) with vertex reduction, `iterations` random
/// partial shortcuts, corner cutting and a last vertex reduction; `edge_free(a, b)` decides
/// whether a straight piece may be used. Deterministic: the same path, RNG state and checker
/// give the same result.
pub fn shortcut_path(
    path: &[DVec3],
    iterations: usize,
    rng: &mut ChaCha8Rng,
    mut edge_free: impl FnMut(DVec3, DVec3) -> bool,
) -> Vec<DVec3> {
    let mut p = path.to_vec();
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    shortest_vertex_subsequence(&mut p, &mut edge_free);
    partial_shortcuts(&mut p, iterations, rng, &mut edge_free);
    cut_corners(&mut p, &mut edge_free);
    reduce_vertices(&mut p, &mut edge_free);
    p
}

/// The shortest path through a subsequence of the vertices (both ends kept), where a jump
/// from `p[i]` to a later `p[j]` needs a free straight piece and at most
/// [`SUBSEQUENCE_WINDOW`] vertices are skipped. Dynamic programming over the vertices in
/// order; for each vertex the candidate predecessors are checked cheapest first (their
/// length so far plus the jump), and the first free one is the best, so most jumps are
/// never checked: the step from `p[j - 1]` (a path segment, free) bounds the candidates.
fn shortest_vertex_subsequence(
    p: &mut Vec<DVec3>,
    edge_free: &mut impl FnMut(DVec3, DVec3) -> bool,
) {
    let n = p.len();
    if n < 3 {
        return;
    }
    let mut best = vec![0.0; n];
    let mut from = vec![0usize; n];
    let mut candidates: Vec<(f64, usize)> = Vec::with_capacity(SUBSEQUENCE_WINDOW);
    for j in 1..n {
        let via_previous = best[j - 1] + p[j - 1].distance(p[j]);
        best[j] = via_previous;
        from[j] = j - 1;
        candidates.clear();
        candidates.extend(
            (j.saturating_sub(SUBSEQUENCE_WINDOW + 1)..j - 1)
                .map(|i| (best[i] + p[i].distance(p[j]), i))
                .filter(|&(cost, _)| cost < via_previous),
        );
        candidates.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        if let Some(&(cost, i)) = candidates.iter().find(|&&(_, i)| edge_free(p[i], p[j])) {
            best[j] = cost;
            from[j] = i;
        }
    }
    let mut out = vec![p[n - 1]];
    let mut k = n - 1;
    while k > 0 {
        k = from[k];
        out.push(p[k]);
    }
    out.reverse();
    *p = out;
}

/// Greedy vertex reduction: from each kept vertex to the farthest later vertex it sees, found
/// by checking the last vertex, then steps of 2, 4, 8 … vertices until one is blocked, then
/// bisecting between the last free and the first blocked step.
fn reduce_vertices(p: &mut Vec<DVec3>, edge_free: &mut impl FnMut(DVec3, DVec3) -> bool) {
    let n = p.len();
    if n < 3 {
        return;
    }
    let mut out = Vec::with_capacity(n);
    out.push(p[0]);
    let mut i = 0;
    let last = n - 1;
    while i < last {
        let j = if i + 1 == last || edge_free(p[i], p[last]) {
            last
        } else {
            // p[i + 1] is always seen (a path segment); p[last] is not.
            let (mut seen, mut blocked) = (i + 1, last);
            let mut step = 2;
            while i + step < blocked {
                if edge_free(p[i], p[i + step]) {
                    seen = i + step;
                    step *= 2;
                } else {
                    blocked = i + step;
                }
            }
            while blocked - seen > 1 {
                let mid = seen + (blocked - seen) / 2;
                if edge_free(p[i], p[mid]) {
                    seen = mid;
                } else {
                    blocked = mid;
                }
            }
            seen
        };
        out.push(p[j]);
        i = j;
    }
    *p = out;
}

/// Random partial shortcuts between two points anywhere on the path.
fn partial_shortcuts(
    p: &mut Vec<DVec3>,
    iterations: usize,
    rng: &mut ChaCha8Rng,
    edge_free: &mut impl FnMut(DVec3, DVec3) -> bool,
) {
    let mut cumulative = Vec::with_capacity(p.len());
    for _ in 0..iterations {
        if p.len() < 3 {
            break;
        }
        cumulative.clear();
        cumulative.push(0.0);
        for w in p.windows(2) {
            let last = cumulative.last().copied().unwrap_or(0.0);
            cumulative.push(last + w[0].distance(w[1]));
        }
        let total = cumulative.last().copied().unwrap_or(0.0);
        let (mut s1, mut s2) = (rng.random::<f64>() * total, rng.random::<f64>() * total);
        if s1 > s2 {
            std::mem::swap(&mut s1, &mut s2);
        }
        let (i, a) = locate(p, &cumulative, s1);
        let (j, b) = locate(p, &cumulative, s2);
        // Same segment: nothing to gain; and only worth a collision check if it is shorter.
        if i >= j || a.distance(b) >= (s2 - s1) - 1e-9 {
            continue;
        }
        if !edge_free(a, b) {
            continue;
        }
        let mut next = Vec::with_capacity(p.len() + 2);
        next.extend_from_slice(&p[..=i]);
        next.push(a);
        next.push(b);
        next.extend_from_slice(&p[j + 1..]);
        next.dedup();
        *p = next;
    }
}

/// Corner cutting, [`CORNER_ROUNDS`] rounds over the path (fewer once a round changes nothing).
fn cut_corners(p: &mut Vec<DVec3>, edge_free: &mut impl FnMut(DVec3, DVec3) -> bool) {
    for _ in 0..CORNER_ROUNDS {
        if p.len() < 3 {
            return;
        }
        let mut out = Vec::with_capacity(2 * p.len());
        out.push(p[0]);
        let mut changed = false;
        for i in 1..p.len() - 1 {
            // `a` is the previous corner's second cut point (on the segment into `v`) or the
            // previous vertex: either way `a → v` is a piece of an already-checked segment.
            let a = out.last().copied().unwrap_or(p[0]);
            let (v, c) = (p[i], p[i + 1]);
            if a.distance(v) + v.distance(c) - a.distance(c) < MIN_CORNER_GAIN_M {
                out.push(v);
                continue;
            }
            if edge_free(a, c) {
                changed = true;
                continue;
            }
            let (mut free_t, mut blocked_t) = (0.0, 1.0);
            for _ in 0..CORNER_BISECTIONS {
                let t = 0.5 * (free_t + blocked_t);
                if edge_free(v.lerp(a, t), v.lerp(c, t)) {
                    free_t = t;
                } else {
                    blocked_t = t;
                }
            }
            if free_t > 0.0 {
                out.push(v.lerp(a, free_t));
                out.push(v.lerp(c, free_t));
                changed = true;
            } else {
                out.push(v);
            }
        }
        out.push(p[p.len() - 1]);
        out.dedup();
        *p = out;
        if !changed {
            return;
        }
    }
}

/// Segment index and point at arc length `s` along `p`.
fn locate(p: &[DVec3], cumulative: &[f64], s: f64) -> (usize, DVec3) {
    let segments = p.len() - 1;
    let i = cumulative[1..segments]
        .partition_point(|&c| c <= s)
        .min(segments - 1);
    let len = cumulative[i + 1] - cumulative[i];
    let f = if len > 0.0 {
        ((s - cumulative[i]) / len).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (i, p[i].lerp(p[i + 1], f))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::path_length;
    use rand::SeedableRng;

    #[test]
    fn shortcut_straightens_a_zigzag_in_free_space_and_keeps_the_ends() {
        let zigzag: Vec<DVec3> = (0..10)
            .map(|k| DVec3::new(k as f64 * 2.0, if k % 2 == 0 { 0.0 } else { 3.0 }, -5.0))
            .collect();
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let out = shortcut_path(&zigzag, 50, &mut rng, |_, _| true);
        assert_eq!(out, vec![zigzag[0], zigzag[9]]);
    }

    #[test]
    fn shortcut_never_uses_a_blocked_piece_and_never_lengthens() {
        // Block any piece crossing the plane x = 5 below y = 2.5 (a wall with a gap above).
        let blocked = |a: DVec3, b: DVec3| {
            if (a.x - 5.0) * (b.x - 5.0) >= 0.0 {
                return false;
            }
            let f = (5.0 - a.x) / (b.x - a.x);
            a.lerp(b, f).y < 2.5
        };
        let path = vec![
            DVec3::new(0.0, 0.0, -5.0),
            DVec3::new(2.0, 1.0, -5.0),
            DVec3::new(4.0, 4.0, -5.0),
            DVec3::new(6.0, 4.0, -5.0),
            DVec3::new(8.0, 1.0, -5.0),
            DVec3::new(10.0, 0.0, -5.0),
        ];
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let out = shortcut_path(&path, 200, &mut rng, |a, b| !blocked(a, b));
        assert_eq!(out.first(), path.first());
        assert_eq!(out.last(), path.last());
        assert!(path_length(&out) < path_length(&path));
        for w in out.windows(2) {
            assert!(!blocked(w[0], w[1]), "{} {}", w[0], w[1]);
        }
    }

    use crate::plan::{PlannerConfig, PlannerKind, plan};
    use crate::world::{Bounds, Obstacle, PaperMission, World};

    /// Raw (unshortened) RRT and RRT-Connect paths of the paper legs, start .. approach point.
    fn raw_paper_paths() -> Vec<Vec<DVec3>> {
        let world = World::paper_scene();
        let mut paths = Vec::new();
        for kind in [PlannerKind::Rrt, PlannerKind::RrtConnect] {
            let c = PlannerConfig {
                kind,
                shortcut: false,
                ..PlannerConfig::default()
            };
            for seed in 0..8u64 {
                for leg in PaperMission::default().legs() {
                    let mut rng = ChaCha8Rng::seed_from_u64(seed);
                    let p = plan(&c, &world, leg.start_ned, leg.goal_ned, &mut rng).expect("path");
                    let n = p.waypoints_ned.len();
                    paths.push(p.waypoints_ned[..n - 1].to_vec());
                }
            }
        }
        paths
    }

    fn assert_free(world: &World, path: &[DVec3], what: &str) {
        for w in path.windows(2) {
            assert!(
                world.is_segment_free(w[0], w[1], 0.4),
                "{what}: {} -> {} is blocked",
                w[0],
                w[1]
            );
        }
    }

    /// Every step on its own, and the whole pass, on the paper legs' raw paths: the ends stay,
    /// every piece is free by `World::is_segment_free`, and no step makes the path longer.
    #[test]
    fn every_step_keeps_the_ends_stays_free_and_never_lengthens_on_the_paper_legs() {
        let world = World::paper_scene();
        let mut free = |a: DVec3, b: DVec3| world.is_segment_free(a, b, 0.4);
        let (mut before, mut after) = (0.0, 0.0);
        for (k, raw) in raw_paper_paths().into_iter().enumerate() {
            let mut rng = ChaCha8Rng::seed_from_u64(k as u64);
            let mut p = raw.clone();
            let mut length = path_length(&p);
            for name in ["subsequence", "partial", "corners", "reduction"] {
                match name {
                    "subsequence" => shortest_vertex_subsequence(&mut p, &mut free),
                    "partial" => partial_shortcuts(&mut p, 20, &mut rng, &mut free),
                    "corners" => cut_corners(&mut p, &mut free),
                    _ => reduce_vertices(&mut p, &mut free),
                }
                assert_eq!(p.first(), raw.first(), "{name}");
                assert_eq!(p.last(), raw.last(), "{name}");
                assert_free(&world, &p, name);
                let l = path_length(&p);
                assert!(l <= length + 1e-9, "{name} lengthened {length} -> {l}");
                length = l;
            }
            let whole = shortcut_path(
                &raw,
                20,
                &mut ChaCha8Rng::seed_from_u64(k as u64),
                |a, b| world.is_segment_free(a, b, 0.4),
            );
            assert_eq!(whole, p, "shortcut_path is the four steps in order");
            before += path_length(&raw);
            after += path_length(&whole);
        }
        // The raw RRT paths are far from tight (about 40 % longer here).
        assert!(after < 0.8 * before, "{before} -> {after}");
    }

    #[test]
    fn the_same_path_and_seed_give_the_same_result() {
        let world = World::paper_scene();
        for raw in raw_paper_paths().iter().step_by(7) {
            let run = |seed| {
                shortcut_path(raw, 20, &mut ChaCha8Rng::seed_from_u64(seed), |a, b| {
                    world.is_segment_free(a, b, 0.4)
                })
            };
            assert_eq!(run(3), run(3));
        }
    }

    /// Around one tall box, from one side to the other: the shortest path bends at the box's
    /// vertical edges, grown by the clearance; the pass gets within 2 % of it from a detour.
    #[test]
    fn corner_cutting_pulls_a_detour_tight_around_a_box() {
        let bounds = Bounds {
            min_ned: DVec3::new(0.0, 0.0, -20.0),
            max_ned: DVec3::new(20.0, 20.0, 0.0),
        };
        let block = Obstacle::aabb(
            "block",
            DVec3::new(8.0, 6.0, -20.0),
            DVec3::new(12.0, 14.0, 0.0),
        );
        let world = World::new(bounds, vec![block], vec![]).expect("world");
        let (start, goal) = (DVec3::new(2.0, 10.0, -5.0), DVec3::new(18.0, 10.0, -5.0));
        // A wide detour round the +y side.
        let detour = vec![
            start,
            DVec3::new(4.0, 17.0, -5.0),
            DVec3::new(10.0, 19.0, -5.0),
            DVec3::new(16.0, 17.0, -5.0),
            goal,
        ];
        assert_free(&world, &detour, "detour");
        let out = shortcut_path(&detour, 20, &mut ChaCha8Rng::seed_from_u64(1), |a, b| {
            world.is_segment_free(a, b, 0.4)
        });
        assert_free(&world, &out, "shortened");
        // The shortest path: tangent from the start to the 0.4 m circle round the edge at
        // (8, 14), the arc, 4 m along y = 14.4, the same on the other side.
        let centre_distance = start.distance(DVec3::new(8.0, 14.0, -5.0));
        let tangent = (centre_distance * centre_distance - 0.16).sqrt();
        let arc = 0.4 * ((4.0f64).atan2(6.0) + (0.4 / centre_distance).asin());
        let optimum = 2.0 * (tangent + arc) + 4.0;
        let l = path_length(&out);
        assert!(
            l >= optimum - 1e-6,
            "{l} shorter than the optimum {optimum}?"
        );
        // From 24.1 m (the vertex subsequence) to about 1 % above the optimum (19.11 vs 18.92).
        assert!(l <= 1.02 * optimum, "{l} vs optimum {optimum}");
    }
}
