//! The payload on a cable in the relay (`scenarios/cable-relay.toml`, issue 30): flown
//! through the plain loop, hooked, lifted off when the cable pulls its weight, carried
//! swinging, set down, handed over, delivered; its load and cable judged for contacts; its
//! figures moved by their causes. Run with `--release`.

use glam::DVec3;
use skyrelay::mission::{
    CustodyEvent, MissionParts, MissionPlanner, MissionSummary, OutcomeKind, PlanningReport,
    run_plain,
};
use skyrelay::world::Obstacle;

mod common;
use common::scenario;

const LOAD_KG: f64 = 0.1;
const G: f64 = 9.81;

fn run(overrides: &[(&str, &str)]) -> MissionSummary {
    let s = run_plain(&scenario("cable-relay", overrides)).expect("mission runs");
    eprintln!(
        "{overrides:?}: {}",
        serde_json::to_string(&s).expect("json")
    );
    s
}

#[test]
fn the_cable_relay_delivers_and_each_carrier_estimates_the_load_through_its_cable_within_5_percent()
{
    let s = run(&[]);
    common::assert_completed_safely(&s);
    for u in &s.uavs {
        let est = u.mass_estimate_kg.expect("carried");
        assert!((est - LOAD_KG).abs() <= 0.05 * LOAD_KG, "{}: {est}", u.id);
        let t = u.mass_convergence_s.expect("converged");
        assert!(t < 10.0, "{}: {t} s", u.id);
    }
    // The giver hands on its estimate while the load hung (0.0833 kg when it was taken at the
    // hook's opening, the load already set down and the observer's force decaying).
    let inherited = s.handovers[0].inherited_mass_kg.expect("inherited");
    assert!((inherited - LOAD_KG).abs() <= 0.01 * LOAD_KG, "{inherited}");
    let cable = s.cable.expect("cable figures");
    assert_eq!(cable.length_m, 1.0);
    assert_eq!(cable.legs.len(), 2);
    for l in &cable.legs {
        // The load hangs on a taut cable: the tension stays near its weight (0.981 N), the
        // swing of a 180 s relay within 20°.
        assert!(l.min_tension_n > 0.7 && l.max_tension_n < 1.3, "{l:?}");
        assert!(
            l.min_tension_n < LOAD_KG * G && l.max_tension_n > LOAD_KG * G,
            "{l:?}"
        );
        assert!(l.max_swing_deg > 1.0 && l.max_swing_deg < 20.0, "{l:?}");
        assert_eq!(l.slack_episodes, 0, "{l:?}");
        assert!(l.carried_s > 15.0, "{l:?}");
    }
    // A rigid run has no cable section: the goldens' JSON is unchanged.
    let rigid = run(&[("payload.attach", "\"rigid\"")]);
    assert!(rigid.cable.is_none());
    assert!(
        !serde_json::to_string(&rigid)
            .expect("json")
            .contains("\"cable\"")
    );
}

#[test]
fn the_load_leaves_its_platform_at_the_step_the_cable_pulls_more_than_its_weight_and_is_set_down_slack()
 {
    let setup = scenario("cable-relay", &[]);
    let plan = MissionPlanner::new(&setup)
        .expect("planner")
        .plan_all()
        .expect("plan");
    let mut parts = MissionParts::new(&setup, plan).expect("parts");
    let mut lift_offs = Vec::new();
    let mut set_downs = Vec::new();
    let mut before_lift: Option<f64> = None;
    while let Some(record) = parts.step() {
        let trace = parts.schedule.world().sling_trace();
        for e in &record.end.custody {
            match *e {
                CustodyEvent::LiftedOff { uav, time_s } => {
                    // The sample of the lift-off's step pulls at least the weight upward, the
                    // one before it (still resting) less.
                    let i = trace
                        .samples
                        .iter()
                        .position(|s| !s.resting)
                        .expect("a lifted sample");
                    let s = trace.samples[i];
                    let q = (s.load_ned - s.holder_ned).normalize();
                    assert!(s.tension_n * q.z >= LOAD_KG * G, "{s:?}");
                    if i > 0 {
                        let p = trace.samples[i - 1];
                        let qp = (p.load_ned - p.holder_ned).normalize();
                        assert!(p.resting && p.tension_n * qp.z < LOAD_KG * G, "{p:?}");
                    } else {
                        let t = before_lift.expect("hooked before the lift-off's tick");
                        assert!(t < LOAD_KG * G, "{t}");
                    }
                    lift_offs.push((uav, time_s));
                }
                CustodyEvent::SetDown { uav, time_s, .. } => set_downs.push((uav, time_s)),
                _ => {}
            }
        }
        before_lift = trace.samples.last().map(|s| s.tension_n);
        if let Some(s) = trace.samples.last()
            && s.resting
            && set_downs.len() == lift_offs.len()
            && !set_downs.is_empty()
        {
            // Resting after its set-down, the cable pulls less than the weight.
            assert!(s.tension_n < LOAD_KG * G, "{s:?}");
        }
    }
    assert_eq!(
        parts.schedule.outcome().map(|o| o.kind),
        Some(OutcomeKind::Completed)
    );
    assert_eq!(
        lift_offs.iter().map(|l| l.0).collect::<Vec<_>>(),
        [0, 1],
        "{lift_offs:?}"
    );
    assert_eq!(set_downs.iter().map(|l| l.0).collect::<Vec<_>>(), [0, 1]);
    for (l, d) in lift_offs.iter().zip(&set_downs) {
        assert!(d.1 > l.1 + 10.0, "{l:?} {d:?}");
    }
}

#[test]
fn a_cable_dragged_through_a_block_below_the_carrier_s_path_fails_the_run() {
    let mut setup = scenario("cable-relay", &[]);
    let plan = MissionPlanner::new(&setup)
        .expect("planner")
        .plan_all()
        .expect("plan");
    // A slab 0.8–1.0 m below the middle of uav1's transport leg: clear of the UAV's sphere
    // (0.6 m below it) but in the way of the load hanging 1 m below.
    let leg = &plan.legs[0][1];
    let p = leg.trajectory.at(0.5 * leg.duration_s()).position_ned;
    let slab = Obstacle::aabb(
        "slab",
        p + DVec3::new(-1.0, -1.0, 0.8),
        p + DVec3::new(1.0, 1.0, 1.0),
    );
    setup.world = setup.world.with_obstacles(vec![slab]).expect("world");
    let report = PlanningReport::new(&plan, &[]);
    let mut parts = MissionParts::new(&setup, plan).expect("parts");
    parts.run_to_end(&mut |_| {});
    let s = parts.schedule.summary(&report);
    assert_eq!(s.outcome, OutcomeKind::Failed, "{}", s.reason);
    let c = s.safety.contacts.first().expect("a contact");
    assert_eq!((c.uav.as_str(), c.with.as_str()), ("uav1", "slab"), "{c:?}");
    assert!(matches!(c.body, Some("payload" | "cable")), "{c:?}");
    assert!(
        s.safety.contacts.iter().all(|c| c.body.is_some()),
        "the UAV itself clears the slab: {:?}",
        s.safety.contacts
    );
    assert!(s.reason.contains("uav1's"), "{}", s.reason);
}

#[test]
fn flying_the_relay_faster_swings_the_load_wider_and_longer() {
    let slow = run(&[]).cable.expect("cable");
    let fast = run(&[("trajectory.total_time_s", "60.0")])
        .cable
        .expect("cable");
    for (s, f) in slow.legs.iter().zip(&fast.legs) {
        assert!(f.max_swing_deg > s.max_swing_deg + 2.0, "{s:?} {f:?}");
        assert!(f.max_tension_n > s.max_tension_n, "{s:?} {f:?}");
        assert!(f.min_tension_n < s.min_tension_n, "{s:?} {f:?}");
    }
    // The faster legs end still swinging above 2°: they settle later after their travel
    // (uav1: 0 s against 0.82 s; uav2: 0.78 s against 0.96 s on seed 1).
    let settle = |l: &skyrelay::mission::referee::CableLegSummary| l.settling_s.expect("settled");
    assert!(
        settle(&fast.legs[0]) > settle(&slow.legs[0]) + 0.5,
        "{slow:?} {fast:?}"
    );
    assert!(
        settle(&fast.legs[1]) > settle(&slow.legs[1]) + 0.1,
        "{slow:?} {fast:?}"
    );
}

#[test]
fn rotortm_s_point_mass_case_is_flown_by_the_report_s_controller_and_estimated_through_its_cable() {
    let setup = scenario("rotortm-point-mass", &[]);
    assert!(setup.uavs.iter().all(|u| u.vehicle.mass_kg == 0.25));
    assert_eq!(setup.payload_mass_kg, 0.07);
    assert_eq!(setup.attach.cable_length_m(), Some(0.5));
    let s = run_plain(&setup).expect("runs");
    common::assert_completed_safely(&s);
    for u in &s.uavs {
        let est = u.mass_estimate_kg.expect("carried");
        assert!((est - 0.07).abs() <= 0.05 * 0.07, "{}: {est}", u.id);
        assert!(u.mass_convergence_s.expect("converged") < 10.0, "{u:?}");
    }
    for l in &s.cable.expect("cable").legs {
        // About the load's weight, 0.687 N.
        assert!(l.min_tension_n > 0.5 && l.max_tension_n < 0.9, "{l:?}");
        assert!(
            l.min_tension_n < 0.07 * G && l.max_tension_n > 0.07 * G,
            "{l:?}"
        );
    }
}

#[test]
fn a_wind_on_the_carriers_drags_their_load_more_the_larger_its_drag() {
    // 6 m/s from the south (ENU [0, 6, 0]) on both UAVs for the whole run.
    let wind = ("faults", r#"[{ kind = "wind", velocity = [0, 6, 0] }]"#);
    let swings = |drag: &str| -> Vec<f64> {
        let s = run(&[wind, ("payload.drag_kg_m", drag)]);
        common::assert_completed_safely(&s);
        s.cable
            .expect("cable")
            .legs
            .iter()
            .map(|l| l.max_swing_deg)
            .collect()
    };
    // The default: a 5 cm sphere's ½ ρ C_D π r² = 0.00226 kg/m, 0.081 N at 6 m/s, a 4.7°
    // lean on the 0.981 N load (seed 1: 12.6° and 14.2° → 14.7° and 19.4° at most).
    let (none, sphere, more) = (swings("0"), swings("0.00226"), swings("0.004"));
    for leg in 0..2 {
        assert!(sphere[leg] > none[leg] + 1.0, "{none:?} {sphere:?}");
        assert!(more[leg] > sphere[leg] + 1.0, "{sphere:?} {more:?}");
    }
    // At 0.005 kg/m (0.18 N, a 10.4° lean) the giver sets the load down 0.34 m downwind of
    // the handover point, beyond the 0.3 m reach of a put: it is not put down there, and the
    // run fails with the payload lost.
    let blown = run(&[wind, ("payload.drag_kg_m", "0.005")]);
    assert_eq!(blown.outcome, OutcomeKind::Failed, "{}", blown.reason);
    assert!(
        blown.reason.contains("the payload fell: uav1 let go"),
        "{}",
        blown.reason
    );
    // Without a wind the load's drag changes nothing (drag is a wind fault's, as on the UAVs).
    let calm = |drag: &str| {
        let s = run(&[("payload.drag_kg_m", drag)]).without_wall_times();
        serde_json::to_string(&s).expect("json")
    };
    assert_eq!(calm("0"), calm("0.5"));
}

#[test]
fn swing_damping_acts_at_every_control_step_the_load_hangs_in_the_air_and_only_then() {
    let on = |when: &str| -> MissionSummary {
        let set = format!("{{ enabled = true, when = \"{when}\" }}");
        let s = run(&[("control.swing_damping", set.as_str())]);
        common::assert_completed_safely(&s);
        s
    };
    let carrying = on("carrying");
    let cable = carrying.cable.as_ref().expect("cable");
    for (u, leg) in carrying.uavs.iter().zip(&cable.legs) {
        let d = u.control.swing_damping.expect("on");
        // At 1 kHz, one control step per millisecond the load hung in the air.
        assert_eq!(
            d.acted_steps,
            (leg.carried_s * 1000.0).round() as u64,
            "{u:?}"
        );
        // Tuned again as the estimate converged from nothing, a few times, not every step.
        assert!(d.tunings >= 2 && d.tunings <= 30, "{d:?}");
    }
    // At a hold only: fewer steps (never on the leg's travel), still some (the stops).
    let holding = on("holding");
    for (h, c) in holding.uavs.iter().zip(&carrying.uavs) {
        let (h, c) = (
            h.control.swing_damping.expect("on"),
            c.control.swing_damping.expect("on"),
        );
        assert!(
            h.acted_steps > 0 && h.acted_steps < c.acted_steps / 2,
            "{h:?} {c:?}"
        );
    }
    // It moves the UAV: the swing differs from the plain controller's; off, the summary has
    // no counters.
    let plain = run(&[]);
    let swing = |s: &MissionSummary| s.cable.as_ref().expect("cable").legs[1].max_swing_deg;
    assert!(
        (swing(&carrying) - swing(&plain)).abs() > 0.1,
        "{} {}",
        swing(&carrying),
        swing(&plain)
    );
    assert!(plain.uavs.iter().all(|u| u.control.swing_damping.is_none()));
}
