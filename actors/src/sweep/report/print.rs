//! The sweep's table as text (`sweep-report` without `--json`).

use std::io::{self, Write};

use super::table::{Group, SweepTable};
use crate::report::Table;
use crate::sweep::results::RunOutcome;

fn rate_text(g: &Group) -> String {
    match (g.completion_rate, g.completion_ci95) {
        (Some(r), Some([a, b])) => {
            format!("{:.1} % ({:.1}–{:.1})", 100.0 * r, 100.0 * a, 100.0 * b)
        }
        _ => "-".to_owned(),
    }
}

/// Which optional column sets a table shows.
#[derive(Clone, Copy)]
struct Columns {
    mpc: bool,
    team: bool,
    cable: bool,
}

fn group_row(t: &mut Table, label: String, g: &Group, c: Columns) {
    let Columns { mpc, team, cable } = c;
    let mut cells = vec![
        label,
        g.runs.to_string(),
        rate_text(g),
        g.payload_dropped.to_string(),
        g.with_contact.to_string(),
        g.grip_error_m.text(3),
        g.sync_time_s.text(2),
        g.mass_convergence_s.text(2),
    ];
    if mpc {
        cells.extend([
            g.commands_beyond_limits.to_string(),
            g.mpc_solves.to_string(),
            g.mpc_mean_iterations
                .map_or_else(|| "-".to_owned(), |m| format!("{m:.2}")),
            g.mpc_fallbacks.to_string(),
        ]);
    }
    if team {
        cells.extend([
            g.team_max_load_error_m.text(3),
            g.team_min_member_distance_m
                .map_or_else(|| "-".to_owned(), |m| format!("{m:.3}")),
            g.team_saturated_s.text(2),
            g.team_estimate_settled_s.text(2),
        ]);
    }
    if cable {
        let newtons = |n: Option<f64>| n.map_or_else(|| "-".to_owned(), |n| format!("{n:.3}"));
        cells.extend([
            g.cable_max_swing_deg.text(2),
            format!(
                "{} – {}",
                newtons(g.cable_min_tension_n),
                newtons(g.cable_max_tension_n)
            ),
            g.cable_slack_episodes.text(0),
            g.cable_settling_s.text(2),
            g.cable_legs_still_swinging.to_string(),
        ]);
    }
    t.row(cells);
}

/// Writes the table for people.
pub fn print(out: &mut dyn Write, t: &SweepTable) -> io::Result<()> {
    let shards = if t.shards == ["0/1"] {
        String::new()
    } else {
        format!(", shards {}", t.shards.join(" "))
    };
    writeln!(
        out,
        "sweep {}: {} of {} runs{shards}, scenario seed {}",
        t.scenario, t.runs, t.runs_total, t.seed
    )?;
    if !t.vary.is_empty() {
        writeln!(out, "vary: {}", t.vary.join("  "))?;
    }
    if !t.set.is_empty() {
        writeln!(out, "set:  {}", t.set.join("  "))?;
    }
    let outcomes: Vec<String> = RunOutcome::ALL
        .iter()
        .map(|o| format!("{} {}", t.overall.outcomes[o.name()], o.name()))
        .collect();
    writeln!(out, "outcomes: {}", outcomes.join(", "))?;
    writeln!(out)?;
    // The MPC's columns only when a run flew it (a PD sweep's table is what it was).
    let mpc = t.overall.mpc_solves > 0;
    // The team's columns only when a run had a team that hooked its load.
    let team = t.overall.team_saturated_s.n > 0;
    // The cable's columns only when a run hung a load on one UAV's cable in the air.
    let cable = t.overall.cable_max_swing_deg.n > 0;
    let columns = Columns { mpc, team, cable };
    let mut header = vec![
        "group",
        "runs",
        "completed [95 % CI]",
        "dropped",
        "contact",
        "grip err p50 / p90 / p99 [m]",
        "sync p50 / p90 / p99 [s]",
        "convergence p50 / p90 / p99 [s]",
    ];
    if mpc {
        header.extend(["beyond limits", "MPC solves", "mean iter", "fallbacks"]);
    }
    if team {
        header.extend([
            "load err max p50 / p90 / p99 [m]",
            "closest members [m]",
            "at thrust limit p50 / p90 / p99 [s]",
            "team estimate p50 / p90 / p99 [s]",
        ]);
    }
    if cable {
        header.extend([
            "swing max p50 / p90 / p99 [deg]",
            "tension min – max [N]",
            "slack p50 / p90 / p99",
            "swing settling p50 / p90 / p99 [s]",
            "still swinging",
        ]);
    }
    let mut table = Table::new(header);
    group_row(&mut table, "all".to_owned(), &t.overall, columns);
    for k in &t.by_key {
        for g in &k.bins {
            group_row(&mut table, format!("{} = {}", k.key, g.label), g, columns);
        }
    }
    for g in &t.by_cause {
        group_row(&mut table, format!("cause {}", g.label), g, columns);
    }
    for g in &t.by_fault_kinds {
        group_row(&mut table, format!("faults {}", g.label), g, columns);
    }
    table.write(out)?;
    if let Some(h) = &t.heat_map {
        writeln!(out)?;
        writeln!(
            out,
            "completion rate [%], {} (rows) × {} (columns):",
            h.y_key, h.x_key
        )?;
        let mut grid = Table::new(std::iter::once(String::new()).chain(h.x_bins.iter().cloned()));
        for (label, row) in h.y_bins.iter().zip(&h.cells) {
            grid.row(std::iter::once(label.clone()).chain(row.iter().map(
                |c| match c.completion_rate {
                    Some(r) => format!("{:.0} ({})", 100.0 * r, c.runs),
                    None => "-".to_owned(),
                },
            )));
        }
        grid.write(out)?;
    }
    writeln!(
        out,
        "\ncompleted: rate and 95 % Wilson interval over all runs of the group; grip error and \
         sync over its handovers, convergence over its UAVs (nearest-rank percentiles)"
    )?;
    if mpc {
        writeln!(
            out,
            "beyond limits: the MPC's commands with a clipped tilt set-point or a thrust over \
             the limit; MPC solves, iterations per solve and fallbacks (iteration cap or not \
             finite): all UAVs of the group's runs"
        )?;
    }
    if team {
        writeln!(
            out,
            "team: the load's largest distance from its path per run that flew it, the least \
             distance two members came while hooked over the group, the longest a member's \
             thrust was at its limit per run, the shared estimate's settling time per run \
             where it settled"
        )?;
    }
    if cable {
        writeln!(
            out,
            "cable: per run over its legs with the load in the air, the largest swing from the \
             vertical, the least and the greatest tension over the group, the taut-to-slack \
             switches summed, the longest swing settling among the legs that settled, and the \
             legs still swinging at their set-down (all runs of the group)"
        )?;
    }
    Ok(())
}
