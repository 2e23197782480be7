//! The `skyrelay` binary: exit codes (0 completed, 1 mission failed, 2 bad input), error
//! messages that name file, line, column and field, and the JSON outputs.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn skyrelay(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skyrelay"))
        .args(args)
        .env("RUST_LOG", "warn")
        .output()
        .expect("the skyrelay binary runs")
}

fn scenario(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(name)
        .display()
        .to_string()
}

fn temp_file(name: &str, text: &str) -> PathBuf {
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::write(&path, text).expect("write temp scenario");
    path
}

fn code(o: &Output) -> i32 {
    o.status.code().expect("exited normally, not by a signal")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn a_completed_mission_exits_with_0_and_prints_seed_outcome_and_json() {
    let o = skyrelay(&["run", &scenario("paper-test1.toml"), "--json", "-"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let json: serde_json::Value =
        serde_json::from_slice(&o.stdout).expect("stdout is only JSON with --json -");
    assert_eq!(json["outcome"], "completed");
    assert!(
        json["wall"]["run_s"].as_f64().is_some_and(|w| w > 0.0),
        "wall time filled: {json}"
    );
    assert!(
        json["wall"]["planning_total_ms"].as_f64().is_some(),
        "planning ms filled: {json}"
    );
    let err = stderr(&o);
    assert!(err.contains("seed"), "the seed is printed at start: {err}");
    assert!(err.contains("outcome: completed"), "{err}");
}

#[test]
fn an_mpc_run_prints_its_solver_table_and_times_its_solves_in_the_wall_section() {
    let path = scenario("paper-test1.toml");
    let mpc = ["run", &path, "--set", "control.position=mpc"];
    let o = skyrelay(&[&mpc[..], &["--json", "-"]].concat());
    let table = stderr(&o);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
    let timed = json["wall"]["mpc_solves"].as_array().expect("solve times");
    assert_eq!(timed.len(), 2, "{timed:?}");
    for (t, u) in timed.iter().zip(json["uavs"].as_array().expect("uavs")) {
        assert_eq!(t["uav"], u["id"]);
        assert_eq!(t["solves"], u["control"]["loop_figures"]["solves"]);
        let (median, p99) = (t["median_us"].as_f64(), t["p99_us"].as_f64());
        assert!(
            median.zip(p99).is_some_and(|(m, p)| 0.0 < m && m <= p),
            "{t}"
        );
    }
    // With `--json -` the tables go to stderr.
    assert!(
        table.contains("solve p99 [µs]") && table.contains("at speed"),
        "{table}"
    );
    // A PD run's output is what it was: no solver table, no solve times.
    let o = skyrelay(&["run", &path, "--json", "-"]);
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
    assert!(json["wall"].get("mpc_solves").is_none(), "{}", json["wall"]);
    let table = stderr(&o);
    assert!(
        table.contains("rms err [m]") && !table.contains("solve p99"),
        "{table}"
    );
}

#[test]
fn a_failed_mission_exits_with_1() {
    let o = skyrelay(&["run", &scenario("paper-test5.toml")]);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("outcome: failed"));
}

#[test]
fn a_misspelt_key_exits_with_2_naming_file_line_and_column() {
    let path = temp_file("misspelt.toml", "seed = 3\n\n[planner]\ndleta_m = 3.0\n");
    for cmd in ["run", "check"] {
        let o = skyrelay(&[cmd, &path.display().to_string()]);
        assert_eq!(code(&o), 2, "{cmd}: {}", stderr(&o));
        let text = format!("{}{}", stderr(&o), String::from_utf8_lossy(&o.stdout));
        assert!(
            text.contains("misspelt.toml:4:"),
            "{cmd}: file and line: {text}"
        );
        assert!(text.contains("dleta_m"), "{cmd}: names the field: {text}");
        assert!(!text.contains("panicked"), "{cmd}: {text}");
    }
}

#[test]
fn a_bad_value_and_a_bad_override_exit_with_2() {
    let o = skyrelay(&[
        "check",
        &scenario("paper-test1.toml"),
        "--set",
        "payload.mass_kg=-1",
    ]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("payload.mass_kg"), "{out}");
    // A field error names the file it came from, too.
    assert!(out.contains("paper-test1.toml: payload.mass_kg"), "{out}");
    let o = skyrelay(&[
        "run",
        &scenario("paper-test1.toml"),
        "--set",
        "no.such.key=1",
    ]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    let o = skyrelay(&["run", "/no/such/file.toml"]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    let o = skyrelay(&["run"]);
    assert_eq!(code(&o), 2, "clap usage error");
}

#[test]
fn check_accepts_every_shipped_scenario() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .expect("scenarios/")
        .filter_map(|e| e.ok())
        .map(|e| e.path().display().to_string())
        .filter(|p| p.ends_with(".toml"))
        .collect();
    files.sort();
    assert!(!files.is_empty());
    let mut args = vec!["check"];
    args.extend(files.iter().map(String::as_str));
    let o = skyrelay(&args);
    assert_eq!(
        code(&o),
        0,
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        stderr(&o)
    );
}

#[test]
fn plan_json_has_issue_3_fields_for_every_leg() {
    let o = skyrelay(&[
        "plan",
        &scenario("paper-test1.toml"),
        "--planner",
        "rrt-connect",
        "--json",
        "--repeat",
        "3",
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
    assert_eq!(json["planner"], "rrt-connect");
    let legs = json["legs"].as_array().expect("legs");
    assert_eq!(legs.len(), 6, "three legs per UAV");
    for leg in legs {
        for key in [
            "uav",
            "from",
            "to",
            "ok",
            "error",
            "iterations",
            "nodes",
            "time_ms",
            "length_m",
            "duration_s",
        ] {
            assert!(leg.get(key).is_some(), "leg lacks {key}: {leg}");
        }
        assert_eq!(leg["ok"], true, "{leg}");
    }
    assert!(json["total_ms"].as_f64().is_some());
    assert_eq!(json["passes"].as_array().map(Vec::len), Some(3));
}

// ------------------------------------------------------------------ issue 14: bad input

fn corpus(expect: &str) -> Vec<(String, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/bad-scenarios");
    let mut files: Vec<(String, String)> = std::fs::read_dir(&dir)
        .expect("tests/bad-scenarios")
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .filter_map(|p| {
            let text = std::fs::read_to_string(&p).ok()?;
            let has = text.lines().any(|l| l == format!("# expect: {expect}"));
            let message = text
                .lines()
                .find_map(|l| l.strip_prefix("# message: "))?
                .to_owned();
            has.then(|| (p.display().to_string(), message))
        })
        .collect();
    files.sort();
    files
}

#[test]
fn check_refuses_every_bad_corpus_file_naming_the_file_and_the_field() {
    let files = corpus("2");
    assert!(files.len() >= 100, "{} files", files.len());
    let mut args = vec!["check"];
    args.extend(files.iter().map(|(p, _)| p.as_str()));
    let o = skyrelay(&args);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(!out.contains("panicked") && !stderr(&o).contains("panicked"));
    for (path, message) in &files {
        let line = out
            .lines()
            .find(|l| l.starts_with(&format!("invalid {path}")))
            .unwrap_or_else(|| panic!("no `invalid {path}` line in\n{out}"));
        assert!(
            line.contains(message.as_str()),
            "{line:?} lacks {message:?}"
        );
    }
}

#[test]
fn a_legal_mission_that_cannot_be_planned_exits_with_1_in_run_and_plan() {
    let files = corpus("1");
    let (caged, message) = files
        .iter()
        .find(|(p, _)| p.contains("unplannable"))
        .expect("an unplannable corpus file");
    let o = skyrelay(&["check", caged]);
    assert_eq!(code(&o), 0, "legal: {}", String::from_utf8_lossy(&o.stdout));
    for cmd in ["run", "plan"] {
        let o = skyrelay(&[cmd, caged]);
        assert_eq!(code(&o), 1, "{cmd}: {}", stderr(&o));
        let text = format!("{}{}", String::from_utf8_lossy(&o.stdout), stderr(&o));
        assert!(text.contains(message.as_str()), "{cmd}: {text}");
        assert!(!text.contains("panicked"), "{cmd}: {text}");
    }
}

#[test]
fn a_diverging_mission_exits_with_1_and_says_when() {
    let files = corpus("1");
    let (path, _) = files
        .iter()
        .find(|(p, _)| p.contains("diverges"))
        .expect("a diverging corpus file");
    let o = skyrelay(&["run", path, "--json", "-"]);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let json: serde_json::Value = serde_json::from_str(&stdout).expect("JSON");
    let reason = json["reason"].as_str().expect("reason");
    assert!(reason.contains("uav1's state diverged at t = "), "{reason}");
    assert!(
        !stdout.contains("NaN") && !stderr(&o).contains("NaN"),
        "{stdout}"
    );
}

#[test]
fn a_seed_beyond_what_a_file_can_hold_is_refused_by_the_parser() {
    let p = scenario("paper-test1.toml");
    for cmd in ["run", "plan"] {
        let o = skyrelay(&[cmd, &p, "--seed", "9223372036854775808"]);
        assert_eq!(code(&o), 2, "{cmd}");
        assert!(stderr(&o).contains("--seed"), "{cmd}: {}", stderr(&o));
    }
}

#[test]
fn a_closed_stdout_is_not_a_panic() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_skyrelay"))
        .args(["plan", &scenario("paper-test1.toml"), "--repeat", "3"])
        .env("RUST_LOG", "warn")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    // Close the reading end before anything is written (`skyrelay plan … | head -0`).
    drop(child.stdout.take());
    let o = child.wait_with_output().expect("wait");
    let err = stderr(&o);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(code(&o), 0, "{err}");
}

/// The tracing log tells the story in the recording's words and levels (one wording,
/// `skyrelay_actors::story`): the same sentence for the same event, whichever reads it.
#[test]
fn the_log_and_the_recording_tell_the_story_in_the_same_words() {
    let o = Command::new(env!("CARGO_BIN_EXE_skyrelay"))
        .args(["run", &scenario("paper-test1.toml")])
        .env("RUST_LOG", "info")
        .output()
        .expect("the skyrelay binary runs");
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let err = stderr(&o);
    let names: Vec<String> = vec!["uav1".into(), "uav2".into()];
    // uav1 attaches on its platform: the recording's text for that event, rendered by the
    // story, must be the log's line.
    let line = err
        .lines()
        .find(|l| l.contains("uav{uav=\"uav1\"}") && l.contains("attached the payload at ENU ("))
        .unwrap_or_else(|| panic!("no attach line in the log:\n{err}"));
    assert!(line.contains(" INFO "), "{line}");
    let phase = skyrelay::mission::Phase::Takeoff;
    let (_, level, text) = skyrelay_actors::story::describe_uav_event(
        &names,
        &skyrelay::mission::UavEvent::PhaseChanged { phase, time_s: 0.0 },
    );
    assert_eq!(level, skyrelay_actors::recorder::EventLevel::Info);
    assert!(err.contains(&text), "{text:?} is not in the log:\n{err}");
}

// ------------------------------------------------------- issue 29: outputs checked first

/// A fresh empty directory of this test's own under the target's temp dir.
fn temp_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("make the temp dir");
    dir
}

/// The command failed with exit 2 before anything ran: its error names `option` and
/// `problem`, and no mission was announced, planned or flown.
fn refused_before_running(o: &Output, option: &str, problem: &str) {
    let err = stderr(o);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(code(o), 2, "{err}{out}");
    assert!(err.contains(option) && err.contains(problem), "{err}");
    for flown in ["scenario ", "outcome", "seed "] {
        assert!(
            !out.contains(flown) && !err.contains(flown),
            "it ran: {out}{err}"
        );
    }
}

#[test]
fn run_refuses_an_unwritable_json_or_save_path_before_it_flies() {
    let dir = temp_dir("outputs-run");
    let plain_file = dir.join("a-file");
    std::fs::write(&plain_file, "x").expect("write");
    let p = scenario("paper-test1.toml");
    let missing = "/nonexistent/dir/out.json".to_owned();
    let under_a_file = plain_file.join("out.json").display().to_string();
    let a_dir = dir.display().to_string();
    for (option, path, problem) in [
        (
            "--json",
            missing.as_str(),
            "the directory /nonexistent/dir does not exist",
        ),
        ("--json", under_a_file.as_str(), "is not a directory"),
        ("--json", a_dir.as_str(), "is a directory, not a file"),
        ("--save", "/nonexistent/dir/out.rrd", "does not exist"),
        ("--save", a_dir.as_str(), "is a directory, not a file"),
    ] {
        let o = skyrelay(&["run", &p, option, path]);
        refused_before_running(&o, &format!("{option} {path}"), problem);
    }
    let entries: Vec<_> = std::fs::read_dir(&dir).expect("dir").collect();
    assert_eq!(entries.len(), 1, "only a-file: {entries:?}");
}

#[test]
fn a_writable_output_path_is_accepted_and_the_check_leaves_nothing_behind() {
    use skyrelay_actors::commands::check_output;
    let dir = temp_dir("outputs-ok");
    let new = dir.join("new.json");
    check_output("--json", &new).expect("a new file in an existing directory");
    assert!(!new.exists(), "the probe file is removed");
    let old = dir.join("old.json");
    std::fs::write(&old, "kept").expect("write");
    check_output("--json", &old).expect("an existing file");
    assert_eq!(
        std::fs::read_to_string(&old).expect("read"),
        "kept",
        "not truncated"
    );
    let e = check_output("--json", &dir).expect_err("a directory");
    assert!(e.to_string().contains("is a directory"), "{e}");
}

#[test]
fn sweep_and_sweep_report_refuse_unwritable_outputs_before_the_first_run() {
    let dir = temp_dir("outputs-sweep");
    let p = scenario("paper-test1.toml");
    let out = dir.join("r.jsonl").display().to_string();
    let sweep = |extra: &[&str]| {
        let mut args = vec!["sweep", p.as_str(), "--runs", "1", "--jobs", "1"];
        args.extend_from_slice(extra);
        skyrelay(&args)
    };
    let o = sweep(&["--out", "/nonexistent/dir/r.jsonl"]);
    refused_before_running(&o, "--out /nonexistent/dir/r.jsonl", "does not exist");
    let o = sweep(&["--out", &out, "--svg", "/nonexistent/dir/p.svg"]);
    refused_before_running(&o, "--svg /nonexistent/dir/p.svg", "does not exist");
    // The default picture path (the results file with .svg) is checked too.
    let a_dir = dir.join("p.svg");
    std::fs::create_dir_all(&a_dir).expect("mkdir");
    let o = sweep(&["--out", &dir.join("p.jsonl").display().to_string()]);
    refused_before_running(&o, "--svg (default: --out with .svg)", "is a directory");
    assert!(!dir.join("r.jsonl").exists() && !dir.join("p.jsonl").exists());
    // sweep-report checks --svg before it reads the results.
    let results = temp_file("outputs-report.jsonl", "");
    let o = skyrelay(&[
        "sweep-report",
        &results.display().to_string(),
        "--svg",
        "/nonexistent/dir/p.svg",
    ]);
    refused_before_running(&o, "--svg /nonexistent/dir/p.svg", "does not exist");
}
