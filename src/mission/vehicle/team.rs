//! A team's members and their load integrated together (issue 31): one [`BodySet`] of every
//! member's plant and the point load on one cable per member, stepped at the physics rate,
//! with the load's support and lift-off judged as for one cable ([`Support`]: it lifts off
//! once the taut cables' upward pull together reaches its weight, and lands on the surface
//! below it).
//!
//! The world hooks one (`team_world.rs`, in `PhysicalWorld::fly_span` beside the one-cable
//! [`super::sling::Sling`]); no mission builds a team's plan yet.

use glam::DVec3;

use super::PlantInput;
use super::sling::{Support, load_forcing};
use crate::dynamics::{ConfigError, QuadState, QuadrotorParams};
use crate::physics::{BodySet, Cable, CableMode, Motion, PointLoad, Vehicle as Body};
use crate::world::World;

/// One member hooked on the team's load.
#[derive(Debug, Clone)]
pub struct HookedMember {
    /// Its plant's parameters.
    pub params: QuadrotorParams,
    /// Its plant's state at the hook.
    pub state: QuadState,
    /// Its cable's length [m].
    pub cable_m: f64,
}

/// What became of the team's bodies over one step.
#[derive(Debug, Clone, PartialEq)]
pub struct TeamStep {
    /// Each member's plant at the step's end, in seat order.
    pub states: Vec<QuadState>,
    /// The load's position and velocity at the step's end, NED [m], [m/s].
    pub load_ned: DVec3,
    pub load_velocity_ned: DVec3,
    /// Each cable's tension at the step's end [N] (zero when slack), in seat order.
    pub tensions_n: Vec<f64>,
    /// Each cable taut at the step's end.
    pub taut: Vec<bool>,
    /// The load left its support at this step.
    pub lifted_off: bool,
    /// The load came to rest on a surface at this step.
    pub landed: bool,
}

/// The team's members, their load and a cable from each.
#[derive(Debug, Clone)]
pub struct TeamSling {
    set: BodySet,
    /// The members by vehicle index, in seat order.
    pub members: Vec<usize>,
    support: Support,
    /// The load's drag coefficient `½ ρ C_D A` [kg/m].
    drag_kg_m: f64,
}

impl TeamSling {
    /// `members` (vehicle indices, seat order) hooked as `hooked` on a load of `mass_kg` at
    /// `load_ned` moving at `load_velocity_ned` (`supported`: resting on a surface), its sphere
    /// `radius_m` and drag coefficient `drag_kg_m` [kg/m]. Every member's gravity must be the
    /// first's.
    #[allow(clippy::too_many_arguments)]
    pub fn hook(
        members: Vec<usize>,
        hooked: Vec<HookedMember>,
        mass_kg: f64,
        load_ned: DVec3,
        load_velocity_ned: DVec3,
        supported: bool,
        radius_m: f64,
        drag_kg_m: f64,
    ) -> Result<TeamSling, ConfigError> {
        let Some(first) = hooked.first() else {
            return Err(ConfigError::new("members", "a team needs a member"));
        };
        if members.len() != hooked.len() {
            return Err(ConfigError::new(
                "members",
                format!("{} members, {} hooked", members.len(), hooked.len()),
            ));
        }
        let g = first.params.gravity_m_s2;
        let cables = hooked
            .iter()
            .enumerate()
            .map(|(i, m)| Cable {
                vehicle: i,
                load: 0,
                length_m: m.cable_m,
            })
            .collect();
        let bodies = hooked
            .into_iter()
            .map(|m| Body {
                params: m.params,
                state: m.state,
                motion: Motion::Free,
            })
            .collect();
        let load = PointLoad {
            mass_kg,
            position_ned: load_ned,
            velocity_ned: load_velocity_ned,
        };
        let mut set = BodySet::new(g, bodies, vec![load], cables)?;
        if supported {
            set.set_load_supported(0, true);
        }
        Ok(TeamSling {
            set,
            members,
            support: Support::new(mass_kg * g, radius_m),
            drag_kg_m,
        })
    }

    /// Whether the load rests on a surface.
    pub fn supported(&self) -> bool {
        self.set.load_supported(0)
    }

    /// One physics step of `dt_s` with member `i`'s rotors and airframe driven by
    /// `inputs[i]`, the load dragged by the mean of the air its members fly in (those a wind
    /// acts on); the load's support judged at its end on `world`.
    pub fn step(&mut self, dt_s: f64, inputs: &[PlantInput], world: &World) -> TeamStep {
        debug_assert_eq!(inputs.len(), self.members.len());
        let before = self.set.loads()[0].position_ned;
        for (i, input) in inputs.iter().enumerate() {
            self.set.set_command(i, input.command, input.disturbance);
        }
        let (sum, n) = inputs
            .iter()
            .filter_map(|i| i.air_ned)
            .fold((DVec3::ZERO, 0u32), |(sum, n), w| (sum + w, n + 1));
        let air = (n > 0).then(|| sum / f64::from(n));
        self.set
            .set_load_forcing(0, load_forcing(air, self.drag_kg_m));
        self.set.step(dt_s);
        let (lifted_off, landed) = self.support.judge(&mut self.set, before, world);
        let load = self.set.loads()[0];
        TeamStep {
            states: self.set.vehicles().iter().map(|v| v.state).collect(),
            load_ned: load.position_ned,
            load_velocity_ned: load.velocity_ned,
            tensions_n: self.set.status().iter().map(|s| s.tension_n).collect(),
            taut: self
                .set
                .status()
                .iter()
                .map(|s| s.mode == CableMode::Taut)
                .collect(),
            lifted_off,
            landed,
        }
    }
}
