//! Several UAVs carrying one point-mass load on cables (issue 31's control core): the load's reference becomes the force its cables must exert, that
//! force is split among the team, and each UAV flies to where its share puts it.
//!
//! ```text
//! load reference ──► load PD: F = m̂_L (a_cmd − g e3) ──► allocation: μ_i (force of cable i on
//!  p_L,d v a             a_cmd = a_d − k_p e_L − k_d ė_L        the load), Σ μ_i = F
//!                                                                   │
//!   UAV i: p_i,d = p_L,d + L_i μ_i/|μ_i|, its PD with p̈_i,d + μ_i/m_i ◄┘  (the cable's pull
//!          on the UAV, −μ_i, fed forward)
//! ```
//!
//! **Allocation** ([`allocate`]). `Σ μ_i = F` has the minimum-norm solution `μ_i = F/N`
//! (`P⁺ F` with `P = [I … I]`, RotorTM's for a point mass); it would put every UAV straight
//! above the load, on top of each other. The formation adds a null-space term that sums to
//! zero: member `i` has a horizontal direction `u_i` from the load (`Σ u_i = 0`) and the
//! team a cone angle `β`, and
//!
//! ```text
//! μ_i = F/N + s u_i,    s = tan β · max(−F_z, 0) / N
//! ```
//!
//! so at hover (`F = −m_L g e3`) every cable leans `β` out and pulls `t_i = |μ_i| =
//! m_L g / (N cos β)`, and with vertical cables (`β = 0`) exactly `m_L g / N` (RotorTM's
//! 0.25 kg box on six: 0.409 N each).
//!
//! **Each UAV** tracks `p_i,d = p_L,d + L_i μ_i / |μ_i|` (the load's reference, not its
//! measured position: the load's feedback acts through `F`) with the report's controller, its
//! own mass as the controller's mass, and the cable's pull `−μ_i` on it fed forward through
//! the reference's acceleration: the UAV's `m_i p̈ = m_i g e3 + T − μ_i` asks for
//! `T = m_i (p̈_i,d − g e3) + μ_i`, which the controller's `T = m̂ (μ − g e3)` gives with
//! `m̂ = m_i` and `μ = p̈_i,d + μ_i / m_i` added to its PD: the thrust then carries the UAV
//! and its share, vertically and sideways.
//!
//! **The team's mass estimate** ([`load_mass_from_member_forces`]). Each member's momentum
//! observer estimates the external force on itself, which is its cable's pull `−μ_i`; the
//! cables together hold the load, `Σ(−μ_i) = m_L (g e3 − a_L)`, so
//! `m̂_L = Σ F̂_i,z / (g − a_L,z)`: every member flies with that one estimate. Closed on
//! itself it needs a low-pass ([`TeamMassEstimate`]): a team that raises its estimate pulls
//! the load up, the load's acceleration adds to the cables' pull and reads as more mass (with
//! the raw sum the team bobs the load ±10 cm at 0.4 Hz for ever).
//!
//! **The cone allocation** ([`SeparatedAllocation`], `qp.rs`): the same split as a
//! second-order cone program that keeps each member within its thrust and every pair of
//! members a minimum distance apart: the closed form when it meets every constraint, else
//! the program's optimum through its dual (`dual.rs`), clarabel where that cannot certify it.
//!
//! **A rigid load** ([`rigid`]): the wrench split at attach points and a team that flies it
//! ([`rigid::RigidTeam`], on [`crate::physics::RigidSet`] in its tests).
//!
//! Flown in a mission by `mission::vehicle`'s team hook (`team_world.rs`: the min-norm split
//! or the cone program's, the known mass or the members' estimates summed).

use glam::DVec3;

use crate::dynamics::{ConfigError, require_non_negative, require_positive};
use crate::trajectory::ReferenceSample;

mod dual;
mod qp;
pub mod rigid;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_dual;
#[cfg(test)]
mod tests_rigid;

pub use qp::{Allocation, AllocationPath, SeparatedAllocation, separation_cone_rad};

/// One team member's place in the formation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Member {
    /// Its horizontal direction from the load (world NED, unit, no vertical part).
    pub direction_ned: DVec3,
    /// Its cable's length [m].
    pub cable_m: f64,
    /// The bare UAV's mass [kg].
    pub mass_kg: f64,
    /// Its largest thrust [N].
    pub max_thrust_n: f64,
}

/// A team and the load it carries.
#[derive(Debug, Clone, PartialEq)]
pub struct Team {
    members: Vec<Member>,
    /// The cables' lean from the vertical at hover [rad].
    cone_rad: f64,
    /// The load's mass as the team flies it [kg] (known, or the team's estimate).
    load_kg: f64,
    /// The load PD's gains `k_p` [1/s²] and `k_d` [1/s], per axis (NED).
    load_kp: DVec3,
    load_kd: DVec3,
    gravity_m_s2: f64,
}

/// One member's share of a load force: what its cable must pull and where that puts it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Share {
    /// The force of the member's cable on the load, world NED [N].
    pub force_on_load_ned: DVec3,
    /// Its tension `|μ_i|` [N].
    pub tension_n: f64,
    /// The member's position relative to the load: `L_i μ_i / |μ_i|` [m, NED].
    pub offset_from_load_ned: DVec3,
}

/// Why a team cannot carry its load as asked.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TeamError {
    /// A parameter is out of range.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The formation's directions do not balance: the null-space term would push the load.
    #[error("the members' directions must sum to zero (a balanced formation), they sum to {0}")]
    Unbalanced(DVec3),
    /// A member would need more thrust than it has.
    #[error(
        "member {member} would need {needed_n:.2} N of thrust to hold itself and its {tension_n:.2} N share, more than its {max_n:.2} N"
    )]
    CannotLift {
        /// Index of the member.
        member: usize,
        /// The thrust it would need [N].
        needed_n: f64,
        /// Its cable's tension [N].
        tension_n: f64,
        /// Its largest thrust [N].
        max_n: f64,
    },
    /// The cone allocation found no split within the thrusts and the separation cones.
    #[error(
        "no split of {force_ned} N within the members' thrusts and separation cones ({status})"
    )]
    Infeasible {
        /// The force asked of the cables [N, NED].
        force_ned: DVec3,
        /// clarabel's status.
        status: String,
    },
    /// The load force does not pull up: no cable can push.
    #[error("the load would have to be pushed down ({0} N up): cables only pull")]
    NotPulling(f64),
}

/// The minimum-norm split of the load force `force_ned` (the cables' total on the load) among
/// members of horizontal directions `directions_ned` (summing to zero), with the formation's
/// null-space term for a cone of `cone_rad` (module docs).
pub fn allocate(force_ned: DVec3, directions_ned: &[DVec3], cone_rad: f64) -> Vec<DVec3> {
    let n = directions_ned.len() as f64;
    let spread = cone_rad.tan() * (-force_ned.z).max(0.0) / n;
    directions_ned
        .iter()
        .map(|u| force_ned / n + *u * spread)
        .collect()
}

/// The load's mass [kg] from the external forces the members' observers estimate on
/// themselves (`forces_ned`, world NED [N]: their cables' pulls) and the load's acceleration
/// (`load_acceleration_ned`, its reference's when it is not measured): `Σ F_z / (g − a_z)`
/// (module docs). Zero when the load accelerates down at `g` or faster (it is falling: its
/// weight is not on the cables).
pub fn load_mass_from_member_forces(
    forces_ned: &[DVec3],
    load_acceleration_ned: DVec3,
    gravity_m_s2: f64,
) -> f64 {
    let down: f64 = forces_ned.iter().map(|f| f.z).sum();
    let support = gravity_m_s2 - load_acceleration_ned.z;
    if support <= 0.0 {
        0.0
    } else {
        (down / support).max(0.0)
    }
}

/// The team's one mass estimate: [`load_mass_from_member_forces`] through a first-order
/// low-pass, discretised exactly for its sample time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TeamMassEstimate {
    /// The estimate [kg].
    mass_kg: f64,
    /// `1 − e^{−ω Ts}`.
    blend: f64,
}

impl TeamMassEstimate {
    /// Starting at `initial_kg`, low-passed at `cutoff_rad_s`, updated every `sample_s` [s].
    pub fn new(initial_kg: f64, cutoff_rad_s: f64, sample_s: f64) -> Result<Self, ConfigError> {
        require_non_negative("initial_kg", initial_kg)?;
        require_positive("cutoff_rad_s", cutoff_rad_s)?;
        require_positive("sample_s", sample_s)?;
        Ok(Self {
            mass_kg: initial_kg,
            blend: 1.0 - (-cutoff_rad_s * sample_s).exp(),
        })
    }

    /// Takes one sample of the members' estimated forces; returns the new estimate [kg].
    pub fn update(
        &mut self,
        forces_ned: &[DVec3],
        load_acceleration_ned: DVec3,
        gravity_m_s2: f64,
    ) -> f64 {
        let raw = load_mass_from_member_forces(forces_ned, load_acceleration_ned, gravity_m_s2);
        self.mass_kg += self.blend * (raw - self.mass_kg);
        self.mass_kg
    }

    /// The estimate [kg].
    pub fn mass_kg(&self) -> f64 {
        self.mass_kg
    }
}

impl Team {
    /// A team carrying `load_kg` with its cables leaning `cone_rad` out at hover and the load
    /// PD's gains `load_kp` [1/s²], `load_kd` [1/s] (NED axes). Errors name the parameter or
    /// say why the formation cannot work.
    pub fn new(
        members: Vec<Member>,
        cone_rad: f64,
        load_kg: f64,
        load_kp: DVec3,
        load_kd: DVec3,
        gravity_m_s2: f64,
    ) -> Result<Self, TeamError> {
        if members.is_empty() {
            return Err(ConfigError::new("members", "a team needs at least one member").into());
        }
        for (i, m) in members.iter().enumerate() {
            require_positive(&format!("members[{i}].cable_m"), m.cable_m)?;
            require_positive(&format!("members[{i}].mass_kg"), m.mass_kg)?;
            require_positive(&format!("members[{i}].max_thrust_n"), m.max_thrust_n)?;
            let d = m.direction_ned;
            if !d.is_finite() || d.z != 0.0 || (d.length() - 1.0).abs() > 1e-9 {
                return Err(ConfigError::new(
                    format!("members[{i}].direction_ned"),
                    format!("must be a horizontal unit vector, got {d}"),
                )
                .into());
            }
        }
        if !(0.0..std::f64::consts::FRAC_PI_2).contains(&cone_rad) {
            return Err(ConfigError::new(
                "cone_rad",
                format!("must be in [0, π/2), got {cone_rad}"),
            )
            .into());
        }
        require_non_negative("load_kg", load_kg)?;
        require_positive("gravity_m_s2", gravity_m_s2)?;
        for (name, k) in [("load_kp", load_kp), ("load_kd", load_kd)] {
            if !k.is_finite() || k.min_element() < 0.0 {
                return Err(ConfigError::new(name, format!("must be finite, ≥ 0, got {k}")).into());
            }
        }
        let sum: DVec3 = members.iter().map(|m| m.direction_ned).sum();
        if cone_rad > 0.0 && sum.length() > 1e-9 {
            return Err(TeamError::Unbalanced(sum));
        }
        Ok(Self {
            members,
            cone_rad,
            load_kg,
            load_kp,
            load_kd,
            gravity_m_s2,
        })
    }

    /// The members, in order.
    pub fn members(&self) -> &[Member] {
        &self.members
    }

    /// The load's mass the team flies with [kg].
    pub fn load_kg(&self) -> f64 {
        self.load_kg
    }

    /// Sets member `i`'s largest thrust [N] (a thrust loss lowers it).
    pub fn set_max_thrust_n(&mut self, i: usize, max_thrust_n: f64) {
        self.members[i].max_thrust_n = max_thrust_n;
    }

    /// Sets the load's mass the team flies with [kg] (an estimate as it improves).
    pub fn set_load_kg(&mut self, load_kg: f64) {
        self.load_kg = load_kg;
    }

    /// The force the cables must exert on the load [N, NED] for the load's `reference` from
    /// its measured position and velocity: `m̂_L (a_d − k_p e − k_d ė − g e3)`.
    pub fn load_force_ned(
        &self,
        reference: &ReferenceSample,
        load_position_ned: DVec3,
        load_velocity_ned: DVec3,
    ) -> DVec3 {
        let e = load_position_ned - reference.position_ned;
        let e_dot = load_velocity_ned - reference.velocity_ned;
        let a = reference.acceleration_ned - self.load_kp * e - self.load_kd * e_dot;
        self.load_kg * (a - DVec3::Z * self.gravity_m_s2)
    }

    /// Each member's share of `force_ned`, checked against its thrust (a member at rest
    /// holding itself and pulling its share).
    pub fn shares(&self, force_ned: DVec3) -> Result<Vec<Share>, TeamError> {
        self.check_pulls(force_ned)?;
        self.shares_of(self.closed_form(force_ned))
    }

    /// The closed form's split of `force_ned` ([`allocate`] with the team's directions and
    /// cone): the cables' forces on the load, one per member [N, NED].
    pub fn closed_form(&self, force_ned: DVec3) -> Vec<DVec3> {
        let directions: Vec<DVec3> = self.members.iter().map(|m| m.direction_ned).collect();
        allocate(force_ned, &directions, self.cone_rad)
    }

    /// Refuses a load force that does not pull up (cables only pull; a load of no mass may
    /// be asked nothing).
    pub fn check_pulls(&self, force_ned: DVec3) -> Result<(), TeamError> {
        if force_ned.z >= 0.0 && self.load_kg > 0.0 {
            return Err(TeamError::NotPulling(-force_ned.z));
        }
        Ok(())
    }

    /// The shares of a split `forces_on_load_ned` (one per member, [N, NED]: the closed
    /// form's or the cone program's), each checked against its member's thrust.
    pub fn shares_of(&self, forces_on_load_ned: Vec<DVec3>) -> Result<Vec<Share>, TeamError> {
        forces_on_load_ned
            .into_iter()
            .zip(&self.members)
            .enumerate()
            .map(|(i, (mu, m))| {
                let tension_n = mu.length();
                // Thrust = m (a − g e3) − (cable on the UAV) = −m g e3 + μ at rest.
                let needed_n = (mu - DVec3::Z * (m.mass_kg * self.gravity_m_s2)).length();
                if needed_n > m.max_thrust_n {
                    return Err(TeamError::CannotLift {
                        member: i,
                        needed_n,
                        tension_n,
                        max_n: m.max_thrust_n,
                    });
                }
                let offset = if tension_n > 0.0 {
                    mu / tension_n * m.cable_m
                } else {
                    DVec3::new(0.0, 0.0, -m.cable_m)
                };
                Ok(Share {
                    force_on_load_ned: mu,
                    tension_n,
                    offset_from_load_ned: offset,
                })
            })
            .collect()
    }

    /// Member `i`'s reference for its own controller: the load's `reference` moved by its
    /// share's offset, with the cable's pull on it (`−μ_i`) fed forward through the
    /// acceleration (`p̈ + μ_i / m_i`; the controller then flies with the member's own mass).
    pub fn member_reference(
        &self,
        i: usize,
        reference: &ReferenceSample,
        share: &Share,
    ) -> ReferenceSample {
        let m = &self.members[i];
        ReferenceSample {
            position_ned: reference.position_ned + share.offset_from_load_ned,
            acceleration_ned: reference.acceleration_ned + share.force_on_load_ned / m.mass_kg,
            ..*reference
        }
    }

    /// `n` members of `mass_kg` and `max_thrust_n` evenly around the load (the first due
    /// north), each on a cable of `cable_m`: a balanced formation for `n ≥ 2`.
    pub fn ring(n: usize, mass_kg: f64, max_thrust_n: f64, cable_m: f64) -> Vec<Member> {
        (0..n)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / n as f64;
                Member {
                    direction_ned: DVec3::new(a.cos(), a.sin(), 0.0),
                    cable_m,
                    mass_kg,
                    max_thrust_n,
                }
            })
            .collect()
    }
}
