//! Planning a carrier whose payload hangs on a cable (`payload.attach = "cable"`): its
//! transport leg is planned for the UAV's centre in a world whose obstacles reach up by the
//! hanging load (the cable's length plus the load's radius) and whose floor is raised by as
//! much, so the planner's clearance around the UAV's path also holds around the load hanging
//! straight below it (a swing of θ moves it `l sin θ` sideways, within the clearance less the
//! UAV's radius for the swings the relay meets: 13° on a 1 m cable is 0.23 m). The platform
//! under the leg's goal (the hook point, which the vertical descent reaches from above) grows
//! around a square column over the goal, the clearance plus [`COLUMN_MARGIN_M`] wide each
//! side, down which the UAV lowers the load (an axis-aligned box; any other shape under the
//! goal keeps its own height). The other legs carry nothing and plan in the world as it is;
//! a replan does not know the cable.

use super::*;
use crate::world::Shape;

impl MissionPlanner {
    /// `world` with the load's reach added, for leg `id` when it carries a payload on a
    /// cable (`None`: plan in `world` as it is).
    pub(super) fn sling_world(&self, id: LegId, world: &World) -> Option<World> {
        let length_m = self.setup.attach.cable_length_m()?;
        if id.leg != Leg::Transport {
            return None;
        }
        let reach_m = length_m + self.setup.payload_radius_m;
        let (_, goal) = self.endpoints(id);
        let clearance = self.setup.planner.clearance_m;
        let mut grown: Vec<Obstacle> = world
            .obstacles()
            .iter()
            .flat_map(|o| {
                let up = reach_up(o, reach_m);
                let covers_goal = World::new(*world.bounds(), vec![up.clone()], Vec::new())
                    .is_ok_and(|alone| !alone.is_point_free(goal, clearance));
                if covers_goal {
                    around_column(o, reach_m, goal, clearance + COLUMN_MARGIN_M)
                } else {
                    vec![up]
                }
            })
            .collect();
        // The floor, raised by the load's reach (up is −z).
        let b = world.bounds();
        grown.push(Obstacle::aabb(
            "the hanging load's floor",
            DVec3::new(b.min_ned.x, b.min_ned.y, -reach_m),
            DVec3::new(b.max_ned.x, b.max_ned.y, 0.0),
        ));
        World::new(*world.bounds(), grown, world.moving().to_vec()).ok()
    }
}

/// How much wider than the planner's clearance the column over a goal is, each side [m].
const COLUMN_MARGIN_M: f64 = 0.1;

/// The part of `o` grown upward by `reach_m` that lies outside the vertical square column of
/// half-width `half_m` around `goal_ned`, as up to four boxes, with `o` itself (unchanged
/// when `o` is not an axis-aligned box).
fn around_column(o: &Obstacle, reach_m: f64, goal_ned: DVec3, half_m: f64) -> Vec<Obstacle> {
    let Shape::Cuboid { half_extents } = o.shape else {
        return vec![o.clone()];
    };
    if o.yaw_rad != 0.0 {
        return vec![o.clone()];
    }
    let (lo, hi) = (o.center_ned - half_extents, o.center_ned + half_extents);
    // The slab above its top (up is −z), split around the column.
    let (z0, z1) = (lo.z - reach_m, lo.z);
    let (cx0, cx1) = (goal_ned.x - half_m, goal_ned.x + half_m);
    let (cy0, cy1) = (goal_ned.y - half_m, goal_ned.y + half_m);
    let mut parts = vec![o.clone()];
    let mut add = |x0: f64, x1: f64, y0: f64, y1: f64| {
        if x1 - x0 > 1e-6 && y1 - y0 > 1e-6 {
            parts.push(Obstacle::aabb(
                o.name.clone(),
                DVec3::new(x0, y0, z0),
                DVec3::new(x1, y1, z1),
            ));
        }
    };
    add(lo.x, cx0.min(hi.x), lo.y, hi.y);
    add(cx1.max(lo.x), hi.x, lo.y, hi.y);
    add(cx0.max(lo.x), cx1.min(hi.x), lo.y, cy0.min(hi.y));
    add(cx0.max(lo.x), cx1.min(hi.x), cy1.max(lo.y), hi.y);
    parts
}

/// `o` grown upward (−z) by `reach_m`, its base where it was.
fn reach_up(o: &Obstacle, reach_m: f64) -> Obstacle {
    let half = 0.5 * reach_m;
    let shape = match o.shape {
        Shape::Cuboid { half_extents } => Shape::Cuboid {
            half_extents: half_extents + DVec3::Z * half,
        },
        Shape::Cylinder {
            radius_m,
            half_height_m,
        } => Shape::Cylinder {
            radius_m,
            half_height_m: half_height_m + half,
        },
    };
    Obstacle {
        name: o.name.clone(),
        shape,
        center_ned: o.center_ned - DVec3::Z * half,
        yaw_rad: o.yaw_rad,
    }
}
