//! RRT* (Karaman & Frazzoli, IJRR 2011) with informed sampling (Gammell, Srinivasa & Barfoot,
//! IROS 2014), run for an iteration budget.
//!
//! Per iteration: sample (uniformly, or once a path exists, uniformly in the prolate
//! ellipsoid of points that could still shorten it), steer by `delta` from the nearest node,
//! choose the parent among the nodes within the rewiring radius that gives the cheapest
//! collision-free connection, then rewire those neighbours through the new node when that
//! is shorter. A node in the goal region with a free edge to the approach point is a goal
//! candidate; the answer is the candidate with the smallest cost to the approach point.
//!
//! The radius is `min(γ (ln n / n)^(1/3), r_max)` with `γ = 2 (1 + 1/3)^(1/3) (V / ζ₃)^(1/3)`
//! (`V` the bounds' volume, an upper bound of the free volume; `ζ₃` the unit ball's volume):
//! the asymptotic-optimality radius of the paper, capped at `r_max` (`delta` by default), and
//! of the nodes inside it only the `2e ln n` nearest are used (the paper's k-nearest variant).

use glam::DVec3;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::tree::{ROOT, Tree};
use super::{PlanError, Problem, RawPlan};
use crate::world::Bounds;

/// `k_RRT = 2e` of k-nearest RRT* (Karaman & Frazzoli 2011, > e (1 + 1/d)).
const K_RRT: f64 = 2.0 * std::f64::consts::E;

/// Runs for `star_iterations` (more until a first solution), or with `stop_at_m`, until the
/// path start → approach point → goal is at most that long [m]; never past `max_iterations`.
pub(crate) fn plan(
    problem: &Problem<'_>,
    rng: &mut ChaCha8Rng,
    stop_at_m: Option<f64>,
) -> Result<RawPlan, PlanError> {
    let config = problem.config;
    let bounds = problem.world.bounds();
    let start = problem.start_ned;
    let approach = problem.approach_ned;
    let mut tree = Tree::new(start, bounds, problem.grid_cell_m(), config.neighbours);
    let mut children: Vec<Vec<u32>> = vec![Vec::new()];
    let mut goal_candidates: Vec<u32> = Vec::new();
    if problem.in_goal_region(start) && problem.edge_free(start, approach) {
        goal_candidates.push(ROOT);
    }

    let volume = bounds.extent().x * bounds.extent().y * bounds.extent().z;
    let unit_ball = 4.0 / 3.0 * std::f64::consts::PI;
    let gamma = 2.0 * (4.0f64 / 3.0).cbrt() * (volume / unit_ball).cbrt();
    let r_max = if config.rewire_radius_m > 0.0 {
        config.rewire_radius_m
    } else {
        config.delta_m
    };
    let informed = Ellipsoid::new(start, approach);

    let mut neighbours: Vec<u32> = Vec::new();
    let mut ranked: Vec<(f64, u32, Edge)> = Vec::new();
    let mut iterations = 0;
    let mut best = best_candidate(&tree, &goal_candidates, approach);
    let go_on = |iterations: usize, best: Option<(u32, f64)>| {
        iterations < config.max_iterations
            && match stop_at_m {
                None => iterations < config.star_iterations || best.is_none(),
                Some(target) => best.is_none_or(|(_, c)| c + config.approach_height_m > target),
            }
    };
    while go_on(iterations, best) {
        iterations += 1;
        let q_rand = match best {
            Some((_, c_best)) if config.informed => informed.sample(c_best, bounds, rng),
            _ if config.goal_bias > 0.0 && rng.random::<f64>() < config.goal_bias => approach,
            _ => bounds.sample(rng),
        };
        let near = tree.nearest(q_rand);
        let q_near = tree.position(near);
        let q_new = problem.steer(q_near, q_rand);
        if q_new == q_near || !problem.point_free(q_new) {
            continue;
        }
        let n = tree.len() as f64 + 1.0;
        let radius = (gamma * (n.ln() / n).cbrt()).min(r_max);
        tree.within(q_new, radius, &mut neighbours);
        // Keep the k nearest (k-nearest RRT*, k = 2e ln n): informed sampling packs nodes into
        // a thin ellipsoid, where the radius alone would give thousands of neighbours.
        let k = (K_RRT * n.ln()).ceil() as usize;
        if neighbours.len() > k {
            let d2 = |i: &u32| tree.position(*i).distance_squared(q_new);
            neighbours.select_nth_unstable_by(k - 1, |a, b| d2(a).total_cmp(&d2(b)).then(a.cmp(b)));
            neighbours.truncate(k);
        }
        if !neighbours.contains(&near) {
            neighbours.push(near);
        }
        // Choose the parent: cheapest total cost first, the first free edge wins.
        ranked.clear();
        ranked.extend(neighbours.iter().map(|&i| {
            let node = &tree.nodes[i as usize];
            (
                node.cost_m + node.position_ned.distance(q_new),
                i,
                Edge::Unknown,
            )
        }));
        ranked.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut parent = None;
        for entry in ranked.iter_mut() {
            let free = problem.edge_free(tree.position(entry.1), q_new);
            entry.2 = if free { Edge::Free } else { Edge::Blocked };
            if free {
                parent = Some(entry.1);
                break;
            }
        }
        let Some(parent) = parent else {
            continue;
        };
        let id = tree.add(q_new, parent);
        children.push(Vec::new());
        children[parent as usize].push(id);

        // Rewire the neighbours through the new node where that is shorter.
        let cost_new = tree.nodes[id as usize].cost_m;
        for &(_, other, edge) in &ranked {
            if other == parent {
                continue;
            }
            let node = tree.nodes[other as usize];
            let via_new = cost_new + q_new.distance(node.position_ned);
            if via_new >= node.cost_m {
                continue;
            }
            let free = match edge {
                Edge::Free => true,
                Edge::Blocked => false,
                Edge::Unknown => problem.edge_free(q_new, node.position_ned),
            };
            if !free {
                continue;
            }
            let old_parent = node.parent as usize;
            children[old_parent].retain(|&c| c != other);
            children[id as usize].push(other);
            tree.nodes[other as usize].parent = id;
            lower_subtree_cost(&mut tree, &children, other, node.cost_m - via_new);
        }

        if problem.in_goal_region(q_new) && problem.edge_free(q_new, approach) {
            goal_candidates.push(id);
        }
        best = best_candidate(&tree, &goal_candidates, approach);
    }
    let Some((last, _)) = best else {
        return Err(PlanError::NoPath { iterations });
    };
    let mut path = tree.path_to(last);
    if path.last() != Some(&approach) {
        path.push(approach);
    }
    Ok(RawPlan {
        path,
        iterations,
        nodes: tree.len(),
        tree_edges: tree.edges().collect(),
    })
}

/// What is known about the edge between a neighbour and the new node.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Edge {
    Unknown,
    Free,
    Blocked,
}

/// The goal candidate with the smallest cost to the approach point, and that cost [m].
fn best_candidate(tree: &Tree, candidates: &[u32], approach: DVec3) -> Option<(u32, f64)> {
    candidates
        .iter()
        .map(|&i| {
            (
                i,
                tree.nodes[i as usize].cost_m + tree.position(i).distance(approach),
            )
        })
        .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
}

/// Lowers the cost of `root` and all its descendants by `delta_m` (after a rewire).
fn lower_subtree_cost(tree: &mut Tree, children: &[Vec<u32>], root: u32, delta_m: f64) {
    let mut stack = vec![root];
    while let Some(i) = stack.pop() {
        tree.nodes[i as usize].cost_m -= delta_m;
        stack.extend_from_slice(&children[i as usize]);
    }
}

/// The informed set: points `x` with `|x − start| + |x − goal| ≤ c_best`, a prolate
/// ellipsoid with foci start and goal.
#[derive(Debug)]
struct Ellipsoid {
    center: DVec3,
    axis: DVec3,
    u: DVec3,
    v: DVec3,
    c_min: f64,
}

impl Ellipsoid {
    fn new(start: DVec3, goal: DVec3) -> Ellipsoid {
        let c_min = start.distance(goal);
        let axis = if c_min > 0.0 {
            (goal - start) / c_min
        } else {
            DVec3::X
        };
        let (u, v) = axis.any_orthonormal_pair();
        Ellipsoid {
            center: (start + goal) * 0.5,
            axis,
            u,
            v,
            c_min,
        }
    }

    /// Uniform sample in the ellipsoid of cost `c_best`, clipped to the bounds by rejection
    /// (falls back to a uniform sample of the bounds if 32 draws in a row fall outside).
    fn sample(&self, c_best: f64, bounds: &Bounds, rng: &mut ChaCha8Rng) -> DVec3 {
        let c = c_best.max(self.c_min);
        let r1 = 0.5 * c;
        let r2 = 0.5 * (c * c - self.c_min * self.c_min).max(0.0).sqrt();
        for _ in 0..32 {
            let b = unit_ball(rng);
            let p =
                self.center + self.axis * (r1 * b.x) + self.u * (r2 * b.y) + self.v * (r2 * b.z);
            if bounds.contains(p) {
                return p;
            }
        }
        bounds.sample(rng)
    }
}

/// Uniform point in the unit ball (rejection from the cube: accepts π/6 ≈ 52 % of draws).
fn unit_ball(rng: &mut ChaCha8Rng) -> DVec3 {
    loop {
        let p = DVec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        if p.length_squared() <= 1.0 {
            return p;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn informed_samples_lie_in_the_ellipsoid() {
        let s = DVec3::new(2.0, 3.0, -4.0);
        let g = DVec3::new(15.0, 12.0, -18.0);
        let e = Ellipsoid::new(s, g);
        let c_best = s.distance(g) * 1.2;
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let bounds = Bounds::default();
        for _ in 0..2000 {
            let p = e.sample(c_best, &bounds, &mut rng);
            assert!(p.distance(s) + p.distance(g) <= c_best + 1e-9);
        }
    }
}
