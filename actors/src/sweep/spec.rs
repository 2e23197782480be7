//! What a sweep varies (`--vary KEY=SPEC`) and which slice of it runs here (`--shard I/K`).
//!
//! A SPEC is one of
//! * `lo..hi`: a range, each run draws a value uniformly between `lo` and `hi`;
//! * `a,b,c`: a list, each run draws one of the values, each equally likely (TOML literals or
//!   bare strings, as `--set` reads them: `rrt,rrt-connect`, `[1, 1, 0.5],[2, 1, 0.5]`);
//! * `lo..hi/steps`: a grid of `steps + 1` evenly spaced values from `lo` to `hi`, both
//!   included; the runs go through the grid in order of their index (with several grid keys,
//!   through every combination, the last key changing fastest), so every grid point gets
//!   the same number of runs (± 1).

use std::fmt;

use thiserror::Error;

/// The most grid points one key may have (a grid is walked in full, cell by cell).
pub const MAX_GRID_STEPS: u32 = 10_000;

/// A bad `--vary` or `--shard`: the flag, what was given, the problem.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{flag} {given}: {problem}")]
pub struct SpecError {
    /// `--vary` or `--shard`.
    pub flag: &'static str,
    /// The text given.
    pub given: String,
    /// What is wrong with it.
    pub problem: String,
}

impl SpecError {
    fn vary(given: &str, problem: impl Into<String>) -> SpecError {
        SpecError {
            flag: "--vary",
            given: given.to_owned(),
            problem: problem.into(),
        }
    }
}

/// The values one key takes.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// `lo..hi`: uniform between the two (in the key's unit).
    Range {
        /// Lower end.
        lo: f64,
        /// Upper end, above `lo`.
        hi: f64,
    },
    /// `a,b,c`: one of these `--set` values, each equally likely.
    List(Vec<String>),
    /// `lo..hi/steps`: `steps + 1` evenly spaced values, walked in run order.
    Grid {
        /// First value.
        lo: f64,
        /// Last value, above `lo`.
        hi: f64,
        /// Intervals between `lo` and `hi` (≥ 1).
        steps: u32,
        /// `lo` and `hi` are integers and `steps` divides their difference: the values are
        /// written as integers (for integer keys such as `planner.max_iterations`).
        integer: bool,
    },
}

/// One `--vary KEY=SPEC`.
#[derive(Debug, Clone, PartialEq)]
pub struct Vary {
    /// The dotted scenario key, as `--set` takes it.
    pub key: String,
    /// Its values.
    pub values: Values,
    /// The SPEC as given (after trimming), for the results' header and the messages.
    pub spec: String,
}

impl fmt::Display for Vary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}={}", self.key, self.spec)
    }
}

impl Vary {
    /// Parses `KEY=SPEC`.
    pub fn parse(given: &str) -> Result<Vary, SpecError> {
        let Some((key, spec)) = given.split_once('=') else {
            return Err(SpecError::vary(
                given,
                "expected KEY=SPEC, as in comms.latency_s=0..0.5 (range), \
                 estimator.kind=momentum,ekf (list) or comms.loss=0..0.1/4 (grid)",
            ));
        };
        let (key, spec) = (key.trim(), spec.trim());
        if key.is_empty() {
            return Err(SpecError::vary(given, "the key is empty"));
        }
        if key == "seed" {
            return Err(SpecError::vary(
                given,
                "every run has a seed of its own already (drawn from the scenario's seed and \
                 the run index); vary another key",
            ));
        }
        if spec.is_empty() {
            return Err(SpecError::vary(given, "the SPEC is empty"));
        }
        let values = match split_range(spec) {
            Some((lo, rest)) => parse_range(given, lo, rest)?,
            None => Values::List(parse_list(given, spec)?),
        };
        Ok(Vary {
            key: key.to_owned(),
            values,
            spec: spec.to_owned(),
        })
    }

    /// The values the validation tries before a sweep starts: a range's ends, every list
    /// value, a grid's points (at most 64 of them, the ends included).
    pub fn probe_values(&self) -> Vec<String> {
        match &self.values {
            Values::Range { lo, hi } => vec![float_text(*lo), float_text(*hi)],
            Values::List(items) => items.clone(),
            Values::Grid { steps, .. } => {
                let n = u64::from(*steps) + 1;
                let take = n.min(64);
                let mut idx: Vec<u64> =
                    (0..take).map(|i| i * (n - 1) / (take - 1).max(1)).collect();
                idx.dedup();
                idx.into_iter().map(|i| self.grid_value(i)).collect()
            }
        }
    }

    /// Number of grid points (1 for a key that is not a grid).
    pub fn grid_points(&self) -> u64 {
        match &self.values {
            Values::Grid { steps, .. } => u64::from(*steps) + 1,
            _ => 1,
        }
    }

    /// The `i`-th grid point as a `--set` value (`i` ≤ steps); the ends are exact, the points
    /// between rounded to 12 significant digits so that `0..0.6/3` gives 0.2, not
    /// 0.19999999999999998.
    pub fn grid_value(&self, i: u64) -> String {
        let Values::Grid {
            lo,
            hi,
            steps,
            integer,
        } = &self.values
        else {
            return String::new();
        };
        let steps = u64::from(*steps);
        let v = if i == 0 {
            *lo
        } else if i >= steps {
            *hi
        } else {
            let raw = lo + (hi - lo) * (i as f64 / steps as f64);
            format!("{raw:.11e}").parse::<f64>().unwrap_or(raw)
        };
        if *integer {
            format!("{}", v.round() as i64)
        } else {
            float_text(v)
        }
    }
}

/// A float as a `--set` value that reads back as the same TOML float (`3.0`, `1e-7`,
/// `0.30000000000000004`): Rust's shortest round-trip form, which never drops the `.0`.
pub fn float_text(v: f64) -> String {
    format!("{v:?}")
}

/// Splits `lo..hi[/steps]` at its `..`, if the SPEC is a range (not inside quotes or brackets).
fn split_range(spec: &str) -> Option<(&str, &str)> {
    if spec.starts_with(['"', '\'', '[', '{']) {
        return None;
    }
    spec.split_once("..")
}

fn number(given: &str, what: &str, text: &str) -> Result<f64, SpecError> {
    let text = text.trim();
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(SpecError::vary(
            given,
            format!("the range's {what} `{text}` is not a finite number"),
        )),
    }
}

fn parse_range(given: &str, lo_text: &str, rest: &str) -> Result<Values, SpecError> {
    let (hi_text, steps_text) = match rest.split_once('/') {
        Some((h, s)) => (h, Some(s.trim())),
        None => (rest, None),
    };
    let lo = number(given, "lower end", lo_text)?;
    let hi = number(given, "upper end", hi_text)?;
    if hi == lo {
        return Err(SpecError::vary(
            given,
            format!("the range {lo_text}..{hi_text} is empty; a fixed value is --set KEY=VALUE"),
        ));
    }
    if hi < lo {
        return Err(SpecError::vary(
            given,
            format!(
                "the upper end {} is below the lower end {}; write lo..hi",
                hi_text.trim(),
                lo_text.trim()
            ),
        ));
    }
    let Some(steps_text) = steps_text else {
        return Ok(Values::Range { lo, hi });
    };
    let steps: u32 = steps_text.parse().map_err(|_| {
        SpecError::vary(
            given,
            format!("the grid's steps `{steps_text}` is not a whole number (lo..hi/steps)"),
        )
    })?;
    if steps == 0 {
        return Err(SpecError::vary(
            given,
            "a grid needs at least 1 step (lo..hi/1 is the two ends)",
        ));
    }
    if steps > MAX_GRID_STEPS {
        return Err(SpecError::vary(
            given,
            format!("{steps} grid steps; at most {MAX_GRID_STEPS}"),
        ));
    }
    let integer = match (lo_text.trim().parse::<i64>(), hi_text.trim().parse::<i64>()) {
        (Ok(l), Ok(h)) => (h - l) % i64::from(steps) == 0,
        _ => false,
    };
    Ok(Values::Grid {
        lo,
        hi,
        steps,
        integer,
    })
}

/// Splits a list at the commas outside brackets, braces and quotes.
fn parse_list(given: &str, spec: &str) -> Result<Vec<String>, SpecError> {
    let mut items = Vec::new();
    let mut depth = 0i32;
    let mut quote: Option<char> = None;
    let mut current = String::new();
    for c in spec.chars() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(c),
            (None, '[' | '{') => depth += 1,
            (None, ']' | '}') => depth -= 1,
            (None, ',') if depth == 0 => {
                items.push(std::mem::take(&mut current));
                continue;
            }
            _ => {}
        }
        current.push(c);
    }
    items.push(current);
    let items: Vec<String> = items.into_iter().map(|s| s.trim().to_owned()).collect();
    if items.iter().any(String::is_empty) {
        return Err(SpecError::vary(given, "the list has an empty value"));
    }
    if items.len() == 1 {
        return Err(SpecError::vary(
            given,
            "one value is not a sweep: give a list a,b, a range lo..hi or a grid lo..hi/steps \
             (a fixed value is --set KEY=VALUE)",
        ));
    }
    for (i, item) in items.iter().enumerate() {
        if items[..i].contains(item) {
            return Err(SpecError::vary(
                given,
                format!("the list has `{item}` twice"),
            ));
        }
    }
    Ok(items)
}

/// `--shard I/K`: the `I`-th of `K` disjoint slices, **0-based** (`0/3`, `1/3`, `2/3`), as a
/// Kubernetes Indexed Job's `JOB_COMPLETION_INDEX` and a Slurm `--array=0-2` number them. Run
/// `i` belongs to shard `i mod K`, so the slices do not depend on `--runs`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    /// This slice, 0 ≤ index < count.
    pub index: u64,
    /// Number of slices, ≥ 1.
    pub count: u64,
}

impl Default for Shard {
    fn default() -> Shard {
        Shard { index: 0, count: 1 }
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Shard {
    /// Parses `I/K`.
    pub fn parse(given: &str) -> Result<Shard, SpecError> {
        let err = |problem: String| SpecError {
            flag: "--shard",
            given: given.to_owned(),
            problem,
        };
        let Some((i, k)) = given.split_once('/') else {
            return Err(err(
                "expected I/K, the 0-based slice I of K (0/3, 1/3, 2/3)".to_owned(),
            ));
        };
        let index: u64 = i
            .trim()
            .parse()
            .map_err(|_| err(format!("`{}` is not a whole number", i.trim())))?;
        let count: u64 = k
            .trim()
            .parse()
            .map_err(|_| err(format!("`{}` is not a whole number", k.trim())))?;
        if count == 0 {
            return Err(err("there must be at least 1 shard".to_owned()));
        }
        if index >= count {
            return Err(err(format!(
                "shard index {index} is out of range: shards are numbered from 0 to {} \
                 (0-based)",
                count - 1
            )));
        }
        Ok(Shard { index, count })
    }

    /// Whether run `run` belongs to this slice.
    pub fn holds(&self, run: u64) -> bool {
        run % self.count == self.index
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn values(s: &str) -> Values {
        Vary::parse(s).expect("parses").values
    }

    fn problem(s: &str) -> String {
        Vary::parse(s).expect_err("refused").to_string()
    }

    #[test]
    fn a_range_a_list_and_a_grid_parse() {
        assert_eq!(
            values("comms.latency_s=0.1..0.5"),
            Values::Range { lo: 0.1, hi: 0.5 }
        );
        assert_eq!(
            values("planner.kind = rrt, rrt-connect"),
            Values::List(vec!["rrt".into(), "rrt-connect".into()])
        );
        assert_eq!(
            values("comms.loss=0..0.1/4"),
            Values::Grid {
                lo: 0.0,
                hi: 0.1,
                steps: 4,
                integer: false
            }
        );
        assert_eq!(
            values("planner.max_iterations=100..500/4"),
            Values::Grid {
                lo: 100.0,
                hi: 500.0,
                steps: 4,
                integer: true
            }
        );
        assert_eq!(values("x=-1..1"), Values::Range { lo: -1.0, hi: 1.0 });
        assert_eq!(values("x=1e-3..2e-3"), Values::Range { lo: 1e-3, hi: 2e-3 });
        let v = Vary::parse("comms.link.0.latency_s=0..1").expect("parses");
        assert_eq!(v.key, "comms.link.0.latency_s");
        assert_eq!(v.to_string(), "comms.link.0.latency_s=0..1");
    }

    #[test]
    fn list_values_keep_their_brackets_and_quotes() {
        assert_eq!(
            values("uav.0.home=[1, 1, 0.5],[2, 1, 0.5]"),
            Values::List(vec!["[1, 1, 0.5]".into(), "[2, 1, 0.5]".into()])
        );
        assert_eq!(
            values("name=\"a,b\",c"),
            Values::List(vec!["\"a,b\"".into(), "c".into()])
        );
        // A quoted text with two dots is a list value, not a range.
        assert_eq!(
            values("name=\"a..b\",c"),
            Values::List(vec!["\"a..b\"".into(), "c".into()])
        );
    }

    #[test]
    fn bad_specs_name_the_flag_and_the_problem() {
        assert!(
            problem("comms.latency_s").starts_with("--vary comms.latency_s: expected KEY=SPEC")
        );
        assert!(problem("=0..1").contains("the key is empty"));
        assert!(problem("x=").contains("the SPEC is empty"));
        assert!(
            problem("x=0.5..0.5").contains("is empty"),
            "{}",
            problem("x=0.5..0.5")
        );
        assert!(
            problem("x=0.5..0.1").contains("the upper end 0.1 is below the lower end 0.5"),
            "{}",
            problem("x=0.5..0.1")
        );
        assert!(problem("x=0..1/0").contains("at least 1 step"));
        assert!(problem("x=0..1/-2").contains("not a whole number"));
        assert!(problem("x=0..1/2.5").contains("not a whole number"));
        assert!(problem("x=0..1/20000").contains("at most 10000"));
        assert!(problem("x=a..1").contains("lower end `a` is not a finite number"));
        assert!(problem("x=0..inf").contains("not a finite number"));
        assert!(problem("x=3").contains("one value is not a sweep"));
        assert!(problem("x=1,,2").contains("empty value"));
        assert!(problem("x=1,2,1").contains("`1` twice"));
        assert!(problem("seed=1..5").contains("seed of its own"));
    }

    #[test]
    fn grid_points_include_both_ends_and_read_as_round_numbers() {
        let g = Vary::parse("comms.latency_s=0..0.6/3").expect("parses");
        let points: Vec<String> = (0..=3).map(|i| g.grid_value(i)).collect();
        assert_eq!(points, ["0.0", "0.2", "0.4", "0.6"]);
        assert_eq!(g.grid_points(), 4);
        let g = Vary::parse("planner.max_iterations=100..500/4").expect("parses");
        let points: Vec<String> = (0..=4).map(|i| g.grid_value(i)).collect();
        assert_eq!(points, ["100", "200", "300", "400", "500"]);
        // Integer ends that the steps do not divide give floats.
        let g = Vary::parse("x=0..1/3").expect("parses");
        assert_eq!(g.grid_value(1), "0.333333333333");
        assert_eq!(g.grid_value(3), "1.0");
    }

    #[test]
    fn the_validation_probes_the_ends_and_every_listed_value() {
        let r = Vary::parse("x=0.1..60.5").expect("parses");
        assert_eq!(r.probe_values(), ["0.1", "60.5"]);
        let l = Vary::parse("x=a,b,c").expect("parses");
        assert_eq!(l.probe_values(), ["a", "b", "c"]);
        let g = Vary::parse("x=0..1000/1000").expect("parses");
        let p = g.probe_values();
        assert_eq!(p.len(), 64);
        assert_eq!(p.first().map(String::as_str), Some("0"));
        assert_eq!(p.last().map(String::as_str), Some("1000"));
    }

    #[test]
    fn floats_read_back_as_toml_floats() {
        for v in [3.0, 0.1 + 0.2, 1e-7, 1e20, -0.5] {
            let text = float_text(v);
            let doc: toml::Table = format!("v = {text}").parse().expect("a TOML literal");
            assert_eq!(doc["v"].as_float(), Some(v), "{text}");
        }
    }

    #[test]
    fn shards_are_zero_based_and_disjoint() {
        assert_eq!(Shard::parse("0/3"), Ok(Shard { index: 0, count: 3 }));
        assert_eq!(Shard::parse(" 2 / 3 "), Ok(Shard { index: 2, count: 3 }));
        let e = Shard::parse("3/3").expect_err("out of range").to_string();
        assert_eq!(
            e,
            "--shard 3/3: shard index 3 is out of range: shards are numbered from 0 to 2 (0-based)"
        );
        assert!(Shard::parse("0/0").is_err());
        assert!(Shard::parse("1").is_err());
        assert!(Shard::parse("a/3").is_err());
        assert!(Shard::parse("-1/3").is_err());
        let shards: Vec<Shard> = (0..3).map(|i| Shard { index: i, count: 3 }).collect();
        for run in 0..30 {
            assert_eq!(shards.iter().filter(|s| s.holds(run)).count(), 1);
        }
    }
}
