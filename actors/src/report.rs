//! Tables for people and JSON for scripts: the output of `run` and `plan`.

use std::io::{self, Write};

use skyrelay::mission::{MissionSummary, OutcomeKind};

mod plan;
mod position_loops;
mod transit;

pub use plan::{PlanLegRow, PlanPass, Spread, plan_json, print_plan};

/// A plain text table: a header and rows, columns padded to their widest cell.
#[derive(Debug, Default)]
pub struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with these column names.
    pub fn new<S: Into<String>>(header: impl IntoIterator<Item = S>) -> Self {
        Self {
            header: header.into_iter().map(Into::into).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends a row (missing cells are empty).
    pub fn row<S: Into<String>>(&mut self, cells: impl IntoIterator<Item = S>) {
        self.rows.push(cells.into_iter().map(Into::into).collect());
    }

    /// Writes the table, two spaces between columns, a rule under the header.
    pub fn write(&self, out: &mut dyn Write) -> io::Result<()> {
        let ncols = self
            .header
            .len()
            .max(self.rows.iter().map(Vec::len).max().unwrap_or(0));
        let mut widths = vec![0usize; ncols];
        for line in std::iter::once(&self.header).chain(&self.rows) {
            for (w, cell) in widths.iter_mut().zip(line) {
                *w = (*w).max(cell.chars().count());
            }
        }
        let write_line = |out: &mut dyn Write, cells: &[String]| -> io::Result<()> {
            let mut line = String::new();
            for (i, w) in widths.iter().enumerate() {
                let cell = cells.get(i).map_or("", String::as_str);
                if i > 0 {
                    line.push_str("  ");
                }
                line.push_str(cell);
                line.extend(std::iter::repeat_n(' ', w - cell.chars().count()));
            }
            writeln!(out, "{}", line.trim_end())
        };
        write_line(out, &self.header)?;
        let rule: Vec<String> = widths.iter().map(|w| "-".repeat(*w)).collect();
        write_line(out, &rule)?;
        for r in &self.rows {
            write_line(out, r)?;
        }
        Ok(())
    }
}

/// `completed` or `failed`.
pub fn outcome_name(kind: OutcomeKind) -> &'static str {
    match kind {
        OutcomeKind::Completed => "completed",
        OutcomeKind::Failed => "failed",
    }
}

pub(crate) fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "-".to_owned(), |x| format!("{x:.digits$}"))
}

/// The outcome and the summary of one run.
pub fn print_summary(out: &mut dyn Write, s: &MissionSummary) -> io::Result<()> {
    writeln!(
        out,
        "outcome: {} at t = {:.2} s: {}",
        outcome_name(s.outcome),
        s.sim_time_s,
        s.reason
    )?;
    if let Some(w) = s.wall.run_s {
        let speed = if w > 0.0 {
            format!(" ({:.0}× real time)", s.sim_time_s / w)
        } else {
            String::new()
        };
        writeln!(
            out,
            "simulated {:.2} s in {:.3} s of wall time{speed}",
            s.sim_time_s, w
        )?;
    }
    writeln!(out)?;
    let mut t = Table::new([
        "uav",
        "rms err [m]",
        "max err [m]",
        "max z sag [m]",
        "pickup peak err [m]",
        "mass true [kg]",
        "mass est [kg]",
        "convergence [s]",
        "holds (gave way)",
        "replans",
        "final phase",
    ]);
    for u in &s.uavs {
        t.row([
            u.id.clone(),
            format!("{:.3}", u.rms_position_error_m),
            format!("{:.3}", u.max_position_error_m),
            format!("{:.3}", u.max_z_sag_m),
            opt(u.peak_error_after_pickup_m, 3),
            opt(u.mass_true_kg, 3),
            opt(u.mass_estimate_kg, 4),
            opt(u.mass_convergence_s, 2),
            format!("{} ({})", u.holds, u.gave_way),
            u.replans.to_string(),
            u.final_phase.clone(),
        ]);
    }
    t.write(out)?;
    position_loops::print(out, s)?;
    if !s.handovers.is_empty() {
        writeln!(out)?;
        let mut t = Table::new([
            "handover",
            "mode",
            "protocol",
            "grip err [m]",
            "put err [m]",
            "sync [s]",
            "shared hold [s]",
            "aborted",
            "inherited [kg]",
            "completed",
        ]);
        for h in &s.handovers {
            t.row([
                format!("{} → {}", h.from, h.to),
                h.mode.clone(),
                h.protocol.clone(),
                opt(h.grip_error_m, 3),
                opt(h.put_error_m, 3),
                opt(h.sync_time_s, 2),
                opt(h.shared_hold_s, 2),
                h.aborted_holds.to_string(),
                opt(h.inherited_mass_kg, 4),
                if h.completed { "yes" } else { "no" }.to_owned(),
            ]);
        }
        t.write(out)?;
    }
    // A team's cables are its own table below.
    if let Some(cable) = s
        .cable
        .as_ref()
        .filter(|c| s.team.is_none() || !c.legs.is_empty())
    {
        writeln!(out)?;
        let mut t = Table::new([
            format!("cable {:.2} m", cable.length_m),
            "leg".into(),
            "carried [s]".into(),
            "max swing [deg]".into(),
            "tension min [N]".into(),
            "tension max [N]".into(),
            "slack episodes".into(),
            "settling [s]".into(),
        ]);
        for l in &cable.legs {
            t.row([
                l.uav.clone(),
                l.leg.to_string(),
                format!("{:.2}", l.carried_s),
                format!("{:.2}", l.max_swing_deg),
                format!("{:.3}", l.min_tension_n),
                format!("{:.3}", l.max_tension_n),
                l.slack_episodes.to_string(),
                l.settling_s
                    .map_or_else(|| "swinging".to_owned(), |v| format!("{v:.2}")),
            ]);
        }
        t.write(out)?;
    }
    if let Some(team) = &s.team {
        writeln!(out)?;
        let mut t = Table::new([
            "team member".to_owned(),
            "tension min [N]".into(),
            "tension max [N]".into(),
            "at thrust limit [s]".into(),
        ]);
        for c in &team.cables {
            t.row([
                c.uav.clone(),
                opt(c.min_tension_n, 3),
                opt(c.max_tension_n, 3),
                format!("{:.2}", c.saturated_s),
            ]);
        }
        t.write(out)?;
        writeln!(
            out,
            "team:     load error RMS {:.3} m, max {:.3} m over {:.1} s in the air; closest members {} m (minimum {} m, {} steps below); {} allocation refusals",
            team.rms_load_error_m,
            team.max_load_error_m,
            team.airborne_s,
            opt(team.min_member_distance_m, 3),
            team.min_separation_m,
            team.steps_below_separation,
            team.allocation_refusals
        )?;
        if let Some(a) = &team.allocation_steps {
            writeln!(
                out,
                "team:     cone allocation: {} steps by the closed form, {} by the dual, {} by clarabel",
                a.closed_form, a.dual, a.cone_program
            )?;
        }
        if let Some(w) = &s.wall.allocation_solves {
            writeln!(
                out,
                "team:     allocation wall time per split: median {:.2} µs, p99 {:.2} µs, slowest {:.1} µs over {} splits",
                w.median_us, w.p99_us, w.max_us, w.solves
            )?;
        }
        match team.load_mass {
            "estimated" => writeln!(
                out,
                "team:     load mass estimated: {} kg at the set-down, within 5 % {}",
                opt(team.flown_load_kg, 3),
                team.estimate_settled_s.map_or_else(
                    || "never for good".to_owned(),
                    |t| format!("{t:.2} s after the lift-off")
                )
            )?,
            _ => writeln!(
                out,
                "team:     load mass known: {} kg",
                opt(team.flown_load_kg, 3)
            )?,
        }
    }
    writeln!(out)?;
    transit::write_transits(s, out)?;
    let p = &s.payload;
    writeln!(
        out,
        "payload:  {}{}, {} at ENU [{:.2}, {:.2}, {:.2}] m",
        if p.delivered {
            "delivered"
        } else {
            "not delivered"
        },
        if p.dropped { ", DROPPED" } else { "" },
        p.state,
        p.final_position[0],
        p.final_position[1],
        p.final_position[2]
    )?;
    writeln!(
        out,
        "safety:   min separation {} m, {}",
        opt(s.safety.min_separation_m, 3),
        match s.safety.contacts.len() {
            0 => "no contacts".to_owned(),
            1 => "1 contact:".to_owned(),
            n => format!("{n} contacts:"),
        }
    )?;
    for c in &s.safety.contacts {
        writeln!(
            out,
            "          {} {} {} from {:.3} s to {:.3} s ({:.3} s), {:.1} cm deep at ENU [{:.2}, {:.2}, {:.2}]",
            c.body
                .map_or_else(|| c.uav.clone(), |b| format!("{}'s {b}", c.uav)),
            if c.kind == "uav" { "and" } else { "with" },
            if c.kind == "moving-obstacle" {
                format!("moving obstacle {}", c.with)
            } else {
                c.with.clone()
            },
            c.start_s,
            c.end_s,
            c.duration_s,
            c.max_depth_m * 100.0,
            c.at_enu[0],
            c.at_enu[1],
            c.at_enu[2]
        )?;
    }
    let pl = &s.planning;
    writeln!(
        out,
        "planning: {} legs, {} iterations, path length {:.1} m, {} ms total (max {} ms per leg)",
        pl.legs,
        pl.iterations,
        pl.path_length_m,
        opt(s.wall.planning_total_ms, 2),
        opt(s.wall.planning_max_ms, 2)
    )?;
    writeln!(
        out,
        "radio:    {} sent, {} delivered, {} lost, {} delayed, {} duplicated",
        s.radio.sent, s.radio.delivered, s.radio.lost, s.radio.delayed, s.radio.duplicated
    )?;
    if !s.faults.is_empty() {
        writeln!(out, "faults:   {} injected", s.faults.len())?;
        for f in &s.faults {
            let mut did = Vec::new();
            let dropped = if f.kind == "crash" {
                "unheard while down"
            } else {
                "dropped"
            };
            for (n, what) in [
                (f.dropped, dropped),
                (f.delayed, "delayed"),
                (f.duplicated, "duplicated"),
            ] {
                if let Some(n) = n.filter(|&n| n > 0) {
                    did.push(format!("{n} {what}"));
                }
            }
            let did = if did.is_empty() {
                String::new()
            } else {
                format!(" ({})", did.join(", "))
            };
            let acted = if f.acted { "" } else { " [never started]" };
            writeln!(out, "  faults[{}] {}{did}{acted}", f.index, f.what)?;
        }
    }
    Ok(())
}

fn per_uav(
    s: &MissionSummary,
    f: impl Fn(&skyrelay::mission::summary::UavSummary) -> String,
) -> String {
    s.uavs.iter().map(f).collect::<Vec<_>>().join(" / ")
}

/// One row per scenario (for `skyrelay run scenarios/paper-test*.toml`).
pub fn print_comparison(out: &mut dyn Write, summaries: &[MissionSummary]) -> io::Result<()> {
    let mut t = Table::new([
        "scenario",
        "seed",
        "outcome",
        "t [s]",
        "path [m]",
        "rms err [m]",
        "max z sag [m]",
        "mass est [kg]",
        "convergence [s]",
        "grip err [m]",
        "sync [s]",
        "contacts",
        "delivered",
        "wall [s]",
    ]);
    for s in summaries {
        t.row([
            s.scenario.clone(),
            s.seed.to_string(),
            outcome_name(s.outcome).to_owned(),
            format!("{:.1}", s.sim_time_s),
            format!("{:.1}", s.planning.path_length_m),
            per_uav(s, |u| format!("{:.3}", u.rms_position_error_m)),
            per_uav(s, |u| format!("{:.3}", u.max_z_sag_m)),
            per_uav(s, |u| opt(u.mass_estimate_kg, 3)),
            per_uav(s, |u| opt(u.mass_convergence_s, 2)),
            s.handovers
                .iter()
                .map(|h| opt(h.grip_error_m, 3))
                .collect::<Vec<_>>()
                .join(" / "),
            s.handovers
                .iter()
                .map(|h| opt(h.sync_time_s, 2))
                .collect::<Vec<_>>()
                .join(" / "),
            s.safety.contacts.len().to_string(),
            if s.payload.delivered { "yes" } else { "no" }.to_owned(),
            opt(s.wall.run_s, 2),
        ]);
    }
    t.write(out)?;
    for s in summaries
        .iter()
        .filter(|s| s.outcome == OutcomeKind::Failed)
    {
        writeln!(out, "{}: {}", s.scenario, s.reason)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_an_even_count_is_the_mean_of_the_middle_two() {
        let s = Spread::of(vec![4.0, 1.0, 3.0, 2.0]).expect("non-empty");
        assert_eq!(
            s,
            Spread {
                median: 2.5,
                min: 1.0,
                max: 4.0
            }
        );
        assert_eq!(Spread::of(vec![]), None);
    }

    #[test]
    fn table_columns_are_padded_to_the_widest_cell() {
        let mut t = Table::new(["a", "bb"]);
        t.row(["long", "x"]);
        let mut buf = Vec::new();
        t.write(&mut buf).expect("write");
        let text = String::from_utf8(buf).expect("utf8");
        assert_eq!(text, "a     bb\n----  --\nlong  x\n");
    }
}
