//! `[world]` → [`World`]: the bounds, the preset or listed static obstacles, and the moving
//! obstacles with their motions (ENU in the file, NED out), value checks naming each field.

use glam::DVec3;

use super::ScenarioError;
use super::checks::{Result, field, finite3, point, positive};
use super::names::{name_or, printable_name};
use super::raw::{RawMotionKind, RawMoving, RawMovingShape, RawWaypointMode, WorldPreset};
use crate::frames::enu_to_ned;
use crate::world::{Bounds, Motion, MovingObstacle, Obstacle, Shape, WaypointMode, World};

fn moving(m: &RawMoving, i: usize) -> Result<MovingObstacle> {
    let base = format!("world.moving[{i}]");
    let name = name_or(&m.name, "mover", i);
    let p = |k: &str| format!("{base}.{k}");
    let need = |k: &str, v: Option<f64>| -> Result<f64> {
        v.ok_or_else(|| {
            ScenarioError::field(
                p(k),
                format!("is required for this shape/motion of mover \"{name}\""),
            )
        })
    };
    let refuse = |k: &str, present: bool, why: &str| -> Result<()> {
        if present {
            field(p(k), format!("does not apply {why}"))
        } else {
            Ok(())
        }
    };
    let shape = match m.shape {
        RawMovingShape::Cylinder => {
            refuse(
                "half_extents",
                m.half_extents.is_some(),
                "to a cylinder (use radius and height)",
            )?;
            let radius_m = need("radius", m.radius)?;
            let height = need("height", m.height)?;
            positive(&p("radius"), radius_m)?;
            positive(&p("height"), height)?;
            Shape::Cylinder {
                radius_m,
                half_height_m: 0.5 * height,
            }
        }
        RawMovingShape::Box => {
            refuse("radius", m.radius.is_some(), "to a box (use half_extents)")?;
            refuse("height", m.height.is_some(), "to a box (use half_extents)")?;
            let h = m
                .half_extents
                .ok_or_else(|| ScenarioError::field(p("half_extents"), "is required for a box"))?;
            for v in h {
                positive(&p("half_extents"), v)?;
            }
            // ENU extents (east, north, up) → NED (north, east, down).
            Shape::Cuboid {
                half_extents: DVec3::new(h[1], h[0], h[2]),
            }
        }
    };
    let linear = m.start.is_some() || m.velocity.is_some();
    let waypoints = m.points.is_some() || m.speed.is_some() || m.mode.is_some();
    let circular = m.orbit_center.is_some()
        || m.orbit_radius.is_some()
        || m.angular_speed_deg_s.is_some()
        || m.phase_deg.is_some();
    let motion = match m.motion {
        RawMotionKind::Linear => {
            refuse("points", waypoints, "to a linear motion (start, velocity)")?;
            refuse(
                "orbit_center",
                circular,
                "to a linear motion (start, velocity)",
            )?;
            let start = m.start.ok_or_else(|| {
                ScenarioError::field(p("start"), "is required for a linear motion")
            })?;
            let velocity = m.velocity.ok_or_else(|| {
                ScenarioError::field(p("velocity"), "is required for a linear motion")
            })?;
            Motion::Linear {
                start_ned: point(&p("start"), start)?,
                velocity_ned: point(&p("velocity"), velocity)?,
            }
        }
        RawMotionKind::Waypoints => {
            refuse(
                "start",
                linear,
                "to a waypoint motion (points, speed, mode)",
            )?;
            refuse(
                "orbit_center",
                circular,
                "to a waypoint motion (points, speed, mode)",
            )?;
            let points = m.points.as_ref().ok_or_else(|| {
                ScenarioError::field(p("points"), "is required for a waypoint motion")
            })?;
            if points.len() < 2 {
                return field(
                    p("points"),
                    format!("needs at least 2 points, got {}", points.len()),
                );
            }
            let points_ned = points
                .iter()
                .enumerate()
                .map(|(k, q)| point(&format!("{base}.points[{k}]"), *q))
                .collect::<Result<Vec<_>>>()?;
            let speed_m_s = need("speed", m.speed)?;
            positive(&p("speed"), speed_m_s)?;
            let mode = match m.mode.unwrap_or_default() {
                RawWaypointMode::Loop => WaypointMode::Loop,
                RawWaypointMode::PingPong => WaypointMode::PingPong,
                RawWaypointMode::Stop => WaypointMode::Stop,
            };
            Motion::Waypoints {
                points_ned,
                speed_m_s,
                mode,
            }
        }
        RawMotionKind::Circular => {
            refuse(
                "start",
                linear,
                "to a circular motion (orbit_center, orbit_radius, angular_speed_deg_s, phase_deg)",
            )?;
            refuse(
                "points",
                waypoints,
                "to a circular motion (orbit_center, orbit_radius, angular_speed_deg_s, phase_deg)",
            )?;
            let center = m.orbit_center.ok_or_else(|| {
                ScenarioError::field(p("orbit_center"), "is required for a circular motion")
            })?;
            let radius_m = need("orbit_radius", m.orbit_radius)?;
            positive(&p("orbit_radius"), radius_m)?;
            let omega_enu = need("angular_speed_deg_s", m.angular_speed_deg_s)?.to_radians();
            let phase_enu = m.phase_deg.unwrap_or(0.0).to_radians();
            if !omega_enu.is_finite() || !phase_enu.is_finite() {
                return field(p("angular_speed_deg_s"), "must be finite");
            }
            // ENU angles run from east towards north; NED ones from north towards east:
            // φ_ned = 90° − φ_enu, so the angular speed changes sign.
            Motion::Circular {
                center_ned: point(&p("orbit_center"), center)?,
                radius_m,
                angular_speed_rad_s: -omega_enu,
                phase_rad: std::f64::consts::FRAC_PI_2 - phase_enu,
            }
        }
    };
    Ok(MovingObstacle {
        name,
        shape,
        motion,
        yaw_rad: -m.yaw_deg.to_radians(),
    })
}

pub(super) fn world(raw: &super::raw::RawWorld) -> Result<World> {
    let preset = match raw.preset {
        WorldPreset::Paper => World::paper_scene(),
        WorldPreset::Empty => World::default(),
    };
    let preset_bounds = *preset.bounds();
    let bounds = match (raw.bounds_min, raw.bounds_max) {
        (None, None) => preset_bounds,
        (lo, hi) => {
            let lo_enu = match lo {
                Some(v) => finite3("world.bounds_min", v)?,
                None => crate::frames::ned_to_enu(preset_bounds.min_ned)
                    .min(crate::frames::ned_to_enu(preset_bounds.max_ned)),
            };
            let hi_enu = match hi {
                Some(v) => finite3("world.bounds_max", v)?,
                None => crate::frames::ned_to_enu(preset_bounds.min_ned)
                    .max(crate::frames::ned_to_enu(preset_bounds.max_ned)),
            };
            if !(lo_enu.cmplt(hi_enu).all()) {
                return field(
                    "world.bounds_max",
                    format!(
                        "must exceed world.bounds_min on every axis: {:?} vs {:?}",
                        hi_enu.to_array(),
                        lo_enu.to_array()
                    ),
                );
            }
            let a = enu_to_ned(lo_enu);
            let b = enu_to_ned(hi_enu);
            // Checked above: finite, and max above min on every axis (`Bounds::new`'s own
            // message would name its NED fields).
            Bounds::new(a.min(b), a.max(b)).map_err(|_| {
                ScenarioError::field(
                    "world.bounds_max",
                    "must exceed world.bounds_min on every axis",
                )
            })?
        }
    };
    let mut obstacles: Vec<Obstacle> = preset.obstacles().to_vec();
    for (i, b) in raw.boxes.iter().enumerate() {
        let path = format!("world.boxes[{i}]");
        let center = point(&format!("{path}.center"), b.center)?;
        for v in b.half_extents {
            positive(&format!("{path}.half_extents"), v)?;
        }
        if !b.yaw_deg.is_finite() {
            return field(format!("{path}.yaw_deg"), "must be finite");
        }
        let h = b.half_extents;
        // ENU yaw turns east towards north; with the extents swapped into NED order the NED
        // yaw (north towards east) is its negative.
        obstacles.push(Obstacle::cuboid(
            name_or(&b.name, "box", i),
            center,
            DVec3::new(h[1], h[0], h[2]),
            -b.yaw_deg.to_radians(),
        ));
    }
    for (i, c) in raw.cylinders.iter().enumerate() {
        let path = format!("world.cylinders[{i}]");
        let center = point(&format!("{path}.center"), c.center)?;
        positive(&format!("{path}.radius"), c.radius)?;
        positive(&format!("{path}.height"), c.height)?;
        obstacles.push(Obstacle {
            name: name_or(&c.name, "cylinder", i),
            shape: Shape::Cylinder {
                radius_m: c.radius,
                half_height_m: 0.5 * c.height,
            },
            center_ned: center,
            yaw_rad: 0.0,
        });
    }
    for (i, w) in raw.walls.iter().enumerate() {
        let path = format!("world.walls[{i}]");
        let from = finite3(&format!("{path}.from"), [w.from[0], w.from[1], 0.0])?;
        let to = finite3(&format!("{path}.to"), [w.to[0], w.to[1], 0.0])?;
        let length = from.distance(to);
        if length <= 0.0 {
            return field(
                format!("{path}.to"),
                "must differ from `from` (a wall needs a length)",
            );
        }
        positive(&format!("{path}.height"), w.height)?;
        positive(&format!("{path}.thickness"), w.thickness)?;
        if !w.base_z.is_finite() {
            return field(format!("{path}.base_z"), "must be finite");
        }
        let mid_enu = DVec3::new(
            0.5 * (from.x + to.x),
            0.5 * (from.y + to.y),
            w.base_z + 0.5 * w.height,
        );
        let dir_ned = enu_to_ned(to - from);
        obstacles.push(Obstacle::cuboid(
            name_or(&w.name, "wall", i),
            enu_to_ned(mid_enu),
            DVec3::new(0.5 * length, 0.5 * w.thickness, 0.5 * w.height),
            dir_ned.y.atan2(dir_ned.x),
        ));
    }
    let movers = raw
        .moving
        .iter()
        .enumerate()
        .map(|(i, m)| moving(m, i))
        .collect::<Result<Vec<_>>>()?;
    // Each obstacle's name with the key that names it (a preset's names are no key).
    let preset_names = preset.obstacles().iter().map(|o| (o.name.as_str(), None));
    let named = |kind: &'static str| {
        move |(i, n): (usize, &Option<String>)| {
            Some(match n {
                Some(_) => format!("world.{kind}[{i}].name"),
                None => format!("world.{kind}[{i}]"),
            })
        }
    };
    let keys = raw
        .boxes
        .iter()
        .map(|b| &b.name)
        .enumerate()
        .map(named("boxes"))
        .chain(
            raw.cylinders
                .iter()
                .map(|c| &c.name)
                .enumerate()
                .map(named("cylinders")),
        )
        .chain(
            raw.walls
                .iter()
                .map(|w| &w.name)
                .enumerate()
                .map(named("walls")),
        )
        .chain(
            raw.moving
                .iter()
                .map(|m| &m.name)
                .enumerate()
                .map(named("moving")),
        );
    let names: Vec<(&str, Option<String>)> = preset_names
        .chain(
            obstacles[preset.obstacles().len()..]
                .iter()
                .map(|o| o.name.as_str())
                .chain(movers.iter().map(|m| m.name.as_str()))
                .zip(keys),
        )
        .collect();
    for (k, (name, key)) in names.iter().enumerate() {
        let key = key.as_deref().unwrap_or("world");
        printable_name(key, name)?;
        if let Some((_, first_key)) = names[..k].iter().find(|(n, _)| n == name) {
            let other = match first_key.as_deref() {
                None => "an obstacle of world.preset".to_owned(),
                Some(p) if p.ends_with(".name") => p.to_owned(),
                Some(p) => format!("{p} (its default name)"),
            };
            let this = if key.ends_with(".name") {
                ""
            } else {
                "its default name "
            };
            return field(
                key,
                format!(
                    "{this}{name:?} is already the name of {other} (obstacle names must be unique)"
                ),
            );
        }
    }
    // The checks above and in `world_limits` cover what `World::new` checks; should one
    // still fail, its message names the core's fields, so say that it is the world's.
    World::new(bounds, obstacles, movers)
        .map_err(|e| ScenarioError::field("world", format!("the world cannot be built: {e}")))
}
