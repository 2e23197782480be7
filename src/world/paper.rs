//! A reconstruction of the course report's scene (section 2.4, figure 2) and its mission points.
//!
//! What the report gives: nine floating blocks; block `i` (1..=9) has a square footprint of
//! half-width `ObstaclesWidth·i/7` and spans altitude `1.3·i` to `ObstacleHeight·i/2` with
//! `ObstacleHeight = 4`, i.e. `2·i` (the listing in section 2.4); the mission points
//! (section 2.2, ENU) `takeoff = [0,0,0.5]`, `take = [17,10,14.5]`, `put = [10,15,16.5]`,
//! `takeoff2 = [0,20,0.5]`, `put2 = [10,3,12.5]`, and that take/put points sit 0.5 m above the
//! block the mass rests on (section 3). Those heights match the tops of blocks 6 (12 m),
//! 7 (14 m) and 8 (16 m) exactly, so blocks 6, 7, 8 are centred under `put2`, `take`, `put`.
//!
//! What the report does not give, and is **chosen here**: `ObstaclesWidth` and the centres of
//! blocks 1–5 and 9 (`ObstaclePositions` is not printed). The choice, `w = 2.5 m` and the
//! centres in [`PAPER_BLOCK_CENTERS_ENU`], satisfies:
//! - the blocks do not overlap each other (nine separate floating blocks, as in figure 2);
//! - every mission point, and the approach point 5 m above each goal, has 0.4 m clearance,
//!   and so do the vertical descents from the approach points to the goals;
//! - every one of the six legs is blocked on the straight line from its start to its approach
//!   point (block 6 or 9 for takeoff→take, 9 for take→put, 8 for put→takeoff and
//!   takeoff2→put, 9 for put→put2, 5 for put2→takeoff2), yet solvable: these properties are
//!   checked by the tests below and in `tests/planning.rs`.

use glam::DVec3;

use super::{Bounds, Obstacle, World};
use crate::frames::enu_to_ned;

/// The reconstructed `ObstaclesWidth` [m]: block `i` has half-width `w·i/7`.
pub const PAPER_BLOCK_WIDTH_M: f64 = 2.5;

/// Centres of blocks 1..=9 in ENU (x east, y north) [m]. Blocks 6, 7, 8 are fixed by the
/// report's put2, take and put points; the others are this reconstruction's choice.
pub const PAPER_BLOCK_CENTERS_ENU: [[f64; 2]; 9] = [
    [3.0, 17.0],
    [5.0, 9.0],
    [17.0, 3.0],
    [4.0, 4.0],
    [4.0, 13.0],
    [10.0, 3.0],
    [17.0, 10.0],
    [10.0, 15.0],
    [11.0, 8.6],
];

/// The report's mission points, NED [m] (converted from its ENU values).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperMission {
    /// UAV1 takeoff/landing point (`takeoff = [0, 0, 0.5]` ENU).
    pub home1_ned: DVec3,
    /// UAV2 takeoff/landing point (`takeoff2 = [0, 20, 0.5]` ENU).
    pub home2_ned: DVec3,
    /// Where UAV1 picks the mass up (`take = [17, 10, 14.5]` ENU), above block 7.
    pub take_ned: DVec3,
    /// Where UAV1 puts it down and UAV2 picks it up (`put = [10, 15, 16.5]` ENU), above block 8.
    pub put_ned: DVec3,
    /// Where UAV2 puts it down (`put2 = [10, 3, 12.5]` ENU), above block 6.
    pub put2_ned: DVec3,
}

/// One planning leg of the report's mission.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperLeg {
    /// 1 or 2.
    pub uav: usize,
    /// Name of the start point (`home1`, `take`, ...).
    pub from: &'static str,
    /// Name of the goal point.
    pub to: &'static str,
    /// Start, NED [m].
    pub start_ned: DVec3,
    /// Goal, NED [m].
    pub goal_ned: DVec3,
}

impl Default for PaperMission {
    fn default() -> Self {
        PaperMission {
            home1_ned: enu_to_ned(DVec3::new(0.0, 0.0, 0.5)),
            home2_ned: enu_to_ned(DVec3::new(0.0, 20.0, 0.5)),
            take_ned: enu_to_ned(DVec3::new(17.0, 10.0, 14.5)),
            put_ned: enu_to_ned(DVec3::new(10.0, 15.0, 16.5)),
            put2_ned: enu_to_ned(DVec3::new(10.0, 3.0, 12.5)),
        }
    }
}

impl PaperMission {
    /// The six legs: UAV1 home1→take→put→home1, UAV2 home2→put→put2→home2 (section 2.2).
    pub fn legs(&self) -> [PaperLeg; 6] {
        let leg = |uav, from, start_ned, to, goal_ned| PaperLeg {
            uav,
            from,
            to,
            start_ned,
            goal_ned,
        };
        [
            leg(1, "home1", self.home1_ned, "take", self.take_ned),
            leg(1, "take", self.take_ned, "put", self.put_ned),
            leg(1, "put", self.put_ned, "home1", self.home1_ned),
            leg(2, "home2", self.home2_ned, "put", self.put_ned),
            leg(2, "put", self.put_ned, "put2", self.put2_ned),
            leg(2, "put2", self.put2_ned, "home2", self.home2_ned),
        ]
    }
}

/// Block `i` (1..=9) of the reconstruction as an axis-aligned box.
pub(crate) fn paper_block(i: usize) -> Obstacle {
    debug_assert!((1..=9).contains(&i));
    let k = i as f64;
    let [x_enu, y_enu] = PAPER_BLOCK_CENTERS_ENU[i - 1];
    let half_width = PAPER_BLOCK_WIDTH_M * k / 7.0;
    let (bottom_alt, top_alt) = (1.3 * k, 2.0 * k);
    let lo = enu_to_ned(DVec3::new(x_enu - half_width, y_enu - half_width, top_alt));
    let hi = enu_to_ned(DVec3::new(
        x_enu + half_width,
        y_enu + half_width,
        bottom_alt,
    ));
    Obstacle::aabb(format!("block{i}"), lo.min(hi), lo.max(hi))
}

impl World {
    /// The reconstruction of the report's nine-block scene in the 22 m cube (see the module
    /// docs of `world::paper` for what is the report's and what is chosen).
    pub fn paper_scene() -> World {
        let obstacles = (1..=9).map(paper_block).collect();
        // The blocks are valid by construction (positive sizes, finite centres).
        match World::new(Bounds::default(), obstacles, Vec::new()) {
            Ok(w) => w,
            Err(e) => unreachable!("the paper scene is valid by construction: {e}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frames::ned_to_enu;

    const CLEARANCE_M: f64 = 0.4;
    const APPROACH_M: f64 = 5.0;

    fn approach(goal_ned: DVec3) -> DVec3 {
        goal_ned - DVec3::Z * APPROACH_M
    }

    #[test]
    fn blocks_follow_the_report_formula() {
        let w = World::paper_scene();
        assert_eq!(w.obstacles().len(), 9);
        for (i, o) in w.obstacles().iter().enumerate() {
            let k = (i + 1) as f64;
            let super::super::Shape::Cuboid { half_extents } = o.shape else {
                panic!("blocks are boxes")
            };
            assert!((half_extents.x - PAPER_BLOCK_WIDTH_M * k / 7.0).abs() < 1e-12);
            assert!((half_extents.y - half_extents.x).abs() < 1e-12);
            let c = ned_to_enu(o.center_ned);
            assert!(
                (c.z - half_extents.z - 1.3 * k).abs() < 1e-9,
                "bottom of block {k}"
            );
            assert!(
                (c.z + half_extents.z - 2.0 * k).abs() < 1e-9,
                "top of block {k}"
            );
        }
    }

    #[test]
    fn take_and_put_points_sit_half_a_metre_above_blocks_six_to_eight() {
        let w = World::paper_scene();
        let m = PaperMission::default();
        for (p, block) in [(m.put2_ned, 6), (m.take_ned, 7), (m.put_ned, 8)] {
            let top = w.support_height_below(p).expect("above ground");
            assert!(
                (top - p.z - 0.5).abs() < 1e-9,
                "block {block}: top {top}, point {p}"
            );
            let o = &w.obstacles()[block - 1];
            assert!((o.center_ned.x - p.x).abs() < 1e-12 && (o.center_ned.y - p.y).abs() < 1e-12);
        }
    }

    #[test]
    fn every_mission_point_and_approach_is_free_with_clearance() {
        let w = World::paper_scene();
        let m = PaperMission::default();
        for p in [m.home1_ned, m.home2_ned, m.take_ned, m.put_ned, m.put2_ned] {
            assert!(w.is_point_free(p, CLEARANCE_M), "{}", ned_to_enu(p));
            assert!(
                w.is_point_free(approach(p), CLEARANCE_M),
                "approach of {}",
                ned_to_enu(p)
            );
            assert!(
                w.is_segment_free(approach(p), p, CLEARANCE_M),
                "descent to {}",
                ned_to_enu(p)
            );
        }
    }

    #[test]
    fn every_leg_is_blocked_on_the_straight_line() {
        let w = World::paper_scene();
        for leg in PaperMission::default().legs() {
            assert!(
                !w.is_segment_free(leg.start_ned, approach(leg.goal_ned), CLEARANCE_M),
                "{} -> {} is trivial",
                leg.from,
                leg.to
            );
        }
    }

    #[test]
    fn blocks_do_not_overlap() {
        let w = World::paper_scene();
        let boxes: Vec<(DVec3, DVec3)> = w
            .obstacles()
            .iter()
            .map(|o| match o.shape {
                super::super::Shape::Cuboid { half_extents } => {
                    (o.center_ned - half_extents, o.center_ned + half_extents)
                }
                super::super::Shape::Cylinder { .. } => unreachable!(),
            })
            .collect();
        for i in 0..9 {
            for j in (i + 1)..9 {
                let (a0, a1) = boxes[i];
                let (b0, b1) = boxes[j];
                let overlap = a0.cmplt(b1).all() && b0.cmplt(a1).all();
                assert!(!overlap, "blocks {} and {} overlap", i + 1, j + 1);
            }
        }
    }
}
