//! Issue 14: bad input never hangs, aborts or runs as nonsense.
//!
//! * The corpus `tests/bad-scenarios/NNN-what.toml`: each file says in its header what it
//!   is, the exit code `skyrelay` must give (`# expect: 2` bad input, `# expect: 1` a legal
//!   mission that cannot be planned or flown) and a substring of the message
//!   (`# message: …`). Exit 2 files must be refused by `skyrelay::scenario::load` with the message;
//!   exit 1 files must load and then fail (a planning error, or a failed outcome) with it.
//!   `actors/tests/cli.rs` checks the same files through the binary's exit codes. Every
//!   exit 2 message starts with `file:line:col: ` and names the file's own key, never a
//!   core field (`…_ned`); an optional `# at: LINE:COL` header pins where.
//! * A fuzz target: a proptest over mutated bundled scenarios (numbers replaced by extremes,
//!   arrays lengthened and shortened, keys dropped, keys set through the `--set` path)
//!   asserting that loading never panics and that whatever loads runs a short mission without
//!   panicking or printing NaN. CI runs a few cases; the longer run is
//!   `SKYRELAY_FUZZ_CASES=2000 cargo test --release --test bad_input fuzz`.

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use skyrelay::mission::{MissionError, OutcomeKind, run_plain};

fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad-scenarios")
}

/// One corpus file: its path, expected exit code, message substring and, if given, the
/// `line:col` the message must name.
struct Case {
    path: PathBuf,
    expect: i32,
    message: String,
    at: Option<String>,
}

fn corpus() -> Vec<Case> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(corpus_dir())
        .expect("tests/bad-scenarios exists")
        .map(|e| e.expect("dir entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    paths.sort();
    paths
        .into_iter()
        .map(|path| {
            let text = std::fs::read_to_string(&path).expect("read corpus file");
            let optional = |key: &str| {
                text.lines()
                    .find_map(|l| l.strip_prefix(&format!("# {key}: ")))
                    .map(str::to_owned)
            };
            let header = |key: &str| {
                optional(key).unwrap_or_else(|| panic!("{}: no `# {key}:` header", path.display()))
            };
            let expect = header("expect").parse().expect("expect is 1 or 2");
            let message = header("message");
            let at = optional("at");
            Case {
                path,
                expect,
                message,
                at,
            }
        })
        .collect()
}

#[test]
fn the_corpus_has_at_least_100_files_with_headers() {
    let cases = corpus();
    assert!(cases.len() >= 100, "{} files", cases.len());
    assert!(cases.iter().all(|c| c.expect == 1 || c.expect == 2));
    assert!(cases.iter().any(|c| c.expect == 1));
}

#[test]
fn every_bad_file_is_refused_by_loading_with_its_message() {
    let mut wrong = Vec::new();
    for c in corpus().iter().filter(|c| c.expect == 2) {
        match skyrelay::scenario::load(&c.path) {
            Ok(_) => wrong.push(format!("{}: loaded", c.path.display())),
            Err(e) if !e.to_string().contains(&c.message) => wrong.push(format!(
                "{}: message {:?} lacks {:?}",
                c.path.display(),
                e.to_string(),
                c.message
            )),
            Err(e) => {
                let text = e.to_string();
                let file = c.path.display().to_string();
                let placed = text
                    .strip_prefix(&format!("{file}:"))
                    .and_then(|rest| rest.split_once(": "))
                    .and_then(|(at, _)| at.split_once(':'))
                    .and_then(|(l, c)| Some((l.parse::<usize>().ok()?, c.parse::<usize>().ok()?)))
                    .filter(|&(l, c)| l > 0 && c > 0);
                if placed.is_none() {
                    wrong.push(format!(
                        "{file}: {text:?} does not start with {file}:LINE:COL: "
                    ));
                }
                if text.contains("_ned") {
                    wrong.push(format!("{file}: {text:?} names a core field"));
                }
                if let Some(at) = &c.at
                    && !text.starts_with(&format!("{file}:{at}: "))
                {
                    wrong.push(format!("{file}: {text:?} is not placed at {at}"));
                }
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn every_legal_but_hopeless_file_loads_and_then_fails_with_its_message() {
    for c in corpus().iter().filter(|c| c.expect == 1) {
        let s = skyrelay::scenario::load(&c.path)
            .unwrap_or_else(|e| panic!("{}: must load: {e}", c.path.display()));
        let text = match run_plain(&s) {
            Ok(summary) => {
                assert_eq!(
                    summary.outcome,
                    OutcomeKind::Failed,
                    "{}: {}",
                    c.path.display(),
                    summary.reason
                );
                summary.reason
            }
            Err(e @ (MissionError::Planning { .. } | MissionError::Trajectory { .. })) => {
                e.to_string()
            }
            Err(e) => panic!("{}: a bad-input error after loading: {e}", c.path.display()),
        };
        assert!(
            text.contains(&c.message),
            "{}: {text:?} lacks {:?}",
            c.path.display(),
            c.message
        );
        assert!(!text.contains("NaN"), "{}: {text}", c.path.display());
    }
}

#[test]
fn a_diverged_state_fails_the_mission_and_no_nan_reaches_the_summary() {
    let case = corpus()
        .into_iter()
        .find(|c| c.path.display().to_string().contains("diverges"))
        .expect("a diverging corpus file");
    let s = skyrelay::scenario::load(&case.path).expect("legal");
    let summary = run_plain(&s).expect("plans");
    assert_eq!(summary.outcome, OutcomeKind::Failed);
    assert!(summary.reason.contains("diverged"), "{}", summary.reason);
    let json = serde_json::to_string(&summary).expect("serializes");
    assert!(!json.contains("NaN"), "{json}");
}

#[test]
fn a_bad_mpc_key_is_refused_with_its_name() {
    // Read only with position = "mpc"; then a step that is not a whole number of control
    // periods, a horizon not a whole number of steps, a zero penalty, a share of the
    // angular acceleration above 1 and a zero snap weight are refused.
    for (key, value, expect) in [
        ("control.mpc.step_s", "0.0125", "control.mpc.step_s"),
        ("control.mpc.horizon_s", "1.01", "control.mpc.horizon_s"),
        ("control.mpc.admm_rho", "0", "control.mpc.admm_rho"),
        (
            "control.mpc.tilt_acceleration_share",
            "1.5",
            "control.mpc.tilt_acceleration_share",
        ),
        (
            "control.mpc.snap_weight",
            "[1, 1, 0]",
            "control.mpc.snap_weight",
        ),
        ("control.position", "lqr", "control.position"),
    ] {
        let e = skyrelay::scenario::from_toml_with_overrides(
            "",
            "f",
            &[("control.position", "mpc"), (key, value)],
        )
        .expect_err("refused");
        assert!(e.to_string().contains(expect), "{key}: {e}");
    }
    // With the PD the control-rate check of the MPC is not made.
    assert!(
        skyrelay::scenario::from_toml_with_overrides("", "f", &[("control.mpc.step_s", "0.0125")])
            .is_ok()
    );
}

#[test]
fn the_same_value_is_refused_in_the_file_and_through_set() {
    let base = "";
    let file = skyrelay::scenario::from_toml_str("[payload]\npickup = [17, 10, 14.5, 999]\n", "f")
        .expect_err("refused in the file");
    let set = skyrelay::scenario::from_toml_with_overrides(
        base,
        "f",
        &[("payload.pickup", "[17, 10, 14.5, 999]")],
    )
    .expect_err("refused through --set");
    assert!(file.to_string().contains("payload.pickup"), "{file}");
    assert!(set.to_string().contains("payload.pickup"), "{set}");
    for (key, value) in [
        ("sim.time_limit_s", "1e12"),
        ("comms.latency_s", "1e20"),
        ("vehicle.mass_kg", "1e-300"),
        ("trajectory.max_speed_m_s", "1e-6"),
    ] {
        let e = skyrelay::scenario::from_toml_with_overrides(base, "f", &[(key, value)])
            .expect_err("refused through --set");
        assert!(e.to_string().contains(key), "{key}: {e}");
    }
}

#[test]
fn every_bundled_scenario_still_loads() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    for e in std::fs::read_dir(dir).expect("scenarios/") {
        let p = e.expect("entry").path();
        if p.extension().is_some_and(|x| x == "toml") {
            skyrelay::scenario::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        }
    }
}

/// Every fixed-length array of the schema, one per line, with the path its error names.
const EVERY_FIXED_ARRAY: &[(&str, &str)] = &[
    ("[payload]", ""),
    ("pickup = [17, 10, 14.5]", "payload.pickup"),
    ("drop = [10, 3, 12.5]", "payload.drop"),
    ("[handover]", ""),
    ("points = [[10, 15, 16.5]]", "handover.points[0]"),
    ("[world]", ""),
    ("bounds_min = [-5, -5, 0]", "world.bounds_min"),
    ("bounds_max = [35, 35, 30]", "world.bounds_max"),
    ("[[world.boxes]]", ""),
    ("center = [30, 30, 5]", "world.boxes[0].center"),
    ("half_extents = [1, 1, 1]", "world.boxes[0].half_extents"),
    ("[[world.cylinders]]", ""),
    ("center = [30, 25, 5]", "world.cylinders[0].center"),
    ("radius = 1", ""),
    ("height = 2", ""),
    ("[[world.walls]]", ""),
    ("from = [30, 0]", "world.walls[0].from"),
    ("to = [30, 5]", "world.walls[0].to"),
    ("height = 2", ""),
    ("thickness = 0.2", ""),
    ("[[world.moving]]", ""),
    ("shape = \"box\"", ""),
    ("half_extents = [1, 1, 1]", "world.moving[0].half_extents"),
    ("motion = \"linear\"", ""),
    ("start = [30, 20, 5]", "world.moving[0].start"),
    ("velocity = [0, 1, 0]", "world.moving[0].velocity"),
    ("[[world.moving]]", ""),
    ("shape = \"box\"", ""),
    ("half_extents = [1, 1, 1]", "world.moving[1].half_extents"),
    ("motion = \"circular\"", ""),
    ("orbit_center = [30, 10, 5]", "world.moving[1].orbit_center"),
    ("orbit_radius = 2", ""),
    ("angular_speed_deg_s = 10", ""),
    ("[[world.moving]]", ""),
    ("shape = \"box\"", ""),
    ("half_extents = [1, 1, 1]", "world.moving[2].half_extents"),
    ("motion = \"waypoints\"", ""),
    (
        "points = [[30, 5, 5], [30, 8, 5]]",
        "world.moving[2].points[0]",
    ),
    ("speed = 1", ""),
    ("[vehicle]", ""),
    (
        "inertia_kg_m2 = [0.24, 0.24, 0.48]",
        "vehicle.inertia_kg_m2",
    ),
    ("max_torque_nm = [10, 10, 10]", "vehicle.max_torque_nm"),
    ("[control]", ""),
    ("position_ki = [0, 0, 0]", "control.position_ki"),
    ("[control.gains]", ""),
    (
        "position = [{ kp = 5, kd = 3 }, { kp = 5, kd = 3 }, { kp = 3, kd = 2 }]",
        "control.gains.position",
    ),
    (
        "attitude = [{ kp = 50, kd = 10 }, { kp = 50, kd = 10 }, { kp = 20, kd = 5 }]",
        "control.gains.attitude",
    ),
    ("[[uav]]", ""),
    ("home = [0, 0, 0.5]", "uav[0].home"),
    ("[uav.vehicle]", ""),
    (
        "inertia_kg_m2 = [0.24, 0.24, 0.48]",
        "uav[0].vehicle.inertia_kg_m2",
    ),
    (
        "max_torque_nm = [10, 10, 10]",
        "uav[0].vehicle.max_torque_nm",
    ),
    ("[uav.control]", ""),
    ("position_ki = [0, 0, 0]", "uav[0].control.position_ki"),
    ("[uav.control.gains]", ""),
    (
        "position = [{ kp = 5, kd = 3 }, { kp = 5, kd = 3 }, { kp = 3, kd = 2 }]",
        "uav[0].control.gains.position",
    ),
    (
        "attitude = [{ kp = 50, kd = 10 }, { kp = 50, kd = 10 }, { kp = 20, kd = 5 }]",
        "uav[0].control.gains.attitude",
    ),
    ("[[uav]]", ""),
    ("home = [0, 20, 0.5]", "uav[1].home"),
    ("[[faults]]", ""),
    ("kind = \"wind\"", ""),
    ("velocity = [1, 0, 0]", "faults[0].velocity"),
    ("gust = [0, 1, 0]", "faults[0].gust"),
    ("[[faults]]", ""),
    ("kind = \"sensor\"", ""),
    ("position_bias = [0, 0, 0]", "faults[1].position_bias"),
    ("velocity_bias = [0, 0, 0]", "faults[1].velocity_bias"),
    (
        "attitude_bias_rad = [0, 0, 0]",
        "faults[1].attitude_bias_rad",
    ),
];

#[test]
fn every_fixed_length_array_one_element_too_long_is_refused_at_its_line() {
    let lines: Vec<&str> = EVERY_FIXED_ARRAY.iter().map(|(l, _)| *l).collect();
    for (k, (line, path)) in EVERY_FIXED_ARRAY.iter().enumerate() {
        if path.is_empty() {
            continue;
        }
        let mut text = lines.clone();
        // One more element in the array (for an array of arrays, in its first element).
        let longer = match line.find("[[") {
            Some(_) => line.replacen("]", ", 9]", 1),
            None if line.contains('{') => line.replacen("}]", "}, { kp = 1, kd = 1 }]", 1),
            None => line.replacen("]", ", 9]", 1),
        };
        text[k] = &longer;
        let doc = text.join("\n");
        let e = skyrelay::scenario::from_toml_str(&doc, "every")
            .expect_err(&format!("{path} one longer must be refused"));
        let want = format!("every:{}:", k + 1);
        let msg = e.to_string();
        assert!(
            msg.starts_with(&want) && msg.contains(&format!("{path}: must have exactly")),
            "{path}: {msg}"
        );
    }
    // Every array as written is of the right length (so each refusal above is the one array).
    let e = skyrelay::scenario::from_toml_str(&lines.join("\n"), "every")
        .map(|_| ())
        .map_err(|e| e.to_string());
    assert!(
        e.as_ref()
            .err()
            .is_none_or(|m| !m.contains("must have exactly")),
        "{e:?}"
    );
}

// ------------------------------------------------------------------------------- fuzz

/// Numbers a mutation puts in place of a value.
const EXTREMES: &[f64] = &[
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    0.0,
    -1.0,
    1e-300,
    1e-9,
    1e300,
    1e12,
    -1e12,
    4e9,
    0.5,
    3.0,
];

/// Keys that bundled files may not spell out, set through the `--set` path.
const KEYS: &[&str] = &[
    "sim.time_limit_s",
    "sim.physics_rate_hz",
    "sim.control_rate_hz",
    "sim.lockstep_s",
    "sim.uav_radius_m",
    "sim.mover_horizon_s",
    "planner.delta_m",
    "planner.max_iterations",
    "planner.clearance_m",
    "trajectory.total_time_s",
    "trajectory.max_speed_m_s",
    "trajectory.pause_s",
    "vehicle.mass_kg",
    "vehicle.max_thrust_n",
    "vehicle.gravity_m_s2",
    "control.filter_natural_freq_rad_s",
    "estimator.sample_time_s",
    "payload.mass_kg",
    "payload.attach_radius_m",
    "handover.dsync_m",
    "handover.meet_offset_m",
    "comms.latency_s",
    "comms.jitter_s",
    "comms.loss",
];

#[derive(Debug, Clone)]
enum Mutation {
    /// Replace the n-th numeric leaf with an extreme.
    Number(usize, usize),
    /// Push a number onto the n-th array.
    Lengthen(usize),
    /// Pop the last element of the n-th array.
    Shorten(usize),
    /// Remove the n-th key.
    Drop(usize),
    /// `--set KEYS[k]=EXTREMES[v]`.
    Set(usize, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 0..EXTREMES.len()).prop_map(|(n, v)| Mutation::Number(n, v)),
        any::<usize>().prop_map(Mutation::Lengthen),
        any::<usize>().prop_map(Mutation::Shorten),
        any::<usize>().prop_map(Mutation::Drop),
        (0..KEYS.len(), 0..EXTREMES.len()).prop_map(|(k, v)| Mutation::Set(k, v)),
    ]
}

/// Visits every value of a document, depth first, in a fixed order.
fn visit(v: &mut toml::Value, f: &mut dyn FnMut(&mut toml::Value)) {
    f(v);
    match v {
        toml::Value::Table(t) => t.iter_mut().for_each(|(_, e)| visit(e, f)),
        toml::Value::Array(a) => a.iter_mut().for_each(|e| visit(e, f)),
        _ => {}
    }
}

fn count(doc: &mut toml::Value, pred: fn(&toml::Value) -> bool) -> usize {
    let mut n = 0;
    visit(doc, &mut |v| n += usize::from(pred(v)));
    n
}

/// Applies `f` to the `n % count`-th value matching `pred`.
fn nth(
    doc: &mut toml::Value,
    pred: fn(&toml::Value) -> bool,
    n: usize,
    f: &mut dyn FnMut(&mut toml::Value),
) {
    let total = count(doc, pred);
    if total == 0 {
        return;
    }
    let target = n % total;
    let mut i = 0;
    visit(doc, &mut |v| {
        if pred(v) {
            if i == target {
                f(v);
            }
            i += 1;
        }
    });
}

fn number(x: f64) -> toml::Value {
    if x.is_finite() && x.fract() == 0.0 && x.abs() < 9e15 {
        toml::Value::Integer(x as i64)
    } else {
        toml::Value::Float(x)
    }
}

fn literal(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        format!("{x:?}")
    }
}

fn apply(doc: &mut toml::Value, m: &Mutation, sets: &mut Vec<(String, String)>) {
    let is_num = |v: &toml::Value| matches!(v, toml::Value::Float(_) | toml::Value::Integer(_));
    match *m {
        Mutation::Number(n, x) => nth(doc, is_num, n, &mut |v| *v = number(EXTREMES[x])),
        Mutation::Lengthen(n) => nth(doc, toml::Value::is_array, n, &mut |v| {
            if let toml::Value::Array(a) = v {
                a.push(toml::Value::Float(1.0));
            }
        }),
        Mutation::Shorten(n) => nth(doc, toml::Value::is_array, n, &mut |v| {
            if let toml::Value::Array(a) = v {
                a.pop();
            }
        }),
        Mutation::Drop(n) => nth(doc, toml::Value::is_table, n, &mut |v| {
            if let toml::Value::Table(t) = v
                && let Some(k) = t.keys().next().cloned()
            {
                t.remove(&k);
            }
        }),
        Mutation::Set(k, x) => sets.push((KEYS[k].to_owned(), literal(EXTREMES[x]))),
    }
}

fn bundled() -> Vec<(String, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut v: Vec<(String, String)> = std::fs::read_dir(dir)
        .expect("scenarios/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| {
            (
                p.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default(),
                std::fs::read_to_string(&p).expect("read"),
            )
        })
        .collect();
    v.sort();
    v
}

fn fuzz_cases() -> u32 {
    std::env::var("SKYRELAY_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(16)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: fuzz_cases(), ..ProptestConfig::default() })]

    /// Loading a mutated bundled scenario never panics; one that loads flies a short mission
    /// (the time limit cut to 1 s, 20 ticks) without panicking, and no NaN reaches its summary;
    /// one that is refused names no core field (`…_ned`).
    #[test]
    fn fuzz_mutated_bundled_scenarios_never_panic(
        which in any::<usize>(),
        mutations in proptest::collection::vec(mutation(), 1..4),
    ) {
        let files = bundled();
        let (name, text) = &files[which % files.len()];
        let mut doc = toml::Value::Table(toml::from_str(text).expect("bundled files parse"));
        let mut sets = Vec::new();
        for m in &mutations {
            apply(&mut doc, m, &mut sets);
        }
        let mutated = toml::to_string(&doc).unwrap_or_default();
        let pairs: Vec<(&str, &str)> = sets.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
        match skyrelay::scenario::from_toml_with_overrides(&mutated, name, &pairs) {
            Ok(mut s) => {
                s.time_limit_s = s.time_limit_s.min(1.0);
                if let Ok(summary) = run_plain(&s) {
                    prop_assert!(!summary.reason.contains("NaN"), "{}", summary.reason);
                    let json = serde_json::to_string(&summary).expect("serializes");
                    prop_assert!(!json.contains("NaN"), "{json}");
                }
            }
            // A refusal names the file's keys, never a core field.
            Err(e) => prop_assert!(!e.to_string().contains("_ned"), "{e}"),
        }
    }
}
