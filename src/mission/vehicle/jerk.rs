//! How smoothly a vehicle flies: `∫‖jerk‖² dt` of its motion, accumulated at the physics
//! rate from the velocity the plant integrated.
//!
//! The acceleration of physics step `n` is `a_n = (v_n − v_{n−1}) / dt`, its jerk
//! `j_n = (a_n − a_{n−1}) / dt`, and the integral adds `‖j_n‖² dt`. Only consecutive steps
//! of one carried mass count: a step that does not follow the last one measured (the vehicle
//! was parked between them: standing before take-off, or touched down and set level, motors
//! off), or whose plant carries another payload mass (a grip, a lift-off, a release), starts
//! the differences afresh. So the figure is how smoothly the controller and the estimator fly
//! the vehicle between custody changes: parking's set-to-rest and a grip's step in mass (one
//! such step alone adds about 10⁴ m²/s⁵ at 1 kHz, as much as the rest of a mission) are not
//! read as jerks. A cable snapping taut acts through the cable, not the plant's mass, and
//! counts.
//!
//! The share at the software's calls (the first physics step of a tick or of a wake-up, when
//! the flight software hands the controller a new mass estimate and may change its command)
//! is kept apart: in the bundled missions it is most of the figure, the estimate stepping the
//! thrust once a tick.

use glam::DVec3;

/// `∫‖jerk‖² dt` over the physics steps a vehicle was integrated [m²/s⁵].
#[derive(Debug, Clone, PartialEq)]
pub struct JerkMeter {
    dt_s: f64,
    /// The last step measured (its index counted from the mission's start), its velocity
    /// [m/s], its plant's payload mass [kg] and, from the second consecutive step on, its
    /// acceleration [m/s²].
    last: Option<(u64, DVec3, f64, Option<DVec3>)>,
    integral: f64,
    at_calls: f64,
}

impl JerkMeter {
    /// A meter for physics steps of `dt_s` [s].
    pub fn new(dt_s: f64) -> JerkMeter {
        JerkMeter {
            dt_s,
            last: None,
            integral: 0.0,
            at_calls: 0.0,
        }
    }

    /// The vehicle's velocity `velocity_ned` [m/s] at the end of physics step `step` (counted
    /// from the mission's start), over which its plant carried `payload_kg` [kg]; `at_call`:
    /// the step is the first after a call of the flight software.
    pub fn record(&mut self, step: u64, velocity_ned: DVec3, payload_kg: f64, at_call: bool) {
        let dt = self.dt_s;
        let acceleration = match self.last {
            Some((prev, v_prev, m_prev, a_prev)) if step == prev + 1 && m_prev == payload_kg => {
                let a = (velocity_ned - v_prev) / dt;
                if let Some(a_prev) = a_prev {
                    let jerk = (a - a_prev) / dt;
                    let added = jerk.length_squared() * dt;
                    self.integral += added;
                    if at_call {
                        self.at_calls += added;
                    }
                }
                Some(a)
            }
            _ => None,
        };
        self.last = Some((step, velocity_ned, payload_kg, acceleration));
    }

    /// `∫‖jerk‖² dt` so far [m²/s⁵].
    pub fn integral_m2_s5(&self) -> f64 {
        self.integral
    }

    /// Of [`Self::integral_m2_s5`], what the steps right after the software's calls added
    /// [m²/s⁵].
    pub fn at_software_calls_m2_s5(&self) -> f64 {
        self.at_calls
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 1e-3;

    /// Feeds the velocity of `position(t)` (its derivative `velocity(t)`) at steps
    /// `from..to`.
    fn feed(meter: &mut JerkMeter, from: u64, to: u64, velocity: impl Fn(f64) -> DVec3) {
        for n in from..to {
            meter.record(n, velocity(n as f64 * DT), 0.0, false);
        }
    }

    #[test]
    fn a_cubic_has_its_constant_jerk_squared_times_the_duration() {
        // p = c t³ on each axis: v = 3 c t², a = 6 c t, j = 6 c; ∫‖j‖² dt = 36 ‖c‖² T over
        // the T covered by the differences (the first two steps start them).
        let c = DVec3::new(0.5, -1.0, 2.0);
        let mut meter = JerkMeter::new(DT);
        feed(&mut meter, 0, 2001, |t| 3.0 * c * t * t);
        let covered_s = 1999.0 * DT;
        let expected = 36.0 * c.length_squared() * covered_s;
        assert!(
            (meter.integral_m2_s5() - expected).abs() <= 1e-6 * expected,
            "{} against {expected}",
            meter.integral_m2_s5()
        );
    }

    #[test]
    fn constant_acceleration_has_no_jerk() {
        let mut meter = JerkMeter::new(DT);
        feed(&mut meter, 0, 500, |t| DVec3::new(2.0, 0.0, -9.81) * t);
        assert!(meter.integral_m2_s5() < 1e-12, "{}", meter.integral_m2_s5());
    }

    #[test]
    fn a_gap_between_steps_starts_the_differences_afresh() {
        // Flying at 1 m/s, parked (set to rest) for 10 steps, then flying at rest: across the
        // gap the velocity jumps by 1 m/s, which consecutive steps would read as a jerk of
        // 1e6 m/s³; the gap is not measured.
        let mut meter = JerkMeter::new(DT);
        feed(&mut meter, 0, 100, |_| DVec3::X);
        feed(&mut meter, 110, 200, |_| DVec3::ZERO);
        assert_eq!(meter.integral_m2_s5(), 0.0);
        // The same jump between consecutive steps is measured.
        let mut meter = JerkMeter::new(DT);
        feed(&mut meter, 0, 100, |_| DVec3::X);
        feed(&mut meter, 100, 200, |_| DVec3::ZERO);
        // a = −1000 m/s² at the jump: jerks of −1e6 then +1e6 m/s³, each for one step.
        let expected = 2.0 * 1e12 * DT;
        assert!((meter.integral_m2_s5() - expected).abs() <= 1e-6 * expected);
    }

    #[test]
    fn a_step_in_the_carried_mass_starts_the_differences_afresh() {
        // The same jump, at a grip: the plant's payload mass changes with it.
        let mut meter = JerkMeter::new(DT);
        for n in 0..200 {
            let (v, kg) = if n < 100 {
                (DVec3::X, 0.0)
            } else {
                (DVec3::ZERO, 0.1)
            };
            meter.record(n, v, kg, false);
        }
        assert_eq!(meter.integral_m2_s5(), 0.0);
        // And the jerk after the grip is measured again: a cubic from step 100 on.
        let mut meter = JerkMeter::new(DT);
        for n in 0..300u64 {
            let t = n as f64 * DT;
            let (v, kg) = if n < 100 {
                (DVec3::ZERO, 0.0)
            } else {
                (3.0 * DVec3::Z * t * t, 0.1)
            };
            meter.record(n, v, kg, false);
        }
        let expected = 36.0 * 198.0 * DT;
        assert!(
            (meter.integral_m2_s5() - expected).abs() <= 1e-6 * expected,
            "{}",
            meter.integral_m2_s5()
        );
    }

    #[test]
    fn the_steps_after_the_software_calls_are_kept_apart() {
        // Constant velocity with a step in acceleration every 50 steps (a command that changes
        // at each call): v grows by 0.001 m/s per step, then 0.002, alternating per call.
        let mut meter = JerkMeter::new(DT);
        let mut v = DVec3::ZERO;
        for n in 0..500u64 {
            let per_step = if (n / 50) % 2 == 0 { 1e-3 } else { 2e-3 };
            v.x += per_step;
            meter.record(n, v, 0.0, n % 50 == 0);
        }
        // Nine switches of a by 1 m/s², each a jerk of 1000 m/s³ for one step at a call.
        let expected = 9.0 * 1e6 * DT;
        assert!((meter.integral_m2_s5() - expected).abs() <= 1e-6 * expected);
        assert_eq!(meter.at_software_calls_m2_s5(), meter.integral_m2_s5());
        // The same switches one step after each call are not at a call.
        let mut meter = JerkMeter::new(DT);
        let mut v = DVec3::ZERO;
        for n in 0..500u64 {
            let per_step = if (n / 50) % 2 == 0 { 1e-3 } else { 2e-3 };
            v.x += per_step;
            meter.record(n, v, 0.0, n % 50 == 1);
        }
        assert!(meter.at_software_calls_m2_s5() < 1e-9 * meter.integral_m2_s5());
    }
}
