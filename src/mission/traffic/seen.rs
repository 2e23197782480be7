//! What a receiver makes of a traffic signal at its own instants: a stale intent resampled,
//! trusted until its promise runs out, and a growing ball past that (RMADER's delay check).
//!
//! A receiver checks its path at `t0 + j · INTENT_STEP_S`. Over the ideal broadcast every
//! signal is one tick old, so its samples are at exactly those instants and are used as they
//! are. Over the radio a signal of time `s` may be older: the receiver reads the sender's
//! intent at its own instants (straight between samples, at rest at the last one). The
//! sender is sure to follow it until `promised_until_s = s + tick + Δ` (a change takes effect
//! `Δ` after it is broadcast, and a broadcast goes out a tick after the decision):
//!
//! * While the promise still holds at the receiver's first instant (`promised_until_s ≥
//!   t0`), the link is live: every change the sender decides later is announced before it
//!   takes effect, so the receiver reads the intent over its whole span (and hears of a
//!   change by the time it takes effect; over the ideal broadcast it hears a tick after).
//! * Once the promise has run out (`promised_until_s < t0`: every signal of the last
//!   `tick + Δ` was lost or late), the sender may have changed its motion unheard: the
//!   receiver puts it anywhere within `max_speed_m_s · (t − promised_until_s)` of the point
//!   it promised last, over the whole horizon.
//!
//! A ball past `promised_until_s` over a live link too (within the horizon) was tried first:
//! at a 3 s horizon it is metres wide even on a perfect link, and 16 of 20 runs of relay,
//! mid-air, three-uav, delay-500ms and moving-obstacle (seeds 1–4) held to the time limit.

use std::borrow::Cow;

use glam::DVec3;

use super::{CLOSING_M, INTENT_STEP_S, TrafficSignal, closest_approach};
use crate::mission::planner::LegTrajectory;

/// Margin on a UAV's fastest planned reference speed for the top speed a receiver assumes of
/// it: the tracking error, and a replanned leg timed at the old leg's average speed.
pub const TOP_SPEED_MARGIN: f64 = 1.25;

/// A UAV's top speed as receivers assume it [m/s]: its legs' fastest reference speed
/// (sampled every 20 ms) times [`TOP_SPEED_MARGIN`].
pub fn top_speed_m_s(legs: &[LegTrajectory]) -> f64 {
    let fastest = legs
        .iter()
        .flat_map(|l| {
            let n = (l.duration_s() / 0.02).ceil() as usize;
            (0..=n).map(move |j| l.trajectory.at(j as f64 * 0.02).velocity_ned.length())
        })
        .fold(0.0, f64::max);
    TOP_SPEED_MARGIN * fastest
}

/// A signal seen from a receiver's instants.
#[derive(Debug, Clone, PartialEq)]
pub struct Seen<'a> {
    /// Where the sender is (or, past its promise, the centre of where it may be), world NED
    /// [m], one per receiver instant.
    track_ned: Cow<'a, [DVec3]>,
    /// Radius of the ball it may be in around the track, per instant [m]; `None`: none (the
    /// promise covers every instant).
    ball_m: Option<Vec<f64>>,
}

impl Seen<'_> {
    /// Where the sender is, per receiver instant [m].
    pub fn track(&self) -> &[DVec3] {
        &self.track_ned
    }

    /// The ball's radius per instant, if the promise runs out within them [m].
    pub fn ball_m(&self) -> Option<&[f64]> {
        self.ball_m.as_deref()
    }
}

impl TrafficSignal {
    /// Where this signal's UAV is at `t0_s + j · INTENT_STEP_S`, `j < n`, as a receiver may
    /// assume it. A signal from `t0_s` that promises its whole span (the ideal broadcast) is
    /// its own intent, bit for bit.
    pub fn seen_from(&self, t0_s: f64, n: usize) -> Seen<'_> {
        if self.time_s == t0_s && self.promised_until_s == f64::INFINITY {
            let m = n.min(self.intent_ned.len());
            return Seen {
                track_ned: Cow::Borrowed(&self.intent_ned[..m]),
                ball_m: None,
            };
        }
        let at = |j: usize| t0_s + j as f64 * INTENT_STEP_S;
        let live = self.promised_until_s >= t0_s;
        let until = if live {
            f64::INFINITY
        } else {
            self.promised_until_s
        };
        let track: Vec<DVec3> = (0..n).map(|j| self.position_at(at(j).min(until))).collect();
        let ball = (!live).then(|| {
            (0..n)
                .map(|j| self.max_speed_m_s * (at(j) - self.promised_until_s).max(0.0))
                .collect()
        });
        Seen {
            track_ned: Cow::Owned(track),
            ball_m: ball,
        }
    }

    /// The intent at `t_s`: straight between samples, the first before them, at rest at the
    /// last after them [m].
    pub fn position_at(&self, t_s: f64) -> DVec3 {
        let Some(&last) = self.intent_ned.last() else {
            return DVec3::ZERO;
        };
        let u = ((t_s - self.time_s) / INTENT_STEP_S).max(0.0);
        let j = u.floor() as usize;
        if j + 1 >= self.intent_ned.len() {
            return last;
        }
        let f = u - j as f64;
        self.intent_ned[j].lerp(self.intent_ned[j + 1], f)
    }
}

/// [`super::closing_below`] against a track that may be anywhere within `ball_m[j]` of
/// `b_ned[j]`: the distance that counts is the centres' minus the ball (its largest radius
/// over each span between samples, so the check errs on the safe side). A ball that grows
/// towards a UAV standing still closes in on it.
pub fn closing_below_ball(
    a_ned: &[DVec3],
    b_ned: &[DVec3],
    ball_m: Option<&[f64]>,
    separation_m: f64,
) -> bool {
    let Some(ball) = ball_m else {
        return super::closing_below(a_ned, b_ned, separation_m);
    };
    let n = a_ned.len().min(b_ned.len()).min(ball.len());
    if n == 0 {
        return false;
    }
    let d0 = a_ned[0].distance(b_ned[0]) - ball[0];
    let mut closest = d0;
    for j in 1..n {
        let d = closest_approach(a_ned[j - 1] - b_ned[j - 1], a_ned[j] - b_ned[j]);
        closest = closest.min(d - ball[j].max(ball[j - 1]));
    }
    closest < separation_m && closest < d0 - CLOSING_M
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mission::Phase;

    fn signal(time_s: f64, promised_until_s: f64, intent_ned: Vec<DVec3>) -> TrafficSignal {
        TrafficSignal {
            uav: 1,
            phase: Phase::ToPickup,
            carrying: false,
            giving_way_to: None,
            time_s,
            intent_ned,
            promised_until_s,
            max_speed_m_s: 2.0,
        }
    }

    fn east(n: usize) -> Vec<DVec3> {
        (0..n).map(|j| DVec3::X * (j as f64 * 0.25)).collect()
    }

    #[test]
    fn a_fresh_ideal_signal_is_its_own_intent_bit_for_bit() {
        let s = signal(3.0, f64::INFINITY, east(13));
        let seen = s.seen_from(3.0, 13);
        assert!(matches!(seen.track_ned, Cow::Borrowed(_)));
        assert_eq!(seen.track(), &s.intent_ned[..]);
        assert!(seen.ball_m().is_none());
    }

    #[test]
    fn a_stale_intent_is_read_at_the_receivers_instants() {
        // 1 m/s east from t = 2 s; seen from t = 2.6 s it is 0.6 m on, then 0.85 m, ...
        let s = signal(2.0, f64::INFINITY, east(13));
        let seen = s.seen_from(2.6, 5);
        for (j, p) in seen.track().iter().enumerate() {
            let x = 0.6 + 0.25 * j as f64;
            assert!((p.x - x).abs() < 1e-12, "sample {j}: {p} not {x}");
        }
        // Past the intent's end it stays at its last sample.
        let late = s.seen_from(6.0, 3);
        assert!(late.track().iter().all(|p| (p.x - 3.0).abs() < 1e-12));
    }

    #[test]
    fn past_its_promise_the_sender_may_be_anywhere_in_a_ball_growing_at_its_top_speed() {
        // Promised until 2.3 s, seen from 2.4 s: the promise ran out, so the track stays at
        // the promised point (0.3 m east) and the ball grows by 2 m/s from 2.3 s.
        let s = signal(2.0, 2.3, east(13));
        let seen = s.seen_from(2.4, 4);
        let ball = seen.ball_m().expect("the promise ran out");
        let want = [0.2, 0.7, 1.2, 1.7];
        for j in 0..4 {
            assert!((ball[j] - want[j]).abs() < 1e-12, "ball {j}: {}", ball[j]);
        }
        assert!(seen.track().iter().all(|p| (p.x - 0.3).abs() < 1e-12));
        // Seen from 2.3 s the promise still holds (a live link): the intent as it is.
        let live = s.seen_from(2.3, 4);
        assert!(live.ball_m().is_none());
        assert!((live.track()[3].x - 1.05).abs() < 1e-12);
    }

    #[test]
    fn a_ball_that_grows_towards_a_uav_standing_still_closes_in_on_it() {
        // The receiver stands 3 m north of a sender that promised to stand still until
        // 0.5 s; it checks at 0.6 s.
        let me = vec![DVec3::new(0.0, 3.0, 0.0); 13];
        let s = signal(0.0, 0.5, vec![DVec3::ZERO; 13]);
        let seen = s.seen_from(0.6, 13);
        // At 3.6 s the ball is 6.2 m across: it reaches within 0.9 m of the receiver.
        assert!(closing_below_ball(&me, seen.track(), seen.ball_m(), 0.9));
        // Trusted for ever (no delay check), the sender stands 3 m away: no conflict.
        let trusted = signal(0.0, f64::INFINITY, vec![DVec3::ZERO; 13]);
        let seen = trusted.seen_from(0.6, 13);
        assert!(!closing_below_ball(&me, seen.track(), seen.ball_m(), 0.9));
        // A slower sender's ball (0.5 m/s) stays 1.45 m off at 3.6 s: no conflict either.
        let slow = TrafficSignal {
            max_speed_m_s: 0.5,
            ..s
        };
        let seen = slow.seen_from(0.6, 13);
        assert!(!closing_below_ball(&me, seen.track(), seen.ball_m(), 0.9));
    }
}
