//! The team's body set ([`super::team::TeamSling`]) with the members on the report's
//! controller and the team's references (`crate::team`): lift-off from the ground, the hover
//! statics against the closed form, set-down; and one default UAV that cannot lift the load.

use glam::DVec3;

use super::PlantInput;
use super::team::{HookedMember, TeamSling};
use crate::control::{ControllerConfig, HierarchicalController};
use crate::dynamics::{ActuatorCommand, QuadState, QuadrotorParams};
use crate::mission::roles::{TeamAllocation, TeamTask};
use crate::team::{Member, Team};
use crate::trajectory::{ReferenceSample, Trajectory};
use crate::world::{Bounds, World};

const DT: f64 = 0.001;
const LOAD_KG: f64 = 1.0;
const RADIUS_M: f64 = 0.05;

fn open_ground() -> World {
    let bounds =
        Bounds::new(DVec3::new(-50.0, -50.0, -50.0), DVec3::new(50.0, 50.0, 0.0)).expect("bounds");
    World::new(bounds, Vec::new(), Vec::new()).expect("an empty world")
}

fn params() -> QuadrotorParams {
    QuadrotorParams::default()
}

/// The roles' team of three on 1 m cables leaning 30° out.
fn roles_team() -> TeamTask {
    TeamTask {
        members: vec![0, 1, 2],
        cable_lengths_m: vec![1.0; 3],
        cone_rad: 30f64.to_radians(),
        allocation: TeamAllocation::MinNorm,
        min_separation_m: 0.6,
        load_mass: Default::default(),
    }
}

/// The control core's team for the roles' team (same directions, cables, cone).
fn control_team(task: &TeamTask) -> Team {
    let p = params();
    let members = (0..task.len())
        .map(|s| Member {
            direction_ned: task.direction_ned(s),
            cable_m: task.cable_lengths_m[s],
            mass_kg: p.mass_kg,
            max_thrust_n: p.max_thrust_n,
        })
        .collect();
    Team::new(
        members,
        task.cone_rad,
        LOAD_KG,
        DVec3::splat(1.0),
        DVec3::splat(1.5),
        p.gravity_m_s2,
    )
    .expect("a valid team")
}

/// The load resting on the ground at the origin, each member at its slot with its cable 5 cm
/// slack (where it hooks), at rest.
fn hooked(task: &TeamTask) -> TeamSling {
    let rest_ned = DVec3::new(0.0, 0.0, -RADIUS_M);
    let hooked = (0..task.len())
        .map(|s| HookedMember {
            params: params(),
            state: QuadState::at_rest(rest_ned + 0.95 * task.slot_offset_ned(s)),
            cable_m: task.cable_lengths_m[s],
        })
        .collect();
    TeamSling::hook(
        task.members.clone(),
        hooked,
        LOAD_KG,
        rest_ned,
        DVec3::ZERO,
        true,
        RADIUS_M,
        0.0,
    )
    .expect("a valid set")
}

/// What a flight saw.
#[derive(Debug, Default)]
struct Seen {
    lift_offs: usize,
    landings: usize,
    /// The last step.
    last: Option<super::team::TeamStep>,
}

/// The team in flight: its bodies, its controllers and what they last measured.
struct Flying<'a> {
    sling: &'a mut TeamSling,
    team: &'a Team,
    controllers: &'a mut [HierarchicalController],
    states: &'a mut Vec<QuadState>,
    load: &'a mut (DVec3, DVec3),
    world: &'a World,
}

/// Flies the team for `seconds` on the load's `reference(t)`: the load force from the load's
/// true state (what the members measure, without noise in this test), split by the team,
/// each member's controller on its reference with its own mass.
/// Stops at the first landing when `until_landing`.
fn fly(
    f: &mut Flying<'_>,
    reference: impl Fn(f64) -> ReferenceSample,
    (t0, seconds): (f64, f64),
    until_landing: bool,
) -> Seen {
    let Flying {
        sling,
        team,
        controllers,
        states,
        load,
        world,
    } = f;
    let mut seen = Seen::default();
    let steps = (seconds / DT).round() as usize;
    for k in 0..steps {
        let t = t0 + k as f64 * DT;
        let r = reference(t);
        let force = team.load_force_ned(&r, load.0, load.1);
        let shares = team.shares(force).expect("liftable");
        let commands: Vec<PlantInput> = controllers
            .iter_mut()
            .enumerate()
            .map(|(i, c)| {
                let mr = team.member_reference(i, &r, &shares[i]);
                let cmd = c.update(&mr, &states[i], params().mass_kg, DT);
                PlantInput::calm(cmd)
            })
            .collect();
        let out = sling.step(DT, &commands, world);
        seen.lift_offs += usize::from(out.lifted_off);
        seen.landings += usize::from(out.landed);
        states.clone_from(&out.states);
        **load = (out.load_ned, out.load_velocity_ned);
        let landed = out.landed;
        seen.last = Some(out);
        if landed && until_landing {
            break;
        }
    }
    seen
}

fn controllers(states: &[QuadState]) -> Vec<HierarchicalController> {
    states
        .iter()
        .map(|s| {
            let mut c = HierarchicalController::new(&ControllerConfig::default(), &params())
                .expect("default gains");
            c.reset(s);
            c
        })
        .collect()
}

#[test]
fn three_members_lift_a_kilogram_off_the_ground_hold_it_at_m_g_over_three_cos_beta_and_set_it_down()
{
    let world = open_ground();
    let task = roles_team();
    let team = control_team(&task);
    let mut sling = hooked(&task);
    let rest_ned = DVec3::new(0.0, 0.0, -RADIUS_M);
    let mut states: Vec<QuadState> = (0..3)
        .map(|s| QuadState::at_rest(rest_ned + 0.95 * task.slot_offset_ned(s)))
        .collect();
    let mut controllers = controllers(&states);
    let mut load = (rest_ned, DVec3::ZERO);
    // Lift the load 1.5 m over 5 s, then hold it there.
    let top_ned = rest_ned - DVec3::Z * 1.5;
    let up = Trajectory::septic(&[rest_ned, top_ned], &[5.0], 0.0).expect("a leg");
    let mut flying = Flying {
        sling: &mut sling,
        team: &team,
        controllers: &mut controllers,
        states: &mut states,
        load: &mut load,
        world: &world,
    };
    let seen = fly(&mut flying, |t| up.at(t), (0.0, 15.0), false);
    assert_eq!(seen.lift_offs, 1, "{seen:?}");
    assert_eq!(seen.landings, 0, "{seen:?}");
    assert!(!sling.supported());
    let last = seen.last.expect("flown");
    assert!(
        last.load_ned.distance(top_ned) < 0.01,
        "{:?}",
        last.load_ned
    );
    // The closed form the roles give: m_L g / (N cos β) = 3.776 N each, within 1 %.
    let expected = task.hover_tension_n(LOAD_KG * params().gravity_m_s2);
    assert!((expected - 3.7757).abs() < 1e-3, "{expected}");
    for (t, taut) in last.tensions_n.iter().zip(&last.taut) {
        assert!(*taut);
        assert!(
            (t - expected).abs() < 0.01 * expected,
            "{t} N against {expected} N"
        );
    }
    // Each member at its slot above the load.
    for (s, st) in last.states.iter().enumerate() {
        let slot = last.load_ned + task.slot_offset_ned(s);
        assert!(
            st.position_ned.distance(slot) < 0.02,
            "seat {s}: {}",
            st.position_ned
        );
    }
    // Set it down: the load's reference 5 cm into the ground, flown until it lands ...
    let down_ned = rest_ned + DVec3::Z * 0.05;
    let down = Trajectory::septic(&[top_ned, down_ned], &[5.0], 15.0).expect("a leg");
    let mut flying = Flying {
        sling: &mut sling,
        team: &team,
        controllers: &mut controllers,
        states: &mut states,
        load: &mut load,
        world: &world,
    };
    let seen = fly(&mut flying, |t| down.at(t), (15.0, 8.0), true);
    assert_eq!((seen.lift_offs, seen.landings), (0, 1), "{seen:?}");
    let landed = seen.last.expect("flown");
    // ... on the ground below where it was lifted (the team drifts it less than 2 mm) ...
    assert_eq!(landed.load_ned.z, rest_ned.z);
    assert!(
        landed.load_ned.distance(rest_ned) < 2e-3,
        "{:?}",
        landed.load_ned
    );
    // ... then each member holds 10 cm below where it stood, carrying nothing: the cables
    // slacken and the load stays down.
    let holds: Vec<DVec3> = landed
        .states
        .iter()
        .map(|s| s.position_ned + DVec3::Z * 0.1)
        .collect();
    let mut last = landed;
    for _ in 0..3000 {
        let commands: Vec<PlantInput> = controllers
            .iter_mut()
            .zip(&holds)
            .zip(&states)
            .map(|((c, &at), st)| {
                let cmd = c.update(&ReferenceSample::hold(at), st, params().mass_kg, DT);
                PlantInput::calm(cmd)
            })
            .collect();
        last = sling.step(DT, &commands, &world);
        assert!(!last.lifted_off);
        states.clone_from(&last.states);
    }
    assert!(sling.supported());
    assert_eq!(last.taut, vec![false; 3], "{last:?}");
    assert_eq!(last.tensions_n, vec![0.0; 3]);
}

#[test]
fn one_default_uav_at_full_thrust_cannot_lift_the_kilogram() {
    // 10 N of thrust less 0.3 kg × 9.81: 7.06 N for the load, under its 9.81 N.
    let world = open_ground();
    let rest_ned = DVec3::new(0.0, 0.0, -RADIUS_M);
    let p = params();
    let mut sling = TeamSling::hook(
        vec![0],
        vec![HookedMember {
            params: p.clone(),
            state: QuadState::at_rest(rest_ned - DVec3::Z * 0.95),
            cable_m: 1.0,
        }],
        LOAD_KG,
        rest_ned,
        DVec3::ZERO,
        true,
        RADIUS_M,
        0.0,
    )
    .expect("a valid set");
    let full = ActuatorCommand {
        thrust_n: p.max_thrust_n,
        torque_body_nm: DVec3::ZERO,
    };
    let mut top = 0.0f64;
    for _ in 0..3000 {
        let out = sling.step(DT, &[PlantInput::calm(full)], &world);
        assert!(!out.lifted_off);
        top = top.max(out.tensions_n[0]);
    }
    assert!(sling.supported());
    // The taut cable holds the UAV as an anchor would: its tension is the thrust's excess.
    let excess = p.max_thrust_n - p.mass_kg * p.gravity_m_s2;
    assert!(
        (top - excess).abs() < 0.05 * excess,
        "{top} N against {excess} N"
    );
    assert!(excess < LOAD_KG * p.gravity_m_s2);
}
