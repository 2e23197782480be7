//! The schedule's mission summary: the referee's figures, the radio's counters, the faults'
//! reports, and a failed run's reason with what was impossible and what was injected; and
//! the per-tick digest that compares dispatchers.

use std::hash::{DefaultHasher, Hash, Hasher};

use super::Lockstep;
use crate::control::SolveTimeSummary;
use crate::mission::coordinator::CoordinatorOutput;
use crate::mission::estimator_unit::OnboardEstimate;
use crate::mission::planner::PlanningReport;
use crate::mission::summary::{
    Cause, MissionSummary, Outcome, OutcomeKind, PlanningSummary, RadioSummary, WallTimes,
};
use crate::mission::uav::UavTickReport;

impl Lockstep {
    /// The mission summary (wall-time fields `None`, planning figures from `planning`).
    pub fn summary(&self, planning: &PlanningReport) -> MissionSummary {
        let referee = &self.env.referee;
        let stopped = Outcome::new(OutcomeKind::Failed, Cause::Stopped, f64::NAN);
        let end = self.finished.as_ref().unwrap_or(&stopped);
        let (outcome, reason, cause, sim_time_s) =
            (end.kind, end.reason.clone(), end.cause.clone(), end.time_s);
        let radio = self.env.radio.stats();
        let end_s = if sim_time_s.is_finite() {
            sim_time_s
        } else {
            self.clock.time_s(self.k)
        };
        let faults = self.fault_reports(end_s);
        // A failure says what was impossible from the start, and which faults had acted by
        // then: the cause before the symptom.
        let reason = match (outcome, self.env.impossibilities.is_empty()) {
            (OutcomeKind::Failed, false) => {
                format!("{reason}; {}", self.env.impossibilities.join("; "))
            }
            _ => reason,
        };
        let reason = match outcome {
            OutcomeKind::Failed if faults.iter().any(|f| f.acted) => {
                let acted: Vec<String> = faults
                    .iter()
                    .filter(|f| f.acted)
                    .map(|f| match (f.dropped, f.missed) {
                        (Some(n), _) if n > 0 && f.kind == "crash" => format!(
                            "faults[{}]: {} ({n} messages arrived while it was down, unheard)",
                            f.index, f.what
                        ),
                        (Some(n), _) if n > 0 => {
                            format!("faults[{}]: {} ({n} messages dropped)", f.index, f.what)
                        }
                        (_, Some(n)) if n > 0 => format!(
                            "faults[{}]: {} ({n} answers missed at the deadline)",
                            f.index, f.what
                        ),
                        _ => format!("faults[{}]: {}", f.index, f.what),
                    })
                    .collect();
                format!(
                    "{reason}; faults injected before the end: {}",
                    acted.join("; ")
                )
            }
            _ => reason,
        };
        let uavs = referee.uav_summaries();
        let world = self.world();
        let mpc_solves = uavs
            .iter()
            .enumerate()
            .filter(|(i, _)| *i < world.len())
            .filter_map(|(i, u)| SolveTimeSummary::of(&u.id, world.vehicle(i).solve_times_us()))
            .collect();
        MissionSummary {
            scenario: self.scenario.clone(),
            seed: self.seed,
            outcome,
            reason,
            cause,
            sim_time_s,
            uavs,
            handovers: referee.handover_summaries(self.protocol),
            planning: PlanningSummary {
                legs: planning.legs,
                iterations: planning.iterations,
                path_length_m: planning.path_length_m,
            },
            payload: referee.payload_summary(),
            safety: referee.safety_summary(),
            radio: RadioSummary {
                sent: radio.sent,
                delivered: radio.delivered,
                lost: radio.lost + radio.blacked_out,
                delayed: radio.delayed,
                duplicated: radio.duplicated,
            },
            faults,
            cable: referee.cable_summary(),
            team: referee.team_summary(),
            wall: WallTimes {
                run_s: None,
                planning_total_ms: planning.total_ms,
                planning_max_ms: planning.max_ms,
                mpc_solves,
                allocation_solves: referee
                    .team_summary()
                    .and_then(|t| t.cables.first().map(|c| c.uav.clone()))
                    .and_then(|leader| {
                        SolveTimeSummary::of(&leader, world.allocation_solve_times_us())
                    }),
            },
        }
    }
}

/// A digest of one tick: every report (states bit for bit, through `Debug`'s round-trip
/// float printing), the coordinator's output and the estimates after the tick.
pub(super) fn digest(
    k: u64,
    reports: &[UavTickReport],
    c: &CoordinatorOutput,
    estimates: &[OnboardEstimate],
) -> u64 {
    let mut h = DefaultHasher::new();
    k.hash(&mut h);
    format!("{reports:?}").hash(&mut h);
    format!("{c:?}").hash(&mut h);
    for e in estimates {
        e.payload_mass_kg.to_bits().hash(&mut h);
        e.inherited_handover.hash(&mut h);
        e.held
            .map(|i| (i.handover, i.payload_mass_kg.to_bits(), i.applied))
            .hash(&mut h);
        e.disturbance_force_ned
            .to_array()
            .map(f64::to_bits)
            .hash(&mut h);
    }
    h.finish()
}
