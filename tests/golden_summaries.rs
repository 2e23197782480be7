//! Golden summaries: every bundled scenario, seeds 1–20, its JSON summary byte for byte.
//!
//! The guard of issue 29's redesign (one physical world, the mission as data): whatever moves
//! inside, a run's summary (`skyrelay run --json` without its `wall` section, which the plain
//! loop leaves empty) must stay what it was, or the change says which figure moved and why
//! and the golden files are written again.
//!
//! The golden files are `tests/golden/summaries/<scenario>.jsonl`, one line per seed:
//! `{"seed":S,"summary":{…}}` (or `"error"` for a mission that could not be planned). They
//! are compared as text, so a float that moves in its last bit fails. To write them again
//! after a change whose figures are meant to move:
//!
//! ```sh
//! SKYRELAY_BLESS_GOLDEN=1 cargo test --release --test golden_summaries
//! git diff --stat tests/golden/   # then say in the commit which figures moved, and why
//! ```
//!
//! The runs use the plain loop (`mission::run_plain`); the actor runtime gives the same
//! ticks (the per-tick digest tests in `actors/tests/actors.rs`), so the same summaries.

use std::fmt::Write as _;
use std::path::PathBuf;

use skyrelay::mission::run_plain;

/// The seeds every scenario is flown with.
const SEEDS: std::ops::RangeInclusive<u64> = 1..=20;

fn golden_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden/summaries")
        .join(format!("{name}.jsonl"))
}

/// One line of the golden file: the seed and what `run_plain` gave.
fn golden_line(name: &str, seed: u64) -> String {
    let path = format!("{}/scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let seed_text = seed.to_string();
    let scenario = skyrelay::scenario::load_with_overrides(&path, &[("seed", seed_text.as_str())])
        .unwrap_or_else(|e| panic!("{name}.toml loads with seed {seed}: {e}"));
    let value = match run_plain(&scenario) {
        Ok(summary) => {
            assert!(
                summary.wall == Default::default(),
                "{name} seed {seed}: the plain loop's summary carries wall-clock figures"
            );
            serde_json::json!({ "seed": seed, "summary": summary })
        }
        Err(e) => serde_json::json!({ "seed": seed, "error": e.to_string() }),
    };
    serde_json::to_string(&value).expect("a summary serialises")
}

/// The first place two JSON values differ, as `path: golden → now`.
fn first_difference(path: &str, golden: &serde_json::Value, now: &serde_json::Value) -> String {
    use serde_json::Value;
    match (golden, now) {
        (Value::Object(a), Value::Object(b)) => {
            for (key, va) in a {
                match b.get(key) {
                    Some(vb) if va != vb => {
                        return first_difference(&format!("{path}.{key}"), va, vb);
                    }
                    None => return format!("{path}.{key}: {va} → (absent)"),
                    _ => {}
                }
            }
            let added = b.keys().find(|k| !a.contains_key(*k));
            match added {
                Some(k) => format!("{path}.{k}: (absent) → {}", b[k]),
                None => format!("{path}: {golden} → {now}"),
            }
        }
        (Value::Array(a), Value::Array(b)) if a.len() == b.len() => a
            .iter()
            .zip(b)
            .enumerate()
            .find(|(_, (x, y))| x != y)
            .map(|(i, (x, y))| first_difference(&format!("{path}[{i}]"), x, y))
            .unwrap_or_else(|| format!("{path}: {golden} → {now}")),
        _ => format!("{path}: {golden} → {now}"),
    }
}

fn check_scenario(name: &str) {
    let now: String = SEEDS.map(|seed| golden_line(name, seed) + "\n").collect();
    let path = golden_path(name);
    if std::env::var_os("SKYRELAY_BLESS_GOLDEN").is_some() {
        std::fs::create_dir_all(path.parent().expect("a parent")).expect("golden dir");
        std::fs::write(&path, &now).expect("golden file written");
        println!("wrote {}", path.display());
        return;
    }
    let golden = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; write it with SKYRELAY_BLESS_GOLDEN=1 (see this file's header)",
            path.display()
        )
    });
    let mut report = String::new();
    let golden_lines: Vec<&str> = golden.lines().collect();
    let now_lines: Vec<&str> = now.lines().collect();
    if golden_lines.len() != now_lines.len() {
        let _ = writeln!(
            report,
            "{} lines in the golden file, {} now",
            golden_lines.len(),
            now_lines.len()
        );
    }
    for (g, n) in golden_lines.iter().zip(&now_lines) {
        if g != n {
            let gv: serde_json::Value = serde_json::from_str(g).expect("golden line is JSON");
            let nv: serde_json::Value = serde_json::from_str(n).expect("a line is JSON");
            let _ = writeln!(
                report,
                "seed {}: {}",
                gv["seed"],
                first_difference("", &gv, &nv)
            );
        }
    }
    assert!(
        report.is_empty(),
        "{name}: the summaries moved against {}:\n{report}",
        path.display()
    );
}

/// One test per bundled scenario, so the harness runs them side by side.
macro_rules! golden {
    ($($test:ident => $name:literal),* $(,)?) => {
        $( #[test] fn $test() { check_scenario($name); } )*

        /// Every scenario in `scenarios/` has its golden test above (a new scenario fails
        /// here until it is added to the list).
        #[test]
        fn every_bundled_scenario_has_a_golden_file() {
            let listed = [$($name),*];
            let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios");
            let mut bundled: Vec<String> = std::fs::read_dir(&dir)
                .expect("scenarios/")
                .filter_map(|e| {
                    let p = e.expect("entry").path();
                    (p.extension()? == "toml").then(|| p.file_stem()?.to_str().map(String::from))?
                })
                .collect();
            bundled.sort();
            let mut listed: Vec<String> = listed.iter().map(|s| s.to_string()).collect();
            listed.sort();
            assert_eq!(bundled, listed, "scenarios/*.toml and the golden list differ");
        }
    };
}

golden! {
    cable_relay => "cable-relay",
    rotortm_point_mass => "rotortm-point-mass",
    team_lift => "team-lift",
    delay_500ms => "delay-500ms",
    mid_air => "mid-air",
    mover_parks => "mover-parks",
    moving_obstacle => "moving-obstacle",
    moving_obstacle_in_time => "moving-obstacle-in-time",
    paper_delta3 => "paper-delta3",
    paper_test1 => "paper-test1",
    paper_test2 => "paper-test2",
    paper_test3 => "paper-test3",
    paper_test4 => "paper-test4",
    paper_test5 => "paper-test5",
    relay => "relay",
    relay_crossing => "relay-crossing",
    swap_4 => "swap-4",
    swap_6 => "swap-6",
    three_movers => "three-movers",
    three_uav => "three-uav",
}

#[test]
fn the_difference_report_names_the_first_moved_figure() {
    let a = serde_json::json!({"seed": 1, "summary": {"x": [1, 2.5], "y": "a"}});
    let b = serde_json::json!({"seed": 1, "summary": {"x": [1, 2.6], "y": "a"}});
    assert_eq!(first_difference("", &a, &b), ".summary.x[1]: 2.5 → 2.6");
    let c = serde_json::json!({"seed": 1, "summary": {"x": [1, 2.5], "y": "a", "z": 0}});
    assert_eq!(first_difference("", &a, &c), ".summary.z: (absent) → 0");
}
