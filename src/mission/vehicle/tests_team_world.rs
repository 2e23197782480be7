//! The world's team hook (`team_world.rs`) flown in the plain world, tick by tick, by a test
//! standing in for the members' software: three default UAVs take off to their slots above a
//! resting 1 kg load, close their hooks, carry it 8 m to the drop on one path (their transport
//! legs, the leader's clock timing it), set it down, unhook once the pull is off, go home and
//! land. And the team's figures, each moved by its cause.

use glam::DVec3;

use super::world::{PhysicalWorld, TeamFigures, TeamPlan, Wake};
use super::{CustodyEvent, LoadBody, Vehicle};
use crate::mission::planner::{Leg, LegId, LegPlan, LegTrajectory};
use crate::mission::protocol::Phase;
use crate::mission::roles::{Roles, TeamAllocation, TeamTask};
use crate::mission::setup::MissionSetup;
use crate::team::{Member, Team};
use crate::trajectory::Trajectory;
use crate::world::{Bounds, World};

const LOAD_KG: f64 = 1.0;

fn task(cone_deg: f64) -> TeamTask {
    TeamTask {
        members: vec![0, 1, 2],
        cable_lengths_m: vec![1.0; 3],
        cone_rad: cone_deg.to_radians(),
        allocation: TeamAllocation::MinNorm,
        min_separation_m: 0.6,
        load_mass: Default::default(),
    }
}

/// A leg along `points` (rest to rest at each), `durations_s` between them.
fn leg(uav: usize, leg: Leg, points: &[DVec3], durations_s: &[f64]) -> LegTrajectory {
    LegTrajectory {
        plan: LegPlan {
            id: LegId { uav, leg },
            waypoints_ned: points.to_vec(),
            iterations: 0,
            length_m: points.windows(2).map(|w| w[0].distance(w[1])).sum(),
            nodes: 0,
            tree_edges: Vec::new(),
        },
        trajectory: Trajectory::septic(points, durations_s, 0.0).expect("a leg"),
    }
}

/// The flight: its world, the drop, the homes, the hover slots.
struct Flight {
    world: PhysicalWorld,
    setup: MissionSetup,
    homes: Vec<DVec3>,
    rest_ned: DVec3,
    drop_rest_ned: DVec3,
}

/// Three default UAVs on open ground with a 1 kg load resting at the origin; the load's path
/// climbs 2.5 m in 4 s, flies 8 m north in `cross_s`, and lowers it in 4 s to 5 cm into the
/// ground at the drop (so it lands). `cone_deg` the formation's cone.
fn flight(cone_deg: f64, cross_s: f64) -> Flight {
    flight_apart(cone_deg, cross_s, 0.6)
}

/// [`flight`] with the members to keep `min_separation_m` apart.
fn flight_apart(cone_deg: f64, cross_s: f64, min_separation_m: f64) -> Flight {
    let bounds =
        Bounds::new(DVec3::new(-30.0, -30.0, -30.0), DVec3::new(30.0, 30.0, 0.0)).expect("bounds");
    let mut setup = MissionSetup::paper();
    setup.world = World::new(bounds, Vec::new(), Vec::new()).expect("an empty world");
    setup.payload_mass_kg = LOAD_KG;
    setup.pickup_ned = DVec3::ZERO;
    setup.drop_ned = DVec3::new(8.0, 0.0, 0.0);
    let task = task(cone_deg);
    let uav = setup.uavs[0].clone();
    let homes: Vec<DVec3> = (0..3)
        .map(|s| DVec3::new(-3.0, -2.0 + 2.0 * s as f64, -0.5))
        .collect();
    setup.uavs = homes
        .iter()
        .map(|&h| {
            let mut u = uav.clone();
            u.home_ned = h;
            u
        })
        .collect();
    setup.roles = Roles::with_team(3, task.clone(), Vec::new()).expect("roles");
    let r = setup.payload_radius_m;
    let rest_ned = DVec3::new(0.0, 0.0, -r);
    let drop_rest_ned = setup.drop_ned - DVec3::Z * r;
    let up = rest_ned - DVec3::Z * 2.5;
    let over = drop_rest_ned - DVec3::Z * 2.5;
    // As the planner's (`planner/team.rs`): the hook's hold and the climb from 2 cm into the
    // ground, the crossing, and the descent to 5 cm into it.
    let below = DVec3::Z * crate::mission::planner::LIFT_DEPTH_M;
    let into = DVec3::Z * crate::mission::planner::SET_DOWN_DEPTH_M;
    let points = [
        rest_ned + below,
        rest_ned + below,
        up,
        over,
        drop_rest_ned + into,
    ];
    let durations = [super::world::HOOK_RAMP_S, 4.0, cross_s, 4.0];
    let load_path = Trajectory::septic(&points, &durations, 0.0).expect("a path");
    let clock = setup.tick_clock().expect("clock");
    let vehicles = (0..3)
        .map(|s| {
            // To 1 cm short of its slot (the cable just slack), then (unused), and home from
            // the drop.
            // The transport leg is the load's path at the member's slot: the leader's (seat
            // 0's) clock on it times the team's load reference.
            let slot = task.slot_offset_ned(s);
            let hover = rest_ned + 0.99 * slot;
            let drop_slot = drop_rest_ned + slot;
            let at_slot: Vec<DVec3> = points.iter().map(|&p| p + slot).collect();
            let legs = vec![
                leg(s, Leg::ToPickup, &[homes[s], hover], &[6.0]),
                leg(s, Leg::Transport, &at_slot, &durations),
                leg(s, Leg::Return, &[drop_slot, homes[s]], &[8.0]),
            ];
            Vehicle::new(&setup, s, legs, clock).expect("vehicle")
        })
        .collect();
    let mut world = PhysicalWorld::new(
        vehicles,
        LoadBody::new(&setup),
        clock.physics_steps_per_tick,
        clock.physics_dt_s,
    );
    let p = &setup.uavs[0].vehicle;
    let members = (0..3)
        .map(|s| Member {
            direction_ned: task.direction_ned(s),
            cable_m: task.cable_lengths_m[s],
            mass_kg: p.mass_kg,
            max_thrust_n: p.max_thrust_n,
        })
        .collect();
    let team = Team::new(
        members,
        task.cone_rad,
        LOAD_KG,
        DVec3::splat(1.0),
        DVec3::splat(1.5),
        p.gravity_m_s2,
    )
    .expect("a team");
    world.plan_team(TeamPlan {
        members: task.members.clone(),
        cable_lengths_m: task.cable_lengths_m.clone(),
        slots_ned: (0..3).map(|s| task.slot_offset_ned(s)).collect(),
        team,
        load_path,
        hook_radius_m: setup.attach_radius_m,
        load_radius_m: r,
        load_drag_kg_m: 0.0,
        min_separation_m,
        load_mass: task.load_mass,
        cone: None,
        load_margin_m: crate::mission::planner::team_load_margin_m(&setup),
        member_clearance_m: crate::mission::planner::team_member_clearance_m(&setup),
        limits: crate::mission::planner::team_limits(&setup),
    });
    Flight {
        world,
        setup,
        homes,
        rest_ned,
        drop_rest_ned,
    }
}

/// What the test's stand-in software saw.
#[derive(Debug, Default)]
struct Seen {
    events: Vec<CustodyEvent>,
    /// Every member landed at home, at this time [s].
    home_s: Option<f64>,
}

/// Flies `f` for up to `seconds`, the members' software played by this loop: take off at 0,
/// close the hooks once all have arrived, open them 1 s after the set-down, then fly home
/// and land.
fn fly(f: &mut Flight, seconds: f64) -> Seen {
    let clock = f.setup.tick_clock().expect("clock");
    let steps = clock.physics_steps_per_tick;
    let wake = |next_step| Wake {
        next_step,
        phase: Phase::Transport,
        payload_estimate_kg: 0.0,
    };
    let mut seen = Seen::default();
    let (mut closed, mut opened) = (false, false);
    let mut k = 0;
    while clock.time_s(k) < seconds {
        let t0 = clock.time_s(k);
        let w = &mut f.world;
        if k == 0 {
            for i in 0..3 {
                w.vehicle_mut(i).start_leg(Leg::ToPickup);
            }
        }
        if !closed && (0..3).all(|i| w.vehicle(i).arrived(Leg::ToPickup)) {
            for i in 0..3 {
                assert!(w.vehicle_mut(i).close_gripper(t0));
            }
            closed = true;
        }
        // The transport legs start once the team has hooked.
        if w.team_hooked() && w.vehicle(0).leg() == Some(Leg::ToPickup) {
            for i in 0..3 {
                w.vehicle_mut(i).start_leg(Leg::Transport);
            }
        }
        // The hooks open once every member's feels the load set down (the pull off, its
        // cable slack), as the members' software does.
        if !opened && (0..3).all(|i| w.vehicle(i).team_load_set_down()) {
            for i in 0..3 {
                assert!(w.vehicle_mut(i).open_gripper(t0));
            }
            opened = true;
        }
        if opened && !w.team_hooked() {
            for i in 0..3 {
                let v = w.vehicle_mut(i);
                if v.leg() != Some(Leg::Return) {
                    v.start_leg(Leg::Return);
                } else if v.arrived(Leg::Return) {
                    v.land();
                }
            }
        }
        let landed = (0..3).all(|i| {
            let s = w.vehicle(i).state();
            s.position_ned.distance(f.homes[i]) < 0.02 && s.velocity_ned.length() < 0.02
        });
        if opened && landed && seen.home_s.is_none() {
            seen.home_s = Some(t0);
        }
        w.begin_tick(k, t0, clock.time_s(k + 1));
        for i in 0..3 {
            w.woke(i, wake(steps));
        }
        while let Some((i, _)) = w.fly() {
            w.woke(i, wake(steps));
        }
        for i in 0..3 {
            w.take_flown(i);
        }
        seen.events.extend(w.take_custody_events());
        k += 1;
    }
    seen
}

fn figures(f: &Flight) -> TeamFigures {
    f.world.team_figures().expect("a team").clone()
}

#[test]
fn three_members_hook_lift_carry_set_down_and_deliver_the_kilogram_then_go_home() {
    let mut f = flight(30.0, 8.0);
    let seen = fly(&mut f, 45.0);
    let t = figures(&f);
    // Hooked, lifted off once, set down once, unhooked: and delivered at the drop.
    let (hooked, lifted, set_down, unhooked) = (
        t.hooked_s.expect("hooked"),
        t.lift_off_s.expect("lifted"),
        t.set_down_s.expect("set down"),
        t.unhooked_s.expect("unhooked"),
    );
    assert!(
        hooked < lifted && lifted < set_down && set_down < unhooked,
        "{t:?}"
    );
    let count = |p: fn(&CustodyEvent) -> bool| seen.events.iter().filter(|e| p(e)).count();
    assert_eq!(count(|e| matches!(e, CustodyEvent::Gripped { .. })), 3);
    assert_eq!(count(|e| matches!(e, CustodyEvent::LiftedOff { .. })), 1);
    assert_eq!(count(|e| matches!(e, CustodyEvent::SetDown { .. })), 1);
    assert_eq!(count(|e| matches!(e, CustodyEvent::Released { .. })), 3);
    assert_eq!(count(|e| matches!(e, CustodyEvent::PutDown { .. })), 1);
    assert_eq!(count(|e| matches!(e, CustodyEvent::Dropped { .. })), 0);
    let p = f.world.payload_snapshot();
    assert!(
        p.position_ned.distance(f.drop_rest_ned) < 0.05,
        "{p:?} against {}",
        f.drop_rest_ned
    );
    assert!(f.rest_ned.z == p.position_ned.z, "on the ground: {p:?}");
    // The figures: a load that follows its path within centimetres, cables that hold it
    // near m_L g / (N cos β) = 3.78 N, the formation kept.
    let hover = 9.81 / (3.0 * 30f64.to_radians().cos());
    assert!(t.rms_load_error_m() < 0.025, "{t:?}");
    assert!(t.max_load_error_m < 0.05, "{t:?}");
    for s in 0..3 {
        assert!(t.min_tension_n[s] > 0.5 * hover, "{t:?}");
        assert!(t.max_tension_n[s] < 1.6 * hover, "{t:?}");
    }
    // Measured: RMS 1.4 cm, 3.2 cm at most; tensions 3.31 to 4.24 N. The members come
    // closest (0.700 m for the formation's 0.866) while they take their shares on over the
    // hook's ramp, the load still on the ground: the cables' pull runs ahead of its
    // feed-forward and draws them in (0.579 m with a 2 s ramp, under the task's 0.6 m).
    assert!(t.min_member_distance_m > 0.65, "{t:?}");
    assert_eq!(t.steps_below_separation, 0, "{t:?}");
    assert_eq!(t.allocation_refusals, 0, "{t:?}");
    // Home and landed, each on its own again.
    assert!(seen.home_s.is_some(), "{seen:?}");
    for i in 0..3 {
        assert!(!f.world.vehicle(i).flies_team_reference());
    }
}

#[test]
fn a_team_with_one_hook_left_open_never_hooks_and_the_load_stays_where_it_rests() {
    // Every member must be ready: member 2's hook never closes (a stuck gripper), so nobody
    // carries and the custody rules of the one-UAV grip are not applied to the others.
    let mut f = flight(30.0, 8.0);
    let seen = fly_without(&mut f, 2, 20.0);
    assert!(figures(&f).hooked_s.is_none());
    assert!(seen.events.is_empty(), "{seen:?}");
    assert_eq!(f.world.payload_snapshot().position_ned, f.rest_ned);
    assert!((0..3).all(|i| !f.world.vehicle(i).flies_team_reference()));
}

/// [`fly`] with member `open`'s hook never closed.
fn fly_without(f: &mut Flight, open: usize, seconds: f64) -> Seen {
    let clock = f.setup.tick_clock().expect("clock");
    let steps = clock.physics_steps_per_tick;
    let wake = |next_step| Wake {
        next_step,
        phase: Phase::Pickup,
        payload_estimate_kg: 0.0,
    };
    let mut seen = Seen::default();
    let mut k = 0;
    while clock.time_s(k) < seconds {
        let t0 = clock.time_s(k);
        let w = &mut f.world;
        if k == 0 {
            for i in 0..3 {
                w.vehicle_mut(i).start_leg(Leg::ToPickup);
            }
        }
        for i in (0..3).filter(|&i| i != open) {
            if w.vehicle(i).arrived(Leg::ToPickup) {
                w.vehicle_mut(i).close_gripper(t0);
            }
        }
        w.begin_tick(k, t0, clock.time_s(k + 1));
        for i in 0..3 {
            w.woke(i, wake(steps));
        }
        while let Some((i, _)) = w.fly() {
            w.woke(i, wake(steps));
        }
        seen.events.extend(w.take_custody_events());
        k += 1;
    }
    seen
}

#[test]
fn each_figure_moves_with_its_cause() {
    // The same 8 m crossed in 4 s instead of 8 (four times the acceleration): the members
    // and the load lag their references more, the tracking error grows.
    let mut stiff = flight(30.0, 8.0);
    fly(&mut stiff, 30.0);
    let mut soft = flight(30.0, 4.0);
    fly(&mut soft, 30.0);
    let (stiff, soft) = (figures(&stiff), figures(&soft));
    // The figures the README quotes (`-- --nocapture`).
    eprintln!("8 s: {stiff:?}\n4 s: {soft:?}");
    assert!(
        soft.max_load_error_m > 1.5 * stiff.max_load_error_m,
        "{soft:?}"
    );
    assert!(soft.rms_load_error_m() > 1.5 * stiff.rms_load_error_m());
    // A wider cone leans the cables out: each pulls m_L g / (N cos β), more at 45° than at
    // 30°, and the members sit further apart (√3 L sin β).
    let mut wide = flight(45.0, 8.0);
    fly(&mut wide, 30.0);
    let wide = figures(&wide);
    eprintln!("45°: {wide:?}");
    for s in 0..3 {
        assert!(wide.min_tension_n[s] > stiff.min_tension_n[s], "{wide:?}");
        assert!(wide.max_tension_n[s] > stiff.max_tension_n[s], "{wide:?}");
    }
    assert!(wide.min_member_distance_m > stiff.min_member_distance_m + 0.2);
    // Asked to keep 0.8 m apart, more than the 0.700 m the members come to on the hook's
    // ramp: the steps closer than that are counted; never at 0.6 m.
    assert_eq!(stiff.steps_below_separation, 0);
    let mut close = flight_apart(30.0, 8.0, 0.8);
    fly(&mut close, 30.0);
    let close = figures(&close);
    assert!(close.steps_below_separation > 0, "{close:?}");
    assert!(
        close.steps_below_separation < close.airborne_steps,
        "{close:?}"
    );
}
