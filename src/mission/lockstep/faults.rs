//! The schedule's faults: when each starts and ends, which agents crash in a tick, and what
//! each fault did, for the summary.

use super::{Crash, Lockstep};
use crate::fault::{Agent, FaultEvent, FaultKind, FaultReport};

impl Lockstep {
    /// The faults whose window starts or ends inside tick `k`.
    pub(super) fn fault_events(&self, k: u64) -> Vec<FaultEvent> {
        let mut events = Vec::new();
        for (fault, f) in self.env.faults.iter().enumerate() {
            let crosses = |b: f64| self.fault_boundary_in(k, fault, b);
            if crosses(f.window.start_s) {
                events.push(FaultEvent::Started {
                    fault,
                    time_s: f.window.start_s,
                    what: f.describe(&self.env.uav_names),
                });
            }
            if crosses(f.window.end_s) {
                events.push(FaultEvent::Ended {
                    fault,
                    time_s: f.window.end_s,
                });
            }
        }
        events
    }
    /// Every injected fault and what it did by `end_s`.
    pub(super) fn fault_reports(&self, end_s: f64) -> Vec<FaultReport> {
        let radio = self.env.radio.fault_stats();
        self.env
            .faults
            .iter()
            .enumerate()
            .map(|(index, f)| {
                let stats = radio.iter().find(|(i, _)| *i == index).map(|(_, s)| *s);
                FaultReport {
                    index,
                    kind: f.kind.name(),
                    what: f.describe(&self.env.uav_names),
                    start_s: f.window.start_s,
                    end_s: f.window.end_s.is_finite().then_some(f.window.end_s),
                    acted: f.window.start_s <= end_s,
                    dropped: match f.kind {
                        FaultKind::Crash {
                            agent: Agent::Uav(_),
                            ..
                        } => Some(
                            self.unheard
                                .iter()
                                .find(|(i, _)| *i == index)
                                .map_or(0, |(_, n)| *n),
                        ),
                        _ => stats.map(|s| s.dropped),
                    },
                    delayed: stats.map(|s| s.delayed),
                    duplicated: stats.map(|s| s.duplicated),
                    missed: matches!(f.kind, FaultKind::Hang { .. }).then(|| {
                        self.missed
                            .iter()
                            .find(|(i, _)| *i == index)
                            .map_or(0, |(_, n)| *n)
                    }),
                }
            })
            .collect()
    }
    /// The crash faults that strike in tick `k` (their time in `(k·tick, (k + 1)·tick]`, or
    /// at 0 for the first tick), in scenario order.
    pub(super) fn crashes(&self, k: u64) -> Vec<Crash> {
        self.env
            .faults
            .iter()
            .enumerate()
            .filter_map(|(fault, f)| match f.kind {
                FaultKind::Crash {
                    agent,
                    restart,
                    reboot_s,
                } => {
                    let strikes = self.fault_boundary_in(k, fault, f.window.start_s);
                    let alive = match agent {
                        Agent::Estimator(i) => !self.estimator_dead[i],
                        Agent::Coordinator => !self.coordinator_dead,
                        Agent::Planner => self.planner_dead_at_s.is_none(),
                        // A UAV's actor always comes back (it hosts the plant).
                        Agent::Uav(_) => true,
                    };
                    (strikes && alive).then(|| Crash {
                        fault,
                        agent,
                        restart,
                        last_estimate: match agent {
                            Agent::Estimator(i) => Some(self.estimates[i]),
                            Agent::Coordinator | Agent::Planner | Agent::Uav(_) => None,
                        },
                        back_at_s: if restart {
                            f.window.start_s + reboot_s
                        } else {
                            f64::INFINITY
                        },
                    })
                }
                _ => None,
            })
            .collect()
    }

    /// The hang faults acting in tick `k` (their window holds the tick's end, the deadline
    /// of its answers), in scenario order: (fault, agent).
    pub(super) fn hangs(&self, k: u64) -> Vec<(usize, Agent)> {
        let deadline_s = self.clock.time_s(k + 1);
        self.env
            .faults
            .iter()
            .enumerate()
            .filter_map(|(fault, f)| match f.kind {
                FaultKind::Hang { agent } if f.window.contains(deadline_s) => Some((fault, agent)),
                _ => None,
            })
            .collect()
    }

    /// Counts a missed answer of `agent` against the hang fault that holds it this tick.
    pub(super) fn count_missed(&mut self, agent: Agent) {
        let Some(&(fault, _)) = self.tick_hangs.iter().find(|(_, a)| *a == agent) else {
            debug_assert!(false, "{agent:?} missed a deadline without a hang");
            return;
        };
        match self.missed.iter_mut().find(|(i, _)| *i == fault) {
            Some((_, n)) => *n += 1,
            None => self.missed.push((fault, 1)),
        }
    }
}
