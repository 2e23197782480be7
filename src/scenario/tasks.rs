//! Each `[[uav]]`'s task: `task = "carry"` (the default: it carries the payload in the relay,
//! in `handover.order`) or `task = "transit"`: it carries nothing and flies from its home to
//! `goal` (ENU [m]), taking off no earlier than `depart_after_s` [s], expected there by
//! `arrive_by_s` [s] (optional: a late arrival is a figure of the summary, not a failure).

use super::checks::{MAX_TIME_S, Result, TIME_WHY, check_free, closed, field, point};
use super::uavs::{RawUav, TaskKind};
use crate::mission::Transit;
use crate::world::World;

/// Each UAV's transit (`None`: it carries), by `[[uav]]` index, with its goal free for a UAV
/// centre in `world` (`clearance_m`: `planner.clearance_m`) and its window in order; the keys
/// of a transit are refused on a carrier.
pub(super) fn transits(
    uavs: &[RawUav],
    world: &World,
    clearance_m: f64,
) -> Result<Vec<Option<Transit>>> {
    uavs.iter()
        .enumerate()
        .map(|(i, u)| transit(i, u, world, clearance_m))
        .collect()
}

fn transit(i: usize, u: &RawUav, world: &World, clearance_m: f64) -> Result<Option<Transit>> {
    let key = |k: &str| format!("uav[{i}].{k}");
    if u.task.unwrap_or_default() == TaskKind::Carry {
        for (k, given) in [
            ("goal", u.goal.is_some()),
            ("depart_after_s", u.depart_after_s.is_some()),
            ("arrive_by_s", u.arrive_by_s.is_some()),
        ] {
            if given {
                return field(
                    key(k),
                    "is a transit's key: set task = \"transit\" for a UAV that flies to a goal, or remove it",
                );
            }
        }
        return Ok(None);
    }
    let Some(goal) = u.goal else {
        return field(
            key("task"),
            "a transit needs a goal: set goal = [x, y, z] (ENU, m)",
        );
    };
    let goal_ned = point(&key("goal"), goal)?;
    check_free(world, &key("goal"), goal_ned, clearance_m)?;
    let home_ned = point(&key("home"), u.home)?;
    if goal_ned.distance(home_ned) < 2.0 * clearance_m {
        return field(
            key("goal"),
            format!(
                "{:.2} m from its home: a transit's goal must be at least 2 × planner.clearance_m = {} m away",
                goal_ned.distance(home_ned),
                2.0 * clearance_m
            ),
        );
    }
    let depart_after_s = u.depart_after_s.unwrap_or(0.0);
    closed(
        &key("depart_after_s"),
        depart_after_s,
        0.0,
        MAX_TIME_S,
        " s",
        TIME_WHY,
    )?;
    if let Some(by) = u.arrive_by_s
        && !(by.is_finite() && by > depart_after_s && by <= MAX_TIME_S)
    {
        return field(
            key("arrive_by_s"),
            format!(
                "must be > depart_after_s = {depart_after_s} s and <= {MAX_TIME_S} s ({TIME_WHY}), got {by}"
            ),
        );
    }
    Ok(Some(Transit {
        goal_ned,
        depart_after_s,
        arrive_by_s: u.arrive_by_s,
    }))
}
