//! The cable's figures (`payload.attach = "cable"`), per UAV and its carrying leg (a cable
//! carries only on a UAV's transport leg, leg 1), from the world's samples of the hooked load
//! at every physics step:
//! * **swing angle**: the cable's angle from the vertical, `acos(q_z)` with `q` the unit
//!   vector from the holder's centre to the load (NED); its maximum over the carry;
//! * **tension**: minimum and maximum over the carry;
//! * **slack episodes**: how many times the cable went from taut to slack during the carry;
//! * **swing settling time**: from the end of the leg's travel (the last tick end at which the
//!   holder's reference moved level faster than [`TRAVEL_SPEED_M_S`]) to the last physics
//!   step at which the swing angle was at least [`SETTLED_DEG`], `0` if it stayed below from
//!   the travel's end; `None` if it was still swinging when the load was set down.
//!
//! The carry is the time the load hangs in the air on the hook: from its lift-off to its
//! set-down (resting samples are left out).

use crate::mission::protocol::Phase;
use crate::mission::summary::{CableLegSummary, CableSummary};
use crate::mission::uav::UavTickReport;
use crate::mission::vehicle::SlingTrace;

/// The swing has settled below this angle [deg].
pub const SETTLED_DEG: f64 = 2.0;
/// The leg's travel is over once its reference moves level slower than this [m/s] (the speed
/// below which swing damping's `when = "holding"` takes the reference to stand still).
pub const TRAVEL_SPEED_M_S: f64 = crate::control::swing::HOLDING_MAX_SPEED_M_S;

/// Accumulates [`CableLegSummary`] per UAV.
#[derive(Debug, Clone, Default)]
pub(super) struct CableFigures {
    length_m: f64,
    legs: Vec<Acc>,
}

#[derive(Debug, Clone)]
struct Acc {
    uav: usize,
    name: String,
    samples: u64,
    max_swing_deg: f64,
    min_tension_n: f64,
    max_tension_n: f64,
    slack_episodes: u32,
    was_taut: bool,
    /// The last time the reference moved level, and the last swing above the threshold [s].
    travel_end_s: Option<f64>,
    last_swing_s: Option<f64>,
    /// The first in-air sample's time, and the last one's swing [s], [deg].
    first_s: f64,
    last_swing_deg: f64,
    dt_s: f64,
}

impl CableFigures {
    pub(super) fn new(length_m: f64) -> CableFigures {
        CableFigures {
            length_m,
            legs: Vec::new(),
        }
    }

    /// One tick of the hooked load (`t_end_s` the tick's end, `dt_s` the physics step).
    pub(super) fn add_tick(
        &mut self,
        trace: &SlingTrace,
        reports: &[UavTickReport],
        names: &[String],
        t_end_s: f64,
        dt_s: f64,
        steps_per_tick: u32,
    ) {
        let Some(holder) = trace.holder else {
            return;
        };
        let in_air = || trace.samples.iter().filter(|s| !s.resting);
        if in_air().next().is_none() {
            return;
        }
        if self.legs.last().map(|a| a.uav) != Some(holder) {
            self.legs.push(Acc {
                uav: holder,
                name: names[holder].clone(),
                samples: 0,
                max_swing_deg: 0.0,
                min_tension_n: f64::INFINITY,
                max_tension_n: 0.0,
                slack_episodes: 0,
                was_taut: true,
                travel_end_s: None,
                last_swing_s: None,
                first_s: f64::NAN,
                last_swing_deg: 0.0,
                dt_s,
            });
        }
        let acc = self.legs.last_mut().expect("pushed");
        for s in in_air() {
            let t = t_end_s - f64::from(steps_per_tick - s.step) * dt_s;
            let r = s.load_ned - s.holder_ned;
            let swing_deg = (r.z / r.length()).clamp(-1.0, 1.0).acos().to_degrees();
            if acc.samples == 0 {
                acc.first_s = t;
            }
            acc.last_swing_deg = swing_deg;
            acc.samples += 1;
            acc.max_swing_deg = acc.max_swing_deg.max(swing_deg);
            acc.min_tension_n = acc.min_tension_n.min(s.tension_n);
            acc.max_tension_n = acc.max_tension_n.max(s.tension_n);
            if acc.was_taut && !s.taut {
                acc.slack_episodes += 1;
            }
            acc.was_taut = s.taut;
            if swing_deg >= SETTLED_DEG {
                acc.last_swing_s = Some(t);
            }
        }
        if let Some(r) = reports.iter().find(|r| r.uav == holder)
            && r.phase != Phase::Done
            && r.reference.velocity_ned.truncate().length() > TRAVEL_SPEED_M_S
        {
            acc.travel_end_s = Some(t_end_s);
        }
    }

    /// The figures, `None` for a rigid run.
    pub(super) fn summary(&self, cable: bool) -> Option<CableSummary> {
        cable.then(|| CableSummary {
            length_m: self.length_m,
            legs: self
                .legs
                .iter()
                .map(|a| CableLegSummary {
                    uav: a.name.clone(),
                    leg: 1,
                    carried_s: a.samples as f64 * a.dt_s,
                    max_swing_deg: a.max_swing_deg,
                    min_tension_n: if a.min_tension_n.is_finite() {
                        a.min_tension_n
                    } else {
                        0.0
                    },
                    max_tension_n: a.max_tension_n,
                    slack_episodes: a.slack_episodes,
                    settling_s: if a.last_swing_deg >= SETTLED_DEG {
                        None
                    } else {
                        let end = a.travel_end_s.unwrap_or(a.first_s);
                        Some(a.last_swing_s.map_or(0.0, |last| (last - end).max(0.0)))
                    },
                })
                .collect(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mission::vehicle::SlingSample;
    use glam::DVec3;

    /// A tick of `(swing from the vertical [deg], taut)` samples on a 1 m cable.
    fn trace(samples: &[(f64, bool)]) -> SlingTrace {
        SlingTrace {
            holder: Some(0),
            load_radius_m: 0.05,
            samples: samples
                .iter()
                .enumerate()
                .map(|(j, &(deg, taut))| {
                    let a = deg.to_radians();
                    SlingSample {
                        step: j as u32 + 1,
                        holder_ned: DVec3::ZERO,
                        load_ned: DVec3::new(a.sin(), 0.0, a.cos()),
                        tension_n: if taut { 1.0 + deg / 100.0 } else { 0.0 },
                        taut,
                        resting: false,
                    }
                })
                .collect(),
            load_judged_elsewhere: false,
        }
    }

    #[test]
    fn the_figures_count_each_slack_episode_and_keep_the_widest_swing_and_the_tension_range() {
        let mut f = CableFigures::new(1.0);
        let names = ["uav1".to_owned()];
        let t = trace(&[
            (3.0, true),
            (10.0, false),
            (12.0, false),
            (5.0, true),
            (1.0, false),
        ]);
        f.add_tick(&t, &[], &names, 0.05, 0.01, 5);
        let s = f.summary(true).expect("cable");
        let l = &s.legs[0];
        assert_eq!(l.slack_episodes, 2);
        assert!((l.max_swing_deg - 12.0).abs() < 1e-9, "{l:?}");
        assert_eq!((l.min_tension_n, l.max_tension_n), (0.0, 1.05));
        assert!((l.carried_s - 0.05).abs() < 1e-12);
        // The last sample is below 2°: settled at the last sample of at least 2° (step 4,
        // t = 0.04 s), 0.03 s after the first in-air sample (t = 0.01 s; no travel seen).
        assert_eq!(l.settling_s.map(|s| (s * 1e9).round() / 1e9), Some(0.03));
        assert!(
            f.summary(false).is_none(),
            "a rigid run has no cable figures"
        );
    }

    #[test]
    fn a_load_still_swinging_at_its_set_down_has_not_settled() {
        let mut f = CableFigures::new(1.0);
        let names = ["uav1".to_owned()];
        f.add_tick(
            &trace(&[(1.0, true), (4.0, true)]),
            &[],
            &names,
            0.02,
            0.01,
            2,
        );
        assert_eq!(f.summary(true).expect("cable").legs[0].settling_s, None);
    }
}
