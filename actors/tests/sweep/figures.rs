//! The table's optional columns on real sweeps of the bundled scenarios: a team's figures
//! (`team-lift.toml`) and a slung load's (`cable-relay.toml`), each moved by its cause.

use serde_json::Value;

use super::{code, relay, short, skyrelay, stderr, stdout, sweep_ok, temp};

#[test]
fn a_team_sweeps_table_has_the_teams_figures_and_a_members_thrust_loss_moves_them() {
    let out = temp("team-thrust-loss.jsonl");
    let scenario = relay().replace("relay.toml", "team-lift.toml");
    // uav2 loses 40 % of its thrust from 70 s (the load in the air), or never (1000 s).
    let fault = r#"faults=[{ kind = "thrust-loss", uav = "uav2", fraction = 0.4, at_s = 70 }]"#;
    let mut args: Vec<&str> = "--runs 6 --vary faults.0.at_s=70,1000".split(' ').collect();
    args.extend(["--set", fault]);
    sweep_ok(&scenario, &out, &args);
    let o = skyrelay(&["sweep-report", &out.display().to_string(), "--json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let table: Value = serde_json::from_slice(&o.stdout).expect("JSON table");
    let bins = table["by_key"][0]["bins"].as_array().expect("bins");
    let (hit, spared) = (&bins[0], &bins[1]);
    assert!(hit["runs"].as_u64() > Some(0) && spared["runs"].as_u64() > Some(0));
    let p = |g: &Value, figure: &str, at: &str| g[figure][at].as_f64().expect(figure);
    // Hit: uav2 at its limit, the load beyond its path's 0.2 m margin: the team gives its carry
    // up and lands it (uav2 19.8 s at its limit on seed 1); spared: neither, and they deliver.
    assert!(p(hit, "team_saturated_s", "p50") > 5.0, "{hit}");
    assert!(p(hit, "team_max_load_error_m", "p50") > 0.2, "{hit}");
    assert_eq!(p(spared, "team_saturated_s", "p99"), 0.0, "{spared}");
    assert!(p(spared, "team_max_load_error_m", "p99") < 0.1, "{spared}");
    let rates = (&hit["completion_rate"], &spared["completion_rate"]);
    assert_eq!(rates, (&0.0.into(), &1.0.into()), "{table}");
    let gave_up = table["by_cause"]
        .as_array()
        .and_then(|c| c.iter().find(|g| g["label"] == "team-short-of-share"));
    assert_eq!(gave_up.map(|g| &g["runs"]), Some(&hit["runs"]), "{table}");
    let closest = table["overall"]["team_min_member_distance_m"].as_f64();
    assert!(closest.is_some_and(|c| c > 0.6 && c < 0.75), "{table}");
    let text = stdout(&skyrelay(&["sweep-report", &out.display().to_string()]));
    assert!(
        text.contains("at thrust limit p50 / p90 / p99 [s]"),
        "{text}"
    );
    assert!(text.contains("closest members"), "{text}");
    // A sweep without a team keeps its table as it was.
    let plain = temp("no-team.jsonl");
    sweep_ok(&short(), &plain, &["--runs", "2"]);
    let text = stdout(&skyrelay(&["sweep-report", &plain.display().to_string()]));
    assert!(!text.contains("closest members"), "{text}");
}

#[test]
fn a_cable_sweeps_table_has_the_slung_loads_figures_and_faster_legs_swing_it_more() {
    let out = temp("cable-legs.jsonl");
    let scenario = relay().replace("relay.toml", "cable-relay.toml");
    // The same relay in 60 s (legs at the trajectory limits) or the file's 180 s.
    sweep_ok(
        &scenario,
        &out,
        &["--runs", "10", "--vary", "trajectory.total_time_s=60,180"],
    );
    let o = skyrelay(&["sweep-report", &out.display().to_string(), "--json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let table: Value = serde_json::from_slice(&o.stdout).expect("JSON table");
    let bins = table["by_key"][0]["bins"].as_array().expect("bins");
    let (fast, slow) = (&bins[0], &bins[1]);
    let runs = |g: &Value| g["runs"].as_u64().expect("runs");
    assert!(runs(fast) > 0 && runs(slow) > 0, "{table}");
    let p = |g: &Value, figure: &str, at: &str| g[figure][at].as_f64().expect(figure);
    // One swing figure per run, each from its two carrying legs (seed 1: 17.7° in 60 s,
    // 12.8° and 14.4° in 180 s).
    assert_eq!(fast["cable_max_swing_deg"]["n"].as_u64(), Some(runs(fast)));
    assert!(
        p(fast, "cable_max_swing_deg", "p50") > p(slow, "cable_max_swing_deg", "p99"),
        "{table}"
    );
    // The faster legs pull harder and less: the tension's range is wider.
    let n = |g: &Value, f: &str| g[f].as_f64().expect(f);
    assert!(n(fast, "cable_max_tension_n") > n(slow, "cable_max_tension_n"));
    assert!(n(fast, "cable_min_tension_n") < n(slow, "cable_min_tension_n"));
    // The load's weight, 0.981 N, lies inside both.
    for g in [fast, slow] {
        assert!(n(g, "cable_min_tension_n") < 0.981 && n(g, "cable_max_tension_n") > 0.981);
        assert_eq!(p(g, "cable_slack_episodes", "p99"), 0.0, "{g}");
        assert_eq!(g["cable_legs_still_swinging"], 0, "{g}");
    }
    let text = stdout(&skyrelay(&["sweep-report", &out.display().to_string()]));
    assert!(text.contains("swing max p50 / p90 / p99 [deg]"), "{text}");
    assert!(text.contains("tension min – max [N]"), "{text}");
    // A rigid grip's sweep keeps its table as it was.
    let plain = temp("no-cable.jsonl");
    sweep_ok(&short(), &plain, &["--runs", "2"]);
    let text = stdout(&skyrelay(&["sweep-report", &plain.display().to_string()]));
    assert!(!text.contains("swing max"), "{text}");
}
