//! Behaviour tests of the relay mission, through the plain runner (`run_plain`), which steps
//! the same objects in the same order as the actor runtime. Run with `--release`: each test
//! simulates a few minutes of flight at 1 kHz.

use glam::DVec3;
use skyrelay::mission::{
    Command, CoordinatorEvent, Endpoint, LinkEvent, MissionParts, MissionPlanner, MissionSetup,
    MissionSummary, OutcomeKind, Phase, RadioBody, UavEvent, run_plain,
};
use skyrelay::world::{Motion, MovingObstacle, Shape, WaypointMode, World};

mod common;
use common::{position, run_with_events, scenario};

fn run(name: &str, overrides: &[(&str, &str)]) -> MissionSummary {
    let s = run_plain(&scenario(name, overrides)).expect("mission runs");
    eprintln!(
        "{name} {overrides:?}: {}",
        serde_json::to_string(&s).expect("json")
    );
    s
}

/// The report's mission with the 0.05 s radio latency that the mover tests below were
/// written with: `MissionSetup::paper()` had it when it was built by hand; it is now the empty
/// file, whose radio is ideal.
fn paper_with_latency() -> MissionSetup {
    skyrelay::scenario::from_toml_str("[comms]\nlatency_s = 0.05\n", "paper-test1")
        .expect("the paper mission with a latency is valid")
}

/// The mission of `setup`, planned and assembled, before its first tick.
fn assembled(setup: &MissionSetup) -> MissionParts {
    let plan = MissionPlanner::new(setup)
        .expect("planner")
        .plan_all()
        .expect("plan");
    MissionParts::new(setup, plan).expect("parts")
}

/// Where UAV1's planned reference is `t_s` into its first leg, NED [m].
fn uav1_reference_at(setup: &MissionSetup, t_s: f64) -> DVec3 {
    let plan = MissionPlanner::new(setup)
        .expect("planner")
        .plan_all()
        .expect("plan");
    plan.legs[0][0].trajectory.at(t_s).position_ned
}

/// Adds a 1 m box moving as `motion` to `setup`'s world.
fn add_box_mover(setup: &mut MissionSetup, name: &str, motion: Motion) {
    let mover = MovingObstacle {
        name: name.into(),
        shape: Shape::Cuboid {
            half_extents: DVec3::splat(0.5),
        },
        motion,
        yaw_rad: 0.0,
    };
    let w = &setup.world;
    setup.world = World::new(*w.bounds(), w.obstacles().to_vec(), vec![mover]).expect("world");
}

fn assert_no_mover_collision(s: &MissionSummary) {
    assert!(
        !s.safety
            .contacts
            .iter()
            .any(|c| c.kind == "moving-obstacle"),
        "{:?}",
        s.safety.contacts
    );
}

#[test]
fn the_relay_completes_with_an_accurate_handover() {
    let s = run("relay", &[]);
    assert_eq!(s.outcome, OutcomeKind::Completed, "{}", s.reason);
    assert!(s.payload.delivered && !s.payload.dropped);
    let h = &s.handovers[0];
    assert!(h.completed);
    let err = h.grip_error_m.expect("handover happened");
    assert!(err < 0.2, "handover position error {err} m");
    assert!(s.uavs.iter().all(|u| u.final_phase == "done"));
    for u in &s.uavs {
        // The estimate reaches the 5 % band within 5 s of the pickup.
        let first = u
            .mass_first_within_band_s
            .expect("estimate reaches the band");
        assert!(first < 5.0, "{}: first within 5 % after {first} s", u.id);
    }
}

/// Issue 34's seed: uav1's transport path left its pickup platform (block 7) sideways at the
/// planner's clearance, the payload came on as it slid over the edge, and the UAV sagged 7 cm
/// into the block. The leg now climbs straight up first (`mission/planner/lift.rs`).
#[test]
fn a_carrier_sagging_at_lift_off_stays_clear_of_its_platform() {
    let s = run("relay", &[("seed", "561169683")]);
    assert!(
        s.safety.contacts.is_empty(),
        "contacts: {:?}",
        s.safety.contacts
    );
    assert_eq!(s.outcome, OutcomeKind::Completed, "{}", s.reason);
}

#[test]
fn the_relays_mass_estimates_converge_within_five_seconds_of_the_lift_off() {
    // Issue 4's target: the payload-mass estimate *stays* within 5 % of the true mass from
    // less than 5 s after the lift-off (uav2 starts from the inherited estimate).
    let s = run("relay", &[]);
    for u in &s.uavs {
        let c = u.mass_convergence_s.expect("estimate converges");
        assert!(c < 5.0, "{}: convergence {c} s", u.id);
    }
}

/// The sync-time target (< 3 s from the giver holding the payload at the handover point to
/// the receiver's grip), and the platform changing hands without the two UAVs coming close:
/// the giver moves out on one side while the receiver moves in from the other, 1 m apart.
#[test]
fn the_relay_meets_the_sync_target() {
    let s = run("relay", &[]);
    let sync = s.handovers[0].sync_time_s.expect("handover happened");
    assert!(sync < 3.0, "sync time {sync} s");
    let sep = s.safety.min_separation_m.expect("both flew");
    assert!(sep > 0.9, "min separation {sep} m");
    assert!(
        !s.safety
            .contacts
            .iter()
            .any(|c| s.uavs.iter().any(|u| u.id == c.with)),
        "{:?}",
        s.safety.contacts
    );
}

/// The report's rule: the receiver departs only when the giver's put-down is heard, so the
/// relay still completes, and the receiver's whole first leg counts as synchronization time.
#[test]
fn the_reports_on_put_down_rule_starts_the_receiver_after_the_put_down() {
    // paper-test1 is the report's mission as written: UAV2 departs at the put-down.
    let s = run("paper-test1", &[]);
    assert_eq!(s.outcome, OutcomeKind::Completed, "{}", s.reason);
    let sync = s.handovers[0].sync_time_s.expect("handover happened");
    assert!(
        sync > 30.0,
        "the receiver flies its first leg after the put-down: {sync} s"
    );
}

#[test]
fn paper_test5_sags_and_never_releases_the_payload() {
    let setup = scenario("paper-test5", &[]);
    let expected_sag = setup.no_estimator_sag_m(0);
    let mut parts = assembled(&setup);
    let mut last_sag = f64::NAN;
    let mut last_phase = Phase::Idle;
    parts.run_to_end(&mut |tick| {
        let r = &tick.reports[0];
        last_sag = r.state.position_ned.z - r.reference.position_ned.z;
        last_phase = r.phase;
    });
    let s = parts.schedule.summary(&Default::default());
    assert_eq!(s.outcome, OutcomeKind::Failed);
    assert!(
        s.reason.contains("uav1 never released the payload"),
        "{}",
        s.reason
    );
    assert!(s.reason.contains("below the put point"), "{}", s.reason);
    assert!(s.reason.contains("estimator is off"), "{}", s.reason);
    assert_eq!(last_phase, Phase::Handover);
    // Steady sag Δm g / (m kp_z) ≈ 1.09 m, hovering below the put point to the end.
    assert!(
        (last_sag - expected_sag).abs() < 0.05,
        "sag {last_sag} m, expected {expected_sag} m"
    );
    assert!(!s.payload.delivered && !s.payload.dropped);
    assert_eq!(s.payload.state, "held by uav1");
}

#[test]
fn mid_air_two_phase_holds_under_asymmetric_delay_and_distance_trigger_drops() {
    // scenarios/mid-air.toml: giver's link 0.1 s, receiver's link 1 s.
    let safe = run("mid-air", &[("handover.protocol", "two-phase")]);
    assert_eq!(safe.outcome, OutcomeKind::Completed, "{}", safe.reason);
    assert!(!safe.payload.dropped);
    let h = &safe.handovers[0];
    assert!(h.completed);
    // Both held it while the confirmation crossed the slow link and the release the fast one.
    let shared = h.shared_hold_s.expect("shared hold");
    assert!(shared >= 1.1, "shared {shared} s");
    assert!(h.grip_error_m.expect("transfer") < 0.2);
    let min_sep = safe.safety.min_separation_m.expect("two UAVs");
    assert!(min_sep > 0.4, "UAVs touched: {min_sep} m");

    let naive = run("mid-air", &[("handover.protocol", "distance-trigger")]);
    assert_eq!(naive.outcome, OutcomeKind::Failed);
    assert!(naive.payload.dropped && !naive.payload.delivered);
    assert!(!naive.handovers[0].completed);
    assert!(naive.reason.contains("payload fell"), "{}", naive.reason);
    assert!(
        naive.reason.contains("uav2 had not gripped it"),
        "{}",
        naive.reason
    );
}

#[test]
fn mass_inheritance_lowers_the_receivers_pickup_sag() {
    let with = run("relay", &[("handover.inherit_mass", "true")]);
    let without = run("relay", &[("handover.inherit_mass", "false")]);
    assert!(with.handovers[0].inherited_mass_kg.is_some());
    assert!(without.handovers[0].inherited_mass_kg.is_none());
    let sag_with = with.uavs[1].peak_z_sag_after_pickup_m.expect("picked up");
    let sag_without = without.uavs[1]
        .peak_z_sag_after_pickup_m
        .expect("picked up");
    assert!(
        sag_with < 0.5 * sag_without,
        "peak z sag after pickup: {sag_with} m with inheritance, {sag_without} m without"
    );
}

#[test]
fn the_same_seed_gives_the_same_summary_and_another_seed_does_not() {
    let a = run("delay-500ms", &[]);
    let b = run("delay-500ms", &[]);
    assert!(a.deterministic_eq(&b));
    assert_eq!(
        serde_json::to_string(&a.without_wall_times()).expect("json"),
        serde_json::to_string(&b.without_wall_times()).expect("json")
    );
    let c = run("delay-500ms", &[("seed", "99")]);
    assert!(!a.deterministic_eq(&c));
}

#[test]
fn three_uavs_relay_the_payload_twice_without_touching() {
    let s = run("three-uav", &[]);
    assert_eq!(s.outcome, OutcomeKind::Completed, "{}", s.reason);
    assert_eq!(s.handovers.len(), 2);
    assert!(s.handovers.iter().all(|h| h.completed));
    assert!(s.safety.min_separation_m.expect("three UAVs") > 0.4);
    assert!(!s.safety.contacts.iter().any(|c| c.with.starts_with("uav")));
}

#[test]
fn a_uav_holds_for_a_mover_crossing_its_path() {
    let mut setup = paper_with_latency();
    let p = uav1_reference_at(&setup, 30.0);
    // A 1 m box sliding east through that point at 1 m/s, there at t = 30 s.
    let velocity = DVec3::new(0.0, 1.0, 0.0);
    let motion = Motion::Linear {
        start_ned: p - velocity * 30.0,
        velocity_ned: velocity,
    };
    add_box_mover(&mut setup, "crosser", motion);
    let s = run_plain(&setup).expect("runs");
    assert!(s.uavs[0].holds >= 1, "uav1 never held");
    assert_no_mover_collision(&s);
    assert_eq!(s.outcome, OutcomeKind::Completed, "{}", s.reason);
}

/// Seeds of moving-obstacle on which a mover caught a UAV (and the run failed) before a UAV
/// had to see a haven before flying on (`FlightSoftware::check_way`: clear over the horizon and on
/// to a stretch where it could stop and stand clear): 32, the patrolling box catching UAV2
/// up from behind at the end of its travel; 37, the orbiter; 141, the box nine times. On seed
/// 210 UAV2's path runs along the box's lane, so no timing crosses it: it holds, and its
/// replan (around the box's whole sweep; it used to fail on the fixed move in) takes it
/// round.
#[test]
fn movers_that_used_to_catch_a_uav_are_waited_for_or_flown_round() {
    for seed in ["32", "37", "141", "210"] {
        let s = run("moving-obstacle", &[("seed", seed)]);
        assert_eq!(
            s.outcome,
            OutcomeKind::Completed,
            "seed {seed}: {}",
            s.reason
        );
        assert!(
            s.safety.contacts.is_empty(),
            "seed {seed}: {:?}",
            s.safety.contacts
        );
        assert!(
            s.uavs.iter().any(|u| u.holds >= 1),
            "seed {seed}: nobody held"
        );
    }
    let s = run("moving-obstacle", &[("seed", "210")]);
    assert!(s.uavs[1].replans >= 1, "uav2 did not replan");
}

/// With the minimum-snap law the final approach of every leg (the descent from the approach
/// point onto a platform, a standoff or home) is the straight vertical the planner checked,
/// flown from rest, and a receiver's move in after it is level. A curve through the approach
/// point swung out by up to 1.07 m (moving-obstacle seed 134: UAV1's transport leg, into UAV2
/// waiting beside the platform).
#[test]
fn minimum_snap_legs_end_with_a_straight_final_approach() {
    for seed in ["11", "134"] {
        let setup = scenario("moving-obstacle", &[("seed", seed)]);
        let plan = MissionPlanner::new(&setup)
            .expect("planner")
            .plan_all()
            .expect("plan");
        for (u, legs) in plan.legs.iter().enumerate() {
            for (l, leg) in legs.iter().enumerate() {
                let w = &leg.plan.waypoints_ned;
                let (i, top) = w
                    .windows(2)
                    .enumerate()
                    .rev()
                    .find(|(_, s)| (s[1] - s[0]).truncate().length() < 1e-9 && s[1].z > s[0].z)
                    .map(|(i, s)| (i, s[0]))
                    .expect("a leg ends with a descent");
                let pieces = leg.trajectory.pieces();
                let after = w.len() - 1 - i;
                for (j, piece) in pieces[pieces.len() - after..].iter().enumerate() {
                    for k in 0..=50 {
                        let t = piece.start_time_s + piece.duration_s * f64::from(k) / 50.0;
                        let p = leg.trajectory.at(t).position_ned;
                        if j == 0 {
                            let off = (p - top).truncate().length();
                            assert!(off < 1e-6, "uav{} leg {l}: {off} m off the descent", u + 1);
                        } else {
                            let dz = (p.z - w[w.len() - 1].z).abs();
                            assert!(dz < 1e-6, "uav{} leg {l}: move in {dz} m off level", u + 1);
                        }
                    }
                }
            }
        }
    }
}

/// The moving-obstacle scenario: uav2 holds for the patrolling box during its climb. The hold
/// slows the leg clock smoothly (with the chain-rule terms of the time scaling), so the UAV
/// stays on its path while it brakes, waits and speeds up again; and its minimum-snap first
/// leg rests at the relay gate, so waiting there is not a tracking error either. Before both
/// fixes uav2 ran away to the tilt limit within a second of the hold (rms error 290 m), and
/// waiting at the gate cost 1.6 m of error. The tilt is measured against the tilt the held
/// reference itself asks for (a hold that starts on a turning stretch of path inherits that
/// stretch's tilt, about 0.11 rad for uav1's return here), and on its own once the hold has
/// brought the reference to rest.
#[test]
fn a_mover_hold_keeps_the_uav_on_its_path() {
    let setup = scenario("moving-obstacle", &[]);
    let mut parts = assembled(&setup);
    let (mut held_ticks, mut max_err_holding) = (0, 0.0f64);
    let (mut max_excess_tilt, mut max_tilt_at_rest, mut rest_ticks) = (0.0f64, 0.0f64, 0);
    parts.run_to_end(&mut |tick| {
        for r in tick.reports.iter().filter(|r| r.holding) {
            held_ticks += 1;
            max_err_holding = max_err_holding.max(r.position_error_m);
            let tilt = r
                .state
                .attitude_rpy
                .x
                .abs()
                .max(r.state.attitude_rpy.y.abs());
            let a = r.reference.acceleration_ned;
            let asked = a.truncate().length().atan2(9.81 - a.z);
            max_excess_tilt = max_excess_tilt.max(tilt - asked);
            if r.reference.velocity_ned.length() < 1e-6 && a.length() < 1e-3 {
                rest_ticks += 1;
                max_tilt_at_rest = max_tilt_at_rest.max(tilt);
            }
        }
    });
    assert!(held_ticks > 0 && rest_ticks > 0, "nobody held to rest");
    assert!(
        max_err_holding < 0.05,
        "error while holding {max_err_holding} m"
    );
    assert!(
        max_excess_tilt < 0.02,
        "tilt beyond the reference's while holding {max_excess_tilt} rad"
    );
    assert!(
        max_tilt_at_rest < 0.1,
        "tilt while holding at rest {max_tilt_at_rest} rad"
    );

    let summary = run_plain(&setup).expect("runs");
    assert_eq!(
        summary.outcome,
        OutcomeKind::Completed,
        "{}",
        summary.reason
    );
    let uav2 = &summary.uavs[1];
    assert!(uav2.holds >= 1);
    assert!(
        uav2.max_position_error_m < 0.5,
        "{} m",
        uav2.max_position_error_m
    );
    assert_no_mover_collision(&summary);
}

/// A UAV waiting for its departure is not integrated (it stays exactly in its initial hover),
/// and a landed UAV parks once it has touched down on its pad: its state no longer changes,
/// it stands level where it touched down, within a centimetre of home's height and 10 cm of
/// home. Also under gusts and sensor noise (before the touchdown rule a landed UAV had to hold
/// home to the millimetre, which it never did there: it hovered on, blown about).
#[test]
fn idle_and_landed_uavs_are_parked() {
    let weather = r#"[{ kind = "wind", gust = [-4.05, -2.0, 0], gust_period_s = 4 }, { kind = "sensor", position_m = 0.02 }]"#;
    // The report's setup, then the weather with the filter that takes position noise.
    let clean: &[(&str, &str)] = &[];
    let windy: &[(&str, &str)] = &[
        ("faults", weather),
        ("control.filter_natural_freq_rad_s", "20"),
    ];
    for overrides in [clean, windy] {
        let setup = scenario("paper-test1", overrides);
        let faults = overrides.first().map_or("[]", |(_, v)| *v);
        let mut parts = assembled(&setup);
        let initial = *parts.schedule.world().vehicle(1).state();
        let mut idle_ticks = 0;
        let mut last_done = vec![None; 2];
        let mut frozen_done_ticks = 0;
        parts.run_to_end(&mut |tick| {
            for r in tick.reports {
                if r.uav == 1 && r.phase == Phase::Idle {
                    idle_ticks += 1;
                    assert_eq!(r.state, initial, "idle uav2 moved at {} s", r.time_s);
                }
                if r.phase == Phase::Done {
                    if last_done[r.uav] == Some(r.state) {
                        frozen_done_ticks += 1;
                    }
                    last_done[r.uav] = Some(r.state);
                }
            }
        });
        // At least 10 s of each (uav2 departs at about 41 s; uav1 lands about 50 s before
        // the end).
        let seconds = |ticks: u32| f64::from(ticks) * setup.lockstep_s;
        assert!(seconds(idle_ticks) > 10.0, "uav2 idled {idle_ticks} ticks");
        assert!(
            seconds(frozen_done_ticks) > 10.0,
            "{faults}: {frozen_done_ticks} parked ticks"
        );
        let home = setup.uavs[0].home_ned;
        let parked = last_done[0].expect("uav1 landed");
        let off = parked.position_ned - home;
        assert!(
            off.z.abs() <= 0.01 && off.truncate().length() <= 0.1,
            "{faults}: {off}"
        );
        assert_eq!(parked.velocity_ned, DVec3::ZERO);
        assert_eq!((parked.attitude_rpy.x, parked.attitude_rpy.y), (0.0, 0.0));
    }
}

/// A box that flies onto UAV1's first leg and stays there: holding alone never ends (the
/// mission fails at its time limit), while with replanning the UAV asks the planner for a new
/// path after `replan_after_s` of holding and completes the relay around it.
#[test]
fn a_uav_replans_around_a_mover_that_parks_on_its_path() {
    let setup_with = |replan_after_s: f64| {
        let mut setup = paper_with_latency();
        setup.replan_after_s = replan_after_s;
        let p = uav1_reference_at(&setup, 30.0);
        let motion = Motion::Waypoints {
            points_ned: vec![p + DVec3::new(0.0, 20.0, 0.0), p],
            speed_m_s: 1.0,
            mode: WaypointMode::Stop,
        };
        add_box_mover(&mut setup, "parker", motion);
        setup.time_limit_s = 300.0;
        setup
    };

    let hold_only = run_plain(&setup_with(0.0)).expect("runs");
    assert_eq!(
        hold_only.outcome,
        OutcomeKind::Failed,
        "{}",
        hold_only.reason
    );
    assert_eq!(hold_only.uavs[0].replans, 0);

    let s = run_plain(&setup_with(5.0)).expect("runs");
    eprintln!(
        "hold only: {}; with replanning: {} (uav1 holds {}, replans {})",
        hold_only.reason, s.reason, s.uavs[0].holds, s.uavs[0].replans
    );
    assert_eq!(s.outcome, OutcomeKind::Completed, "{}", s.reason);
    assert!(
        s.uavs[0].holds >= 1 && s.uavs[0].replans >= 1,
        "{:?}",
        s.uavs[0]
    );
    assert_no_mover_collision(&s);
}

// ---- The coordinator's and the radio's events (for logs and recordings) -----------------

/// mover-parks: UAV1's new path around the parked box is shorter than its plan, so it will
/// reach the platform about 10 s early. The coordinator hears the replan while UAV2 still waits
/// on its pad and sends it a new, earlier departure time (withdrawing the first), so the
/// handover keeps near the relay's 2.8 s instead of the 13.2 s of a receiver timed by the
/// first plan.
#[test]
fn a_givers_new_path_re_times_the_receivers_departure() {
    let run = run_with_events("mover-parks", &[]);
    let departs: Vec<f64> = run
        .coordinator
        .iter()
        .filter_map(|(_, e)| match e {
            CoordinatorEvent::Issued {
                to: Endpoint::Uav(1),
                body: RadioBody::Command(Command::Depart { start_time_s }),
            } => Some(*start_time_s),
            _ => None,
        })
        .collect();
    assert_eq!(departs.len(), 2, "{departs:?}");
    assert!(departs[1] < departs[0] - 5.0, "{departs:?}");
    let sync = run.summary.handovers[0]
        .sync_time_s
        .expect("handover happened");
    assert!(sync < 4.0, "sync time {sync} s");
}

#[test]
fn the_coordinators_events_are_its_sends_and_tell_the_mid_air_handover_in_order() {
    let run = run_with_events("mid-air", &[]);
    assert_eq!(
        run.summary.outcome,
        OutcomeKind::Completed,
        "{}",
        run.summary.reason
    );
    // Collecting events changes nothing.
    let plain = run_plain(&scenario("mid-air", &[])).expect("runs");
    assert!(run.summary.deterministic_eq(&plain));

    // Every send is an Issued or a Resent event of that tick, in order, and no other.
    let sends: Vec<(u64, Endpoint, RadioBody)> = run
        .sent
        .iter()
        .map(|(k, m)| (*k, m.to, m.body.clone()))
        .collect();
    let told: Vec<(u64, Endpoint, RadioBody)> =
        run.coordinator
            .iter()
            .filter_map(|(k, e)| match e {
                CoordinatorEvent::Issued { to, body }
                | CoordinatorEvent::Resent { to, body, .. } => Some((*k, *to, body.clone())),
                _ => None,
            })
            .collect();
    assert_eq!(sends, told);

    // Two-phase mid-air: depart, the receiver's attach is heard, then Release to the giver,
    // its release is heard, and the Release is confirmed.
    let e = &run.coordinator;
    let release = RadioBody::Command(Command::Release);
    let depart = position(e, |e| {
        matches!(
            e,
            CoordinatorEvent::Issued {
                to: Endpoint::Uav(1),
                body: RadioBody::Command(Command::Depart { .. })
            }
        )
    });
    let attached = position(e, |e| {
        matches!(
            e,
            CoordinatorEvent::Heard {
                uav: 1,
                event: UavEvent::Attached { .. },
                ..
            }
        )
    });
    let issued = position(e, |e| {
        *e == CoordinatorEvent::Issued {
            to: Endpoint::Uav(0),
            body: release.clone(),
        }
    });
    let released = position(e, |e| {
        matches!(
            e,
            CoordinatorEvent::Heard {
                uav: 0,
                event: UavEvent::Released { .. },
                ..
            }
        )
    });
    let confirmed = position(
        e,
        |e| matches!(e, CoordinatorEvent::Confirmed { to: Endpoint::Uav(0), body, sends } if *body == release && *sends >= 1),
    );
    assert!(depart < attached && attached < issued && issued < released && released < confirmed);
    assert!(e.iter().any(|(_, e)| matches!(
        e,
        CoordinatorEvent::Issued {
            to: Endpoint::Estimator(1),
            body: RadioBody::InheritMass { handover: 0, .. }
        }
    )));
    // A resend counts its sends: 2, 3, … for the same message.
    for (i, (_, ev)) in e.iter().enumerate() {
        if let CoordinatorEvent::Resent { to, body, sends } = ev {
            assert!(*sends >= 2);
            let before = e[..i].iter().filter(|(_, x)| match x {
                CoordinatorEvent::Issued { to: t, body: b } => t == to && b == body,
                CoordinatorEvent::Resent { to: t, body: b, .. } => t == to && b == body,
                _ => false,
            });
            assert_eq!(before.count() as u32 + 1, *sends, "{ev:?}");
        }
    }
}

#[test]
fn a_distance_trigger_mid_air_handover_issues_grip_and_release_in_one_tick() {
    let run = run_with_events("mid-air", &[("handover.protocol", "distance-trigger")]);
    let tick_of = |to: usize, c: Command| {
        run.coordinator
            .iter()
            .find(|(_, e)| {
                *e == CoordinatorEvent::Issued {
                    to: Endpoint::Uav(to),
                    body: RadioBody::Command(c),
                }
            })
            .map(|(k, _)| *k)
    };
    let grip = tick_of(1, Command::Grip).expect("Grip issued");
    assert_eq!(tick_of(0, Command::Release), Some(grip));
}

#[test]
fn the_radios_events_count_every_drop_and_each_outage_once() {
    // On a 10 ms grid (not the default 25 ms), so that the tick arithmetic below is exact and
    // the jitter's rounding is finer than its spread.
    let run = run_with_events(
        "delay-500ms",
        &[
            (
                "comms.outage",
                r#"[{ uav = "uav1", from_s = 30.0, to_s = 31.5 }]"#,
            ),
            ("sim.lockstep_s", "0.01"),
            ("sim.record_rate_hz", "50"),
        ],
    );
    let count = |f: &dyn Fn(&LinkEvent) -> bool| run.link.iter().filter(|(_, e)| f(e)).count();
    let lost = count(&|e| matches!(e, LinkEvent::Lost { .. }));
    let blacked = count(&|e| matches!(e, LinkEvent::BlackedOut { link: 0, .. }));
    let radio = &run.summary.radio;
    assert_eq!((lost + blacked) as u64, radio.lost);
    assert!(lost > 100, "1 % of ~50 000 messages: {lost}");
    // uav1 sends telemetry every tick: 150 ticks of it vanish (and whatever the coordinator sent).
    assert!(blacked >= 150, "{blacked}");
    assert_eq!(
        run.link
            .iter()
            .filter(|(_, e)| matches!(
                e,
                LinkEvent::OutageStarted { .. } | LinkEvent::OutageEnded { .. }
            ))
            .map(|(k, e)| (*k, e.clone()))
            .collect::<Vec<_>>(),
        vec![
            (
                2999,
                LinkEvent::OutageStarted {
                    link: 0,
                    start_s: 30.0,
                    end_s: 31.5
                }
            ),
            (
                3149,
                LinkEvent::OutageEnded {
                    link: 0,
                    end_s: 31.5
                }
            ),
        ]
    );
    // Jitter ±50 ms around 500 ms, on the 1 ms physics-step grid: a message takes a step
    // longer or more (0.501 to 0.550 s) when its jitter is 0.5 ms or more, 49 % of the time.
    let delayed: Vec<f64> = run
        .link
        .iter()
        .filter_map(|(_, e)| match e {
            LinkEvent::Delayed {
                delay_s, nominal_s, ..
            } => {
                assert!((nominal_s - 0.5).abs() < 1e-9);
                Some(*delay_s)
            }
            _ => None,
        })
        .collect();
    assert!(
        delayed.iter().all(|&d| d > 0.5005 && d < 0.5505),
        "{} delays outside (0.5005, 0.5505) s",
        delayed
            .iter()
            .filter(|&&d| !(d > 0.5005 && d < 0.5505))
            .count()
    );
    let share = delayed.len() as f64 / radio.sent as f64;
    assert!(share > 0.44 && share < 0.54, "{share}");
}

/// The radio delivers inside the tick: over a 130 ms link, which is not a whole number of
/// 50 ms ticks, the giver lets go 130 ms ± 1 ms (one physics step) after the coordinator's
/// `Release` leaves, not at the next tick start (150 ms). With a 150 ms link it is 150 ms, so
/// the figure follows the latency.
#[test]
fn a_command_is_applied_at_the_physics_step_its_latency_says() {
    for (latency, expected_s) in [("0.13", 0.130), ("0.15", 0.150)] {
        let s = scenario(
            "mid-air",
            &[
                ("handover.protocol", "distance-trigger"),
                ("comms.link.0.latency_s", latency),
            ],
        );
        let setup = s;
        let tick_s = setup.lockstep_s;
        let mut parts = assembled(&setup);
        let (mut release_left_s, mut released_s) = (None, None);
        parts.run_to_end(&mut |tick| {
            let release = tick.coordinator.outgoing.iter().any(|m| {
                m.to == Endpoint::Uav(0) && m.body == RadioBody::Command(Command::Release)
            });
            if release && release_left_s.is_none() {
                release_left_s = Some((tick.k + 1) as f64 * tick_s);
            }
            for e in &tick.reports[0].events {
                if let UavEvent::Released { time_s, .. } = e {
                    released_s.get_or_insert(*time_s);
                }
            }
        });
        let (left, let_go) = (
            release_left_s.expect("release sent"),
            released_s.expect("released"),
        );
        let delay = let_go - left;
        assert!(
            (delay - expected_s).abs() <= 0.001 + 1e-9,
            "latency {latency}: let go {delay} s after the release left"
        );
    }
}
