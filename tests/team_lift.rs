//! Issue 31: the load a team is for is one that no single default UAV can carry. The relay
//! given it (each carrier alone under it) does not deliver it, rigid or on a cable, and says
//! why; the same relay with a load one UAV can carry delivers it. The team of
//! `scenarios/team-lift.toml` carries it: its figures, each moved by its cause, its safety
//! judged, and a load beyond it refused with the reason.

mod common;

use glam::DVec3;
use skyrelay::mission::outcome::{Cause, TeamEnd};
use skyrelay::mission::planner::team_rest_ned;
use skyrelay::mission::{
    Leg, LegId, MissionPlanner, MissionSummary, OutcomeKind, SHORT_PERSIST_S, STOP_S, run_plain,
};
use skyrelay::scenario::from_toml_with_overrides;

fn relay_with(overrides: &[(&str, &str)]) -> MissionSummary {
    let setup = from_toml_with_overrides("", "relay-heavy", overrides).expect("loads");
    run_plain(&setup).expect("runs")
}

#[test]
fn the_relay_given_a_kilogram_no_default_uav_can_lift_does_not_deliver_it_and_says_why() {
    // 10 N of thrust less 0.3 kg × 9.81 m/s²: 0.72 kg at most, hovering.
    for attach in ["rigid", "cable"] {
        let s = relay_with(&[("payload.mass_kg", "1.0"), ("payload.attach", attach)]);
        assert_eq!(s.outcome, OutcomeKind::Failed, "{attach}: {}", s.reason);
        for uav in ["uav1", "uav2"] {
            let why = format!(
                "the 1.000 kg payload is heavier than {uav} can lift: carrying it takes 12.75 N, its rotors give at most 10.00 N"
            );
            assert!(s.reason.contains(&why), "{attach}: {}", s.reason);
        }
    }
    // The same relay with 0.5 kg, within one UAV's thrust, delivers it.
    let s = relay_with(&[("payload.mass_kg", "0.5")]);
    assert_eq!(s.outcome, OutcomeKind::Completed, "{}", s.reason);
}

/// `scenarios/team-lift.toml` with `overrides`, flown in the plain loop.
fn team_with(overrides: &[(&str, &str)]) -> MissionSummary {
    run_plain(&common::scenario("team-lift", overrides)).expect("runs")
}

#[test]
fn three_uavs_carry_the_kilogram_together_deliver_it_and_land_with_no_contact() {
    let s = team_with(&[]);
    assert_eq!(s.outcome, OutcomeKind::Completed, "{}", s.reason);
    assert!(s.payload.delivered, "{:?}", s.payload);
    assert!(s.safety.contacts.is_empty(), "{:?}", s.safety.contacts);
    let t = s.team.as_ref().expect("the team's figures");
    let (hooked, lifted, set_down, unhooked) = (
        t.hooked_s.expect("hooked"),
        t.lift_off_s.expect("lifted off"),
        t.set_down_s.expect("set down"),
        t.unhooked_s.expect("unhooked"),
    );
    assert!(
        hooked < lifted && lifted < set_down && set_down < unhooked,
        "{t:?}"
    );
    // Each cable holds about m g / (3 cos 30°) = 3.78 N while the load flies; the load stays
    // within centimetres of its path; the members never come within the task's 0.6 m.
    let hover = 9.81 / (3.0 * 30f64.to_radians().cos());
    for c in &t.cables {
        let (lo, hi) = (
            c.min_tension_n.expect("flew"),
            c.max_tension_n.expect("flew"),
        );
        assert!(lo > 0.8 * hover && hi < 1.2 * hover, "{c:?}");
    }
    // Measured: RMS 3.5 cm, 6.7 cm at most; closest members 0.706 m.
    assert!(t.rms_load_error_m < 0.05, "{t:?}");
    assert!(t.max_load_error_m < 0.1, "{t:?}");
    assert!(t.min_member_distance_m.expect("hooked") > 0.65, "{t:?}");
    assert_eq!(t.steps_below_separation, 0);
    assert_eq!(t.allocation_refusals, 0);
    // No member's rotors ever give all they have (about 6.2 N of 10 N at hover).
    for c in &t.cables {
        assert_eq!(c.saturated_s, 0.0, "{c:?}");
    }
    // No member is said to be unable to lift: the team can.
    assert!(!s.reason.contains("lift"), "{}", s.reason);
    let closest = s.safety.min_separation_m.expect("three UAVs");
    assert!(closest > 0.6, "closest {closest} m");
}

#[test]
fn members_whose_first_paths_crossed_a_neighbours_descent_reach_their_slots_and_deliver() {
    // Seeds 7 and 11 held to the time limit while each member's way to its slot was planned
    // on its own: a member stood beside a neighbour's descent giving way to it, the neighbour
    // could not pass it, and each held for the other. Planned clear of each other's verticals
    // (`MissionPlanner::team_keep_out`), they hook, deliver and land.
    for seed in ["7", "11"] {
        let s = team_with(&[("seed", seed)]);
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
    }
}

#[test]
fn the_cone_program_flies_the_closed_form_until_its_cones_bind_and_then_keeps_within_them() {
    let min_norm = team_with(&[]);
    let cone = team_with(&[("task.0.allocation", "cone")]);
    let (m, c) = (min_norm.team.as_ref().unwrap(), cone.team.as_ref().unwrap());
    assert_eq!((m.allocation, c.allocation), ("min-norm", "cone"));
    assert_eq!(m.allocation_steps, None);
    // At 0.6 m the cones (half-angle 8.2° around each cable's hover direction) never bind:
    // every hooked step's split is the closed form's, and the flight is the same one.
    let steps = c.allocation_steps.expect("the cone program's counts");
    assert_eq!((steps.dual, steps.cone_program), (0, 0), "{steps:?}");
    assert!(steps.closed_form > 80_000, "{steps:?}");
    assert_eq!(cone.outcome, OutcomeKind::Completed, "{}", cone.reason);
    assert_eq!(c.cables, m.cables);
    assert_eq!(
        (
            c.rms_load_error_m,
            c.max_load_error_m,
            c.min_member_distance_m
        ),
        (
            m.rms_load_error_m,
            m.max_load_error_m,
            m.min_member_distance_m
        )
    );
    assert_eq!(cone.sim_time_s, min_norm.sim_time_s);
    // At 0.7 m the cones narrow to 5.2°: the accelerations' splits leave them, the dual
    // brings them back, and the load, pulled less sideways, strays further from its path
    // (measured: 8.6 cm at most against 6.7 cm); the run still completes, no contact.
    let tight = team_with(&[
        ("task.0.allocation", "cone"),
        ("task.0.min_separation_m", "0.7"),
    ]);
    let t = tight.team.as_ref().unwrap();
    let steps = t.allocation_steps.expect("the cone program's counts");
    assert!(steps.dual > 1000, "{steps:?}");
    assert_eq!(t.allocation_refusals, 0);
    assert!(t.max_load_error_m > m.max_load_error_m + 0.01, "{t:?}");
    common::assert_completed_safely(&tight);
}

#[test]
fn a_team_asked_to_keep_further_apart_than_its_formation_allows_fails_its_safety() {
    // The members come 0.706 m apart while they take on their shares: asked to keep 0.75 m
    // (the formation's spacing is 0.866 m, so the file accepts it), the run is not completed
    // and says why.
    let s = team_with(&[("task.0.min_separation_m", "0.75")]);
    assert_eq!(s.outcome, OutcomeKind::Failed, "{}", s.reason);
    assert!(
        s.reason.contains("two team members came 0.7")
            && s.reason
                .contains("closer than the task's min_separation_m (0.75 m)"),
        "{}",
        s.reason
    );
    let t = s.team.as_ref().expect("figures");
    assert!(t.steps_below_separation > 0, "{t:?}");
    // The rest of the mission went as before.
    assert!(s.payload.delivered);
}

#[test]
fn the_team_figures_move_with_their_causes() {
    let base = team_with(&[]);
    let base_t = base.team.clone().expect("figures");
    // A wider cone leans the cables out: each pulls m g / (N cos β), more at 40° than at 30°.
    let wide = team_with(&[("task.0.cone_deg", "40")]);
    assert_eq!(wide.outcome, OutcomeKind::Completed, "{}", wide.reason);
    let wide_t = wide.team.expect("figures");
    for (a, b) in wide_t.cables.iter().zip(&base_t.cables) {
        assert!(a.min_tension_n > b.min_tension_n, "{a:?} {b:?}");
        assert!(a.max_tension_n > b.max_tension_n, "{a:?} {b:?}");
    }
    assert!(wide_t.min_member_distance_m > base_t.min_member_distance_m);
    // A heavier load, in the team's reach (3 × 10 N less the members' weights), pulls harder.
    let heavy = team_with(&[("payload.mass_kg", "1.4")]);
    assert_eq!(heavy.outcome, OutcomeKind::Completed, "{}", heavy.reason);
    let heavy_t = heavy.team.expect("figures");
    for (a, b) in heavy_t.cables.iter().zip(&base_t.cables) {
        assert!(a.min_tension_n > b.min_tension_n, "{a:?} {b:?}");
    }
    // Slower (the trajectory's limits below the team's cap of 1.5 m/s and 1 m/s² are the
    // team's): the load is tracked more closely.
    let slow = team_with(&[
        ("trajectory.max_speed_m_s", "0.5"),
        ("trajectory.max_acceleration_m_s2", "0.25"),
        ("sim.time_limit_s", "900"),
    ]);
    assert_eq!(slow.outcome, OutcomeKind::Completed, "{}", slow.reason);
    let slow_t = slow.team.expect("figures");
    // Measured: RMS 0.51 cm against 3.6 cm (the largest, 4.9 cm against 6.7, is the lag at
    // the lift-off, which the speed changes less).
    assert!(
        slow_t.rms_load_error_m < 0.5 * base_t.rms_load_error_m,
        "{slow_t:?} against {base_t:?}"
    );
    assert!(slow_t.max_load_error_m < base_t.max_load_error_m);
}

#[test]
fn a_load_beyond_the_team_fails_and_names_the_member_short_of_thrust() {
    // A member's share at hover takes √((m g + T cos β)² + (T sin β)²), T = m_L g / (3 cos β):
    // for the default 0.3 kg, 10 N UAV at 30°, 10.5 N at 2.2 kg (1.94 kg at most). The run
    // fails, and its reason names the shortfall.
    let s = team_with(&[("payload.mass_kg", "2.2")]);
    assert_eq!(s.outcome, OutcomeKind::Failed, "{}", s.reason);
    assert!(
        s.reason
            .contains("the team cannot lift the 2.200 kg payload: uav1's share takes"),
        "{}",
        s.reason
    );
}

/// `team-lift.toml` with uav2's rotors losing `fraction` of their thrust from 70 s (the load in
/// the air since 42 s) to the end, its split by `allocation`.
fn losing_thrust(fraction: f64, allocation: &str) -> MissionSummary {
    let fault =
        format!(r#"[{{ kind = "thrust-loss", uav = "uav2", fraction = {fraction}, at_s = 70 }}]"#);
    team_with(&[("faults", &fault), ("task.0.allocation", allocation)])
}

/// The team of `s` gave its carry up: the member it names, when the load went beyond the
/// margin and when the team gave up [s], the load's error then [m], where it was landed and how
/// far from the drop [m] (the run failed, with no contact and the members kept apart).
fn gave_up(s: &MissionSummary) -> (String, f64, f64, f64, DVec3, f64) {
    assert_eq!(s.outcome, OutcomeKind::Failed, "{}", s.reason);
    assert!(!s.payload.delivered, "{:?}", s.payload);
    assert!(s.safety.contacts.is_empty(), "{:?}", s.safety.contacts);
    let Cause::TeamShortOfShare {
        member,
        since_s,
        at_s,
        load_error_m,
        margin_m,
        ended: TeamEnd::Landed {
            at_enu,
            from_drop_m,
        },
        ..
    } = &s.cause
    else {
        panic!("not a team that landed its load: {}", s.reason);
    };
    assert_eq!(
        *margin_m, 0.2,
        "planner.clearance_m 0.4 less sim.uav_radius_m 0.2"
    );
    assert!(*load_error_m > *margin_m);
    // Landed where it rests on the ground (its centre its radius up), where the team let go.
    assert!((at_enu.z - 0.05).abs() < 1e-6, "{at_enu:?}");
    let t = s.team.as_ref().expect("figures");
    assert!(t.set_down_s.expect("set down") > at_s + STOP_S);
    assert!(t.unhooked_s.expect("let go") >= t.set_down_s.expect("set down"));
    assert_eq!(t.steps_below_separation, 0, "{t:?}");
    (
        member.clone(),
        *since_s,
        *at_s,
        *load_error_m,
        *at_enu,
        *from_drop_m,
    )
}

#[test]
fn a_member_losing_thrust_is_relieved_by_the_cone_program_or_the_team_lands_the_load() {
    // At 40 % uav2's rotors give 6 N: its own weight (2.94 N) and its 3.78 N share at hover
    // take more. The closed form still asks it for its share: it stays at its limit, its side
    // of the load sags, and 2.2 s after the loss the load is beyond the 0.2 m margin its path
    // was planned with: the team gives up 0.5 s later, stops on its path and lowers the load
    // onto the ground below (measured: 72.70 s, landed 13.24 m from the drop). Before the
    // team gave up on that, it flew on, 35 cm off its path at most, and delivered it.
    let min_norm = losing_thrust(0.4, "min-norm");
    let (member, since_s, at_s, error_m, _, from_drop_m) = gave_up(&min_norm);
    assert_eq!(member, "uav2");
    assert!(since_s > 70.0 && since_s < 75.0, "{since_s}");
    assert!(
        (at_s - since_s - SHORT_PERSIST_S).abs() < 2e-3,
        "{at_s} {since_s}"
    );
    assert!(error_m < 0.25, "{error_m}");
    assert!(from_drop_m > 5.0, "{from_drop_m}");
    assert!(
        min_norm
            .reason
            .starts_with("uav2 could not give its share of the team's load: at its thrust limit"),
        "{}",
        min_norm.reason
    );
    let m = min_norm.team.as_ref().expect("figures");
    // The cone program splits within the 6 N: the others take what uav2 cannot (measured:
    // 7.7 cm at most off the path, 33.7 s at the limit, 61 500 steps split by the dual), so
    // the load stays within the margin and the team carries on.
    let cone = losing_thrust(0.4, "cone");
    common::assert_completed_safely(&cone);
    let c = cone.team.as_ref().expect("figures");
    assert!(c.max_load_error_m < 0.1, "{c:?}");
    let limit = |t: &skyrelay::mission::summary::TeamSummary, uav: &str| {
        t.cables
            .iter()
            .find(|c| c.uav == uav)
            .expect("member")
            .saturated_s
    };
    assert!(limit(c, "uav2") > 20.0, "{c:?}");
    for t in [m, c] {
        assert_eq!((limit(t, "uav1"), limit(t, "uav3")), (0.0, 0.0), "{t:?}");
    }
    assert!(c.allocation_steps.expect("counts").dual > 10_000, "{c:?}");
    // At 30 % uav2 touches its limit for 0.8 s on a climb with the load well within the
    // margin: the team carries on and delivers it.
    let mild = losing_thrust(0.3, "min-norm");
    assert_eq!(mild.outcome, OutcomeKind::Completed, "{}", mild.reason);
    assert!(limit(mild.team.as_ref().expect("figures"), "uav2") > 0.0);
    // At 50 % the load is beyond the margin sooner and further (before the team gave up, it
    // sagged 0.78 m and came to rest 0.66 m from the drop, where it was never let go: the run
    // hung to the time limit); seed 2 too.
    let short = losing_thrust(0.5, "min-norm");
    let (member, since_50_s, _, error_50_m, _, _) = gave_up(&short);
    assert_eq!(member, "uav2");
    assert!(since_50_s < since_s, "{since_50_s} against {since_s}");
    assert!(error_50_m > error_m, "{error_50_m} against {error_m}");
    let fault = r#"[{ kind = "thrust-loss", uav = "uav2", fraction = 0.5, at_s = 70 }]"#;
    let seed2 = team_with(&[("faults", fault), ("seed", "2")]);
    assert_eq!(gave_up(&seed2).0, "uav2");
}

#[test]
fn a_team_still_carrying_at_the_time_limit_is_named_with_its_load_and_its_member_at_the_limit() {
    // Hooked from 42 s, with uav2 at 40 % from 70 s under the cone program (it carries on):
    // at a 90 s limit the load still hangs on its way.
    let fault = r#"[{ kind = "thrust-loss", uav = "uav2", fraction = 0.4, at_s = 70 }]"#;
    let s = team_with(&[
        ("faults", fault),
        ("task.0.allocation", "cone"),
        ("sim.time_limit_s", "90"),
    ]);
    assert_eq!(s.outcome, OutcomeKind::Failed, "{}", s.reason);
    assert!(
        s.reason.starts_with(
            "time limit (90 s) reached: the team (uav1, uav2, uav3) never set the load down at the drop point: the load hung"
        ),
        "{}",
        s.reason
    );
    assert!(
        s.reason.contains("; uav2's rotors gave all they had for"),
        "{}",
        s.reason
    );
}

/// `team-lift.toml` with a `mass_kg` load that the team estimates from a guess of `guess_kg`.
fn estimating(mass_kg: &str, guess_kg: &str) -> MissionSummary {
    team_with(&[
        ("payload.mass_kg", mass_kg),
        ("task.0.load_mass", "estimated"),
        ("task.0.initial_load_kg", guess_kg),
    ])
}

#[test]
fn a_team_that_estimates_the_load_finds_its_mass_in_flight_and_the_figures_follow_the_guess() {
    // Known, the team flies with the payload's mass and says so (no settling time: nothing
    // to settle).
    let known = team_with(&[]);
    let known_t = known.team.as_ref().expect("figures");
    assert_eq!(known_t.load_mass, "known");
    assert_eq!(known_t.flown_load_kg, Some(1.0));
    assert_eq!(known_t.estimate_settled_s, None);
    // Estimated from the right guess: the members' summed estimates hold it within 5 % from
    // the lift-off on, and the carry is the known one's (measured: RMS 3.6 cm against 3.5).
    let right = estimating("1.0", "1.0");
    common::assert_completed_safely(&right);
    let right_t = right.team.as_ref().expect("figures");
    assert_eq!(right_t.load_mass, "estimated");
    let flown = right_t.flown_load_kg.expect("hooked");
    assert!((flown - 1.0).abs() <= 0.02, "{right_t:?}");
    assert_eq!(right_t.estimate_settled_s, Some(0.0), "{right_t:?}");
    assert!(
        right_t.rms_load_error_m < 1.1 * known_t.rms_load_error_m,
        "{right_t:?} against {known_t:?}"
    );
    // From 20 % low: it lifts all the same, finds the kilogram within 2 % (measured: within
    // 5 % 1.35 s after the lift-off) and delivers it with no contact; the wrong guess shows
    // as a lag at the lift-off (21 cm at most against 6.7).
    let low = estimating("1.0", "0.8");
    common::assert_completed_safely(&low);
    let low_t = low.team.as_ref().expect("figures");
    let flown = low_t.flown_load_kg.expect("hooked");
    assert!((flown - 1.0).abs() <= 0.02, "{low_t:?}");
    let settled_low = low_t.estimate_settled_s.expect("settled");
    assert!(settled_low > 0.5, "{low_t:?}");
    assert!(
        low_t.max_load_error_m > 2.0 * known_t.max_load_error_m,
        "{low_t:?}"
    );
    // From 40 % low, seed 1: the flown mass, taken on no faster than the hook's ramp takes
    // the guess on (0.15 kg/s), keeps the members 0.6 m apart (measured 0.638 m; flown as the
    // summed estimates came, 0.4 kg in about 1.5 s, they came 0.450 m apart and the run
    // failed). On seeds 1-300 it is marginal: 200 complete.
    let far = estimating("1.0", "0.6");
    assert_eq!(far.outcome, OutcomeKind::Completed, "{}", far.reason);
    let far_t = far.team.as_ref().expect("figures");
    assert!(
        far_t.min_member_distance_m.expect("hooked") > 0.6,
        "{far_t:?}"
    );
    assert!(
        far_t.estimate_settled_s.expect("settled") > settled_low,
        "{far_t:?}"
    );
    // From 10 % high the load leaves the ground during the hook's hold and may rest on it
    // again: the members' estimates are summed only while it hangs (measured: within 5 %
    // 0.18 s after the lift-off; summed while it rested too, 7.05 s).
    let high = estimating("1.0", "1.1");
    assert_eq!(high.outcome, OutcomeKind::Completed, "{}", high.reason);
    let high_t = high.team.as_ref().expect("figures");
    assert!(
        high_t.estimate_settled_s.expect("settled") < 1.0,
        "{high_t:?}"
    );
    // A heavier load is found as such: the figure is the estimate, not the guess.
    let heavy = estimating("1.4", "1.12");
    assert_eq!(heavy.outcome, OutcomeKind::Completed, "{}", heavy.reason);
    let heavy_t = heavy.team.as_ref().expect("figures");
    let flown = heavy_t.flown_load_kg.expect("hooked");
    assert!((flown - 1.4).abs() <= 0.028, "{heavy_t:?}");
}

/// How close `p` comes to a vertical cylinder standing on the ground at `axis` (x, y),
/// `radius_m` wide and `top_m` tall [m] (0 inside it).
fn distance_to_column(p: DVec3, axis: DVec3, radius_m: f64, top_m: f64) -> f64 {
    let beside = (p.truncate() - axis.truncate()).length() - radius_m;
    let above = -p.z - top_m;
    beside.max(0.0).hypot(above.max(0.0))
}

/// Each member's way to its slot and its way home keep the planner's clearance from the
/// column (twice the UAV radius, from the ground to the top of the descent or climb) around
/// every other member's vertical there (`MissionPlanner::team_keep_out`). Seed 7's first legs
/// crossed: uav3 stood 0.56 m beside uav1's descent, giving way to it, and uav1 could not pass
/// it (both held to the time limit).
#[test]
fn a_member_plans_its_way_to_its_slot_and_home_clear_of_its_neighbours_verticals() {
    for seed in [1, 7, 11, 26] {
        let seed = seed.to_string();
        let setup = common::scenario("team-lift", &[("seed", &seed)]);
        let planner = MissionPlanner::new(&setup).expect("a valid team");
        let team = &setup.roles.teams()[0];
        let radius = 2.0 * setup.uav_radius_m;
        let clearance = setup.planner.clearance_m;
        for (leg, rest) in [
            (Leg::ToPickup, team_rest_ned(&setup, setup.pickup_ned)),
            (Leg::Return, team_rest_ned(&setup, setup.drop_ned)),
        ] {
            for seat in 0..team.len() {
                let id = LegId {
                    uav: team.members[seat],
                    leg,
                };
                // The planned leg, with the climb from the slot in front on the way home.
                let plan = planner.plan_leg(id).expect("plans");
                for other in (0..team.len()).filter(|&o| o != seat) {
                    let axis = rest + team.slot_offset_ned(other);
                    let top = setup.planner.approach_height_m - axis.z + radius;
                    let closest = plan
                        .waypoints_ned
                        .windows(2)
                        .flat_map(|w| (0..=200).map(move |k| w[0].lerp(w[1], f64::from(k) / 200.0)))
                        .map(|p| distance_to_column(p, axis, radius, top))
                        .fold(f64::INFINITY, f64::min);
                    // The planner's clearance, to the sampling's half step.
                    assert!(
                        closest >= clearance - 0.01,
                        "seed {seed}, {leg:?} of seat {seat}: {closest:.3} m from seat {other}'s column"
                    );
                }
            }
        }
    }
}
