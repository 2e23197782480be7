//! The body set: its bodies, cables and inputs, validation, and the buffers a step reuses
//! (the resolution of the cables at a switch is in `resolve.rs`).

use super::solve::MAX_CABLES;
use super::{Cable, CableEvent, CableMode, CableStatus, LoadForcing, Motion, PointLoad, Vehicle};
use crate::DVec3;
use crate::dynamics::rpy::Trig;
use crate::dynamics::{
    ActuatorCommand, ConfigError, Disturbance, Kinematic, QuadState, RotorProfile, StepConstants,
    require_positive,
};

/// A cable this much shorter than its length [m], or closer, is "at its length" when the
/// cables are resolved (it may pull or snap).
pub(crate) const AT_LENGTH_M: f64 = 1e-9;
/// Relative speeds along a cable below this [m/s] count as zero when resolving.
pub(crate) const SPEED_TOLERANCE_M_S: f64 = 1e-9;

/// A load's integrated state.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct LoadKin {
    pub(crate) p: DVec3,
    pub(crate) v: DVec3,
}

/// Every body's integrated state (or its derivative), in set order.
#[derive(Debug, Clone, Default)]
pub(crate) struct SetState {
    pub(crate) vehicles: Vec<Kinematic>,
    pub(crate) loads: Vec<LoadKin>,
}

/// Buffers reused by every step (no allocation after the first).
#[derive(Debug, Clone, Default)]
pub(crate) struct Scratch {
    pub(crate) x0: SetState,
    pub(crate) x1: SetState,
    pub(crate) stage: SetState,
    pub(crate) k: [SetState; 4],
    pub(crate) trig0: Vec<Trig>,
    pub(crate) trig_stage: Vec<Trig>,
    pub(crate) rotors: Vec<RotorProfile>,
}

/// Vehicles, loads and the cables between them, integrated together (module docs).
#[derive(Debug, Clone)]
pub struct BodySet {
    pub(crate) gravity_m_s2: f64,
    pub(crate) vehicles: Vec<Vehicle>,
    pub(crate) loads: Vec<PointLoad>,
    pub(crate) cables: Vec<Cable>,
    pub(crate) commands: Vec<ActuatorCommand>,
    pub(crate) disturbances: Vec<Disturbance>,
    pub(crate) forcing: Vec<LoadForcing>,
    pub(crate) status: Vec<CableStatus>,
    /// Indices of the taut cables, ascending.
    pub(crate) taut: Vec<usize>,
    pub(crate) events: Vec<CableEvent>,
    pub(crate) constants: Vec<StepConstants>,
    /// `1 / m_Q` per vehicle, zero when pinned [1/kg].
    pub(crate) vehicle_inverse_mass: Vec<f64>,
    /// `1 / m_L` per load, zero while it rests on a support [1/kg].
    pub(crate) load_inverse_mass: Vec<f64>,
    /// Per load: resting on a support (held still, as by an infinite mass).
    pub(crate) supported: Vec<bool>,
    pub(crate) scratch: Scratch,
    pub(crate) capped_steps: u64,
}

impl BodySet {
    /// A set under gravity `gravity_m_s2` [m/s²] (every vehicle's `params.gravity_m_s2` must
    /// equal it). Each vehicle's rotors hold their present output until
    /// [`BodySet::set_command`]; the cables start resolved (a cable at its length whose load
    /// separates snaps; one that must pull is taut). The error names the bad field
    /// (`vehicles[1].mass_kg`, `cables[0].length_m`, ...).
    pub fn new(
        gravity_m_s2: f64,
        vehicles: Vec<Vehicle>,
        loads: Vec<PointLoad>,
        cables: Vec<Cable>,
    ) -> Result<BodySet, ConfigError> {
        require_positive("gravity_m_s2", gravity_m_s2)?;
        for (i, v) in vehicles.iter().enumerate() {
            v.params
                .validate()
                .map_err(|e| ConfigError::new(format!("vehicles[{i}].{}", e.field), e.problem))?;
            if v.params.gravity_m_s2 != gravity_m_s2 {
                return Err(ConfigError::new(
                    format!("vehicles[{i}].gravity_m_s2"),
                    format!(
                        "must equal the set's gravity {gravity_m_s2} m/s², got {}",
                        v.params.gravity_m_s2
                    ),
                ));
            }
            check_finite(&format!("vehicles[{i}].state"), &v.state)?;
        }
        for (j, l) in loads.iter().enumerate() {
            require_positive(&format!("loads[{j}].mass_kg"), l.mass_kg)?;
            if !(l.position_ned.is_finite() && l.velocity_ned.is_finite()) {
                return Err(ConfigError::new(
                    format!("loads[{j}]"),
                    "position and velocity must be finite",
                ));
            }
        }
        if cables.len() > MAX_CABLES {
            return Err(ConfigError::new(
                "cables",
                format!("at most {MAX_CABLES} cables, got {}", cables.len()),
            ));
        }
        for (c, cable) in cables.iter().enumerate() {
            require_positive(&format!("cables[{c}].length_m"), cable.length_m)?;
            if cable.vehicle >= vehicles.len() {
                return Err(ConfigError::new(
                    format!("cables[{c}].vehicle"),
                    format!(
                        "no vehicle {} (the set has {})",
                        cable.vehicle,
                        vehicles.len()
                    ),
                ));
            }
            if cable.load >= loads.len() {
                return Err(ConfigError::new(
                    format!("cables[{c}].load"),
                    format!("no load {} (the set has {})", cable.load, loads.len()),
                ));
            }
        }
        let commands = vehicles
            .iter()
            .map(|v| ActuatorCommand {
                thrust_n: v.state.thrust_n,
                torque_body_nm: v.state.torque_body_nm,
            })
            .collect();
        let constants = vehicles
            .iter()
            .map(|v| StepConstants::new(&v.params, v.params.mass_kg))
            .collect();
        let vehicle_inverse_mass = vehicles
            .iter()
            .map(|v| match v.motion {
                Motion::Pinned => 0.0,
                Motion::Free | Motion::AttitudeLocked => 1.0 / v.params.mass_kg,
            })
            .collect();
        let load_inverse_mass = loads.iter().map(|l| 1.0 / l.mass_kg).collect();
        let slack = CableStatus {
            mode: CableMode::Slack,
            tension_n: 0.0,
        };
        let mut set = BodySet {
            gravity_m_s2,
            disturbances: vec![Disturbance::default(); vehicles.len()],
            forcing: vec![LoadForcing::default(); loads.len()],
            status: vec![slack; cables.len()],
            taut: Vec::with_capacity(cables.len()),
            events: Vec::new(),
            commands,
            constants,
            vehicle_inverse_mass,
            load_inverse_mass,
            supported: vec![false; loads.len()],
            scratch: Scratch::default(),
            capped_steps: 0,
            vehicles,
            loads,
            cables,
        };
        set.check_lengths()?;
        set.settle();
        Ok(set)
    }

    /// The vehicles, in set order.
    pub fn vehicles(&self) -> &[Vehicle] {
        &self.vehicles
    }

    /// The loads, in set order.
    pub fn loads(&self) -> &[PointLoad] {
        &self.loads
    }

    /// The cables, in set order.
    pub fn cables(&self) -> &[Cable] {
        &self.cables
    }

    /// Each cable's mode and tension at the end of the last step.
    pub fn status(&self) -> &[CableStatus] {
        &self.status
    }

    /// The switches of the last step, in time order.
    pub fn events(&self) -> &[CableEvent] {
        &self.events
    }

    /// Steps that reached the cap of switches per step and integrated their remainder
    /// without locating further switches (zero in every test).
    pub fn capped_steps(&self) -> u64 {
        self.capped_steps
    }

    /// Sets vehicle `i`'s rotor command and external wrench for the following steps (held,
    /// like [`crate::dynamics::step`]'s).
    pub fn set_command(&mut self, i: usize, command: ActuatorCommand, disturbance: Disturbance) {
        self.commands[i] = command;
        self.disturbances[i] = disturbance;
    }

    /// Sets what acts on load `j` for the following steps.
    pub fn set_load_forcing(&mut self, j: usize, forcing: LoadForcing) {
        self.forcing[j] = forcing;
    }

    /// Rests load `j` on a support (`true`: it is held still, at zero velocity, as by an
    /// infinite mass, so a taut cable pulls its vehicle as if anchored; the caller lifts it
    /// off with `false` when the cable's pull exceeds its weight) or frees it. The cables
    /// are resolved again.
    pub fn set_load_supported(&mut self, j: usize, supported: bool) {
        self.supported[j] = supported;
        self.load_inverse_mass[j] = if supported {
            self.loads[j].velocity_ned = DVec3::ZERO;
            0.0
        } else {
            1.0 / self.loads[j].mass_kg
        };
        self.settle();
    }

    /// Whether load `j` rests on a support ([`BodySet::set_load_supported`]).
    pub fn load_supported(&self, j: usize) -> bool {
        self.supported[j]
    }

    /// Moves vehicle `i` (a reset, not physics); the cables are resolved again.
    pub fn set_vehicle_state(&mut self, i: usize, state: QuadState) -> Result<(), ConfigError> {
        check_finite(&format!("vehicles[{i}].state"), &state)?;
        let old = std::mem::replace(&mut self.vehicles[i].state, state);
        self.after_reset(|set| set.vehicles[i].state = old)
    }

    /// Moves load `j` (a reset, not physics); the cables are resolved again.
    pub fn set_load_state(
        &mut self,
        j: usize,
        position_ned: DVec3,
        velocity_ned: DVec3,
    ) -> Result<(), ConfigError> {
        let load = &mut self.loads[j];
        let old = (load.position_ned, load.velocity_ned);
        load.position_ned = position_ned;
        load.velocity_ned = velocity_ned;
        self.after_reset(|set| {
            set.loads[j].position_ned = old.0;
            set.loads[j].velocity_ned = old.1;
        })
    }

    fn after_reset(&mut self, undo: impl FnOnce(&mut BodySet)) -> Result<(), ConfigError> {
        if let Err(e) = self.check_lengths() {
            undo(self);
            return Err(e);
        }
        self.settle();
        Ok(())
    }

    /// After construction or a reset: fresh buffers and rotor profiles, the cables resolved
    /// and their tensions computed; the snaps this causes are not reported as step events.
    fn settle(&mut self) {
        let mut sc = self.new_scratch();
        self.resolve(0.0, &mut sc);
        self.events.clear();
        self.update_tensions(&mut sc, 0.0);
        self.scratch = sc;
    }

    /// Translational kinetic energy of the moving bodies (pinned vehicles excluded) [J].
    pub fn translational_kinetic_energy_j(&self) -> f64 {
        self.moving_bodies()
            .map(|(m, _, v)| 0.5 * m * v.length_squared())
            .sum()
    }

    /// Linear momentum of the moving bodies, world NED [kg·m/s].
    pub fn momentum_ned(&self) -> DVec3 {
        self.moving_bodies().map(|(m, _, v)| v * m).sum()
    }

    /// Centre of mass of the moving bodies, world NED [m].
    pub fn centre_of_mass_ned(&self) -> DVec3 {
        let (mass, moment) = self
            .moving_bodies()
            .fold((0.0, DVec3::ZERO), |(m, s), (mi, p, _)| {
                (m + mi, s + p * mi)
            });
        moment / mass
    }

    /// `(mass, position, velocity)` of every body that is not pinned or supported.
    fn moving_bodies(&self) -> impl Iterator<Item = (f64, DVec3, DVec3)> + '_ {
        let vehicles = self
            .vehicles
            .iter()
            .filter(|v| v.motion != Motion::Pinned)
            .map(|v| (v.params.mass_kg, v.state.position_ned, v.state.velocity_ned));
        let loads = self
            .loads
            .iter()
            .zip(&self.supported)
            .filter(|(_, s)| !**s)
            .map(|(l, _)| (l.mass_kg, l.position_ned, l.velocity_ned));
        vehicles.chain(loads)
    }

    fn check_lengths(&self) -> Result<(), ConfigError> {
        for (c, cable) in self.cables.iter().enumerate() {
            let (r, _) = self.relative(c);
            let d = r.length();
            if d > cable.length_m * (1.0 + 1e-9) {
                return Err(ConfigError::new(
                    format!("cables[{c}]"),
                    format!(
                        "the load is {d} m from the vehicle, beyond the cable's length {} m",
                        cable.length_m
                    ),
                ));
            }
        }
        Ok(())
    }

    fn new_scratch(&self) -> Scratch {
        let state = SetState {
            vehicles: self
                .vehicles
                .iter()
                .map(|v| Kinematic::of(&v.state))
                .collect(),
            loads: vec![LoadKin::default(); self.loads.len()],
        };
        let trig: Vec<Trig> = self
            .vehicles
            .iter()
            .map(|v| Trig::new(v.state.attitude_rpy))
            .collect();
        let rotors = self
            .vehicles
            .iter()
            .zip(&self.commands)
            .map(|(v, cmd)| RotorProfile::new(&v.params, &v.state, cmd))
            .collect();
        Scratch {
            x0: state.clone(),
            x1: state.clone(),
            stage: state.clone(),
            k: [state.clone(), state.clone(), state.clone(), state],
            trig0: trig.clone(),
            trig_stage: trig,
            rotors,
        }
    }

    /// `(x_L − x_Q, v_L − v_Q)` of cable `c` from the bodies' present states.
    pub(crate) fn relative(&self, c: usize) -> (DVec3, DVec3) {
        let cable = &self.cables[c];
        let v = &self.vehicles[cable.vehicle].state;
        let l = &self.loads[cable.load];
        (
            l.position_ned - v.position_ned,
            l.velocity_ned - v.velocity_ned,
        )
    }

    /// Copies the bodies' states into `x`.
    pub(crate) fn store_into(&self, x: &mut SetState) {
        for (k, v) in x.vehicles.iter_mut().zip(&self.vehicles) {
            *k = Kinematic::of(&v.state);
        }
        for (k, l) in x.loads.iter_mut().zip(&self.loads) {
            *k = LoadKin {
                p: l.position_ned,
                v: l.velocity_ned,
            };
        }
    }

    /// Copies `x` into the bodies' states (rotor outputs untouched).
    pub(crate) fn load_from(&mut self, x: &SetState) {
        for (v, k) in self.vehicles.iter_mut().zip(&x.vehicles) {
            v.state.position_ned = k.p;
            v.state.velocity_ned = k.v;
            v.state.attitude_rpy = k.eta;
            v.state.attitude_rate = k.eta_dot;
        }
        for (l, k) in self.loads.iter_mut().zip(&x.loads) {
            l.position_ned = k.p;
            l.velocity_ned = k.v;
        }
    }
}

fn check_finite(field: &str, s: &QuadState) -> Result<(), ConfigError> {
    let finite = s.position_ned.is_finite()
        && s.velocity_ned.is_finite()
        && s.attitude_rpy.is_finite()
        && s.attitude_rate.is_finite()
        && s.thrust_n.is_finite()
        && s.torque_body_nm.is_finite();
    if finite {
        Ok(())
    } else {
        Err(ConfigError::new(field, "every component must be finite"))
    }
}
