//! Ranges of the `[world]` keys: coordinates and sizes within the largest world, mover
//! speeds, counts (with the helpers and constants of [`super::checks`]).

use super::checks::{
    MAX_MOVER_POINTS, MAX_MOVER_SPEED_M_S, MAX_MOVERS, MAX_OBSTACLES, Result, closed, coordinates,
    count, field, open_lo, size,
};
use super::raw::{RawMotionKind, RawWorld};

/// `[world]` after its own checks: coordinates, sizes, mover speeds and counts.
pub(super) fn world(w: &RawWorld) -> Result<()> {
    for (path, v) in [
        ("world.bounds_min", w.bounds_min),
        ("world.bounds_max", w.bounds_max),
    ] {
        if let Some(v) = v {
            coordinates(path, &v)?;
        }
    }
    count(
        "world",
        w.boxes.len() + w.cylinders.len() + w.walls.len(),
        0,
        MAX_OBSTACLES,
        "static obstacles (boxes, cylinders and walls together; every collision query visits each)",
    )?;
    count(
        "world.moving",
        w.moving.len(),
        0,
        MAX_MOVERS,
        "moving obstacles",
    )?;
    for (i, b) in w.boxes.iter().enumerate() {
        let p = format!("world.boxes[{i}]");
        coordinates(&format!("{p}.center"), &b.center)?;
        for h in b.half_extents {
            size(&format!("{p}.half_extents"), h)?;
        }
        closed(
            &format!("{p}.yaw_deg"),
            b.yaw_deg,
            -360.0,
            360.0,
            "°",
            "one turn either way",
        )?;
    }
    for (i, c) in w.cylinders.iter().enumerate() {
        let p = format!("world.cylinders[{i}]");
        coordinates(&format!("{p}.center"), &c.center)?;
        size(&format!("{p}.radius"), c.radius)?;
        size(&format!("{p}.height"), c.height)?;
    }
    for (i, wall) in w.walls.iter().enumerate() {
        let p = format!("world.walls[{i}]");
        coordinates(&format!("{p}.from"), &wall.from)?;
        coordinates(&format!("{p}.to"), &wall.to)?;
        coordinates(&format!("{p}.base_z"), &[wall.base_z])?;
        size(&format!("{p}.height"), wall.height)?;
        size(&format!("{p}.thickness"), wall.thickness)?;
    }
    for (i, m) in w.moving.iter().enumerate() {
        mover(m, i)?;
    }
    Ok(())
}

fn mover(m: &super::raw::RawMoving, i: usize) -> Result<()> {
    let p = |k: &str| format!("world.moving[{i}].{k}");
    let speed_why = "the fastest mover the look-ahead and the sampler are sized for";
    for (k, v) in [("radius", m.radius), ("height", m.height)] {
        if let Some(v) = v {
            size(&p(k), v)?;
        }
    }
    if let Some(h) = m.half_extents {
        for v in h {
            size(&p("half_extents"), v)?;
        }
    }
    closed(
        &p("yaw_deg"),
        m.yaw_deg,
        -360.0,
        360.0,
        "°",
        "one turn either way",
    )?;
    match m.motion {
        RawMotionKind::Linear => {
            if let Some(s) = m.start {
                coordinates(&p("start"), &s)?;
            }
            if let Some(v) = m.velocity {
                let speed = glam::DVec3::from_array(v).length();
                closed(
                    &p("velocity"),
                    speed,
                    0.0,
                    MAX_MOVER_SPEED_M_S,
                    " m/s (its length)",
                    speed_why,
                )?;
            }
        }
        RawMotionKind::Waypoints => {
            if let Some(points) = &m.points {
                count(&p("points"), points.len(), 2, MAX_MOVER_POINTS, "waypoints")?;
                for (k, q) in points.iter().enumerate() {
                    coordinates(&format!("world.moving[{i}].points[{k}]"), q)?;
                }
                for (k, w) in points.windows(2).enumerate() {
                    let d = glam::DVec3::from_array(w[0]).distance(glam::DVec3::from_array(w[1]));
                    if d < 0.01 {
                        return field(
                            format!("world.moving[{i}].points[{}]", k + 1),
                            format!(
                                "is {d:e} m from the point before it; consecutive waypoints must be at least 0.01 m apart (each arrival is a turn the sampler must follow)"
                            ),
                        );
                    }
                }
            }
            if let Some(s) = m.speed {
                open_lo(&p("speed"), s, 0.0, MAX_MOVER_SPEED_M_S, " m/s", speed_why)?;
            }
        }
        RawMotionKind::Circular => {
            if let Some(c) = m.orbit_center {
                coordinates(&p("orbit_center"), &c)?;
            }
            if let Some(r) = m.orbit_radius {
                size(&p("orbit_radius"), r)?;
            }
            if let Some(w) = m.angular_speed_deg_s {
                closed(
                    &p("angular_speed_deg_s"),
                    w.abs(),
                    0.0,
                    3600.0,
                    "°/s (absolute value)",
                    "ten turns a second",
                )?;
                let rim = w.abs().to_radians() * m.orbit_radius.unwrap_or(0.0);
                if rim > MAX_MOVER_SPEED_M_S {
                    return field(
                        p("angular_speed_deg_s"),
                        format!(
                            "{w} °/s on orbit_radius {} m is a rim speed of {rim:.1} m/s, above the {MAX_MOVER_SPEED_M_S} m/s {speed_why}",
                            m.orbit_radius.unwrap_or(0.0)
                        ),
                    );
                }
            }
            if let Some(ph) = m.phase_deg {
                closed(
                    &p("phase_deg"),
                    ph,
                    -360.0,
                    360.0,
                    "°",
                    "one turn either way",
                )?;
            }
        }
    }
    Ok(())
}
