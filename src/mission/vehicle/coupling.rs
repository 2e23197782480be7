//! Couplings: what ties a vehicle to the payload body, stepped by the world at every physics
//! step ([`super::PhysicalWorld`]).
//!
//! Two kinds. The rigid grip: the payload moves with its holder (a point mass at the
//! holder's centre) and its mass is part of the holder's plant, shared evenly while two
//! vehicles hold it (the mid-air shared hold: two couplings on one load). A grip closed on a
//! payload that rests on a platform leaves its weight on the platform until the holder has
//! climbed `payload.lift_m` above the grip point (the plant takes it on in proportion to the
//! climb), or dragged it off the platform's edge: that instant is the lift-off.
//!
//! The cable hook (`payload.attach = "cable"`, issue 30): the holder's plant carries none of
//! the load; the holder and the load are integrated together in a [`crate::physics::BodySet`]
//! (`sling.rs`), so the cable's tension is a force on the plant. The load stays on its
//! support until the cable pulls more than its weight (the lift-off), and lands when lowered.
//!
//! **Adding a coupling kind**: a variant of [`Coupling`] with its state, its share of the
//! load for the holder's plant in [`Coupling::plant_load_kg`] and, in `custody.rs`'s
//! `LoadBody::follow` (or the world's body set), how the load moves while it holds it.

use glam::DVec3;

use crate::dynamics::QuadState;
use crate::world::World;

/// A coupling between one vehicle and the payload.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Coupling {
    /// The gripper holds the payload rigidly.
    Rigid(RigidGrip),
    /// The hook holds the payload on a cable (the world's body set moves both).
    Cable(CableHook),
}

/// A cable hook.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CableHook {
    /// The holding vehicle (its index in relay order).
    pub holder: usize,
    /// The load still rests on the surface it was hooked on (no lift-off yet).
    pub on_support: bool,
}

/// The rigid grip.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidGrip {
    /// The holding vehicle (its index in relay order).
    pub holder: usize,
    /// Where the holder's centre was when it gripped the payload still resting on its
    /// platform, NED [m]; `None` once lifted off (or gripped in the air).
    pub support_grip_ned: Option<DVec3>,
}

/// How a rigid grip on a platform's payload takes the weight on.
#[derive(Debug, Clone, Copy)]
pub struct LiftRamp<'a> {
    /// The support surfaces.
    pub world: &'a World,
    /// Climb above the grip point over which the weight comes on [m] (0: at once).
    pub lift_m: f64,
}

impl Coupling {
    /// A rigid grip by `holder`, the payload left on its platform at `support_grip_ned`
    /// (`None`: it hangs from the holder at once).
    pub fn rigid(holder: usize, support_grip_ned: Option<DVec3>) -> Coupling {
        Coupling::Rigid(RigidGrip {
            holder,
            support_grip_ned,
        })
    }

    /// The vehicle it ties to the payload.
    pub fn holder(&self) -> usize {
        match self {
            Coupling::Rigid(g) => g.holder,
            Coupling::Cable(h) => h.holder,
        }
    }

    /// Where the holder gripped the payload still resting on its platform, NED [m].
    pub fn support_grip_ned(&self) -> Option<DVec3> {
        match self {
            Coupling::Rigid(g) => g.support_grip_ned,
            Coupling::Cable(_) => None,
        }
    }

    /// The payload mass the holder's plant carries at a step that starts in `holder` [kg],
    /// `share_kg` being its share of the load; `true` with it when the payload leaves its
    /// platform at this step (the coupling then holds it in the air).
    pub fn plant_load_kg(
        &mut self,
        share_kg: f64,
        holder: &QuadState,
        ramp: LiftRamp<'_>,
    ) -> (f64, bool) {
        match self {
            // The tension acts on the plant instead (the world's body set).
            Coupling::Cable(_) => (0.0, false),
            Coupling::Rigid(g) => {
                let Some(grip) = g.support_grip_ned else {
                    return (share_kg, false);
                };
                // The weight comes on as the holder climbs off its grip point, or at once if
                // it drags the payload sideways off the edge of its platform.
                let p = holder.position_ned;
                let climb = grip.z - p.z;
                let dragged_off = !same_platform(ramp.world, grip, p);
                let fraction = if ramp.lift_m > 0.0 && !dragged_off {
                    (climb / ramp.lift_m).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                let lifted = fraction >= 1.0;
                if lifted {
                    g.support_grip_ned = None;
                }
                (share_kg * fraction, lifted)
            }
        }
    }
}

/// Whether a payload gripped at `grip_ned` and dragged level to below `p_ned` still rests on
/// the surface it was gripped on (the top under it is as high as the one under the grip,
/// within 1 cm).
fn same_platform(world: &World, grip_ned: DVec3, p_ned: DVec3) -> bool {
    let dragged = DVec3::new(p_ned.x, p_ned.y, grip_ned.z);
    match (
        world.support_height_below(grip_ned),
        world.support_height_below(dragged),
    ) {
        (Some(a), Some(b)) => (a - b).abs() < 0.01,
        _ => false,
    }
}
