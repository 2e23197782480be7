//! A cable's holder and its load integrated together: one [`BodySet`] of the holding
//! vehicle's plant and the point load on one cable, stepped by the world at the physics rate
//! while the hook holds (`payload.attach = "cable"`).
//!
//! The load's support is modelled around the body set, at each step's end: a load resting on
//! a surface is held still by it ([`BodySet::set_load_supported`]: the taut cable then pulls
//! its vehicle as an anchor would) until the cable's upward pull `t q_z` reaches its weight,
//! the lift-off; a free load whose sphere reaches the surface below it lands there (stopped:
//! an inelastic touch-down) and is supported again, so lowering it slackens the cable. Both
//! are detected at the end of the physics step (to 1 ms, not located inside it as the cable's
//! own switches are). Horizontal pulls on a resting load are taken by friction (it does not
//! slide).

use glam::DVec3;

use super::PlantInput;
use crate::dynamics::{ConfigError, QuadState, QuadrotorParams};
use crate::physics::{BodySet, Cable, CableMode, LoadForcing, Motion, PointLoad, Vehicle as Body};
use crate::world::World;

/// What became of the load over one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct SlingStep {
    /// The holder's plant at the step's end.
    pub state: QuadState,
    /// The load's position and velocity at the step's end, NED [m], [m/s].
    pub load_ned: DVec3,
    pub load_velocity_ned: DVec3,
    /// The cable's tension at the step's end [N] (zero when slack).
    pub tension_n: f64,
    /// Taut at the step's end.
    pub taut: bool,
    /// The load left its support at this step.
    pub lifted_off: bool,
    /// The load came to rest on a surface at this step.
    pub landed: bool,
}

/// The hooked load after one physics step of a tick, for the referee (safety and figures).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlingSample {
    /// The physics step of the tick after which this is (1-based, as the UAVs' paths).
    pub step: u32,
    /// The holder's centre, NED [m].
    pub holder_ned: DVec3,
    /// The load's centre, NED [m].
    pub load_ned: DVec3,
    /// The cable's tension [N] (zero when slack).
    pub tension_n: f64,
    /// The cable is taut.
    pub taut: bool,
    /// The load rests on a surface.
    pub resting: bool,
}

/// A hooked load over one tick: its holder and its samples (empty when no hook held it).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SlingTrace {
    /// The holder (relay order), `None` when no hook held the load this tick.
    pub holder: Option<usize>,
    /// The load's radius [m].
    pub load_radius_m: f64,
    /// One sample per physics step the hook held it.
    pub samples: Vec<SlingSample>,
    /// The load is judged with another trace (a team's: each member's cable has its own
    /// trace, the load's contacts are judged with the first member's).
    pub load_judged_elsewhere: bool,
}

/// The holder, the load and the cable between them.
#[derive(Debug, Clone)]
pub(super) struct Sling {
    set: BodySet,
    /// The holding vehicle (relay order).
    pub holder: usize,
    support: Support,
    /// The load's drag coefficient `½ ρ C_D A` [kg/m].
    drag_kg_m: f64,
}

/// The load's support, judged at each step's end around a body set of one load (load 0) on
/// any number of cables: a cable's holder ([`Sling`]) or a team's members
/// ([`super::team::TeamSling`]).
#[derive(Debug, Clone)]
pub(super) struct Support {
    radius_m: f64,
    weight_n: f64,
    /// The surface below the load where it was last looked up: `(where, its top's z)`, NED
    /// [m]; looked up again once the load has moved [`SURFACE_CACHE_M`] level from there.
    surface: Option<(DVec3, Option<f64>)>,
}

impl Support {
    /// The support of a load of `weight_n` [N] and sphere `radius_m` [m].
    pub fn new(weight_n: f64, radius_m: f64) -> Support {
        Support {
            radius_m,
            weight_n,
            surface: None,
        }
    }

    /// The load's radius [m].
    pub fn radius_m(&self) -> f64 {
        self.radius_m
    }

    /// After a step of `set` that began with the load at `before` (NED [m]): a resting load
    /// lifts off once its taut cables' upward pull `Σ t_i q_z,i` reaches its weight; a free
    /// one whose sphere reaches the surface below it comes to rest there (never stretching a
    /// cable). Returns `(lifted_off, landed)`.
    pub fn judge(&mut self, set: &mut BodySet, before: DVec3, world: &World) -> (bool, bool) {
        let (mut lifted_off, mut landed) = (false, false);
        if set.load_supported(0) {
            let load_ned = set.loads()[0].position_ned;
            let (mut pull_up_n, mut taut) = (0.0, false);
            for (c, status) in set.cables().iter().zip(set.status()) {
                let r = load_ned - set.vehicles()[c.vehicle].state.position_ned;
                // q_z t: the cable's pull on the load, upward (q from vehicle to load, NED).
                pull_up_n += status.tension_n * r.z / r.length();
                taut |= status.mode == CableMode::Taut;
            }
            if taut && pull_up_n >= self.weight_n {
                set.set_load_supported(0, false);
                lifted_off = true;
            }
        } else {
            let load = set.loads()[0];
            let bottom = before + DVec3::Z * self.radius_m;
            let stale = self
                .surface
                .is_none_or(|(at, _)| (at - bottom).truncate().length() > SURFACE_CACHE_M);
            if stale {
                self.surface = Some((bottom, world.support_height_below(bottom - DVec3::Z * 1e-9)));
            }
            let top = self.surface.and_then(|(_, top)| top);
            let touches = top.is_some_and(|top_z| load.position_ned.z + self.radius_m >= top_z);
            if touches && load.velocity_ned.z >= 0.0 {
                let top_z = top.unwrap_or(load.position_ned.z + self.radius_m);
                let rest = DVec3::new(
                    load.position_ned.x,
                    load.position_ned.y,
                    top_z - self.radius_m,
                );
                // Landing never stretches a cable: the load stops at its length if need be.
                let stretches = set.cables().iter().any(|c| {
                    rest.distance(set.vehicles()[c.vehicle].state.position_ned) > c.length_m
                });
                let rest = if stretches { load.position_ned } else { rest };
                if set.set_load_state(0, rest, DVec3::ZERO).is_ok() {
                    set.set_load_supported(0, true);
                    landed = true;
                }
            }
        }
        (lifted_off, landed)
    }
}

/// How far the load moves level before the surface below it is looked up again [m] (a ray
/// cast per physics step cost a third of the cable relay's run time).
const SURFACE_CACHE_M: f64 = 0.02;

impl Sling {
    /// `holder` (its plant `params`, `state`) hooked on a load of `mass_kg` at `load_ned`
    /// (moving at `load_velocity_ned`; `supported`: resting on a surface) by a cable of
    /// `length_m`; `radius_m` the load's sphere, `drag_kg_m` its drag coefficient.
    #[allow(clippy::too_many_arguments)]
    pub fn hook(
        holder: usize,
        params: &QuadrotorParams,
        state: QuadState,
        mass_kg: f64,
        load_ned: DVec3,
        load_velocity_ned: DVec3,
        supported: bool,
        length_m: f64,
        radius_m: f64,
        drag_kg_m: f64,
    ) -> Result<Sling, ConfigError> {
        let g = params.gravity_m_s2;
        let mut set = BodySet::new(
            g,
            vec![Body {
                params: params.clone(),
                state,
                motion: Motion::Free,
            }],
            vec![PointLoad {
                mass_kg,
                position_ned: load_ned,
                velocity_ned: load_velocity_ned,
            }],
            vec![Cable {
                vehicle: 0,
                load: 0,
                length_m,
            }],
        )?;
        if supported {
            set.set_load_supported(0, true);
        }
        Ok(Sling {
            set,
            holder,
            support: Support::new(mass_kg * g, radius_m),
            drag_kg_m,
        })
    }

    /// The load's radius [m].
    pub fn radius_m(&self) -> f64 {
        self.support.radius_m()
    }

    /// Whether the load rests on a surface.
    pub fn supported(&self) -> bool {
        self.set.load_supported(0)
    }

    /// One physics step of `dt_s` with the holder's rotors and airframe driven by `input`,
    /// the load dragged by the air it flies in; the load's support judged at its end on
    /// `world`.
    pub fn step(&mut self, dt_s: f64, input: &PlantInput, world: &World) -> SlingStep {
        let before = self.set.loads()[0].position_ned;
        self.set.set_command(0, input.command, input.disturbance);
        self.set
            .set_load_forcing(0, load_forcing(input.air_ned, self.drag_kg_m));
        self.set.step(dt_s);
        let (lifted_off, landed) = self.support.judge(&mut self.set, before, world);
        let load = self.set.loads()[0];
        let status = self.set.status()[0];
        SlingStep {
            state: self.set.vehicles()[0].state,
            load_ned: load.position_ned,
            load_velocity_ned: load.velocity_ned,
            tension_n: status.tension_n,
            taut: status.mode == CableMode::Taut,
            lifted_off,
            landed,
        }
    }
}

/// What acts on a hanging load in the air `air_ned` [m/s] of a wind fault: the drag of a
/// coefficient `drag_kg_m` [kg/m]; nothing without a wind (as on the UAVs' airframes).
pub(super) fn load_forcing(air_ned: Option<DVec3>, drag_kg_m: f64) -> LoadForcing {
    match air_ned {
        Some(air) => LoadForcing {
            force_ned_n: DVec3::ZERO,
            wind_ned_m_s: air,
            drag_kg_m,
        },
        None => LoadForcing::default(),
    }
}
