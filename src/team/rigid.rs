//! A rigid load (a bar, a plate, a box) held at several attach points: the wrench the load
//! needs, split among the points, and where each UAV must be for its cable to pull that way.
//!
//! With `r_i` the attach points from the load's centre of mass and `μ_i` the force cable `i`
//! exerts on the load (world NED, like `r_i`), the load needs
//!
//! ```text
//! Σ μ_i = F,   Σ r_i × μ_i = τ      i.e.  G μ = w,  G = [ I … I ; [r_1]× … [r_N]× ]  (6 × 3N)
//! ```
//!
//! ([`wrench_matrix`]). The minimum-norm split is `μ = G⁺ w` (RotorTM's for a rigid payload;
//! [`allocate_wrench`], through nalgebra's pseudo-inverse, so two points on a bar, whose `G`
//! has rank 5 — no cable can twist a bar about its own axis — are handled too). For a vertical
//! weight on a bar this is the lever rule: the point nearer the centre of mass takes more.
//!
//! Min-norm cables all hang straight up, the UAVs above their attach points. The formation
//! ([`with_spread`]) adds `k (r_i − r̄)`, `r̄` the attach points' mean: these sum to zero and
//! so do their moments (`Σ r_i × (r_i − r̄) = −(Σ r_i) × r̄ = −N r̄ × r̄ = 0`), so the load's
//! wrench is exactly unchanged while every cable leans outwards, away from the others.
//!
//! A UAV on a taut cable of length `L_i` is at `p_i = a_i + L_i μ_i / |μ_i|`, `a_i` the attach
//! point in the world ([`member_positions`]): cables of unequal length only move the UAVs.
//!
//! **Flying it** ([`RigidTeam`], on [`crate::physics::RigidSet`] in `tests_rigid.rs`). The
//! load's frame is the physics' (body axes at the centre of mass, `R = world_from_body`,
//! `ω` in body axes). A PD on the centre and one on the attitude give the wrench the cables
//! must exert,
//!
//! ```text
//! F = m (a_d − k_p e − k_d ė − g e3)                       [N, world NED]
//! τ = R (I (−k_R e_R − k_ω ω) + ω × I ω)                    [N m, world, about the centre]
//! e_R = the rotation vector of R_dᵀ R (body axes)           [rad]
//! ```
//!
//! split at the attach points as they are (`r_i = R r_i,b`: [`allocate_wrench`], then the
//! formation's [`with_spread`]).
//!
//! **The members follow the load as it is** (RotorTM's cooperative controller, whose UAVs
//! track their cable's direction from the attach point). Member `i` flies to its share's line
//! from its attach point where the load is, `p_i,d = a_i + L_i ξ_i`, `ξ_i = μ_i / |μ_i|`, with
//!
//! ```text
//! ṗ_i,d = ȧ_i + L_i ξ̇_i,   ξ̇_i = (I − ξ_i ξ_iᵀ) μ̇_i / |μ_i|,   μ̇ = G⁺ (m j_d, 0)    [m/s]
//! p̈_i,d = a_G + α × r_i + ω × (ω × r_i) + μ_i / m_i                                  [m/s²]
//! ```
//!
//! `a_G = F_G / m + g e3` and `α = R I⁻¹ (Rᵀ τ_G − ω × I ω)` the load's accelerations under
//! the wrench `(F_G, τ_G) = G μ` the cables are asked to give (for a bar, without the twist
//! about its axis that no cable gives), `j_d` the reference's jerk: the member moves with its
//! attach point, its line turning as the load's reference acceleration does, and feeds its
//! cable's pull `−μ_i` forward. The load's PD then acts through the cables' forces, their
//! tension differences and their horizontal components. Holding the members about the
//! load's *reference* pose instead (the first version) left the load a pendulum from points
//! its members' slow position loops (`k_p` 3–5 /s², about 2 rad/s) move: RotorTM's bar kept
//! swinging 1.47 cm / 2.1° at 0.8 Hz across its axis, the swing growing.

use glam::{DQuat, DVec3};
use nalgebra::{DMatrix, DVector};

use crate::dynamics::{ConfigError, require_non_negative, require_positive};
use crate::physics::RigidLoad;
use crate::trajectory::ReferenceSample;

/// `G`, the 6 × 3N map from the cables' forces on the load to its wrench (force, then torque
/// about the centre of mass), for attach points `r_i` from the centre of mass [m].
pub fn wrench_matrix(attach_from_com_ned: &[DVec3]) -> DMatrix<f64> {
    let n = attach_from_com_ned.len();
    let mut g = DMatrix::zeros(6, 3 * n);
    for (i, r) in attach_from_com_ned.iter().enumerate() {
        let c = 3 * i;
        for k in 0..3 {
            g[(k, c + k)] = 1.0;
        }
        // [r]×: r × μ.
        let cross = [[0.0, -r.z, r.y], [r.z, 0.0, -r.x], [-r.y, r.x, 0.0]];
        for (row, line) in cross.iter().enumerate() {
            for (col, v) in line.iter().enumerate() {
                g[(3 + row, c + col)] = *v;
            }
        }
    }
    g
}

/// The wrench (force [N], torque about the centre of mass [N m]) that cable forces `forces`
/// at `attach_from_com_ned` exert on the load.
pub fn wrench_of(attach_from_com_ned: &[DVec3], forces_ned: &[DVec3]) -> (DVec3, DVec3) {
    attach_from_com_ned
        .iter()
        .zip(forces_ned)
        .fold((DVec3::ZERO, DVec3::ZERO), |(f, t), (r, mu)| {
            (f + *mu, t + r.cross(*mu))
        })
}

/// The minimum-norm cable forces on the load [N] that give it `force_ned` [N] and
/// `torque_ned` [N m] about its centre of mass, one per attach point (`G⁺ w`). A wrench no
/// cable set can give (a twist of a bar about its axis) gets its least-squares part.
pub fn allocate_wrench(
    attach_from_com_ned: &[DVec3],
    force_ned: DVec3,
    torque_ned: DVec3,
) -> Vec<DVec3> {
    let g = wrench_matrix(attach_from_com_ned);
    let w = DVector::from_column_slice(&[
        force_ned.x,
        force_ned.y,
        force_ned.z,
        torque_ned.x,
        torque_ned.y,
        torque_ned.z,
    ]);
    // Singular values below this relative size are the directions no cable set reaches.
    let pinv = g
        .clone()
        .pseudo_inverse(1e-12 * g.norm().max(1.0))
        .expect("a non-negative tolerance");
    let mu = pinv * w;
    (0..attach_from_com_ned.len())
        .map(|i| DVec3::new(mu[3 * i], mu[3 * i + 1], mu[3 * i + 2]))
        .collect()
}

/// `forces_ned` with the formation's internal forces added: `k (r_i − r̄)` with `k` chosen
/// so that the cables lean out by `lean_rad` on average where the load hangs (`k = tan β ·
/// max(−F_z, 0) / Σ |r_i − r̄|`, `F_z` the forces' vertical sum). The load's wrench is
/// unchanged (module docs).
pub fn with_spread(
    attach_from_com_ned: &[DVec3],
    forces_ned: &[DVec3],
    lean_rad: f64,
) -> Vec<DVec3> {
    let n = attach_from_com_ned.len().max(1) as f64;
    let mean = attach_from_com_ned.iter().copied().sum::<DVec3>() / n;
    let spread_m: f64 = attach_from_com_ned
        .iter()
        .map(|r| (*r - mean).length())
        .sum();
    let up_n = (-forces_ned.iter().map(|f| f.z).sum::<f64>()).max(0.0);
    let k = if spread_m > 0.0 {
        lean_rad.tan() * up_n / spread_m
    } else {
        0.0
    };
    attach_from_com_ned
        .iter()
        .zip(forces_ned)
        .map(|(r, mu)| *mu + (*r - mean) * k)
        .collect()
}

/// Where each UAV must be for its taut cable (length `cable_lengths_m[i]` [m]) to pull along
/// its force: the attach point in the world (`com_ned + attach_from_com_ned[i]`) plus
/// `L_i μ_i / |μ_i|`. A zero force leaves the UAV straight above its attach point.
pub fn member_positions(
    com_ned: DVec3,
    attach_from_com_ned: &[DVec3],
    cable_lengths_m: &[f64],
    forces_ned: &[DVec3],
) -> Vec<DVec3> {
    attach_from_com_ned
        .iter()
        .zip(cable_lengths_m)
        .zip(forces_ned)
        .map(|((r, l), mu)| {
            let along = mu.try_normalize().unwrap_or(-DVec3::Z);
            com_ned + *r + along * *l
        })
        .collect()
}

/// The gains of a rigid load's PD, per axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidGains {
    /// Position `k_p` [1/s²], world NED axes.
    pub position_kp: DVec3,
    /// Velocity `k_d` [1/s], world NED axes.
    pub position_kd: DVec3,
    /// Attitude `k_R` [1/s²], body axes.
    pub attitude_kp: DVec3,
    /// Angular rate `k_ω` [1/s], body axes.
    pub attitude_kd: DVec3,
}

/// A team holding a rigid load by cables at its attach points (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct RigidTeam {
    attach_body_m: Vec<DVec3>,
    cables_m: Vec<f64>,
    member_masses_kg: Vec<f64>,
    load_kg: f64,
    inertia_body_kg_m2: DVec3,
    lean_rad: f64,
    gains: RigidGains,
    gravity_m_s2: f64,
}

/// One solve of the team: the wrench asked of the cables and each member's share.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidShares {
    /// The cables' total force on the load, world NED [N].
    pub force_ned: DVec3,
    /// Their total torque about its centre of mass, world NED [N m].
    pub torque_ned: DVec3,
    /// Each member's cable force on the load, world NED [N].
    pub forces_on_load_ned: Vec<DVec3>,
}

impl RigidTeam {
    /// Member `i` holds attach point `attach_body_m[i]` (load body axes from the centre of
    /// mass [m]) on a cable of `cables_m[i]` [m] and weighs `member_masses_kg[i]`; the load
    /// weighs `load_kg` with principal inertia `inertia_body_kg_m2` [kg m²]; the cables lean
    /// `lean_rad` out on average in hover. Errors name the parameter.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        attach_body_m: Vec<DVec3>,
        cables_m: Vec<f64>,
        member_masses_kg: Vec<f64>,
        load_kg: f64,
        inertia_body_kg_m2: DVec3,
        lean_rad: f64,
        gains: RigidGains,
        gravity_m_s2: f64,
    ) -> Result<Self, ConfigError> {
        let n = attach_body_m.len();
        if n < 2 {
            return Err(ConfigError::new(
                "attach_body_m",
                "a team needs at least two members",
            ));
        }
        for (name, len) in [
            ("cables_m", cables_m.len()),
            ("member_masses_kg", member_masses_kg.len()),
        ] {
            if len != n {
                return Err(ConfigError::new(
                    name,
                    format!("one per attach point ({n}), got {len}"),
                ));
            }
        }
        for i in 0..n {
            if !attach_body_m[i].is_finite() {
                return Err(ConfigError::new(
                    format!("attach_body_m[{i}]"),
                    "must be finite",
                ));
            }
            require_positive(&format!("cables_m[{i}]"), cables_m[i])?;
            require_positive(&format!("member_masses_kg[{i}]"), member_masses_kg[i])?;
        }
        require_positive("load_kg", load_kg)?;
        if !(inertia_body_kg_m2.is_finite() && inertia_body_kg_m2.min_element() > 0.0) {
            return Err(ConfigError::new(
                "inertia_body_kg_m2",
                format!("every principal moment must be finite and > 0, got {inertia_body_kg_m2}"),
            ));
        }
        if !(0.0..std::f64::consts::FRAC_PI_2).contains(&lean_rad) {
            return Err(ConfigError::new(
                "lean_rad",
                format!("must be in [0, π/2), got {lean_rad}"),
            ));
        }
        for (name, k) in [
            ("gains.position_kp", gains.position_kp),
            ("gains.position_kd", gains.position_kd),
            ("gains.attitude_kp", gains.attitude_kp),
            ("gains.attitude_kd", gains.attitude_kd),
        ] {
            if !k.is_finite() || k.min_element() < 0.0 {
                return Err(ConfigError::new(
                    name,
                    format!("must be finite, ≥ 0, got {k}"),
                ));
            }
        }
        require_non_negative("gravity_m_s2", gravity_m_s2)?;
        Ok(Self {
            attach_body_m,
            cables_m,
            member_masses_kg,
            load_kg,
            inertia_body_kg_m2,
            lean_rad,
            gains,
            gravity_m_s2,
        })
    }

    /// The wrench the cables must exert on `load` for its `reference` (position) and
    /// `attitude_ref` (`world_from_body`), split among the members (module docs).
    pub fn shares(
        &self,
        reference: &ReferenceSample,
        attitude_ref: DQuat,
        load: &RigidLoad,
    ) -> RigidShares {
        let k = &self.gains;
        let e = load.position_ned - reference.position_ned;
        let e_dot = load.velocity_ned - reference.velocity_ned;
        let a = reference.acceleration_ned - k.position_kp * e - k.position_kd * e_dot;
        let force_ned = self.load_kg * (a - DVec3::Z * self.gravity_m_s2);
        let mut error = attitude_ref.inverse() * load.world_from_body;
        if error.w < 0.0 {
            error = -error;
        }
        let w = load.angular_velocity_body_rad_s;
        let inertia = self.inertia_body_kg_m2;
        let torque_body = inertia * (-k.attitude_kp * error.to_scaled_axis() - k.attitude_kd * w)
            + w.cross(inertia * w);
        let torque_ned = load.world_from_body * torque_body;
        let attach: Vec<DVec3> = self
            .attach_body_m
            .iter()
            .map(|r| load.world_from_body * *r)
            .collect();
        let forces = allocate_wrench(&attach, force_ned, torque_ned);
        RigidShares {
            force_ned,
            torque_ned,
            forces_on_load_ned: with_spread(&attach, &forces, self.lean_rad),
        }
    }

    /// Each member's reference for its own controller: on its share's line from its attach
    /// point *as the load is*, moving with that point and with the line as the reference's
    /// jerk turns it, accelerating with the point as the asked wrench moves the load, its
    /// cable's pull fed forward (module docs).
    pub fn member_references(
        &self,
        reference: &ReferenceSample,
        load: &RigidLoad,
        shares: &RigidShares,
    ) -> Vec<ReferenceSample> {
        let q = load.world_from_body;
        let attach: Vec<DVec3> = self.attach_body_m.iter().map(|r| q * *r).collect();
        let mu = &shares.forces_on_load_ned;
        // The load's acceleration under the wrench the cables are asked to give (a bar's twist
        // about its own axis, which none can give, is not in it).
        let (force_ned, torque_ned) = wrench_of(&attach, mu);
        let accel_ned = force_ned / self.load_kg + DVec3::Z * self.gravity_m_s2;
        let w = load.angular_velocity_body_rad_s;
        let inertia = self.inertia_body_kg_m2;
        let alpha_ned = q * ((q.inverse() * torque_ned - w.cross(inertia * w)) / inertia);
        let w_ned = q * w;
        // How fast the shares turn as the reference's acceleration changes: G⁺ (m j_d, 0).
        let mu_dot = allocate_wrench(&attach, reference.jerk_ned * self.load_kg, DVec3::ZERO);
        (0..attach.len())
            .map(|i| {
                let (r, l) = (attach[i], self.cables_m[i]);
                let along = mu[i].try_normalize().unwrap_or(-DVec3::Z);
                let turning = match mu[i].length() {
                    t if t > 0.0 => (mu_dot[i] - along * along.dot(mu_dot[i])) / t,
                    _ => DVec3::ZERO,
                };
                let point_accel = accel_ned + alpha_ned.cross(r) + w_ned.cross(w_ned.cross(r));
                ReferenceSample {
                    position_ned: load.position_ned + r + along * l,
                    velocity_ned: load.velocity_ned + w_ned.cross(r) + turning * l,
                    acceleration_ned: point_accel + mu[i] / self.member_masses_kg[i],
                    ..*reference
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: f64 = 9.81;

    fn close(a: DVec3, b: DVec3, tol: f64) -> bool {
        (a - b).length() <= tol
    }

    /// A 1 kg bar held 0.3 m and 0.7 m either side of its centre of mass: the lever rule,
    /// 0.7 / 1.0 and 0.3 / 1.0 of its weight, all vertical.
    #[test]
    fn a_bar_held_off_centre_shares_its_weight_by_the_lever_rule() {
        let r = [DVec3::new(-0.3, 0.0, 0.0), DVec3::new(0.7, 0.0, 0.0)];
        let weight_up = DVec3::new(0.0, 0.0, -G);
        let mu = allocate_wrench(&r, weight_up, DVec3::ZERO);
        assert!(close(mu[0], weight_up * 0.7, 1e-12), "{mu:?}");
        assert!(close(mu[1], weight_up * 0.3, 1e-12), "{mu:?}");
        let (f, t) = wrench_of(&r, &mu);
        assert!(close(f, weight_up, 1e-12) && close(t, DVec3::ZERO, 1e-12));
    }

    /// Three points at the corners of a triangle around the centre of mass: equal thirds when
    /// it is the centroid, and the barycentric weights when it is not.
    #[test]
    fn a_plate_shares_its_weight_by_the_centre_of_mass_barycentric_weights() {
        let corners = [
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(-0.5, 0.8, 0.0),
            DVec3::new(-0.5, -0.8, 0.0),
        ];
        let up = DVec3::new(0.0, 0.0, -3.0);
        let mu = allocate_wrench(&corners, up, DVec3::ZERO);
        for m in &mu {
            assert!(close(*m, up / 3.0, 1e-12), "{mu:?}");
        }
        // Centre of mass at barycentric (0.5, 0.3, 0.2) of the corners.
        let w = [0.5, 0.3, 0.2];
        let com = corners[0] * w[0] + corners[1] * w[1] + corners[2] * w[2];
        let r: Vec<DVec3> = corners.iter().map(|c| *c - com).collect();
        let mu = allocate_wrench(&r, up, DVec3::ZERO);
        for (m, wi) in mu.iter().zip(w) {
            assert!(close(*m, up * wi, 1e-12), "{mu:?}");
        }
    }

    /// Any wrench a box's four corners can give is given exactly (G μ = w), and it is the
    /// least-norm such split: adding a null-space direction only makes it longer.
    #[test]
    fn a_box_gets_any_wrench_exactly_with_the_least_norm() {
        let r = [
            DVec3::new(0.4, 0.3, -0.2),
            DVec3::new(-0.4, 0.3, -0.2),
            DVec3::new(-0.4, -0.3, -0.2),
            DVec3::new(0.4, -0.3, -0.2),
        ];
        let f = DVec3::new(0.7, -1.1, -12.0);
        let t = DVec3::new(0.2, -0.35, 0.15);
        let mu = allocate_wrench(&r, f, t);
        let (gf, gt) = wrench_of(&r, &mu);
        assert!(close(gf, f, 1e-12) && close(gt, t, 1e-12), "{gf} {gt}");
        let norm = |m: &[DVec3]| m.iter().map(|v| v.length_squared()).sum::<f64>();
        let spread = with_spread(&r, &mu, 0.3);
        let (sf, st) = wrench_of(&r, &spread);
        assert!(close(sf, f, 1e-12) && close(st, t, 1e-12));
        assert!(norm(&spread) > norm(&mu) + 1e-3);
    }

    /// A twist about the bar's own axis: no two cables on the axis can give it, so the split
    /// gives the rest of the wrench and none of the twist.
    #[test]
    fn a_bar_cannot_be_twisted_about_its_axis_and_the_rest_is_still_given() {
        let r = [DVec3::new(-0.5, 0.0, 0.0), DVec3::new(0.5, 0.0, 0.0)];
        let f = DVec3::new(0.0, 0.0, -5.0);
        let yaw = DVec3::new(0.0, 0.0, 0.4);
        let mu = allocate_wrench(&r, f, DVec3::new(1.0, 0.0, 0.0) + yaw);
        let (gf, gt) = wrench_of(&r, &mu);
        assert!(close(gf, f, 1e-12), "{gf}");
        assert!(close(gt, yaw, 1e-12), "{gt}");
        // A yaw torque is a horizontal couple: ±0.4 N across the 1 m bar.
        assert!(
            close(mu[1] - mu[0], DVec3::new(0.0, 0.8, 0.0), 1e-12),
            "{mu:?}"
        );
    }

    /// The spread leans each cable outwards at the asked angle for a symmetric load, and
    /// each UAV sits its own cable's length from its attach point, along its force.
    #[test]
    fn spread_cables_lean_out_and_unequal_cables_only_move_their_uavs() {
        let r = [DVec3::new(-0.5, 0.0, 0.0), DVec3::new(0.5, 0.0, 0.0)];
        let up = DVec3::new(0.0, 0.0, -G);
        let mu = with_spread(&r, &allocate_wrench(&r, up, DVec3::ZERO), 0.25);
        for (m, side) in mu.iter().zip([-1.0, 1.0]) {
            let lean = (m.x.hypot(m.y)).atan2(-m.z);
            assert!((lean - 0.25).abs() < 1e-12, "{lean}");
            assert!(m.x * side > 0.0, "leans away from the other: {m}");
        }
        let com = DVec3::new(2.0, 3.0, -4.0);
        let lengths = [1.0, 1.6];
        let p = member_positions(com, &r, &lengths, &mu);
        for i in 0..2 {
            let cable = p[i] - (com + r[i]);
            assert!((cable.length() - lengths[i]).abs() < 1e-12);
            assert!(cable.normalize().dot(mu[i].normalize()) > 1.0 - 1e-12);
        }
    }
}
