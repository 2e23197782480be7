//! Helpers shared by the behaviour tests (each test binary uses what it needs).
#![allow(dead_code)]

use skyrelay::mission::{
    CoordinatorEvent, LinkEvent, MissionParts, MissionPlanner, MissionSetup, MissionSummary,
    PlanningReport, RadioMessage, UavEvent,
};

/// The bundled scenario `scenarios/{name}.toml` with `--set` style overrides.
pub fn scenario(name: &str, overrides: &[(&str, &str)]) -> MissionSetup {
    let path = format!("{}/scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    skyrelay::scenario::load_with_overrides(&path, overrides).expect("scenario loads")
}

/// What one run produced, tick by tick, besides its summary.
pub struct EventRun {
    pub summary: MissionSummary,
    pub coordinator: Vec<(u64, CoordinatorEvent)>,
    pub link: Vec<(u64, LinkEvent)>,
    /// The coordinator's radio messages, per tick.
    pub sent: Vec<(u64, RadioMessage)>,
}

/// The bundled scenario `name` with `overrides`, planned and assembled before its first
/// tick, and its planning report (for the summary).
pub fn assembled(name: &str, overrides: &[(&str, &str)]) -> (MissionParts, PlanningReport) {
    let setup = scenario(name, overrides);
    let plan = MissionPlanner::new(&setup)
        .expect("planner")
        .plan_all()
        .expect("plan");
    let report = PlanningReport::new(&plan, &[]);
    (MissionParts::new(&setup, plan).expect("parts"), report)
}

/// A run through the plain loop, keeping every event and the coordinator's sends.
pub fn run_with_events(name: &str, overrides: &[(&str, &str)]) -> EventRun {
    let (mut p, report) = assembled(name, overrides);
    let (mut coordinator, mut link, mut sent) = (Vec::new(), Vec::new(), Vec::new());
    p.run_to_end(&mut |tick| {
        let k = tick.k;
        coordinator.extend(tick.coordinator.events.iter().cloned().map(|e| (k, e)));
        link.extend(tick.end.link_events.iter().cloned().map(|e| (k, e)));
        sent.extend(tick.coordinator.outgoing.iter().cloned().map(|m| (k, m)));
    });
    EventRun {
        summary: p.schedule.summary(&report),
        coordinator,
        link,
        sent,
    }
}

pub fn position(
    events: &[(u64, CoordinatorEvent)],
    f: impl Fn(&CoordinatorEvent) -> bool,
) -> usize {
    events
        .iter()
        .position(|(_, e)| f(e))
        .expect("the event is in the run")
}

/// When the giver (UAV 0) released in a clean run of `name`, on board [s].
pub fn release_time_s(name: &str) -> f64 {
    let run = run_with_events(name, &[]);
    run.coordinator
        .iter()
        .find_map(|(_, e)| match e {
            CoordinatorEvent::Heard {
                uav: 0,
                event: UavEvent::Released { time_s, .. },
                ..
            } => Some(*time_s),
            _ => None,
        })
        .expect("the giver releases")
}

/// Asserts that the run of `s` completed with no contact (a run with a contact never
/// completes: both are checked, and the message says which failed and why).
#[track_caller]
pub fn assert_completed_safely(s: &MissionSummary) {
    assert_eq!(
        s.outcome,
        skyrelay::mission::OutcomeKind::Completed,
        "{}",
        s.reason
    );
    assert!(
        s.safety.contacts.is_empty(),
        "completed with contacts: {:?}",
        s.safety.contacts
    );
}
