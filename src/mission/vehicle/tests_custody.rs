//! The payload body against closed forms: the fall, the lift-off instant, a drop's event at
//! the step it happens.

use glam::DVec3;

use super::custody::GripperAt;
use super::*;
use crate::dynamics::QuadState;
use crate::dynamics::payload::PayloadState;
use crate::mission::MissionParts;
use crate::mission::setup::MissionSetup;

const DT: f64 = 1e-3;

fn gripper(position_ned: DVec3, velocity_ned: DVec3, closed: bool) -> GripperAt {
    GripperAt {
        position_ned,
        velocity_ned,
        closed,
    }
}

fn at(position_ned: DVec3, velocity_ned: DVec3) -> QuadState {
    QuadState {
        velocity_ned,
        ..QuadState::at_rest(position_ned)
    }
}

/// The paper setup's payload gripped on its platform by vehicle 0 (vehicle 1 far away).
fn gripped_on_platform() -> (MissionSetup, LoadBody) {
    let setup = MissionSetup::paper();
    let mut body = LoadBody::new(&setup);
    let far = gripper(DVec3::new(0.0, 0.0, -30.0), DVec3::ZERO, false);
    body.judge(0.0, &[gripper(setup.pickup_ned, DVec3::ZERO, true), far]);
    let events = body.take_events();
    assert!(
        matches!(
            events.as_slice(),
            [CustodyEvent::Gripped {
                uav: 0,
                on_support: true,
                shared: false,
                ..
            }]
        ),
        "{events:?}"
    );
    (setup, body)
}

#[test]
fn the_weight_comes_on_with_the_climb_and_the_payload_lifts_off_when_the_climb_reaches_lift_m() {
    let (setup, mut body) = gripped_on_platform();
    let grip = setup.pickup_ned;
    let (lift_m, mass) = (setup.lift_m, setup.payload_mass_kg);
    // Climbing at 7 cm/s from the grip point: the climb reaches lift_m = 5 cm at 0.714 s, so
    // the first step that starts there is step 715.
    let climb_m_s = 0.07;
    let mut loads = [0.0; 2];
    let mut lifted_at = None;
    for i in 0..1000u32 {
        let t = f64::from(i) * DT;
        let holder = at(grip - DVec3::Z * (climb_m_s * t), -DVec3::Z * climb_m_s);
        body.plant_loads(t, |_| &holder, &mut loads);
        let expected = mass * (climb_m_s * t / lift_m).min(1.0);
        if lifted_at.is_none() {
            assert!(
                (loads[0] - expected).abs() < 1e-9,
                "step {i}: load {} kg, climb says {expected} kg",
                loads[0]
            );
        }
        assert_eq!(loads[1], 0.0);
        for e in body.take_events() {
            if let CustodyEvent::LiftedOff { uav: 0, time_s } = e {
                assert!(lifted_at.is_none(), "lifted off twice");
                lifted_at = Some((i, time_s));
            }
        }
        body.follow(DT, t + DT, |_| &holder);
    }
    let (step, time_s) = lifted_at.expect("lifted off");
    assert_eq!(step, 715);
    assert_eq!(time_s, 0.715);
    assert_eq!(loads[0], mass, "the whole weight once lifted");
    // Once lifted it moves with its holder.
    assert_eq!(body.payload().state, PayloadState::HeldBy(0));
    let p = body.payload().position_ned;
    assert!((p - (grip - DVec3::Z * (climb_m_s * 0.999))).length() < 1e-12);
}

#[test]
fn a_payload_let_go_in_the_air_falls_as_half_g_t_squared_at_the_physics_rate_and_lands() {
    let (setup, mut body) = gripped_on_platform();
    let g = setup.uavs[0].vehicle.gravity_m_s2;
    let lifted = at(setup.pickup_ned - DVec3::Z, DVec3::ZERO);
    let mut loads = [0.0; 2];
    body.plant_loads(0.0, |_| &lifted, &mut loads);
    assert!(matches!(
        body.take_events().as_slice(),
        [CustodyEvent::LiftedOff { uav: 0, .. }]
    ));
    // Let go 3 m above the pickup, away from every put point.
    let from = setup.pickup_ned - DVec3::Z * 3.0;
    let t_release = 2.0;
    body.judge(
        t_release,
        &[
            gripper(from, DVec3::ZERO, false),
            gripper(DVec3::new(0.0, 0.0, -30.0), DVec3::ZERO, false),
        ],
    );
    let events = body.take_events();
    assert!(
        matches!(
            events.as_slice(),
            [
                CustodyEvent::Released {
                    uav: 0,
                    left_to: LeftTo::Free,
                    ..
                },
                CustodyEvent::Dropped { uav: 0, time_s, .. },
            ] if *time_s == t_release
        ),
        "{events:?}"
    );
    let surface_z = setup
        .world
        .support_height_below(from)
        .expect("a support under the pickup");
    let fall_m = surface_z - from.z;
    let t_land = (2.0 * fall_m / g).sqrt();
    let nobody = at(DVec3::ZERO, DVec3::ZERO);
    let mut landed = None;
    for n in 1..=2000u32 {
        let t = t_release + f64::from(n) * DT;
        body.follow(DT, t, |_| &nobody);
        if let [CustodyEvent::Landed { time_s, .. }] = body.take_events().as_slice() {
            landed = Some((n, *time_s));
            break;
        }
        let fallen = f64::from(n) * DT;
        let z = body.payload().position_ned.z;
        assert!(
            (z - (from.z + 0.5 * g * fallen * fallen)).abs() < 1e-9,
            "after {n} steps: z {z}"
        );
        assert!((body.payload().velocity_ned.z - g * fallen).abs() < 1e-9);
    }
    let (n, time_s) = landed.expect("landed");
    // It lands at the first physics step whose end is past the closed-form instant.
    let steps_to_land = (t_land / DT).ceil() as u32;
    assert_eq!(n, steps_to_land, "t_land {t_land} s");
    assert!(time_s - t_release >= t_land && time_s - t_release < t_land + DT);
    assert_eq!(body.payload().state, PayloadState::Resting);
    assert_eq!(body.payload().position_ned.z, surface_z);
}

#[test]
fn a_gripper_opened_mid_tick_drops_the_payload_at_that_physics_step() {
    let setup = MissionSetup::paper();
    let (mut parts, _) = MissionParts::planned(&setup, None).expect("paper mission plans");
    // Fly until UAV 0 carries the payload 2 m above its platform.
    let mut carried = false;
    for _ in 0..4000 {
        parts.step().expect("mission runs");
        let world = parts.schedule.world();
        let climbed = setup.pickup_ned.z - world.vehicle(0).state().position_ned.z;
        if world.payload_snapshot().state == PayloadPhase::HeldBy(0) && climbed > 2.0 {
            carried = true;
            break;
        }
    }
    assert!(carried, "UAV 0 never carried the payload 2 m up");
    // One tick dispatched by hand: UAV 0's software woken at step 20, where it opens.
    let inputs = parts.schedule.begin_tick().expect("a tick");
    let k = inputs[0].k;
    let t0 = k as f64 * setup.lockstep_s;
    for (i, input) in inputs.into_iter().enumerate() {
        let world = parts.schedule.world_mut();
        let mut wake = parts.uavs[i].begin(world.vehicle_mut(i), input);
        if i == 0 {
            wake.next_step = 20;
        }
        world.woke(i, wake);
    }
    let world = parts.schedule.world_mut();
    assert_eq!(world.fly(), Some((0, 20)));
    let released = *world.vehicle(0).state();
    let t_open = t0 + 20.0 * DT;
    assert!(world.vehicle_mut(0).open_gripper(t_open));
    let wake = parts.uavs[0].wake(world.vehicle_mut(0), 20);
    world.woke(0, wake);
    assert_eq!(world.fly(), None);
    let events = world.take_custody_events();
    let dropped: Vec<_> = events
        .iter()
        .filter_map(|e| match e {
            CustodyEvent::Dropped {
                uav: 0,
                time_s,
                from_ned,
            } => Some((*time_s, *from_ned)),
            _ => None,
        })
        .collect();
    assert_eq!(
        dropped,
        [(t_open, released.position_ned)],
        "events: {events:?}"
    );
    // Falling since: 30 steps from the release's position and velocity.
    let g = setup.uavs[0].vehicle.gravity_m_s2;
    let s = 30.0 * DT;
    let expected = released.position_ned + released.velocity_ned * s + DVec3::Z * (0.5 * g * s * s);
    let snapshot = world.payload_snapshot();
    assert_eq!(snapshot.state, PayloadPhase::Falling);
    assert!(
        (snapshot.position_ned - expected).length() < 1e-9,
        "{:?} vs {expected:?}",
        snapshot.position_ned
    );
    // The plant no longer carries it.
    assert_eq!(world.vehicle(0).plant_payload_kg(), 0.0);
}
