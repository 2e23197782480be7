//! The swap benchmark's scene (issue 33 item 4), shared by `swap_scenes` (which writes it) and
//! `swap_sweep` (which flies it): `n` UAVs on a circle, each flying a transit to its antipode,
//! no payload (RMADER's scene, smaller: skyrelay's world is 20 m across and its UAVs fly at
//! 3 m/s).
//!
//! UAV `i` starts at angle 2πi/n on a circle of `RADIUS_M` about the scene's centre, at
//! `ALTITUDE_M`, and its goal is the opposite point, so every straight path crosses the
//! centre. The planner is RRT-Connect with shortcutting and no vertical final approach (the
//! paths are the straight chords where nothing is in the way), the reference acceleration
//! 1 m/s² (README, "Transit tasks": at the default 2 m/s² a replan's short rest-to-rest
//! segments excite the UAV).

use std::fmt::Write as _;

/// Circle radius [m].
pub const RADIUS_M: f64 = 8.0;
/// Altitude of homes and goals, ENU z [m].
const ALTITUDE_M: f64 = 5.0;
/// The circle's centre, ENU [m] (the middle of the default 20 m world).
const CENTRE_ENU: [f64; 2] = [10.0, 10.0];

/// The scene of `n` UAVs as a scenario file, in an empty world. (Among the paper's blocks it
/// cannot be placed as it is: at 5 m a goal is inside block 4, and no altitude between 2 m
/// and 18 m is clear of every block's height band.)
pub fn scene(n: usize) -> String {
    let mut s = format!(
        "# swap-{n}: {n} UAVs swap to the antipodes of an {RADIUS_M} m circle, no payload.\n\
         # Reproduces: the scene of RMADER's swap benchmark (issue 33 item 4), smaller: every UAV\n\
         # flies a transit (task = \"transit\") through the centre, judged completed when each is\n\
         # at its goal with no contact.\n\
         # Values: written by `cargo run --release --example swap_scenes -- {n}`\n\
         # (examples/common/swap_scene.rs says why each key has its value).\n\
         name = \"swap-{n}\"\n\
         description = \"{n} UAVs swap to the antipodes of a circle, no payload\"\n\
         seed = 1\n\n\
         [world]\npreset = \"empty\"\n\n\
         [planner]\nkind = \"rrt-connect\"\napproach_height_m = 0.0\nshortcut = true\n\n\
         [trajectory]\nmax_acceleration_m_s2 = 1.0\n\n\
         [sim]\ntime_limit_s = 120.0\n"
    );
    for i in 0..n {
        let a = std::f64::consts::TAU * i as f64 / n as f64;
        let (dx, dy) = (RADIUS_M * a.cos(), RADIUS_M * a.sin());
        let [cx, cy] = CENTRE_ENU;
        let _ = write!(
            s,
            "\n[[uav]]\nname = \"uav{}\"\nhome = [{:.4}, {:.4}, {ALTITUDE_M:.1}]\ntask = \"transit\"\ngoal = [{:.4}, {:.4}, {ALTITUDE_M:.1}]\n",
            i + 1,
            cx + dx,
            cy + dy,
            cx - dx,
            cy - dy,
        );
    }
    s
}
