//! Where the 3D view's camera starts: the whole mission from south-west and above, or, for the
//! tab a recording opens on, its event framed (the zone and the UAVs where they were at the
//! event) from a side whose line of sight no obstacle crosses.

use rerun::blueprint::components::Eye3DKind;
use rerun::external::re_sdk_types::blueprint::archetypes::EyeControls3D;
use skyrelay::DVec3;

use super::display::enu;
use super::records::{SceneRecord, ShapeRecord};

/// Half of the 3D view's vertical field of view that the framing assumes [rad] (the viewer's
/// default is about 55°; a little less keeps a margin round the framed points).
const HALF_FOV_RAD: f64 = 0.42;

/// The smallest radius framed [m]: a tight event still shows the UAVs' bodies and their
/// surroundings.
const MIN_FRAME_RADIUS_M: f64 = 3.0;

/// An orbital camera at `eye_ned` looking at `target_ned`, z up.
fn orbital(eye_ned: DVec3, target_ned: DVec3) -> EyeControls3D {
    EyeControls3D::new()
        .with_kind(Eye3DKind::Orbital)
        .with_position(enu(eye_ned))
        .with_look_target(enu(target_ned))
        .with_eye_up([0.0, 0.0, 1.0])
}

/// Where the 3D view's camera starts: looking at the centre of the flight volume (or of the
/// mission points) from south-west and above, far enough to see all of it.
pub(super) fn mission_eye(scene: &SceneRecord) -> Option<EyeControls3D> {
    let (lo, hi) = match scene.bounds_ned {
        Some((a, b)) => (enu(a), enu(b)),
        None => {
            let pts: Vec<[f32; 3]> = scene.points.iter().map(|p| enu(p.position_ned)).collect();
            let first = *pts.first()?;
            pts.iter().fold((first, first), |(lo, hi), p| {
                (
                    [lo[0].min(p[0]), lo[1].min(p[1]), lo[2].min(p[2])],
                    [hi[0].max(p[0]), hi[1].max(p[1]), hi[2].max(p[2])],
                )
            })
        }
    };
    let c = [
        0.5 * (lo[0] + hi[0]),
        0.5 * (lo[1] + hi[1]),
        0.5 * (lo[2] + hi[2]),
    ];
    let size = (0..3).map(|i| hi[i] - lo[i]).fold(1.0_f32, f32::max);
    let d = 1.1 * size;
    Some(
        EyeControls3D::new()
            .with_kind(Eye3DKind::Orbital)
            .with_position([c[0] - 0.8 * d, c[1] - 1.1 * d, c[2] + 0.9 * d])
            .with_look_target(c)
            .with_eye_up([0.0, 0.0, 1.0]),
    )
}

/// The camera on an event (`focus_ned` and the points `frame_ned`): centred on what it
/// frames, far enough that all of it fits the view, from the first of eight sides (south-west
/// first, then round) from which no obstacle stands between the camera and the event; from
/// above if every side is blocked.
pub(super) fn event_eye(
    scene: &SceneRecord,
    focus_ned: Option<DVec3>,
    frame_ned: &[DVec3],
) -> Option<EyeControls3D> {
    let points: Vec<DVec3> = focus_ned
        .into_iter()
        .chain(frame_ned.iter().copied())
        .collect();
    let (target, eye) = framing(scene, &points)?;
    Some(orbital(eye, target))
}

/// The target and eye position (NED) that frame `points`; `None` without points.
pub(super) fn framing(scene: &SceneRecord, points: &[DVec3]) -> Option<(DVec3, DVec3)> {
    let first = *points.first()?;
    let (lo, hi) = points
        .iter()
        .fold((first, first), |(lo, hi), &p| (lo.min(p), hi.max(p)));
    let target = 0.5 * (lo + hi);
    let radius = (0.5 * (hi - lo).length()).max(MIN_FRAME_RADIUS_M);
    let distance = radius / HALF_FOV_RAD.sin();
    // Directions towards the camera: azimuth from north towards east, 25° above the horizon
    // (higher, a roof under the event fills the view).
    let elevation = 25f64.to_radians();
    let sides = (0..8).map(|k| {
        let azimuth = (225.0 + 45.0 * f64::from(k)).to_radians();
        DVec3::new(
            elevation.cos() * azimuth.cos(),
            elevation.cos() * azimuth.sin(),
            -elevation.sin(),
        )
    });
    let above = DVec3::new(-0.2, -0.15, -1.0).normalize();
    let eye = sides
        .map(|dir| target + distance * dir)
        .find(|&eye| line_of_sight_is_clear(scene, eye, target))
        .unwrap_or(target + distance * above);
    Some((target, eye))
}

/// Whether the segment from `eye` to `target` passes outside every static obstacle (a
/// cylinder taken as the box round it).
fn line_of_sight_is_clear(scene: &SceneRecord, eye: DVec3, target: DVec3) -> bool {
    scene.obstacles.iter().all(|o| {
        let half = match o.shape {
            ShapeRecord::Cuboid { half_extents_m } => half_extents_m,
            ShapeRecord::Cylinder {
                radius_m,
                half_height_m,
            } => DVec3::new(radius_m, radius_m, half_height_m),
        };
        // Into the box's frame: about its centre, unyawed.
        let (sin, cos) = o.yaw_rad.sin_cos();
        let local = |p: DVec3| {
            let d = p - o.center_ned;
            DVec3::new(cos * d.x + sin * d.y, -sin * d.x + cos * d.y, d.z)
        };
        !segment_meets_box(local(eye), local(target), half)
    })
}

/// Whether the segment `[a, b]` meets the box `|x| ≤ half` (slab test).
fn segment_meets_box(a: DVec3, b: DVec3, half: DVec3) -> bool {
    let d = b - a;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for k in 0..3 {
        if d[k].abs() < 1e-12 {
            if a[k].abs() > half[k] {
                return false;
            }
        } else {
            let (mut lo, mut hi) = ((-half[k] - a[k]) / d[k], (half[k] - a[k]) / d[k]);
            if lo > hi {
                std::mem::swap(&mut lo, &mut hi);
            }
            t0 = t0.max(lo);
            t1 = t1.min(hi);
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recorder::records::ObstacleRecord;

    fn scene_with(obstacles: Vec<ObstacleRecord>) -> SceneRecord {
        SceneRecord {
            obstacles,
            ..SceneRecord::default()
        }
    }

    #[test]
    fn the_framed_points_fit_the_view_from_the_eye() {
        let points = [DVec3::new(0.0, 0.0, -10.0), DVec3::new(8.0, 6.0, -10.0)];
        let (target, eye) = framing(&scene_with(Vec::new()), &points).expect("points");
        assert_eq!(target, DVec3::new(4.0, 3.0, -10.0));
        // Radius 5 m (half the 10 m diagonal) seen under the half field of view.
        assert!((eye.distance(target) - 5.0 / HALF_FOV_RAD.sin()).abs() < 1e-9);
        // No obstacle: from south-west (north −, east −) and above (down −).
        let d = eye - target;
        assert!(d.x < 0.0 && d.y < 0.0 && d.z < 0.0, "{d}");
        assert!((d.x - d.y).abs() < 1e-9, "south-west: {d}");
    }

    #[test]
    fn a_block_in_the_line_of_sight_moves_the_camera_to_a_clear_side() {
        let points = [DVec3::new(0.0, 0.0, -5.0)];
        let open = framing(&scene_with(Vec::new()), &points).expect("points").1;
        // A block half-way between the event and the south-west camera.
        let block = ObstacleRecord {
            name: "block".to_owned(),
            shape: ShapeRecord::Cuboid {
                half_extents_m: DVec3::splat(2.0),
            },
            center_ned: 0.5 * (open + points[0]),
            yaw_rad: 0.0,
        };
        let scene = scene_with(vec![block.clone()]);
        let (target, eye) = framing(&scene, &points).expect("points");
        assert_ne!(eye, open);
        assert!(line_of_sight_is_clear(&scene, eye, target));
        assert!(!line_of_sight_is_clear(&scene, open, target));
    }

    #[test]
    fn a_segment_meets_a_box_only_where_it_crosses_it() {
        let half = DVec3::new(1.0, 2.0, 3.0);
        let x = |a: [f64; 3], b: [f64; 3]| segment_meets_box(DVec3::from(a), DVec3::from(b), half);
        assert!(x([-5.0, 0.0, 0.0], [5.0, 0.0, 0.0]), "through the middle");
        assert!(!x([-5.0, 2.5, 0.0], [5.0, 2.5, 0.0]), "beside it");
        assert!(!x([-5.0, 0.0, 0.0], [-1.5, 0.0, 0.0]), "ends before it");
        assert!(x([0.0, 0.0, 0.0], [0.0, 0.0, 9.0]), "starts inside");
        assert!(x([-2.0, -3.0, 0.0], [2.0, 3.0, 0.0]), "diagonally through");
        assert!(!x([-2.0, 3.0, 0.0], [2.0, 5.0, 0.0]), "diagonally past");
    }
}
