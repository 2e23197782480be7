//! Kinematic and inertial matrices of the RPY model (course report, section 3.3): `R_b`, `Q`,
//! `Q̇`, `M`, `C`.
//!
//! Convention: `η = (φ, θ, ψ)` roll–pitch–yaw, ZYX, `R_b = Rz(ψ) Ry(θ) Rx(φ)` maps body
//! (forward–right–down) vectors into the world NED frame. `Q(η)` maps Euler rates to the body
//! angular velocity, `ω_b = Q(η) η̇`. Every matrix is singular at `θ = ±π/2` (gimbal lock); the
//! controller's tilt limit keeps the vehicle far from it.

use glam::{DMat3, DVec3};

/// Builds a matrix from its rows (glam stores columns; the report prints rows).
fn from_rows(r0: [f64; 3], r1: [f64; 3], r2: [f64; 3]) -> DMat3 {
    DMat3::from_cols(
        DVec3::new(r0[0], r1[0], r2[0]),
        DVec3::new(r0[1], r1[1], r2[1]),
        DVec3::new(r0[2], r1[2], r2[2]),
    )
}

/// Skew-symmetric matrix `S(w)` with `S(w) v = w × v`.
pub fn skew(w: DVec3) -> DMat3 {
    from_rows([0.0, -w.z, w.y], [w.z, 0.0, -w.x], [-w.y, w.x, 0.0])
}

/// `world_from_body` rotation `R_b(η) = Rz(ψ) Ry(θ) Rx(φ)`.
///
/// The report prints row 2 as `[cθ sψ, cφ cθ sψ + cφ cψ, cφ sθ sψ − cφ cψ]`, which is not a
/// rotation (typo); the standard ZYX row `[cθ sψ, sφ sθ sψ + cφ cψ, cφ sθ sψ − sφ cψ]` is used.
pub fn rotation_body_to_world(eta: DVec3) -> DMat3 {
    let (sf, cf) = eta.x.sin_cos();
    let (st, ct) = eta.y.sin_cos();
    let (sp, cp) = eta.z.sin_cos();
    from_rows(
        [ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
        [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
        [-st, sf * ct, cf * ct],
    )
}

/// Third column of `R_b`, `R_b e3`: the body z axis (thrust points along its negative) in NED.
pub fn body_z_in_world(eta: DVec3) -> DVec3 {
    let (sf, cf) = eta.x.sin_cos();
    let (st, ct) = eta.y.sin_cos();
    let (sp, cp) = eta.z.sin_cos();
    DVec3::new(cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct)
}

/// `Q(η)`, with `ω_b = Q(η) η̇` (report section 3.3).
pub fn q_matrix(eta: DVec3) -> DMat3 {
    let (sf, cf) = eta.x.sin_cos();
    let (st, ct) = eta.y.sin_cos();
    from_rows([1.0, 0.0, -st], [0.0, cf, ct * sf], [0.0, -sf, ct * cf])
}

/// `Q(η)⁻¹` in closed form (maps body rates to Euler rates); singular at `θ = ±π/2`.
pub fn q_matrix_inverse(eta: DVec3) -> DMat3 {
    let (sf, cf) = eta.x.sin_cos();
    let (st, ct) = eta.y.sin_cos();
    debug_assert!(ct.abs() > 1e-9, "gimbal lock: θ = ±π/2");
    let tt = st / ct;
    from_rows(
        [1.0, sf * tt, cf * tt],
        [0.0, cf, -sf],
        [0.0, sf / ct, cf / ct],
    )
}

/// Time derivative `Q̇(η, η̇)`.
pub fn q_matrix_dot(eta: DVec3, eta_dot: DVec3) -> DMat3 {
    let (sf, cf) = eta.x.sin_cos();
    let (st, ct) = eta.y.sin_cos();
    let (df, dt) = (eta_dot.x, eta_dot.y);
    from_rows(
        [0.0, 0.0, -ct * dt],
        [0.0, -sf * df, -st * dt * sf + ct * cf * df],
        [0.0, -cf * df, -st * dt * cf - ct * sf * df],
    )
}

/// Inertia matrix in Euler coordinates, `M(η) = Qᵀ I_b Q`.
pub fn mass_matrix(eta: DVec3, inertia_kg_m2: DVec3) -> DMat3 {
    let q = q_matrix(eta);
    q.transpose() * DMat3::from_diagonal(inertia_kg_m2) * q
}

/// Coriolis matrix `C(η, η̇) = Qᵀ S(Q η̇) I_b Q + Qᵀ I_b Q̇` (report section 3.3).
pub fn coriolis(eta: DVec3, eta_dot: DVec3, inertia_kg_m2: DVec3) -> DMat3 {
    let q = q_matrix(eta);
    let ib = DMat3::from_diagonal(inertia_kg_m2);
    let qt = q.transpose();
    qt * skew(q * eta_dot) * ib * q + qt * ib * q_matrix_dot(eta, eta_dot)
}

/// Euler-angle acceleration `η̈` of the report's model `M η̈ = −C η̇ + Qᵀ τ`.
///
/// Evaluated through the equivalent Newton–Euler form `η̈ = Q⁻¹ (I_b⁻¹ (τ − ω × I_b ω) − Q̇ η̇)`
/// with `ω = Q η̇` (multiply the report's equation by `Q⁻ᵀ`): the same equation, without
/// building and inverting `M`, which matters at four evaluations per RK4 step. A test checks
/// the two forms agree.
pub fn euler_acceleration(
    eta: DVec3,
    eta_dot: DVec3,
    inertia_kg_m2: DVec3,
    torque_body_nm: DVec3,
) -> DVec3 {
    euler_acceleration_with(
        &Trig::new(eta),
        eta_dot,
        inertia_kg_m2,
        inertia_kg_m2.recip(),
        torque_body_nm,
    )
}

/// Sines and cosines of `η`, computed once per model evaluation.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Trig {
    sf: f64,
    cf: f64,
    st: f64,
    ct: f64,
    sp: f64,
    cp: f64,
}

impl Trig {
    pub(crate) fn new(eta: DVec3) -> Self {
        let (sf, cf) = eta.x.sin_cos();
        let (st, ct) = eta.y.sin_cos();
        let (sp, cp) = eta.z.sin_cos();
        Self {
            sf,
            cf,
            st,
            ct,
            sp,
            cp,
        }
    }

    /// The sines and cosines of `η + δ` from those of `η`, by the angle-addition formulas
    /// with Taylor series for the small `δ` of an RK4 stage (`η̇ · dt/2` ≈ 10⁻³ rad): a few
    /// multiplications instead of three `sin_cos` calls. For `|δ| ≤ 0.05` the series' error
    /// (`δ⁹/9!` ≈ 5·10⁻¹⁸) is below the rounding of the result; larger `δ` take `sin_cos`.
    #[inline]
    pub(crate) fn shifted(&self, eta: DVec3, delta: DVec3) -> Self {
        const SERIES_LIMIT: f64 = 0.05;
        if delta.abs().max_element() > SERIES_LIMIT {
            return Self::new(eta + delta);
        }
        #[inline(always)]
        fn small_sin_cos(d: f64) -> (f64, f64) {
            let d2 = d * d;
            // Horner with constant coefficients (no divisions: this runs 9 times per step).
            const S3: f64 = -1.0 / 6.0;
            const S5: f64 = 1.0 / 120.0;
            const S7: f64 = -1.0 / 5040.0;
            const C2: f64 = -1.0 / 2.0;
            const C4: f64 = 1.0 / 24.0;
            const C6: f64 = -1.0 / 720.0;
            const C8: f64 = 1.0 / 40320.0;
            let s = d * (1.0 + d2 * (S3 + d2 * (S5 + d2 * S7)));
            let c = 1.0 + d2 * (C2 + d2 * (C4 + d2 * (C6 + d2 * C8)));
            (s, c)
        }
        let add = |s: f64, c: f64, d: f64| {
            let (sd, cd) = small_sin_cos(d);
            (s * cd + c * sd, c * cd - s * sd)
        };
        let (sf, cf) = add(self.sf, self.cf, delta.x);
        let (st, ct) = add(self.st, self.ct, delta.y);
        let (sp, cp) = add(self.sp, self.cp, delta.z);
        Self {
            sf,
            cf,
            st,
            ct,
            sp,
            cp,
        }
    }

    /// `(sin φ, cos φ, sin θ, cos θ)`.
    pub(crate) fn roll_pitch(&self) -> (f64, f64, f64, f64) {
        (self.sf, self.cf, self.st, self.ct)
    }

    /// `R_b e3`.
    pub(crate) fn body_z_in_world(&self) -> DVec3 {
        let Self {
            sf,
            cf,
            st,
            ct,
            sp,
            cp,
        } = *self;
        DVec3::new(cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct)
    }
}

/// [`euler_acceleration`] with the trigonometry and the inertia's reciprocal (`1 / I_b`,
/// element-wise) already done: this runs four times per RK4 step.
pub(crate) fn euler_acceleration_with(
    trig: &Trig,
    eta_dot: DVec3,
    inertia_kg_m2: DVec3,
    inverse_inertia: DVec3,
    torque_body_nm: DVec3,
) -> DVec3 {
    let Trig { sf, cf, st, ct, .. } = *trig;
    debug_assert!(ct.abs() > 1e-9, "gimbal lock: θ = ±π/2");
    let (df, dt, dp) = (eta_dot.x, eta_dot.y, eta_dot.z);
    // ω = Q η̇
    let w = DVec3::new(
        df - st * dp,
        cf * dt + ct * sf * dp,
        -sf * dt + ct * cf * dp,
    );
    let iw = inertia_kg_m2 * w;
    let wdot_body = (torque_body_nm - w.cross(iw)) * inverse_inertia;
    // Q̇ η̇ (first column of Q̇ is zero).
    let qdot_etadot = DVec3::new(
        -ct * dt * dp,
        -sf * df * dt + (-st * dt * sf + ct * cf * df) * dp,
        -cf * df * dt + (-st * dt * cf - ct * sf * df) * dp,
    );
    let r = wdot_body - qdot_etadot;
    // Q⁻¹ r in closed form.
    let inv_ct = 1.0 / ct;
    let tt = st * inv_ct;
    DVec3::new(
        r.x + sf * tt * r.y + cf * tt * r.z,
        cf * r.y - sf * r.z,
        (sf * r.y + cf * r.z) * inv_ct,
    )
}

/// Rate of the angular generalized momentum `M(η) η̇` without torques: `(Ṁ − C) η̇`,
/// evaluated as `Q̇ᵀ I_b ω − Qᵀ (ω × I_b ω)` with `ω = Q η̇`.
///
/// The report's observer writes this term as `Cᵀ η̇`, which holds only for a `C` with
/// `Ṁ = C + Cᵀ`; the report's own `C` does not satisfy that (a test shows the gap), so the
/// momentum observer uses this exact form.
pub fn momentum_rate_unforced(eta: DVec3, eta_dot: DVec3, inertia_kg_m2: DVec3) -> DVec3 {
    let q = q_matrix(eta);
    let w = q * eta_dot;
    let iw = inertia_kg_m2 * w;
    q_matrix_dot(eta, eta_dot).transpose() * iw - q.transpose() * w.cross(iw)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rx(a: f64) -> DMat3 {
        DMat3::from_rotation_x(a)
    }
    fn ry(a: f64) -> DMat3 {
        DMat3::from_rotation_y(a)
    }
    fn rz(a: f64) -> DMat3 {
        DMat3::from_rotation_z(a)
    }

    const SAMPLES: [[f64; 3]; 5] = [
        [0.0, 0.0, 0.0],
        [0.3, -0.2, 1.1],
        [-0.7, 0.5, -2.9],
        [1.2, 1.0, 0.4],
        [0.05, -1.3, 3.0],
    ];

    #[test]
    fn shifted_trigonometry_matches_sin_cos_to_rounding() {
        let eta = DVec3::new(0.3, -0.7, 2.9);
        let base = Trig::new(eta);
        for delta in [
            DVec3::new(1e-3, -2e-3, 5e-4),
            DVec3::new(0.05, -0.05, 0.049),
            DVec3::new(0.2, 0.0, -1.0), // beyond the series: falls back to sin_cos
        ] {
            let got = base.shifted(eta, delta);
            let want = Trig::new(eta + delta);
            for (g, w) in [
                (got.sf, want.sf),
                (got.cf, want.cf),
                (got.st, want.st),
                (got.ct, want.ct),
                (got.sp, want.sp),
                (got.cp, want.cp),
            ] {
                assert!((g - w).abs() < 4e-16, "{delta}: {g} vs {w}");
            }
        }
    }

    #[test]
    fn rotation_is_orthonormal_and_equals_zyx_composition() {
        for s in SAMPLES {
            let eta = DVec3::from_array(s);
            let r = rotation_body_to_world(eta);
            let composed = rz(eta.z) * ry(eta.y) * rx(eta.x);
            assert!(r.abs_diff_eq(composed, 1e-14), "{r:?} vs {composed:?}");
            assert!((r.transpose() * r).abs_diff_eq(DMat3::IDENTITY, 1e-14));
            assert!((r.determinant() - 1.0).abs() < 1e-14);
            assert!((body_z_in_world(eta) - r.z_axis).length() < 1e-15);
        }
    }

    #[test]
    fn q_maps_euler_rates_to_body_rates() {
        // ω_b = Rᵀ ω_world, ω_world = ψ̇ e_z + Rz θ̇ e_y + Rz Ry φ̇ e_x (ZYX composition).
        for s in SAMPLES {
            let eta = DVec3::from_array(s);
            let rate = DVec3::new(0.4, -1.3, 0.7);
            let w_world = DVec3::Z * rate.z
                + rz(eta.z) * DVec3::Y * rate.y
                + rz(eta.z) * ry(eta.y) * DVec3::X * rate.x;
            let w_body = rotation_body_to_world(eta).transpose() * w_world;
            assert!((q_matrix(eta) * rate - w_body).length() < 1e-13);
            assert!((q_matrix_inverse(eta) * q_matrix(eta)).abs_diff_eq(DMat3::IDENTITY, 1e-12));
        }
    }

    #[test]
    fn q_dot_matches_a_finite_difference() {
        let eta = DVec3::new(0.3, -0.4, 0.9);
        let rate = DVec3::new(0.8, 0.5, -1.1);
        let h = 1e-6;
        let fd = (q_matrix(eta + rate * h) - q_matrix(eta - rate * h)) * (0.5 / h);
        assert!(q_matrix_dot(eta, rate).abs_diff_eq(fd, 1e-8));
    }

    #[test]
    fn momentum_rate_matches_m_dot_minus_c_and_not_the_reports_c_transpose() {
        // d(M η̇)/dt = (Ṁ − C) η̇ + Qᵀ τ. With the report's C, Ṁ ≠ C + Cᵀ, so the observer's
        // printed term Cᵀ η̇ misses −Qᵀ (ω × I_b ω); `momentum_rate_unforced` is exact.
        let ib = DVec3::new(0.2416, 0.2416, 0.4832);
        let eta = DVec3::new(0.2, 0.6, -1.0);
        let rate = DVec3::new(-0.5, 0.9, 1.4);
        let h = 1e-6;
        let mdot = (mass_matrix(eta + rate * h, ib) - mass_matrix(eta - rate * h, ib)) * (0.5 / h);
        let c = coriolis(eta, rate, ib);
        let exact = mdot * rate - c * rate;
        assert!((momentum_rate_unforced(eta, rate, ib) - exact).length() < 1e-8);
        let w = q_matrix(eta) * rate;
        let printed = c.transpose() * rate - q_matrix(eta).transpose() * w.cross(ib * w);
        assert!((printed - exact).length() < 1e-8);
        assert!((c.transpose() * rate - exact).length() > 1e-3);
    }

    #[test]
    fn newton_euler_form_equals_the_reports_m_c_form() {
        let ib = DVec3::new(0.2416, 0.3, 0.4832);
        for s in SAMPLES {
            let eta = DVec3::from_array(s);
            let rate = DVec3::new(0.7, -0.3, 1.9);
            let tau = DVec3::new(0.1, -0.25, 0.05);
            let m = mass_matrix(eta, ib);
            let rhs = -(coriolis(eta, rate, ib) * rate) + q_matrix(eta).transpose() * tau;
            let reference = m.inverse() * rhs;
            let fast = euler_acceleration(eta, rate, ib, tau);
            assert!((fast - reference).length() < 1e-10, "{fast} vs {reference}");
        }
    }
}
