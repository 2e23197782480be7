//! The 3D scene. Static, logged once: bounds, obstacles, movers' shapes, mission points,
//! handover zones, the UAV bodies at true scale (arms, rotors, heading, body axes, clearance
//! sphere) and the payload's shape. At their time, one row each: every plan's path, waypoints,
//! trajectory and (with `--record-tree`) RRT tree, and a marker at every contact. The moving
//! parts (poses, trails, labels) are [`columns`](super::columns).

use rerun::{
    Boxes3D, Color, Cylinders3D, Ellipsoids3D, FillMode, LineStrips3D, Points3D, RecordingStream,
};
use skyrelay::frames::ned_to_enu;

use super::buffers::{send_row, send_static};
use super::display::{enu, half_extents, yaw_quaternion};
use super::error::RecorderError;
use super::layout::{self, Layout};
use super::options::RecorderOptions;
use super::records::{ContactRecord, EventKind, PlanRecord, SceneRecord, ShapeRecord};
use super::style::{mark_style, point_color, uav_color, uav_color_light, with_alpha};

/// Logs everything that never changes, once, as static data.
pub(super) fn log_static_scene(
    rec: &RecordingStream,
    scene: &SceneRecord,
    layout: &Layout,
    options: &RecorderOptions,
) -> Result<(), RecorderError> {
    use super::layout::WORLD;
    send_static(rec, WORLD, &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;

    if let Some((min_ned, max_ned)) = scene.bounds_ned {
        let (a, b) = (ned_to_enu(min_ned), ned_to_enu(max_ned));
        let center = ((a + b) * 0.5).as_vec3().to_array();
        let half = ((b - a).abs() * 0.5).as_vec3().to_array();
        send_static(
            rec,
            format!("{WORLD}/bounds"),
            &Boxes3D::from_centers_and_half_sizes([center], [half])
                .with_colors([Color::from_unmultiplied_rgba(160, 160, 160, 120)])
                .with_radii([rerun::Radius::new_ui_points(0.75)]),
        )?;
    }

    let solid = Color::from_rgb(150, 140, 130);
    for (o, part) in scene.obstacles.iter().zip(&layout.obstacles) {
        let path = format!("{WORLD}/obstacles/{part}");
        log_shape(rec, &path, &o.shape, enu(o.center_ned), o.yaw_rad, solid)?;
    }
    let mover_color = Color::from_unmultiplied_rgba(230, 80, 60, 200);
    for (i, m) in scene.moving_obstacles.iter().enumerate() {
        let path = format!("{}/shape", layout.mover(i));
        log_shape(rec, &path, &m.shape, [0.0; 3], 0.0, mover_color)?;
    }

    for (p, part) in scene.points.iter().zip(&layout.points) {
        send_static(
            rec,
            format!("{WORLD}/points/{part}"),
            &Points3D::new([enu(p.position_ned)])
                .with_colors([point_color(p.kind)])
                // Small, in screen units: the sync sphere around a handover point stays visible.
                .with_radii([rerun::Radius::new_ui_points(5.0)])
                .with_labels([p.name.as_str()])
                .with_show_labels(true),
        )?;
    }
    for (z, part) in scene.handover_zones.iter().zip(&layout.zones) {
        send_static(
            rec,
            format!("{WORLD}/handover_zones/{part}"),
            &Ellipsoids3D::from_centers_and_radii([enu(z.center_ned)], [z.radius_m as f32])
                .with_colors([Color::from_unmultiplied_rgba(210, 40, 200, 70)])
                .with_line_radii([rerun::Radius::new_ui_points(0.75)])
                .with_fill_mode(FillMode::Solid)
                .with_labels([format!("{}: {} {:.2} m", z.name, z.radius_name, z.radius_m)]),
        )?;
    }

    for (i, uav) in scene.uavs.iter().enumerate() {
        let root = layout.uav(i);
        // Rotor tips on the body radius: arm to the rotor centre 0.7 r, rotor radius 0.3 r.
        let radius = (uav.arm_length_m * options.uav_draw_scale) as f32;
        let arm = 0.7 * radius;
        let color = uav_color(i);
        // X-frame: two crossed arms, four rotor discs and a heading arrow (body FLU axes).
        let diag = std::f32::consts::FRAC_1_SQRT_2;
        let quarter = rerun::Quaternion::from_xyzw([0.0, 0.0, 0.382_683_43, 0.923_879_5]);
        let minus_quarter = rerun::Quaternion::from_xyzw([0.0, 0.0, -0.382_683_43, 0.923_879_5]);
        send_static(
            rec,
            format!("{root}/body"),
            &Boxes3D::from_half_sizes([[arm, 0.06 * arm, 0.04 * arm]; 2])
                .with_quaternions([quarter, minus_quarter])
                .with_colors([color])
                .with_fill_mode(FillMode::Solid),
        )?;
        let rotor_centers = [[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]]
            .map(|[sx, sy]| [sx * arm * diag, sy * arm * diag, 0.05 * arm]);
        send_static(
            rec,
            format!("{root}/rotors"),
            &Cylinders3D::from_lengths_and_radii([0.04 * arm], [0.3 * radius])
                .with_centers(rotor_centers)
                .with_colors([Color::from_unmultiplied_rgba(40, 40, 40, 160)])
                .with_fill_mode(FillMode::Solid),
        )?;
        send_static(
            rec,
            format!("{root}/heading"),
            &rerun::Arrows3D::from_vectors([[1.3 * arm, 0.0, 0.0]])
                .with_colors([color])
                .with_radii([0.04 * arm]),
        )?;
        // Body axes (forward-left-up, drawn red-green-blue) at the pose.
        send_static(
            rec,
            root.as_str(),
            &rerun::TransformAxes3D::new(1.5 * radius),
        )?;
        // The clearance sphere: a faint wireframe, its own entity so it can be hidden.
        send_static(
            rec,
            format!("{root}/clearance"),
            &Ellipsoids3D::from_radii([uav.clearance_radius_m as f32])
                .with_colors([with_alpha(color, 70)])
                .with_line_radii([rerun::Radius::new_ui_points(0.5)])
                .with_fill_mode(FillMode::MajorWireframe),
        )?;
        send_static(
            rec,
            format!("{root}/label"),
            &Points3D::new([[0.0_f32, 0.0, 0.6 * arm]])
                .with_radii([0.0_f32])
                .with_colors([color])
                .with_show_labels(true),
        )?;
    }

    if let Some(h) = scene.payload_half_extents_m {
        send_static(
            rec,
            format!("{WORLD}/payload/shape"),
            &Boxes3D::from_half_sizes([half_extents(h)])
                .with_colors([Color::from_rgb(240, 150, 30)])
                .with_fill_mode(FillMode::Solid)
                .with_show_labels(true),
        )?;
    }
    Ok(())
}

fn log_shape(
    rec: &RecordingStream,
    path: &str,
    shape: &ShapeRecord,
    center: [f32; 3],
    yaw_rad: f64,
    color: Color,
) -> Result<(), RecorderError> {
    match *shape {
        ShapeRecord::Cuboid { half_extents_m } => send_static(
            rec,
            path,
            &Boxes3D::from_centers_and_half_sizes([center], [half_extents(half_extents_m)])
                .with_quaternions([yaw_quaternion(yaw_rad)])
                .with_colors([color])
                .with_fill_mode(FillMode::Solid),
        )?,
        ShapeRecord::Cylinder {
            radius_m,
            half_height_m,
        } => send_static(
            rec,
            path,
            &Cylinders3D::from_lengths_and_radii([2.0 * half_height_m as f32], [radius_m as f32])
                .with_centers([center])
                .with_colors([color])
                .with_fill_mode(FillMode::Solid),
        )?,
    }
    Ok(())
}

/// Draws a planned path, its waypoints and its smoothed trajectory (and with `--record-tree`
/// the RRT tree), visible from the plan's time on.
pub(super) fn record_plan(
    rec: &RecordingStream,
    scene: &SceneRecord,
    layout: &Layout,
    options: &RecorderOptions,
    plan: &PlanRecord,
) -> Result<(), RecorderError> {
    if plan.uav >= scene.uavs.len() {
        return Err(RecorderError::Input {
            field: "plan.uav",
            problem: format!(
                "UAV index {} out of range (the scene has {} UAVs)",
                plan.uav,
                scene.uavs.len()
            ),
        });
    }
    let root = layout.plan(plan.uav, plan.leg);
    let (step, t) = (plan.step, plan.time_s);
    let light = uav_color_light(plan.uav);
    let label = if plan.label.is_empty() {
        format!("{} leg {}", scene.uavs[plan.uav].name, plan.leg)
    } else {
        format!(
            "{} leg {}: {}",
            scene.uavs[plan.uav].name, plan.leg, plan.label
        )
    };
    if plan.waypoints_ned.len() >= 2 {
        let pts: Vec<[f32; 3]> = plan.waypoints_ned.iter().map(|&p| enu(p)).collect();
        send_row(
            rec,
            &format!("{root}/path"),
            step,
            t,
            &LineStrips3D::new([pts.clone()])
                .with_colors([with_alpha(light, 110)])
                .with_radii([rerun::Radius::new_ui_points(0.75)]),
        )?;
        send_row(
            rec,
            &format!("{root}/waypoints"),
            step,
            t,
            &Points3D::new(pts)
                .with_colors([light])
                .with_radii([rerun::Radius::new_ui_points(3.0)]),
        )?;
    }
    if plan.trajectory_ned.len() >= 2 {
        let pts: Vec<[f32; 3]> = plan.trajectory_ned.iter().map(|&p| enu(p)).collect();
        send_row(
            rec,
            &format!("{root}/trajectory"),
            step,
            t,
            // Planned: thin and light; the flown trail is thick and full colour.
            &LineStrips3D::new([pts])
                .with_colors([with_alpha(light, 200)])
                .with_radii([rerun::Radius::new_ui_points(1.0)])
                // Shown on hover, not drawn: several legs would clutter the scene.
                .with_labels([label])
                .with_show_labels(false),
        )?;
    }
    if options.record_tree && !plan.tree_edges_ned.is_empty() {
        let strips: Vec<Vec<[f32; 3]>> = plan
            .tree_edges_ned
            .iter()
            .map(|&(a, b)| vec![enu(a), enu(b)])
            .collect();
        send_row(
            rec,
            &format!("{root}/tree"),
            step,
            t,
            &LineStrips3D::new(strips)
                .with_colors([Color::from_unmultiplied_rgba(150, 150, 150, 110)])
                .with_radii([rerun::Radius::new_ui_points(0.5)]),
        )?;
    }
    Ok(())
}

/// Draws the marker of contact number `index`, labelled with its UAV, at its time.
pub(super) fn draw_contact(
    rec: &RecordingStream,
    scene: &SceneRecord,
    contact: &ContactRecord,
    index: usize,
) -> Result<(), RecorderError> {
    let path = format!("{}/contacts/{index:03}", layout::WORLD);
    let label = format!(
        "{}: contact with {}",
        scene.uavs.get(contact.uav).map_or("?", |u| u.name.as_str()),
        contact.with
    );
    send_row(
        rec,
        &path,
        contact.step,
        contact.time_s,
        &Points3D::new([enu(contact.position_ned)])
            .with_colors([mark_style(EventKind::Contact).1])
            .with_radii([rerun::Radius::new_ui_points(8.0)])
            .with_labels([label])
            .with_show_labels(true),
    )
}
