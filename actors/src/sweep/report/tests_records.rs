//! The compact runs and their groups (`records.rs`), on hand-written result lines.

use super::*;

/// A completed run's line with `handovers` and `uavs` (each a JSON list's items) and `more`
/// (further fields of the summary, each `"key": value`, or nothing).
fn line_with(run: u64, handovers: &str, uavs: &str, more: &str) -> LineFigures {
    let more = if more.is_empty() {
        String::new()
    } else {
        format!(", {more}")
    };
    serde_json::from_str(&format!(
        r#"{{"run": {run}, "set": [], "outcome": "completed", "cause": "delivered",
            "summary": {{"faults": [], "payload": {{"dropped": false}},
            "safety": {{"contacts": []}}, "handovers": [{handovers}], "uavs": [{uavs}]{more}}}}}"#
    ))
    .expect("a line")
}

fn line(run: u64, uavs: &str) -> LineFigures {
    line_with(run, "", uavs, "")
}

#[test]
fn a_group_sums_the_mpc_counters_of_its_runs_and_a_pd_run_adds_none() {
    let mpc = |beyond: u64, solves: u64, iterations: u64, fallbacks: u64| {
        format!(
            r#"{{"mass_convergence_s": null, "control": {{"beyond_limits": {beyond},
                "loop_figures": {{"solves": {solves}, "iterations": {iterations},
                "fallbacks": {fallbacks}}}}}}}"#
        )
    };
    let mut records = Records::default();
    let two = format!("{}, {}", mpc(2, 10, 30, 1), mpc(0, 30, 50, 4));
    records.add(line(0, &two), 0, &[]).expect("added");
    records
        .add(line(1, r#"{"mass_convergence_s": 1.5}"#), 0, &[])
        .expect("added");
    let g = records.group("all".to_owned(), records.list.iter());
    assert_eq!(g.runs, 2);
    assert_eq!(
        (g.commands_beyond_limits, g.mpc_solves, g.mpc_fallbacks),
        (2, 40, 5)
    );
    assert_eq!(g.mpc_mean_iterations, Some(2.0));
    let pd = records.group("pd".to_owned(), records.list[1..].iter());
    assert_eq!((pd.mpc_solves, pd.mpc_mean_iterations), (0, None));
}

/// A run line with a team's figures (`team` the summary's `team` object's JSON).
fn team_line(run: u64, team: &str) -> LineFigures {
    line_with(
        run,
        r#"{"grip_error_m": 0.5, "sync_time_s": null}"#,
        r#"{"mass_convergence_s": 2.0}"#,
        &format!(r#""team": {team}"#),
    )
}

#[test]
fn a_group_keeps_each_team_figure_of_its_runs_and_a_run_without_one_adds_none() {
    let team = |flew: f64, error: f64, closest: &str, saturated: [f64; 2], settled: &str| {
        format!(
            r#"{{"airborne_s": {flew}, "max_load_error_m": {error},
                "min_member_distance_m": {closest}, "estimate_settled_s": {settled},
                "cables": [{{"saturated_s": {}}}, {{"saturated_s": {}}}]}}"#,
            saturated[0], saturated[1]
        )
    };
    let mut records = Records::default();
    records
        .add(
            team_line(0, &team(70.0, 0.07, "0.706", [0.0, 33.7], "1.35")),
            0,
            &[],
        )
        .expect("added");
    // Never lifted (no load error), never settled: those two are not samples.
    records
        .add(
            team_line(1, &team(0.0, 0.0, "0.65", [2.5, 1.0], "null")),
            0,
            &[],
        )
        .expect("added");
    records
        .add(line(2, r#"{"mass_convergence_s": 1.5}"#), 0, &[])
        .expect("added");
    let g = records.group("all".to_owned(), records.list.iter());
    assert_eq!(g.runs, 3);
    assert_eq!(
        (g.team_max_load_error_m.n, g.team_max_load_error_m.p50),
        (1, Some(0.07))
    );
    assert_eq!(g.team_min_member_distance_m, Some(0.65));
    // Per run, the longest any member was at its limit.
    assert_eq!(
        (
            g.team_saturated_s.n,
            g.team_saturated_s.p50,
            g.team_saturated_s.p99
        ),
        (2, Some(2.5), Some(33.7))
    );
    assert_eq!(
        (g.team_estimate_settled_s.n, g.team_estimate_settled_s.p50),
        (1, Some(1.35))
    );
    // The team's samples sit after the run's own: those are unchanged.
    assert_eq!(g.grip_error_m.n, 2);
    assert_eq!(g.mass_convergence_s.n, 3);
    assert_eq!(g.mass_convergence_s.p99, Some(2.0));
    let plain = records.group("plain".to_owned(), records.list[2..].iter());
    assert_eq!(plain.team_saturated_s.n, 0);
    assert_eq!(plain.team_min_member_distance_m, None);
}

#[test]
fn a_group_keeps_each_cable_figure_of_its_runs_over_the_legs_that_flew_the_load() {
    let leg = |carried: f64, swing: f64, tension: [f64; 2], slack: u32, settling: &str| {
        format!(
            r#"{{"carried_s": {carried}, "max_swing_deg": {swing},
                "min_tension_n": {}, "max_tension_n": {}, "slack_episodes": {slack},
                "settling_s": {settling}}}"#,
            tension[0], tension[1]
        )
    };
    let cable_line = |run: u64, legs: &[String]| -> LineFigures {
        let cable = format!(
            r#""cable": {{"length_m": 1.0, "legs": [{}]}}"#,
            legs.join(", ")
        );
        line_with(run, "", r#"{"mass_convergence_s": 2.0}"#, &cable)
    };
    let mut records = Records::default();
    // Two legs: the largest swing and tension, the least tension, the slack summed, the
    // longer settling; a third leg that never flew the load counts for nothing.
    let first = [
        leg(30.0, 12.8, [0.82, 1.20], 1, "0.4"),
        leg(28.0, 14.4, [0.80, 1.19], 2, "0.78"),
        leg(0.0, 0.0, [0.0, 0.0], 0, "null"),
    ];
    records.add(cable_line(0, &first), 0, &[]).expect("added");
    // Still swinging at its set-down: no settling, one leg counted as swinging.
    let second = [leg(30.0, 40.0, [0.5, 3.0], 0, "null")];
    records.add(cable_line(1, &second), 0, &[]).expect("added");
    records
        .add(line(2, r#"{"mass_convergence_s": 1.5}"#), 0, &[])
        .expect("added");
    let g = records.group("all".to_owned(), records.list.iter());
    assert_eq!(
        (
            g.cable_max_swing_deg.n,
            g.cable_max_swing_deg.p50,
            g.cable_max_swing_deg.p99
        ),
        (2, Some(14.4), Some(40.0))
    );
    assert_eq!(
        (g.cable_min_tension_n, g.cable_max_tension_n),
        (Some(0.5), Some(3.0))
    );
    assert_eq!(
        (g.cable_slack_episodes.n, g.cable_slack_episodes.p99),
        (2, Some(3.0))
    );
    assert_eq!(
        (g.cable_settling_s.n, g.cable_settling_s.p50),
        (1, Some(0.78))
    );
    assert_eq!(g.cable_legs_still_swinging, 1);
    // The run's own samples are unchanged, and a rigid run adds no cable figure.
    assert_eq!(g.mass_convergence_s.n, 3);
    let rigid = records.group("rigid".to_owned(), records.list[2..].iter());
    assert_eq!(
        (rigid.cable_max_swing_deg.n, rigid.cable_min_tension_n),
        (0, None)
    );
    assert_eq!(rigid.team_saturated_s.n, 0);
}

#[test]
fn a_record_stays_small() {
    // The table holds one per run in memory (ARCHITECTURE.md, "Sweeps": memory).
    assert!(
        std::mem::size_of::<Record>() <= 48,
        "{}",
        std::mem::size_of::<Record>()
    );
}
