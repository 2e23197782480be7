//! What one MPC solve is given: the limits, and the closed-form projections onto them
//! (the thrust/tilt set `𝒰` and the speed set of [`super::solver`]'s QP).

use glam::DVec3;

/// What one solve is given.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Limits {
    /// `tan θ_max` (with a hair of margin).
    pub tan_tilt: f64,
    /// `f_max / m̂` [m/s²].
    pub max_specific_thrust: f64,
    /// Largest downward commanded acceleration `0.9 g` [m/s²].
    pub max_down_m_s2: f64,
    /// Largest jerk on each horizontal axis [m/s³] (the vertical's is free).
    pub max_jerk_m_s3: f64,
    /// Largest snap on each horizontal axis [m/s⁴] (the vertical's is free: the thrust
    /// has no attitude to turn first).
    pub max_snap_m_s4: f64,
    /// Gravity [m/s²].
    pub g: f64,
    /// Horizontal speed limit [m/s].
    pub max_speed_m_s: f64,
    /// Vertical speed limit [m/s].
    pub max_vertical_speed_m_s: f64,
}

impl Limits {
    /// The projection of the commanded acceleration `u` (NED) onto `𝒰`: onto the tilt cone
    /// `‖w_xy‖ ≤ tan θ w_z` (apex at `u = g e₃`), then onto the thrust ball around the apex.
    pub fn project_thrust_tilt(&self, u: DVec3) -> DVec3 {
        let (wx, wy, wz) = (u.x, u.y, self.g - u.z);
        let s = (wx * wx + wy * wy).sqrt();
        let alpha = self.tan_tilt;
        let (mut px, mut py, mut pz) = (wx, wy, wz);
        if s > alpha * wz {
            if alpha * s <= -wz {
                (px, py, pz) = (0.0, 0.0, 0.0);
            } else {
                // Onto the boundary ray (x̂ sin θ, cos θ): the length of w along it.
                let cos = 1.0 / (1.0 + alpha * alpha).sqrt();
                let sin = alpha * cos;
                let along = s * sin + wz * cos;
                let radial = along * sin;
                (px, py, pz) = (wx / s * radial, wy / s * radial, along * cos);
            }
        }
        let norm = (px * px + py * py + pz * pz).sqrt();
        if norm > self.max_specific_thrust {
            let f = self.max_specific_thrust / norm;
            (px, py, pz) = (px * f, py * f, pz * f);
        }
        DVec3::new(px, py, self.g - pz)
    }

    /// The projection of a velocity onto the speed set (a disk times an interval).
    pub fn project_speed(&self, v: DVec3) -> DVec3 {
        let s = (v.x * v.x + v.y * v.y).sqrt();
        let f = if s > self.max_speed_m_s {
            self.max_speed_m_s / s
        } else {
            1.0
        };
        DVec3::new(
            v.x * f,
            v.y * f,
            v.z.clamp(-self.max_vertical_speed_m_s, self.max_vertical_speed_m_s),
        )
    }

    /// How far `u` is inside the input limits (the smallest of the three margins, in m/s²;
    /// negative outside).
    #[cfg(test)]
    pub fn input_margin(&self, u: DVec3) -> f64 {
        let m = self.input_margins(u);
        m.tilt.min(m.thrust).min(m.dive)
    }

    /// How far `u` is inside each input limit [m/s²] (negative outside): the tilt cone (the
    /// distance to its surface), the thrust ball, the dive cap.
    pub fn input_margins(&self, u: DVec3) -> InputMargins {
        let (wxy, wz) = ((u.x * u.x + u.y * u.y).sqrt(), self.g - u.z);
        InputMargins {
            tilt: (self.tan_tilt * wz - wxy) / (1.0 + self.tan_tilt * self.tan_tilt).sqrt(),
            thrust: self.max_specific_thrust - (wxy * wxy + wz * wz).sqrt(),
            dive: self.max_down_m_s2 - u.z,
        }
    }
}

/// How far a commanded acceleration is inside each input limit [m/s²] (negative outside).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct InputMargins {
    /// To the tilt cone's surface.
    pub tilt: f64,
    /// To the thrust ball's surface.
    pub thrust: f64,
    /// To the 0.9 g dive cap.
    pub dive: f64,
}
