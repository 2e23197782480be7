//! The output of `skyrelay plan`: each leg's row, the spread over passes, the table and the
//! JSON.

use std::io::{self, Write};

use serde::Serialize;
use skyrelay::plan::PlannerKind;

use super::Table;

/// One leg of one planning pass (`skyrelay plan`).
#[derive(Debug, Clone, Serialize)]
pub struct PlanLegRow {
    /// UAV name.
    pub uav: String,
    /// Leg index (0 home → pickup, 1 pickup → drop, 2 drop → home).
    pub leg: usize,
    /// Start point's name.
    pub from: String,
    /// Goal point's name.
    pub to: String,
    /// Start, ENU [m].
    pub from_enu: [f64; 3],
    /// Goal, ENU [m].
    pub to_enu: [f64; 3],
    /// A path was found.
    pub ok: bool,
    /// The planner's error, if not.
    pub error: Option<String>,
    /// Planner iterations.
    pub iterations: Option<usize>,
    /// Tree nodes.
    pub nodes: Option<usize>,
    /// Planning wall time [ms].
    pub time_ms: f64,
    /// Path length [m].
    pub length_m: Option<f64>,
    /// Duration of the leg's trajectory [s] (needs every leg of the UAV to be planned).
    pub duration_s: Option<f64>,
}

/// Every leg of one planning pass.
#[derive(Debug, Clone, Serialize)]
pub struct PlanPass {
    /// Seed of this pass.
    pub seed: u64,
    /// One row per leg, canonical order.
    pub legs: Vec<PlanLegRow>,
    /// Planning wall time of all legs [ms].
    pub total_ms: f64,
}

/// Median, min, max.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    /// Median (mean of the two middle values for an even count).
    pub median: f64,
    /// Smallest.
    pub min: f64,
    /// Largest.
    pub max: f64,
}

impl Spread {
    /// The spread of `values` (`None` if empty).
    pub fn of(mut values: Vec<f64>) -> Option<Spread> {
        if values.is_empty() {
            return None;
        }
        values.sort_by(f64::total_cmp);
        let n = values.len();
        let median = if n % 2 == 1 {
            values[n / 2]
        } else {
            0.5 * (values[n / 2 - 1] + values[n / 2])
        };
        Some(Spread {
            median,
            min: values[0],
            max: values[n - 1],
        })
    }

    fn show(s: Option<Spread>, digits: usize) -> String {
        s.map_or_else(
            || "-".to_owned(),
            |s| {
                format!(
                    "{:.d$} [{:.d$}, {:.d$}]",
                    s.median,
                    s.min,
                    s.max,
                    d = digits
                )
            },
        )
    }
}

fn leg_spread(
    passes: &[PlanPass],
    i: usize,
    f: impl Fn(&PlanLegRow) -> Option<f64>,
) -> Option<Spread> {
    Spread::of(
        passes
            .iter()
            .filter_map(|p| p.legs.get(i))
            .filter_map(f)
            .collect(),
    )
}

/// The leg table of `skyrelay plan` (with `--repeat`: median [min, max] over the passes).
pub fn print_plan(out: &mut dyn Write, kind: PlannerKind, passes: &[PlanPass]) -> io::Result<()> {
    let Some(first) = passes.first() else {
        return Ok(());
    };
    let repeat = passes.len() > 1;
    if repeat {
        writeln!(
            out,
            "{} passes (seeds {}..{}): median [min, max]",
            passes.len(),
            first.seed,
            first.seed + passes.len() as u64 - 1
        )?;
    }
    let mut t = Table::new([
        "uav",
        "leg",
        "planner",
        "ok",
        "iterations",
        "time [ms]",
        "nodes",
        "path length [m]",
        "duration [s]",
    ]);
    for (i, leg) in first.legs.iter().enumerate() {
        let ok = passes
            .iter()
            .filter(|p| p.legs.get(i).is_some_and(|l| l.ok))
            .count();
        t.row([
            leg.uav.clone(),
            format!("{} → {}", leg.from, leg.to),
            kind.name().to_owned(),
            if repeat {
                format!("{ok}/{}", passes.len())
            } else if leg.ok {
                "yes".into()
            } else {
                "NO".into()
            },
            Spread::show(leg_spread(passes, i, |l| l.iterations.map(|v| v as f64)), 0),
            Spread::show(leg_spread(passes, i, |l| Some(l.time_ms)), 3),
            Spread::show(leg_spread(passes, i, |l| l.nodes.map(|v| v as f64)), 0),
            Spread::show(leg_spread(passes, i, |l| l.length_m), 2),
            Spread::show(leg_spread(passes, i, |l| l.duration_s), 2),
        ]);
    }
    t.write(out)?;
    writeln!(
        out,
        "total [ms]: {}",
        Spread::show(Spread::of(passes.iter().map(|p| p.total_ms).collect()), 3)
    )?;
    for p in passes {
        for l in p.legs.iter().filter(|l| !l.ok) {
            writeln!(
                out,
                "seed {}: {} leg {} ({} → {}): {}",
                p.seed,
                l.uav,
                l.leg,
                l.from,
                l.to,
                l.error.as_deref().unwrap_or("?")
            )?;
        }
    }
    Ok(())
}

/// The JSON of `skyrelay plan --json`: issue 3's fields for one pass; with `--repeat` the
/// same shape from the first pass plus `repeat`, per-leg `*_spread` and `passes`.
pub fn plan_json(
    scenario: &str,
    seed: u64,
    kind: PlannerKind,
    passes: &[PlanPass],
) -> serde_json::Value {
    let Some(first) = passes.first() else {
        return serde_json::Value::Null;
    };
    let mut legs = Vec::with_capacity(first.legs.len());
    for (i, leg) in first.legs.iter().enumerate() {
        let mut v = serde_json::to_value(leg).unwrap_or(serde_json::Value::Null);
        if passes.len() > 1
            && let Some(obj) = v.as_object_mut()
        {
            let spread = |f: &dyn Fn(&PlanLegRow) -> Option<f64>| {
                serde_json::to_value(leg_spread(passes, i, f)).unwrap_or_default()
            };
            obj.insert("time_ms_spread".into(), spread(&|l| Some(l.time_ms)));
            obj.insert("length_m_spread".into(), spread(&|l| l.length_m));
            obj.insert(
                "iterations_spread".into(),
                spread(&|l| l.iterations.map(|x| x as f64)),
            );
            obj.insert(
                "nodes_spread".into(),
                spread(&|l| l.nodes.map(|x| x as f64)),
            );
            obj.insert(
                "ok_count".into(),
                passes
                    .iter()
                    .filter(|p| p.legs.get(i).is_some_and(|l| l.ok))
                    .count()
                    .into(),
            );
        }
        legs.push(v);
    }
    let mut root = serde_json::json!({
        "scenario": scenario,
        "seed": seed,
        "planner": kind.name(),
        "legs": legs,
        "total_ms": first.total_ms,
    });
    if passes.len() > 1
        && let Some(obj) = root.as_object_mut()
    {
        obj.insert("repeat".into(), passes.len().into());
        obj.insert(
            "total_ms_spread".into(),
            serde_json::to_value(Spread::of(passes.iter().map(|p| p.total_ms).collect()))
                .unwrap_or_default(),
        );
        obj.insert(
            "passes".into(),
            serde_json::to_value(passes).unwrap_or_default(),
        );
    }
    root
}
