//! The rigid-load set: its bodies, cables and inputs, validation, the conserved quantities the
//! tests check, and the buffers a step reuses.

use glam::DQuat;

use super::{AttachedCable, RigidForcing, RigidLoad};
use crate::DVec3;
use crate::dynamics::{
    ActuatorCommand, ConfigError, Disturbance, Kinematic, RotorProfile, StepConstants,
    require_positive,
};
use crate::physics::solve::MAX_CABLES;
use crate::physics::{CableEvent, CableMode, CableStatus, Motion, Vehicle};

/// A rigid load's integrated state (or its derivative: `q` then holds `q̇`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct BodyKin {
    pub(crate) p: DVec3,
    pub(crate) v: DVec3,
    pub(crate) q: DQuat,
    /// Angular velocity (or acceleration), body axes.
    pub(crate) w: DVec3,
}

/// Every body's integrated state (or its derivative), in set order.
#[derive(Debug, Clone, Default)]
pub(crate) struct State {
    pub(crate) vehicles: Vec<Kinematic>,
    pub(crate) loads: Vec<BodyKin>,
}

/// Buffers reused by every step.
#[derive(Debug, Clone, Default)]
pub(crate) struct Scratch {
    pub(crate) x0: State,
    pub(crate) x1: State,
    pub(crate) stage: State,
    pub(crate) k: [State; 4],
    pub(crate) rotors: Vec<RotorProfile>,
}

/// Vehicles and rigid loads with cables between them, integrated together (module docs).
#[derive(Debug, Clone)]
pub struct RigidSet {
    pub(crate) gravity_m_s2: f64,
    pub(crate) vehicles: Vec<Vehicle>,
    pub(crate) loads: Vec<RigidLoad>,
    pub(crate) cables: Vec<AttachedCable>,
    pub(crate) commands: Vec<ActuatorCommand>,
    pub(crate) disturbances: Vec<Disturbance>,
    pub(crate) forcing: Vec<RigidForcing>,
    pub(crate) status: Vec<CableStatus>,
    /// Indices of the taut cables, ascending.
    pub(crate) taut: Vec<usize>,
    pub(crate) events: Vec<CableEvent>,
    pub(crate) constants: Vec<StepConstants>,
    /// `1 / m_Q` per vehicle, zero when pinned [1/kg].
    pub(crate) vehicle_inverse_mass: Vec<f64>,
    /// `1 / m` per load [1/kg].
    pub(crate) load_inverse_mass: Vec<f64>,
    /// `I⁻¹` per load, element-wise in body axes [1/(kg·m²)].
    pub(crate) load_inverse_inertia: Vec<DVec3>,
    pub(crate) scratch: Scratch,
    pub(crate) capped_steps: u64,
}

impl RigidSet {
    /// A set under gravity `gravity_m_s2` [m/s²] (every vehicle's `params.gravity_m_s2` must
    /// equal it). Rotors hold their present output until [`RigidSet::set_command`]; the
    /// cables start resolved. The error names the bad field (`loads[0].inertia_body_kg_m2`,
    /// `cables[2].load`, ...).
    pub fn new(
        gravity_m_s2: f64,
        vehicles: Vec<Vehicle>,
        loads: Vec<RigidLoad>,
        cables: Vec<AttachedCable>,
    ) -> Result<RigidSet, ConfigError> {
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
            let s = &v.state;
            if !(s.position_ned.is_finite()
                && s.velocity_ned.is_finite()
                && s.attitude_rpy.is_finite()
                && s.attitude_rate.is_finite())
            {
                return Err(ConfigError::new(
                    format!("vehicles[{i}].state"),
                    "every component must be finite",
                ));
            }
        }
        for (j, l) in loads.iter().enumerate() {
            require_positive(&format!("loads[{j}].mass_kg"), l.mass_kg)?;
            let inertia = l.inertia_body_kg_m2;
            if !(inertia.is_finite() && inertia.min_element() > 0.0) {
                return Err(ConfigError::new(
                    format!("loads[{j}].inertia_body_kg_m2"),
                    format!("every principal moment must be finite and > 0, got {inertia}"),
                ));
            }
            let q = l.world_from_body;
            if !(q.is_finite() && (q.length() - 1.0).abs() < 1e-9) {
                return Err(ConfigError::new(
                    format!("loads[{j}].world_from_body"),
                    format!("must be a unit quaternion, got {q} (length {})", q.length()),
                ));
            }
            if !(l.position_ned.is_finite()
                && l.velocity_ned.is_finite()
                && l.angular_velocity_body_rad_s.is_finite())
            {
                return Err(ConfigError::new(
                    format!("loads[{j}]"),
                    "position, velocity and angular velocity must be finite",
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
            if !cable.attach_body_m.is_finite() {
                return Err(ConfigError::new(
                    format!("cables[{c}].attach_body_m"),
                    "must be finite",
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
        let slack = CableStatus {
            mode: CableMode::Slack,
            tension_n: 0.0,
        };
        let mut set = RigidSet {
            gravity_m_s2,
            disturbances: vec![Disturbance::default(); vehicles.len()],
            forcing: vec![RigidForcing::default(); loads.len()],
            status: vec![slack; cables.len()],
            taut: Vec::with_capacity(cables.len()),
            events: Vec::new(),
            commands,
            constants,
            vehicle_inverse_mass,
            load_inverse_mass: loads.iter().map(|l| 1.0 / l.mass_kg).collect(),
            load_inverse_inertia: loads.iter().map(|l| l.inertia_body_kg_m2.recip()).collect(),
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

    /// The rigid loads, in set order.
    pub fn loads(&self) -> &[RigidLoad] {
        &self.loads
    }

    /// The cables, in set order.
    pub fn cables(&self) -> &[AttachedCable] {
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

    /// Steps that reached the cap of switches per step (zero in every test).
    pub fn capped_steps(&self) -> u64 {
        self.capped_steps
    }

    /// Sets vehicle `i`'s rotor command and external wrench for the following steps (held).
    pub fn set_command(&mut self, i: usize, command: ActuatorCommand, disturbance: Disturbance) {
        self.commands[i] = command;
        self.disturbances[i] = disturbance;
    }

    /// Sets what acts on load `j` for the following steps.
    pub fn set_load_forcing(&mut self, j: usize, forcing: RigidForcing) {
        self.forcing[j] = forcing;
    }

    /// After construction: fresh buffers, the cables resolved and their tensions computed;
    /// the snaps this causes are not reported as step events.
    fn settle(&mut self) {
        let mut sc = self.new_scratch();
        self.store_into(&mut sc.x0);
        let mut x = std::mem::take(&mut sc.x0);
        self.resolve(&mut x, 0.0, &mut sc);
        self.events.clear();
        self.update_tensions(&x, &mut sc, 0.0);
        self.load_from(&x);
        sc.x0 = x;
        self.scratch = sc;
    }

    /// Kinetic energy of the moving bodies: the vehicles' translation (pinned ones
    /// excluded) and each load's `½ m |v|² + ½ ωᵀ I ω` [J].
    pub fn kinetic_energy_j(&self) -> f64 {
        let vehicles: f64 = self
            .vehicles
            .iter()
            .filter(|v| v.motion != Motion::Pinned)
            .map(|v| 0.5 * v.params.mass_kg * v.state.velocity_ned.length_squared())
            .sum();
        let loads: f64 = self
            .loads
            .iter()
            .map(|l| {
                let w = l.angular_velocity_body_rad_s;
                0.5 * l.mass_kg * l.velocity_ned.length_squared()
                    + 0.5 * w.dot(l.inertia_body_kg_m2 * w)
            })
            .sum();
        vehicles + loads
    }

    /// Gravitational potential energy of the moving bodies, `−Σ m g z_ned` [J].
    pub fn potential_energy_j(&self) -> f64 {
        self.moving_points()
            .map(|(m, p, _)| -m * self.gravity_m_s2 * p.z)
            .sum()
    }

    /// Linear momentum of the moving bodies, world NED [kg·m/s].
    pub fn momentum_ned(&self) -> DVec3 {
        self.moving_points().map(|(m, _, v)| v * m).sum()
    }

    /// Centre of mass of the moving bodies, world NED [m].
    pub fn centre_of_mass_ned(&self) -> DVec3 {
        let (mass, moment) = self
            .moving_points()
            .fold((0.0, DVec3::ZERO), |(m, s), (mi, p, _)| {
                (m + mi, s + p * mi)
            });
        moment / mass
    }

    /// Angular momentum about the moving bodies' centre of mass, world NED [kg·m²/s]: the
    /// bodies' orbits about it plus each load's spin `R I ω` (the vehicles' own spin left
    /// out: their cables, at their centres of mass, exert no torque on them).
    pub fn angular_momentum_about_centre_ned(&self) -> DVec3 {
        let c = self.centre_of_mass_ned();
        let v_c = self.momentum_ned() / self.moving_points().map(|(m, _, _)| m).sum::<f64>();
        let orbits: DVec3 = self
            .moving_points()
            .map(|(m, p, v)| (p - c).cross(v - v_c) * m)
            .sum();
        let spins: DVec3 = self
            .loads
            .iter()
            .map(|l| l.world_from_body * (l.inertia_body_kg_m2 * l.angular_velocity_body_rad_s))
            .sum();
        orbits + spins
    }

    /// `(mass, position, velocity)` of every vehicle that is not pinned and every load.
    fn moving_points(&self) -> impl Iterator<Item = (f64, DVec3, DVec3)> + '_ {
        let vehicles = self
            .vehicles
            .iter()
            .filter(|v| v.motion != Motion::Pinned)
            .map(|v| (v.params.mass_kg, v.state.position_ned, v.state.velocity_ned));
        let loads = self
            .loads
            .iter()
            .map(|l| (l.mass_kg, l.position_ned, l.velocity_ned));
        vehicles.chain(loads)
    }

    fn check_lengths(&self) -> Result<(), ConfigError> {
        for (c, cable) in self.cables.iter().enumerate() {
            let attach = self.loads[cable.load].point_ned(cable.attach_body_m);
            let d = attach.distance(self.vehicles[cable.vehicle].state.position_ned);
            if d > cable.length_m * (1.0 + 1e-9) {
                return Err(ConfigError::new(
                    format!("cables[{c}]"),
                    format!(
                        "the attach point is {d} m from the vehicle, beyond the cable's length {} m",
                        cable.length_m
                    ),
                ));
            }
        }
        Ok(())
    }

    fn new_scratch(&self) -> Scratch {
        let mut state = State {
            vehicles: self
                .vehicles
                .iter()
                .map(|v| Kinematic::of(&v.state))
                .collect(),
            loads: vec![
                BodyKin {
                    p: DVec3::ZERO,
                    v: DVec3::ZERO,
                    q: DQuat::IDENTITY,
                    w: DVec3::ZERO,
                };
                self.loads.len()
            ],
        };
        self.store_into(&mut state);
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
            rotors,
        }
    }

    /// Copies the bodies' states into `x`.
    pub(crate) fn store_into(&self, x: &mut State) {
        for (k, v) in x.vehicles.iter_mut().zip(&self.vehicles) {
            *k = Kinematic::of(&v.state);
        }
        for (k, l) in x.loads.iter_mut().zip(&self.loads) {
            *k = BodyKin {
                p: l.position_ned,
                v: l.velocity_ned,
                q: l.world_from_body,
                w: l.angular_velocity_body_rad_s,
            };
        }
    }

    /// Copies `x` into the bodies' states (rotor outputs untouched).
    pub(crate) fn load_from(&mut self, x: &State) {
        for (v, k) in self.vehicles.iter_mut().zip(&x.vehicles) {
            v.state.position_ned = k.p;
            v.state.velocity_ned = k.v;
            v.state.attitude_rpy = k.eta;
            v.state.attitude_rate = k.eta_dot;
        }
        for (l, k) in self.loads.iter_mut().zip(&x.loads) {
            l.position_ned = k.p;
            l.velocity_ned = k.v;
            l.world_from_body = k.q;
            l.angular_velocity_body_rad_s = k.w;
        }
    }
}
