//! `[[task]]` (`team.rs`): a team carry's roles from the file, and every refusal naming its key.

use crate::mission::roles::{TeamAllocation, TeamSeat};
use crate::mission::{Leg, Roles};

/// Three UAVs and a 1 kg load on cables, the team's `task` lines after `[[task]]`.
fn file(task: &str) -> String {
    format!(
        "[payload]\nmass_kg = 1.0\nattach = \"cable\"\n\n\
         [[uav]]\nhome = [0.0, 0.0, 0.5]\n[[uav]]\nhome = [2.0, 0.0, 0.5]\n\
         [[uav]]\nhome = [4.0, 0.0, 0.5]\n\n[[task]]\n{task}"
    )
}

const TEAM: &str = "kind = \"team-carry\"\nuavs = [\"uav3\", \"uav1\", \"uav2\"]\n";

/// The roles of `text`, before the mission's own checks (which refuse to fly a team yet).
fn roles_of(text: &str) -> Result<Roles, String> {
    let raw: super::raw::RawScenario = toml::from_str(text).map_err(|e| e.to_string())?;
    let doc: toml::Table = toml::from_str(text).map_err(|e| e.to_string())?;
    super::validate::assemble(raw, &doc, "t")
        .map(|s| s.roles)
        .map_err(|e| super::locate::place(e, text, "t", &[]).to_string())
}

#[test]
fn a_team_carry_gives_each_member_its_seat_the_cables_and_the_formation() {
    let r = roles_of(&file(&format!(
        "{TEAM}cable_length_m = [1.0, 1.2, 0.9]\ncone_deg = 35.0\nallocation = \"cone\"\nmin_separation_m = 0.7\n"
    )))
    .unwrap();
    let team = &r.teams()[0];
    assert_eq!(team.members, vec![2, 0, 1]);
    assert_eq!(team.cable_lengths_m, vec![1.0, 1.2, 0.9]);
    assert!((team.cone_rad - 35f64.to_radians()).abs() < 1e-15);
    assert_eq!(team.allocation, TeamAllocation::Cone);
    assert_eq!(team.min_separation_m, 0.7);
    assert_eq!(r.team_seat(0), Some(TeamSeat { team: 0, seat: 1 }));
    assert_eq!(r.legs(2), &Leg::CARRY);
    assert_eq!(r.handover_count(), 0);
    // The defaults: the payload's cable for all, 30°, min-norm, 0.6 m.
    let r = roles_of(&file(TEAM)).unwrap();
    let team = &r.teams()[0];
    assert_eq!(team.cable_lengths_m, vec![1.0; 3]);
    assert!((team.cone_rad - 30f64.to_radians()).abs() < 1e-15);
    assert_eq!(team.allocation, TeamAllocation::MinNorm);
    assert_eq!(team.min_separation_m, 0.6);
    let one = roles_of(&file(&format!("{TEAM}cable_length_m = 1.5\n"))).unwrap();
    assert_eq!(one.teams()[0].cable_lengths_m, vec![1.5; 3]);
}

#[test]
fn a_loaded_team_carry_is_accepted_and_a_cone_program_that_cannot_keep_its_members_apart_is_refused()
 {
    let setup = crate::scenario::from_toml_str(&file(TEAM), "t").expect("a team carry loads");
    assert_eq!(setup.roles.teams().len(), 1);
    let cone =
        crate::scenario::from_toml_str(&file(&format!("{TEAM}allocation = \"cone\"\n")), "t")
            .expect("the cone program's split loads");
    assert_eq!(cone.roles.teams()[0].allocation, TeamAllocation::Cone);
    // A short third cable: the formation keeps every pair 0.78 m apart, but the cones use a
    // pair's shorter cable, and 0.6 m of it cannot keep seats 0 and 2 0.6 m apart. The same
    // file with the closed form flies.
    let short = format!("{TEAM}cable_length_m = [1.0, 1.0, 0.6]\n");
    assert!(roles_of(&file(&short)).is_ok());
    let e = error(&format!("{short}allocation = \"cone\"\n"));
    assert!(
        e.contains(
            "task[0].min_separation_m: the cone program (allocation = \"cone\") cannot keep the members this far apart: members 0 and 2 hang 51.3° apart on 0.6 m cables"
        ),
        "{e}"
    );
}

fn error(task: &str) -> String {
    roles_of(&file(task)).unwrap_err()
}

#[test]
fn a_bad_team_names_its_key_and_place() {
    let e = error("kind = \"team-carry\"\nuavs = [\"uav1\"]\n");
    assert!(
        e.contains("t:14:8: task[0].uavs: a team has 2 to 6 members, got 1"),
        "{e}"
    );
    let e = error("kind = \"team-carry\"\nuavs = [\"uav1\", \"uav9\", \"uav3\"]\n");
    assert!(
        e.contains("task[0].uavs[1]: no UAV is named \"uav9\""),
        "{e}"
    );
    let e = error("kind = \"team-carry\"\nuavs = [\"uav1\", \"uav2\", \"uav1\"]\n");
    assert!(
        e.contains("task[0].uavs[2]: \"uav1\" is named twice"),
        "{e}"
    );
    let e = error("kind = \"team-carry\"\nuavs = [\"uav1\", \"uav2\"]\n");
    assert!(
        e.contains("uav[2].task: \"uav3\" would carry in a relay"),
        "{e}"
    );
    let e = error(&format!("{TEAM}cable_length_m = [1.0, 1.0]\n"));
    assert!(
        e.contains("task[0].cable_length_m: one length per member"),
        "{e}"
    );
    let e = error(&format!("{TEAM}cable_length_m = [1.0, -1.0, 1.0]\n"));
    assert!(e.contains("task[0].cable_length_m[1]: must be > 0"), "{e}");
    let e = error(&format!("{TEAM}cable_length_m = \"long\"\n"));
    assert!(
        e.contains("task[0].cable_length_m: must be a length in m"),
        "{e}"
    );
    let e = error(&format!("{TEAM}cone_deg = 0.0\n"));
    assert!(e.contains("task[0].cone_deg: must be > 0"), "{e}");
    let e = error(&format!("{TEAM}cone_deg = 15.0\n"));
    assert!(
        e.contains("task[0].cone_deg: the hover formation puts two members 0.448 m apart"),
        "{e}"
    );
    let e = error(&format!("{TEAM}min_separation_m = 0.3\n"));
    assert!(
        e.contains("task[0].min_separation_m: must be at least two UAV spheres"),
        "{e}"
    );
    let e = error(&format!("{TEAM}allocation = \"best\"\n"));
    assert!(
        e.contains("line 15, column 14") && e.contains("unknown variant `best`"),
        "{e}"
    );
    let e = error("kind = \"team-lift\"\nuavs = [\"uav1\", \"uav2\", \"uav3\"]\n");
    assert!(e.contains("unknown variant `team-lift`"), "{e}");
    let e = error(&format!("{TEAM}\n[[task]]\n{TEAM}"));
    assert!(e.contains("task[1]: one payload, one team"), "{e}");
}

#[test]
fn a_team_hands_nothing_on_and_hangs_the_load_on_cables() {
    let with = |extra: &str| roles_of(&format!("{extra}\n{}", file(TEAM))).unwrap_err();
    let e = with("[handover]\norder = [\"uav1\", \"uav2\", \"uav3\"]\n");
    assert!(e.contains("handover.order: a team carries the payload from the pickup to the drop, with no handover"), "{e}");
    let e = with("[handover]\npoints = [[10.0, 15.0, 16.5]]\n");
    assert!(e.contains("handover.points: a team carries"), "{e}");
    let e = with("[handover]\nmode = \"mid-air\"\n");
    assert!(e.contains("handover.mode: a team carries"), "{e}");
    let rigid = file(TEAM).replace("attach = \"cable\"\n", "");
    let e = roles_of(&rigid).unwrap_err();
    assert!(
        e.contains("payload.attach: a team carries the payload on cables"),
        "{e}"
    );
}

#[test]
fn a_member_slot_outside_the_free_space_is_refused_with_the_member_and_the_place() {
    // 8 m cables leaning 60° out put uav1's slot 6.9 m east of the pickup, out of bounds.
    let e = error(&format!("{TEAM}cable_length_m = 8.0\ncone_deg = 60.0\n"));
    assert!(
        e.contains("task[0].uavs[") && e.contains("its slot above the pickup"),
        "{e}"
    );
}

#[test]
fn a_team_estimates_the_load_from_a_guess_and_every_wrong_combination_names_its_key() {
    use crate::mission::roles::TeamMass;
    let r = roles_of(&file(TEAM)).unwrap();
    assert_eq!(r.teams()[0].load_mass, TeamMass::Known);
    let r = roles_of(&file(&format!(
        "{TEAM}load_mass = \"estimated\"\ninitial_load_kg = 0.6\n"
    )))
    .unwrap();
    assert_eq!(
        r.teams()[0].load_mass,
        TeamMass::Estimated { initial_kg: 0.6 }
    );
    let e = error(&format!("{TEAM}load_mass = \"estimated\"\n"));
    assert!(
        e.contains("task[0].initial_load_kg: a team that estimates the load"),
        "{e}"
    );
    let e = error(&format!("{TEAM}initial_load_kg = 0.6\n"));
    assert!(
        e.contains("t:15:19: task[0].initial_load_kg: only a team that estimates the load"),
        "{e}"
    );
    let e = error(&format!(
        "{TEAM}load_mass = \"estimated\"\ninitial_load_kg = 0.0\n"
    ));
    assert!(e.contains("task[0].initial_load_kg: must be > 0"), "{e}");
    let e = error(&format!("{TEAM}load_mass = \"guessed\"\n"));
    assert!(e.contains("unknown variant `guessed`"), "{e}");
    // Each member's estimator is summed: one without any is refused, naming it.
    let text = format!(
        "{}load_mass = \"estimated\"\ninitial_load_kg = 0.6\n",
        file(TEAM)
    )
    .replacen(
        "[[uav]]\nhome = [2.0, 0.0, 0.5]\n",
        "[[uav]]\nhome = [2.0, 0.0, 0.5]\nestimator.kind = \"none\"\n",
        1,
    );
    let e = roles_of(&text).unwrap_err();
    assert!(
        e.contains(
            "task[0].load_mass: \"estimated\" sums the members' estimates, but \"uav2\" has none"
        ),
        "{e}"
    );
}
