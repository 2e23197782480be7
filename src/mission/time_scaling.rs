//! Slowing down and speeding up along a planned trajectory without leaving it (the hold for a
//! moving obstacle).
//!
//! A UAV flies its leg trajectory `p(τ)` on a *leg clock* `τ(t)` with `τ̇ = s(t)`, the speed
//! factor (1: as planned, 0: stopped on the path). By the chain rule the reference it tracks is
//!
//! ```text
//! v = p′ s,   a = p″ s² + p′ ṡ,   j = p‴ s³ + 3 p″ s ṡ + p′ s̈
//! ```
//!
//! Every term matters: the attitude set-point comes from `a`, and the report's 800 rad/s
//! set-point filter turns any jump in it into an `η̈_d` spike of `ω_n² Δ` (640 000 × Δ rad/s²)
//! that saturates the 2 N·m torque limit. A speed factor that steps once per lockstep tick,
//! or an `a` that omits `p′ ṡ`, makes such jumps; saturation clips the spikes unevenly and the
//! attitude runs away (this was the moving-obstacle divergence). So `s` moves along a quintic
//! that starts from the current `(s, ṡ, s̈)` and ends at rest at the target: `s`, `ṡ` and `s̈`
//! are continuous, and the reference is sampled at the controller's own rate.

use crate::trajectory::ReferenceSample;

/// The speed factor and its derivatives at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedSample {
    /// `s` [-].
    pub s: f64,
    /// `ṡ` [1/s].
    pub s_dot: f64,
    /// `s̈` [1/s²].
    pub s_ddot: f64,
}

/// A speed factor that is constant, or on a quintic ramp towards a new constant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedProfile {
    /// Value after the ramp (and before it, when there is none).
    target: f64,
    ramp: Option<Ramp>,
}

/// `s(t) = Σ c_k (t − start)^k` on `[start, start + duration]`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Ramp {
    start_s: f64,
    duration_s: f64,
    c: [f64; 6],
}

impl Ramp {
    /// The quintic from `(x0, v0, a0)` to `(x1, 0, 0)` in `duration_s`.
    fn new(start_s: f64, duration_s: f64, from: SpeedSample, x1: f64) -> Ramp {
        let (t, h) = (duration_s, x1 - from.s);
        let (v0, a0) = (from.s_dot, from.s_ddot);
        Ramp {
            start_s,
            duration_s,
            c: [
                from.s,
                v0,
                a0 / 2.0,
                (20.0 * h - 12.0 * v0 * t - 3.0 * a0 * t * t) / (2.0 * t.powi(3)),
                (-30.0 * h + 16.0 * v0 * t + 3.0 * a0 * t * t) / (2.0 * t.powi(4)),
                (12.0 * h - 6.0 * v0 * t - a0 * t * t) / (2.0 * t.powi(5)),
            ],
        }
    }

    fn end_s(&self) -> f64 {
        self.start_s + self.duration_s
    }

    fn sample(&self, t_s: f64) -> SpeedSample {
        let u = (t_s - self.start_s).clamp(0.0, self.duration_s);
        let c = &self.c;
        SpeedSample {
            s: c[0] + u * (c[1] + u * (c[2] + u * (c[3] + u * (c[4] + u * c[5])))),
            s_dot: c[1] + u * (2.0 * c[2] + u * (3.0 * c[3] + u * (4.0 * c[4] + u * 5.0 * c[5]))),
            s_ddot: 2.0 * c[2] + u * (6.0 * c[3] + u * (12.0 * c[4] + u * 20.0 * c[5])),
        }
    }

    /// `∫ s dt` from the ramp's start to `start + u` (`u` within the ramp) [s].
    fn integral_to(&self, u: f64) -> f64 {
        let c = &self.c;
        u * (c[0]
            + u * (c[1] / 2.0
                + u * (c[2] / 3.0 + u * (c[3] / 4.0 + u * (c[4] / 5.0 + u * c[5] / 6.0)))))
    }
}

impl SpeedProfile {
    /// A constant speed factor `s`.
    pub fn constant(s: f64) -> SpeedProfile {
        SpeedProfile {
            target: s,
            ramp: None,
        }
    }

    /// The value the profile settles at.
    pub fn target(&self) -> f64 {
        self.target
    }

    /// `s`, `ṡ`, `s̈` at time `t_s`.
    pub fn sample(&self, t_s: f64) -> SpeedSample {
        match self.ramp {
            Some(r) if t_s < r.end_s() => r.sample(t_s),
            _ => SpeedSample {
                s: self.target,
                s_dot: 0.0,
                s_ddot: 0.0,
            },
        }
    }

    /// From `t_s` on, ramps from the current value (and rates) to `target` in `duration_s`
    /// (> 0). Retargeting mid-ramp keeps `s`, `ṡ` and `s̈` continuous.
    pub fn retarget(&mut self, t_s: f64, target: f64, duration_s: f64) {
        debug_assert!(duration_s > 0.0);
        let now = self.sample(t_s);
        self.ramp = Some(Ramp::new(t_s, duration_s, now, target));
        self.target = target;
    }

    /// Leg-clock advance `∫ s dt` over `[t_s, t_s + elapsed_s]` [s]; exactly `s · elapsed_s`
    /// while constant.
    pub fn advance(&self, t_s: f64, elapsed_s: f64) -> f64 {
        match self.ramp {
            Some(r) if t_s < r.end_s() => {
                let (u0, u1) = ((t_s - r.start_s).max(0.0), t_s + elapsed_s - r.start_s);
                if u1 <= r.duration_s {
                    r.integral_to(u1) - r.integral_to(u0)
                } else {
                    r.integral_to(r.duration_s) - r.integral_to(u0)
                        + self.target * (u1 - r.duration_s)
                }
            }
            _ => self.target * elapsed_s,
        }
    }

    /// Drops a finished ramp (keeps `advance` on its exact constant form).
    pub fn settle(&mut self, t_s: f64) {
        if self.ramp.is_some_and(|r| t_s >= r.end_s()) {
            self.ramp = None;
        }
    }
}

/// The reference seen on a scaled clock: `sample` is `p(τ)` and its `τ`-derivatives, `speed`
/// is `τ̇ = s` and its derivatives (module docs for the chain rule). Yaw scales the same way.
pub fn scale_reference(sample: &ReferenceSample, speed: SpeedSample) -> ReferenceSample {
    let SpeedSample { s, s_dot, s_ddot } = speed;
    ReferenceSample {
        position_ned: sample.position_ned,
        velocity_ned: sample.velocity_ned * s,
        acceleration_ned: sample.acceleration_ned * (s * s) + sample.velocity_ned * s_dot,
        jerk_ned: sample.jerk_ned * (s * s * s)
            + sample.acceleration_ned * (3.0 * s * s_dot)
            + sample.velocity_ned * s_ddot,
        yaw_rad: sample.yaw_rad,
        yaw_rate_rad_s: sample.yaw_rate_rad_s * s,
        yaw_accel_rad_s2: sample.yaw_accel_rad_s2 * (s * s) + sample.yaw_rate_rad_s * s_dot,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::Trajectory;
    use glam::DVec3;

    #[test]
    fn a_ramp_from_cruise_ends_at_rest_at_its_target() {
        let mut p = SpeedProfile::constant(1.0);
        p.retarget(10.0, 0.0, 1.5);
        let start = p.sample(10.0);
        assert_eq!((start.s, start.s_dot, start.s_ddot), (1.0, 0.0, 0.0));
        let end = p.sample(11.5);
        assert!(end.s.abs() < 1e-12 && end.s_dot.abs() < 1e-12 && end.s_ddot.abs() < 1e-9);
        assert_eq!(p.sample(20.0).s, 0.0);
        // Monotone and within [0, 1] on the way.
        let mut last = 1.0;
        for i in 0..=150 {
            let s = p.sample(10.0 + i as f64 * 0.01).s;
            assert!(s <= last + 1e-12 && (-1e-12..=1.0 + 1e-12).contains(&s));
            last = s;
        }
    }

    #[test]
    fn retargeting_mid_ramp_keeps_the_rate_and_acceleration_continuous() {
        let mut p = SpeedProfile::constant(1.0);
        p.retarget(0.0, 0.0, 1.0);
        let before = p.sample(0.4);
        p.retarget(0.4, 1.0, 1.0);
        let after = p.sample(0.4);
        assert!((before.s - after.s).abs() < 1e-12);
        assert!((before.s_dot - after.s_dot).abs() < 1e-12);
        assert!((before.s_ddot - after.s_ddot).abs() < 1e-12);
        let end = p.sample(1.4);
        assert!((end.s - 1.0).abs() < 1e-12 && end.s_dot.abs() < 1e-12);
    }

    #[test]
    fn derivatives_and_advance_match_finite_differences_and_quadrature() {
        let mut p = SpeedProfile::constant(1.0);
        p.retarget(2.0, 0.3, 1.2);
        let h = 1e-6;
        for i in 0..=12 {
            let t = 2.0 + 0.1 * i as f64 + 0.05;
            let (a, b) = (p.sample(t - h), p.sample(t + h));
            let mid = p.sample(t);
            assert!(((b.s - a.s) / (2.0 * h) - mid.s_dot).abs() < 1e-6);
            assert!(((b.s_dot - a.s_dot) / (2.0 * h) - mid.s_ddot).abs() < 1e-5);
        }
        // Across the ramp's end: midpoint-rule quadrature over 1 µs steps.
        let (t0, span) = (2.5, 1.5);
        let n = 1_500_000;
        let dt = span / n as f64;
        let sum: f64 = (0..n)
            .map(|k| p.sample(t0 + (k as f64 + 0.5) * dt).s * dt)
            .sum();
        assert!(
            (p.advance(t0, span) - sum).abs() < 1e-9,
            "{} vs {sum}",
            p.advance(t0, span)
        );
        assert_eq!(SpeedProfile::constant(0.5).advance(3.0, 0.01), 0.005);
    }

    #[test]
    fn the_scaled_reference_is_the_time_derivative_of_the_followed_path() {
        // Follow a septic leg on a ramping clock; the scaled velocity and acceleration must
        // be the numerical derivatives of the position actually commanded.
        let traj = Trajectory::septic(&[DVec3::ZERO, DVec3::new(10.0, -4.0, -6.0)], &[8.0], 0.0)
            .expect("valid leg");
        let mut p = SpeedProfile::constant(1.0);
        p.retarget(1.0, 0.0, 1.5);
        let tau = |t: f64| 1.0 + p.advance(1.0, t - 1.0);
        let at = |t: f64| scale_reference(&traj.at(tau(t)), p.sample(t));
        let h = 1e-5;
        for i in 0..30 {
            let t = 1.0 + 0.06 * i as f64 + 0.01;
            let (a, m, b) = (at(t - h), at(t), at(t + h));
            let v = (b.position_ned - a.position_ned) / (2.0 * h);
            let acc = (b.velocity_ned - a.velocity_ned) / (2.0 * h);
            let jerk = (b.acceleration_ned - a.acceleration_ned) / (2.0 * h);
            assert!((v - m.velocity_ned).length() < 1e-6, "t={t}");
            assert!((acc - m.acceleration_ned).length() < 1e-5, "t={t}");
            assert!((jerk - m.jerk_ned).length() < 1e-4, "t={t}");
        }
    }
}
