//! The delay check on the sender's side (RMADER's, `sim.v2v = "radio"`): a UAV's broadcast
//! intent is a promise. A change of motion decided at a tick's start `t0` (a hold, a resume,
//! a back-up, a replanned leg, a departure) goes out in the broadcast at `t0 + tick` and takes
//! effect only at the first tick start at or after `t0 + tick + Δ`, `Δ` the worst delay of a
//! traffic signal; until then the UAV flies the old promise, and each check of the way in
//! between judges the change again against everything it hears (a later decision is one more
//! change, queued after it). So a receiver holding a signal of time `s` knows its sender
//! follows it until `s + tick + Δ`, lost messages or not.
//!
//! The one exception is a UAV that must stop for safety: when no way that keeps the promise
//! (the old motion for `Δ`, then the change) is clear, it changes at once, as without the
//! check, and counts a broken promise ([`FlightSoftware::broken_promises`]). Stopping at once
//! keeps it on its promised path, behind its promised point; the receivers' margin absorbs
//! that lag, and the count says how often it was needed.

use super::*;

/// A change of the speed factor waiting for its time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Promised {
    /// When it takes effect (a tick start) [s].
    pub at_s: f64,
    /// The speed factor it ramps to.
    pub target: f64,
    /// It steps there at once instead (a replanned leg that starts at rest).
    pub jump: bool,
}

/// The speed factor as promised: the vehicle's now, then each queued change at its time.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Motion {
    /// `(from, profile)`: the profile in force from `from` on (the first from always).
    pieces: Vec<(f64, SpeedProfile)>,
}

/// The ramp to a new speed factor: a stop's `HOLD_RAMP_S`, longer for a larger change (from
/// backing up to full speed: twice as long, at the same peak of `ṡ`) [s].
pub(super) fn ramp_s(from: f64, to: f64) -> f64 {
    HOLD_RAMP_S * (to - from).abs().max(1.0)
}

impl Motion {
    /// The profile `now` alone.
    pub fn now(speed: SpeedProfile) -> Motion {
        Motion {
            pieces: vec![(f64::NEG_INFINITY, speed)],
        }
    }

    /// This motion with one more change at `at_s` (after every change already in it).
    pub fn then(self, at_s: f64, target: f64) -> Motion {
        self.then_change(at_s, target, false)
    }

    /// As [`Motion::then`]; `jump`: the speed factor steps to `target` instead of ramping.
    fn then_change(mut self, at_s: f64, target: f64, jump: bool) -> Motion {
        let mut next = self.pieces[self.pieces.len() - 1].1;
        if jump {
            next = SpeedProfile::constant(target);
        } else {
            let from = next.sample(at_s).s;
            next.retarget(at_s, target, ramp_s(from, target));
        }
        self.pieces.push((at_s, next));
        self
    }

    /// The speed factor it settles at.
    pub fn target(&self) -> f64 {
        self.pieces[self.pieces.len() - 1].1.target()
    }

    /// Leg-clock advance `∫ s dt` over `[t_s, t_s + elapsed_s]` [s]: exactly the vehicle's
    /// profile's when nothing is queued.
    pub fn advance(&self, t_s: f64, elapsed_s: f64) -> f64 {
        if let [(_, only)] = self.pieces.as_slice() {
            return only.advance(t_s, elapsed_s);
        }
        let end = t_s + elapsed_s;
        let mut total = 0.0;
        for (i, (from, profile)) in self.pieces.iter().enumerate() {
            let until = self.pieces.get(i + 1).map_or(f64::INFINITY, |p| p.0);
            let (a, b) = (t_s.max(*from), end.min(until));
            if b > a {
                total += profile.advance(a, b - a);
            }
        }
        total
    }
}

impl FlightSoftware {
    /// Whether its changes of motion wait for the delay check.
    pub(super) fn keeps_promises(&self) -> bool {
        self.check_window_s.is_some()
    }

    /// When a change decided at the tick start `t0` takes effect: the first tick start at or
    /// after `t0 + tick + Δ` [s] (`t0` without the check).
    pub(super) fn effect_at(&self, t0: f64) -> f64 {
        let Some(window_s) = self.check_window_s else {
            return t0;
        };
        let tick = self.clock.tick_s;
        let k0 = (t0 / tick).round() as u64;
        let wait = ((tick + window_s) / tick - 1e-9).ceil() as u64;
        self.clock.time_s(k0 + wait.max(1))
    }

    /// The speed factor as this UAV promised it: the vehicle's, then the queued changes.
    pub(super) fn promised_motion(&self, v: &Vehicle) -> Motion {
        self.promised.iter().fold(Motion::now(*v.speed()), |m, p| {
            m.then_change(p.at_s, p.target, p.jump)
        })
    }

    /// Applies the queued changes whose time has come (at a tick start `t0`).
    pub(super) fn keep_promises(&mut self, v: &mut Vehicle, t0: f64) {
        while let Some(p) = self.promised.first().copied() {
            if p.at_s > t0 + 1e-9 {
                break;
            }
            self.promised.remove(0);
            if p.jump {
                v.stand_at(p.target);
            } else {
                let from = v.speed().sample(t0).s;
                v.retarget_speed(t0, p.target, ramp_s(from, p.target));
            }
        }
    }

    /// Changes the speed factor to `target` from `t0` on: at once without the check; with it,
    /// queued to take effect at [`FlightSoftware::effect_at`], or at once if `urgent` (no way
    /// that keeps the promise is clear), which breaks the promise.
    pub(super) fn change_speed(&mut self, v: &mut Vehicle, t0: f64, target: f64, urgent: bool) {
        if !self.keeps_promises() || urgent {
            if self.keeps_promises() && (!self.promised.is_empty() || v.speed().target() != target)
            {
                self.broken_promises += 1;
            }
            self.promised.clear();
            if target != v.speed().target() {
                let from = v.speed().sample(t0).s;
                v.retarget_speed(t0, target, ramp_s(from, target));
            }
            return;
        }
        let at_s = self.effect_at(t0);
        self.promised.push(Promised {
            at_s,
            target,
            jump: false,
        });
    }

    /// Times this UAV had to change its motion at once for safety, before its promise ran
    /// out (with the delay check only).
    pub fn broken_promises(&self) -> u32 {
        self.broken_promises
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mission::{LinkProfile, V2v};

    fn software(v2v: V2v, latency_s: f64, jitter_s: f64) -> FlightSoftware {
        let mut setup = MissionSetup::paper();
        setup.v2v = v2v;
        for l in &mut setup.links {
            *l = LinkProfile {
                latency_s,
                jitter_s,
                ..LinkProfile::default()
            };
        }
        let clock = setup.tick_clock().expect("clock");
        FlightSoftware::new(&setup, 0, clock)
    }

    #[test]
    fn a_change_takes_effect_a_tick_and_the_worst_delay_after_its_decision() {
        // Δ = 0.3 + 0.1 s; decided at t0 = 2 s (tick 40 of 50 ms): broadcast at 2.05 s,
        // effective at the first tick start at or after 2.45 s.
        let radio = software(V2v::Radio, 0.3, 0.1);
        assert_eq!(radio.check_window_s, Some(0.4));
        assert!((radio.effect_at(2.0) - 2.45).abs() < 1e-12);
        // 0.42 s of delay: 2.47 s, rounded up to the tick grid.
        let radio = software(V2v::Radio, 0.32, 0.1);
        assert!((radio.effect_at(2.0) - 2.5).abs() < 1e-12);
        // A link without latency still waits the tick its broadcast takes.
        let perfect = software(V2v::Radio, 0.0, 0.0);
        assert!((perfect.effect_at(2.0) - 2.05).abs() < 1e-12);
        // Over the ideal broadcast a change takes effect at once.
        let ideal = software(V2v::Ideal, 0.3, 0.1);
        assert_eq!(ideal.check_window_s, None);
        assert_eq!(ideal.effect_at(2.0), 2.0);
        assert!(!ideal.keeps_promises());
    }

    #[test]
    fn a_motion_with_nothing_queued_advances_as_its_profile_bit_for_bit() {
        let mut profile = SpeedProfile::constant(1.0);
        profile.retarget(1.0, 0.0, 1.5);
        let motion = Motion::now(profile);
        for (t, e) in [(0.3, 0.25), (1.2, 0.7), (2.0, 3.0)] {
            assert_eq!(
                motion.advance(t, e).to_bits(),
                profile.advance(t, e).to_bits()
            );
        }
    }

    #[test]
    fn a_queued_hold_flies_the_old_speed_until_its_time_then_ramps_to_rest() {
        // At full speed, a hold queued for 2 s: 2 s of leg clock by then, and the quintic
        // ramp to rest over 1.5 s adds half of it (0.75 s), whatever comes after.
        let motion = Motion::now(SpeedProfile::constant(1.0)).then(2.0, 0.0);
        assert!((motion.advance(0.0, 2.0) - 2.0).abs() < 1e-12);
        assert!((motion.advance(0.0, 1.0) - 1.0).abs() < 1e-12);
        assert!((motion.advance(0.0, 5.0) - 2.75).abs() < 1e-9);
        assert!((motion.advance(2.0, 1.5) - 0.75).abs() < 1e-9);
        assert_eq!(motion.target(), 0.0);
        // Resumed at 4 s: from rest back to full speed over 1.5 s (again half of it).
        let resumed = motion.then(4.0, 1.0);
        assert!((resumed.advance(0.0, 6.5) - (2.75 + 0.75 + 1.0)).abs() < 1e-9);
    }
}
