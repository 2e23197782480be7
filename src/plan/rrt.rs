//! The report's RRT (section 2.1).
//!
//! Per iteration: draw `q_rand` uniformly in the bounds, find the nearest tree node
//! `q_near`, step at most `delta` towards `q_rand` to get `q_new`, keep it if its clearance
//! sphere and the edge `q_near → q_new` are free; stop as soon as `q_new` lies in the goal
//! sphere (radius `range_goal` around the approach point) and the edge to the approach point
//! is free. The path is read back from the tree by following parents to the root (the
//! report's adjacency-matrix walk, here a parent index per node).

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::tree::{ROOT, Tree};
use super::{PlanError, Problem, RawPlan};

pub(crate) fn plan(problem: &Problem<'_>, rng: &mut ChaCha8Rng) -> Result<RawPlan, PlanError> {
    let config = problem.config;
    let bounds = problem.world.bounds();
    let mut tree = Tree::new(
        problem.start_ned,
        bounds,
        problem.grid_cell_m(),
        config.neighbours,
    );
    let finish = |tree: &Tree, last: u32, iterations: usize| {
        let mut path = tree.path_to(last);
        if path.last() != Some(&problem.approach_ned) {
            path.push(problem.approach_ned);
        }
        RawPlan {
            path,
            iterations,
            nodes: tree.len(),
            tree_edges: tree.edges().collect(),
        }
    };
    // The root itself may already see the approach point.
    if problem.in_goal_region(problem.start_ned)
        && problem.edge_free(problem.start_ned, problem.approach_ned)
    {
        return Ok(finish(&tree, ROOT, 0));
    }
    for iteration in 1..=config.max_iterations {
        let q_rand = if config.goal_bias > 0.0 && rng.random::<f64>() < config.goal_bias {
            problem.approach_ned
        } else {
            bounds.sample(rng)
        };
        let near = tree.nearest(q_rand);
        let q_near = tree.position(near);
        let q_new = problem.steer(q_near, q_rand);
        if q_new == q_near || !problem.point_free(q_new) || !problem.edge_free(q_near, q_new) {
            continue;
        }
        let id = tree.add(q_new, near);
        if problem.in_goal_region(q_new) && problem.edge_free(q_new, problem.approach_ned) {
            return Ok(finish(&tree, id, iteration));
        }
    }
    Err(PlanError::NoPath {
        iterations: config.max_iterations,
    })
}
