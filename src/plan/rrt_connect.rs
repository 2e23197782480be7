//! RRT-Connect (Kuffner & LaValle, ICRA 2000): one tree from the start, one from the approach
//! point; each iteration extends one tree by a `delta` step towards a uniform sample and then
//! greedily steps the other tree towards the new node until it reaches it or is blocked; the
//! trees swap roles every iteration. Node and edge tests are the same as the report's RRT.

use glam::DVec3;
use rand_chacha::ChaCha8Rng;

use super::tree::Tree;
use super::{PlanError, Problem, RawPlan};
use crate::world::BlockerMemory;

pub(crate) fn plan(problem: &Problem<'_>, rng: &mut ChaCha8Rng) -> Result<RawPlan, PlanError> {
    let config = problem.config;
    let bounds = problem.world.bounds();
    let cell = problem.grid_cell_m();
    let mut from_start = Tree::new(problem.start_ned, bounds, cell, config.neighbours);
    let mut from_goal = Tree::new(problem.approach_ned, bounds, cell, config.neighbours);
    if problem.in_goal_region(problem.start_ned)
        && problem.edge_free(problem.start_ned, problem.approach_ned)
    {
        let mut path = vec![problem.start_ned];
        if problem.start_ned != problem.approach_ned {
            path.push(problem.approach_ned);
        }
        return Ok(RawPlan {
            path,
            iterations: 0,
            nodes: 2,
            tree_edges: Vec::new(),
        });
    }
    // A greedy connect walks at most diagonal / delta steps; the cap only guards rounding.
    let max_connect_steps = (bounds.extent().length() / config.delta_m).ceil() as usize + 2;
    // A connect's steps and the next extensions are blocked by the same few obstacles.
    let mut memory = BlockerMemory::default();
    for iteration in 1..=config.max_iterations {
        let q_rand = bounds.sample(rng);
        let start_side = iteration % 2 == 1;
        let (grow, other) = if start_side {
            (&mut from_start, &mut from_goal)
        } else {
            (&mut from_goal, &mut from_start)
        };
        let Some(new_id) = extend(problem, grow, q_rand, &mut memory) else {
            continue;
        };
        let q_new = grow.position(new_id);
        let Some(meet_id) = connect(problem, other, q_new, max_connect_steps, &mut memory) else {
            continue;
        };
        let (start_tree, start_id, goal_tree, goal_id) = if start_side {
            (&from_start, new_id, &from_goal, meet_id)
        } else {
            (&from_start, meet_id, &from_goal, new_id)
        };
        let mut path = start_tree.path_to(start_id);
        let mut back = goal_tree.path_to(goal_id);
        back.reverse();
        // Both halves contain the meeting point: keep it once.
        path.extend(back.into_iter().skip(1));
        debug_assert_eq!(path.last(), Some(&problem.approach_ned));
        return Ok(RawPlan {
            path,
            iterations: iteration,
            nodes: from_start.len() + from_goal.len(),
            tree_edges: from_start.edges().chain(from_goal.edges()).collect(),
        });
    }
    Err(PlanError::NoPath {
        iterations: config.max_iterations,
    })
}

/// One `delta` step of `tree` towards `target`; the new node's index if it is valid.
fn extend(
    problem: &Problem<'_>,
    tree: &mut Tree,
    target: DVec3,
    memory: &mut BlockerMemory,
) -> Option<u32> {
    let near = tree.nearest(target);
    let q_near = tree.position(near);
    let q_new = problem.steer(q_near, target);
    if q_new == q_near
        || !problem.point_free(q_new)
        || !problem.edge_free_remembering(q_near, q_new, memory)
    {
        return None;
    }
    Some(tree.add(q_new, near))
}

/// Steps `tree` towards `target` until it reaches it (its node index) or is blocked (None).
fn connect(
    problem: &Problem<'_>,
    tree: &mut Tree,
    target: DVec3,
    max_steps: usize,
    memory: &mut BlockerMemory,
) -> Option<u32> {
    let mut current = tree.nearest(target);
    for _ in 0..max_steps {
        let q_cur = tree.position(current);
        if q_cur == target {
            return Some(current);
        }
        let q_next = problem.steer(q_cur, target);
        if !problem.point_free(q_next) || !problem.edge_free_remembering(q_cur, q_next, memory) {
            return None;
        }
        current = tree.add(q_next, current);
        if q_next == target {
            return Some(current);
        }
    }
    None
}
