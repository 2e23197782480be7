//! Obstacle shapes and static obstacles, and their mapping to parry3d-f64 shapes.
//!
//! Every shape is described in its own local frame and placed by a centre (NED, metres)
//! and a yaw about the NED down axis. Cylinders are always vertical: parry's `Cylinder`
//! lies along its local +Y axis, so [`Shape::local_rotation`] turns it onto +Z.

use glam::{DQuat, DVec3};
use parry3d_f64::math::Pose;
use parry3d_f64::shape::{Cuboid, Cylinder};
use serde::{Deserialize, Serialize};

use super::WorldError;

/// The geometry of an obstacle, in its local frame (centred on the origin).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub enum Shape {
    /// A box. Rotated about the vertical by the obstacle's yaw.
    Cuboid {
        /// Half the box's size along its local x, y, z axes [m] (all > 0).
        half_extents: DVec3,
    },
    /// A vertical cylinder (axis along NED z).
    Cylinder {
        /// Radius [m] (> 0).
        radius_m: f64,
        /// Half the cylinder's height [m] (> 0).
        half_height_m: f64,
    },
}

impl Shape {
    /// Checks the dimensions; `field` is the path used in the error (e.g. `obstacles[2].shape`).
    pub fn validate(&self, field: &str) -> Result<(), WorldError> {
        match *self {
            Shape::Cuboid { half_extents } => {
                for (axis, v) in [
                    ("x", half_extents.x),
                    ("y", half_extents.y),
                    ("z", half_extents.z),
                ] {
                    positive_finite(&format!("{field}.half_extents.{axis}"), v)?;
                }
                Ok(())
            }
            Shape::Cylinder {
                radius_m,
                half_height_m,
            } => {
                positive_finite(&format!("{field}.radius_m"), radius_m)?;
                positive_finite(&format!("{field}.half_height_m"), half_height_m)
            }
        }
    }

    /// Rotation from the parry shape's local frame to the obstacle's (un-yawed) frame:
    /// identity for boxes, +Y → +Z for cylinders.
    pub(crate) fn local_rotation(&self) -> DQuat {
        match self {
            Shape::Cuboid { .. } => DQuat::IDENTITY,
            Shape::Cylinder { .. } => DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2),
        }
    }

    /// The parry shape (local frame, see [`Shape::local_rotation`]).
    pub(crate) fn to_parry(self) -> ParryShape {
        match self {
            Shape::Cuboid { half_extents } => ParryShape::Cuboid(Cuboid::new(half_extents)),
            Shape::Cylinder {
                radius_m,
                half_height_m,
            } => ParryShape::Cylinder(Cylinder::new(half_height_m, radius_m)),
        }
    }

    /// Parry pose of this shape placed at `center_ned` with `yaw_rad`.
    pub(crate) fn pose(&self, center_ned: DVec3, yaw_rad: f64) -> Pose {
        Pose::from_parts(
            center_ned,
            DQuat::from_rotation_z(yaw_rad) * self.local_rotation(),
        )
    }

    /// Radius of the smallest sphere about the centre that holds the shape [m].
    pub fn bounding_radius_m(&self) -> f64 {
        match *self {
            Shape::Cuboid { half_extents } => half_extents.length(),
            Shape::Cylinder {
                radius_m,
                half_height_m,
            } => radius_m.hypot(half_height_m),
        }
    }

    /// Half of the vertical extent [m] (for support surfaces and quick bounds).
    pub fn half_height_m(&self) -> f64 {
        match *self {
            Shape::Cuboid { half_extents } => half_extents.z,
            Shape::Cylinder { half_height_m, .. } => half_height_m,
        }
    }
}

/// A concrete parry shape (no trait object, so `World` stays `Debug + Clone` cheaply).
#[derive(Debug, Clone, Copy)]
pub(crate) enum ParryShape {
    Cuboid(Cuboid),
    Cylinder(Cylinder),
}

impl ParryShape {
    pub(crate) fn as_dyn(&self) -> &dyn parry3d_f64::shape::Shape {
        match self {
            ParryShape::Cuboid(c) => c,
            ParryShape::Cylinder(c) => c,
        }
    }
}

/// A static obstacle: a shape placed in the world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    /// Name shown in errors and recordings.
    pub name: String,
    /// Geometry in the local frame.
    pub shape: Shape,
    /// Centre of the shape, NED [m].
    pub center_ned: DVec3,
    /// Rotation about the NED down axis [rad] (positive turns north towards east).
    #[serde(default)]
    pub yaw_rad: f64,
}

impl Obstacle {
    /// An axis-aligned box from its NED corners `min_ned` and `max_ned` [m].
    pub fn aabb(name: impl Into<String>, min_ned: DVec3, max_ned: DVec3) -> Obstacle {
        Obstacle {
            name: name.into(),
            shape: Shape::Cuboid {
                half_extents: (max_ned - min_ned) * 0.5,
            },
            center_ned: (min_ned + max_ned) * 0.5,
            yaw_rad: 0.0,
        }
    }

    /// A box of `half_extents` [m] centred at `center_ned`, turned by `yaw_rad` about the vertical.
    pub fn cuboid(
        name: impl Into<String>,
        center_ned: DVec3,
        half_extents: DVec3,
        yaw_rad: f64,
    ) -> Obstacle {
        Obstacle {
            name: name.into(),
            shape: Shape::Cuboid { half_extents },
            center_ned,
            yaw_rad,
        }
    }

    /// A vertical cylinder standing on the ground (`z_ned` from `-height_m` to 0) at `base_ned` (x, y used).
    pub fn cylinder(
        name: impl Into<String>,
        base_ned: DVec3,
        radius_m: f64,
        height_m: f64,
    ) -> Obstacle {
        Obstacle {
            name: name.into(),
            shape: Shape::Cylinder {
                radius_m,
                half_height_m: height_m * 0.5,
            },
            center_ned: DVec3::new(base_ned.x, base_ned.y, -height_m * 0.5),
            yaw_rad: 0.0,
        }
    }

    /// A thin wall standing on the ground between the ground points `from_ned` and `to_ned`
    /// (their x, y are used; the wall's base is at `z_ned = 0`), `height_m` tall and
    /// `thickness_m` thick: a box rotated to lie along the line between the points.
    pub fn wall(
        name: impl Into<String>,
        from_ned: DVec3,
        to_ned: DVec3,
        height_m: f64,
        thickness_m: f64,
    ) -> Result<Obstacle, WorldError> {
        let name = name.into();
        let dx = to_ned.x - from_ned.x;
        let dy = to_ned.y - from_ned.y;
        let length_m = dx.hypot(dy);
        let field = format!("wall \"{name}\"");
        positive_finite(
            &format!("{field}.length (distance between its ground points)"),
            length_m,
        )?;
        positive_finite(&format!("{field}.height_m"), height_m)?;
        positive_finite(&format!("{field}.thickness_m"), thickness_m)?;
        Ok(Obstacle {
            name,
            shape: Shape::Cuboid {
                half_extents: DVec3::new(length_m * 0.5, thickness_m * 0.5, height_m * 0.5),
            },
            center_ned: DVec3::new(
                (from_ned.x + to_ned.x) * 0.5,
                (from_ned.y + to_ned.y) * 0.5,
                -height_m * 0.5,
            ),
            yaw_rad: dy.atan2(dx),
        })
    }

    /// Checks shape, centre and yaw; `field` prefixes the error path.
    pub fn validate(&self, field: &str) -> Result<(), WorldError> {
        self.shape.validate(&format!("{field}.shape"))?;
        if !self.center_ned.is_finite() {
            return Err(WorldError::invalid(
                format!("{field}.center_ned"),
                "must be finite",
            ));
        }
        if !self.yaw_rad.is_finite() {
            return Err(WorldError::invalid(
                format!("{field}.yaw_rad"),
                "must be finite",
            ));
        }
        Ok(())
    }

    /// Parry pose of the obstacle.
    pub(crate) fn pose(&self) -> Pose {
        self.shape.pose(self.center_ned, self.yaw_rad)
    }
}

pub(crate) fn positive_finite(field: &str, v: f64) -> Result<(), WorldError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(WorldError::invalid(
            field,
            format!("must be a finite number > 0, got {v}"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cylinder_pose_turns_parry_y_axis_onto_ned_z() {
        let shape = Shape::Cylinder {
            radius_m: 0.5,
            half_height_m: 3.0,
        };
        let pose = shape.pose(DVec3::new(1.0, 2.0, -3.0), 0.7);
        let cyl = shape.to_parry();
        // 2.9 m up the axis is inside; 0.6 m sideways is outside.
        assert!(
            cyl.as_dyn()
                .contains_point(&pose, DVec3::new(1.0, 2.0, -5.9))
        );
        assert!(
            cyl.as_dyn()
                .contains_point(&pose, DVec3::new(1.0, 2.0, -0.1))
        );
        assert!(
            !cyl.as_dyn()
                .contains_point(&pose, DVec3::new(1.6, 2.0, -3.0))
        );
    }

    #[test]
    fn wall_lies_along_its_ground_points() {
        let wall = Obstacle::wall(
            "w",
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(4.0, 4.0, 0.0),
            3.0,
            0.2,
        )
        .expect("valid wall");
        let shape = wall.shape.to_parry();
        let pose = wall.pose();
        assert!(
            shape
                .as_dyn()
                .contains_point(&pose, DVec3::new(3.9, 3.9, -2.9))
        );
        assert!(
            shape
                .as_dyn()
                .contains_point(&pose, DVec3::new(0.1, 0.1, -0.1))
        );
        assert!(
            !shape
                .as_dyn()
                .contains_point(&pose, DVec3::new(2.0, 2.3, -1.0))
        );
        assert!(
            !shape
                .as_dyn()
                .contains_point(&pose, DVec3::new(2.0, 2.0, -3.1))
        );
    }

    #[test]
    fn degenerate_wall_is_a_typed_error_naming_the_wall() {
        let err =
            Obstacle::wall("north", DVec3::ONE, DVec3::ONE, 3.0, 0.2).expect_err("zero length");
        assert!(err.to_string().contains("north"), "{err}");
        let err =
            Obstacle::wall("w", DVec3::ZERO, DVec3::X, 3.0, -0.1).expect_err("negative thickness");
        assert!(err.to_string().contains("thickness_m"), "{err}");
    }

    #[test]
    fn yawed_box_rotates_about_the_vertical() {
        let b = Obstacle::cuboid(
            "b",
            DVec3::ZERO,
            DVec3::new(2.0, 0.1, 1.0),
            std::f64::consts::FRAC_PI_2,
        );
        let s = b.shape.to_parry();
        // After a quarter turn the long side points east (NED y).
        assert!(
            s.as_dyn()
                .contains_point(&b.pose(), DVec3::new(0.0, 1.9, 0.0))
        );
        assert!(
            !s.as_dyn()
                .contains_point(&b.pose(), DVec3::new(1.9, 0.0, 0.0))
        );
    }
}
