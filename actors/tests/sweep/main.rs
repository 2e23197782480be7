//! `skyrelay sweep` and `sweep-report` on real small sweeps of a short scenario
//! (`tests/data/sweep-short.toml`, about 60 ms a run): the results lines, their reproducing
//! commands, determinism across jobs and shards, resume, the table's figures, bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

mod figures;

fn skyrelay(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skyrelay"))
        .args(args)
        .env("RUST_LOG", "warn")
        .output()
        .expect("the skyrelay binary runs")
}

fn short() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/sweep-short.toml")
        .display()
        .to_string()
}

fn relay() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios/relay.toml")
        .display()
        .to_string()
}

/// A fresh path in the test target's temporary folder.
fn temp(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("sweep-tests");
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join(name);
    let _ = std::fs::remove_file(&path);
    let _ = std::fs::remove_file(path.with_extension("svg"));
    path
}

fn code(o: &Output) -> i32 {
    o.status.code().expect("exited normally")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Runs `skyrelay sweep SCENARIO --out OUT ARGS…` and expects exit code 0.
fn sweep_ok(scenario: &str, out: &Path, args: &[&str]) -> Output {
    let out_s = out.display().to_string();
    let mut all = vec!["sweep", scenario, "--out", out_s.as_str()];
    all.extend_from_slice(args);
    let o = skyrelay(&all);
    assert_eq!(code(&o), 0, "sweep {args:?}: {}{}", stderr(&o), stdout(&o));
    o
}

/// The header and the run lines of a results file, the runs sorted by index.
fn read(path: &Path) -> (Value, Vec<Value>) {
    let text = std::fs::read_to_string(path).expect("results file");
    let mut lines = text
        .lines()
        .map(|l| serde_json::from_str::<Value>(l).expect("a JSON line"));
    let header = lines.next().expect("a header line");
    assert_eq!(header["type"], "sweep");
    let mut runs: Vec<Value> = lines.collect();
    assert!(runs.iter().all(|r| r["type"] == "run"));
    runs.sort_by_key(|r| r["run"].as_u64().expect("run index"));
    (header, runs)
}

/// `v` without its wall-clock fields.
fn without_wall(mut v: Value) -> Value {
    if let Some(s) = v.get_mut("summary").and_then(Value::as_object_mut) {
        s.remove("wall");
    } else if let Some(s) = v.as_object_mut() {
        s.remove("wall");
    }
    v
}

fn indices(runs: &[Value]) -> Vec<u64> {
    runs.iter()
        .map(|r| r["run"].as_u64().expect("index"))
        .collect()
}

#[test]
fn each_line_holds_its_run_and_its_command_reproduces_it() {
    let out = temp("reproduce.jsonl");
    let o = sweep_ok(
        &short(),
        &out,
        &[
            "--runs",
            "4",
            "--jobs",
            "2",
            "--vary",
            "comms.link.0.latency_s=0..0.3",
            "--vary",
            "planner.kind=rrt,rrt-connect",
            "--set",
            "trajectory.pause_s=2",
        ],
    );
    let (header, runs) = read(&out);
    assert_eq!(header["scenario"], "sweep-short");
    assert_eq!(header["runs"], 4);
    assert_eq!(
        header["vary"],
        serde_json::json!([
            "comms.link.0.latency_s=0..0.3",
            "planner.kind=rrt,rrt-connect"
        ])
    );
    assert_eq!(header["set"], serde_json::json!(["trajectory.pause_s=2"]));
    assert_eq!(indices(&runs), [0, 1, 2, 3]);
    let seeds: std::collections::BTreeSet<u64> = runs
        .iter()
        .map(|r| r["seed"].as_u64().expect("seed"))
        .collect();
    assert_eq!(seeds.len(), 4, "every run has its own seed");
    for r in &runs {
        let summary = &r["summary"];
        assert_eq!(summary["seed"], r["seed"], "the summary is the run's");
        assert_eq!(r["outcome"], summary["outcome"]);
        assert_eq!(r["cause"], summary["cause"]["kind"]);
        let set = r["set"].as_array().expect("set pairs");
        assert_eq!(set[0][0], "comms.link.0.latency_s");
        let latency: f64 = set[0][1].as_str().expect("text").parse().expect("a number");
        assert!((0.0..=0.3).contains(&latency), "{latency}");
        assert!(["rrt", "rrt-connect"].contains(&set[1][1].as_str().expect("text")));
    }
    // Every line reproduces alone with its command: the same summary outside `wall`.
    for r in &runs {
        let cmd = r["command"].as_str().expect("command");
        assert!(cmd.starts_with("skyrelay run "), "{cmd}");
        assert!(cmd.contains("--set trajectory.pause_s=2 --set comms.link.0.latency_s="));
        assert!(!cmd.contains('\''), "no quoting needed here: {cmd}");
        let mut words: Vec<&str> = cmd.split_whitespace().skip(1).collect();
        words.extend(["--json", "-"]);
        let o = skyrelay(&words);
        assert!(code(&o) <= 1, "{cmd}: {}", stderr(&o));
        let alone: Value = serde_json::from_slice(&o.stdout).expect("JSON");
        assert_eq!(
            without_wall(alone),
            without_wall(r["summary"].clone()),
            "{cmd} does not reproduce run {}",
            r["run"]
        );
    }
    let err = stderr(&o);
    assert!(
        err.contains("sweep sweep-short: 4 runs on 2 threads"),
        "{err}"
    );
    assert!(
        err.contains("sweep: 4/4 runs, completed"),
        "plain progress lines when stderr is not a terminal: {err}"
    );
    let svg = std::fs::read_to_string(out.with_extension("svg")).expect("the picture");
    assert!(svg.starts_with("<svg"), "{}", &svg[..svg.len().min(80)]);
    assert!(svg.contains("completion rate by comms.link.0.latency_s"));
    assert!(svg.contains("completion rate: comms.link.0.latency_s × planner.kind"));
}

#[test]
fn one_or_two_jobs_give_the_same_lines() {
    let (a, b) = (temp("jobs1.jsonl"), temp("jobs2.jsonl"));
    let args = ["--runs", "5", "--vary", "comms.link.1.latency_s=0..1/2"];
    sweep_ok(&short(), &a, &[&args[..], &["--jobs", "1"]].concat());
    sweep_ok(&short(), &b, &[&args[..], &["--jobs", "2"]].concat());
    let (ha, ra) = read(&a);
    let (hb, rb) = read(&b);
    assert_eq!(ha, hb);
    let strip = |r: Vec<Value>| r.into_iter().map(without_wall).collect::<Vec<_>>();
    assert_eq!(strip(ra.clone()), strip(rb));
    // The grid: 0, 0.5, 1 in run order, then again.
    let values: Vec<&str> = ra
        .iter()
        .map(|r| r["set"][0][1].as_str().expect("text"))
        .collect();
    assert_eq!(values, ["0.0", "0.5", "1.0", "0.0", "0.5"]);
}

#[test]
fn three_shards_merged_give_the_unsharded_lines_and_table() {
    let whole = temp("whole.jsonl");
    let args = [
        "--runs",
        "9",
        "--jobs",
        "2",
        "--vary",
        "comms.link.0.latency_s=0..0.4",
        "--vary",
        "comms.link.1.latency_s=0.1,45",
    ];
    sweep_ok(&short(), &whole, &args);
    let mut shard_files = Vec::new();
    for i in 0..3 {
        let f = temp(&format!("shard{i}.jsonl"));
        let shard = format!("{i}/3");
        sweep_ok(&short(), &f, &[&args[..], &["--shard", &shard]].concat());
        let (h, runs) = read(&f);
        assert_eq!(h["shard"], serde_json::json!({"index": i, "count": 3}));
        assert!(indices(&runs).iter().all(|r| r % 3 == i), "shard {i}");
        shard_files.push(f);
    }
    let (_, whole_runs) = read(&whole);
    let mut merged: Vec<Value> = shard_files.iter().flat_map(|f| read(f).1).collect();
    merged.sort_by_key(|r| r["run"].as_u64().expect("index"));
    assert_eq!(indices(&merged), (0..9).collect::<Vec<u64>>());
    let strip = |r: Vec<Value>| r.into_iter().map(without_wall).collect::<Vec<_>>();
    assert_eq!(
        strip(merged),
        strip(whole_runs),
        "line for line outside wall"
    );

    let report = |files: &[&PathBuf], json: bool| {
        let mut a: Vec<String> = vec!["sweep-report".into()];
        a.extend(files.iter().map(|f| f.display().to_string()));
        if json {
            a.push("--json".into());
        }
        let refs: Vec<&str> = a.iter().map(String::as_str).collect();
        let o = skyrelay(&refs);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        stdout(&o)
    };
    let one = report(&[&whole], true);
    // Shards in any order give the same table.
    let three = report(&[&shard_files[2], &shard_files[0], &shard_files[1]], true);
    assert_eq!(
        one, three,
        "the JSON table of 3 shards is the unsharded one"
    );
    let table: Value = serde_json::from_str(&one).expect("JSON table");
    assert_eq!(table["runs"], 9);
    // The text table says which shards it read.
    let text = report(&[&shard_files[0], &shard_files[1], &shard_files[2]], false);
    assert!(text.contains("9 of 9 runs, shards 0/3 1/3 2/3"), "{text}");
    // Two shards only: the table says what it lacks.
    let part = report(&[&shard_files[0], &shard_files[1]], false);
    assert!(part.contains("6 of 9 runs, shards 0/3 1/3"), "{part}");
    // The same file twice is refused (a run counted twice).
    let o = skyrelay(&[
        "sweep-report",
        &shard_files[0].display().to_string(),
        &shard_files[0].display().to_string(),
    ]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("run 0 is in"), "{}", stderr(&o));
}

/// The table breaks the runs down by the fault kinds that hit them: an estimator crash drawn
/// at 1 s or after the 135 s limit splits the runs into `crash` and `none`, each with its own
/// completion rate, and the groups add up to all runs. (The crash's panic is the fault: the
/// sweep counted it as the run panicking until this test.)
#[test]
fn the_table_breaks_the_runs_down_by_the_fault_kinds_that_hit_them() {
    let out = temp("fault-kinds.jsonl");
    sweep_ok(
        &short(),
        &out,
        &[
            "--runs",
            "6",
            "--set",
            r#"faults=[{ kind = "crash", actor = "estimator", uav = "uav1", at_s = 1, restart = true }]"#,
            "--vary",
            "faults.0.at_s=1,500",
        ],
    );
    let o = skyrelay(&["sweep-report", &out.display().to_string(), "--json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let table: Value = serde_json::from_slice(&o.stdout).expect("JSON table");
    let groups = table["by_fault_kinds"].as_array().expect("fault kinds");
    let labels: Vec<&str> = groups
        .iter()
        .map(|g| g["label"].as_str().unwrap())
        .collect();
    let mut sorted = labels.clone();
    sorted.sort_unstable();
    assert_eq!(sorted, ["crash", "none"], "{groups:?}");
    let bins = table["by_key"][0]["bins"].as_array().expect("bins");
    let runs_of =
        |label: &str| groups.iter().find(|g| g["label"] == label).expect("group")["runs"].as_u64();
    // at_s = 1 acts, at_s = 500 never does: the groups are the key's bins.
    assert_eq!(runs_of("crash"), bins[0]["runs"].as_u64());
    assert_eq!(runs_of("none"), bins[1]["runs"].as_u64());
    let total: u64 = groups.iter().map(|g| g["runs"].as_u64().unwrap()).sum();
    assert_eq!(total, 6);
    // The crash is the run's fault, not the run panicking: restarted, every run completes.
    for g in groups {
        assert_eq!(g["outcomes"]["panicked"], 0, "{g}");
        assert_eq!(g["completion_rate"], 1.0, "{g}");
    }
    let text = stdout(&skyrelay(&["sweep-report", &out.display().to_string()]));
    assert!(
        text.contains("faults crash") && text.contains("faults none"),
        "{text}"
    );
}

#[test]
fn a_latency_that_makes_runs_fail_lowers_the_completion_rate_of_its_bin() {
    let out = temp("fails.jsonl");
    // 60 s on uav2's radio (the most a link may have): the handover's messages come too late for the 135 s limit.
    sweep_ok(
        &short(),
        &out,
        &[
            "--runs",
            "8",
            "--vary",
            "comms.link.1.latency_s=0.1,60",
            "--json",
        ],
    );
    let o = skyrelay(&["sweep-report", &out.display().to_string(), "--json"]);
    let table: Value = serde_json::from_slice(&o.stdout).expect("JSON table");
    let bins = table["by_key"][0]["bins"].as_array().expect("bins");
    assert_eq!(bins[0]["label"], "0.1");
    assert_eq!(bins[1]["label"], "60");
    let (fast, slow) = (&bins[0], &bins[1]);
    let rate = |g: &Value| g["completion_rate"].as_f64().expect("a rate");
    assert!(fast["runs"].as_u64() > Some(0) && slow["runs"].as_u64() > Some(0));
    assert_eq!(rate(fast), 1.0, "{fast}");
    assert_eq!(rate(slow), 0.0, "{slow}");
    let overall = &table["overall"];
    let n = overall["runs"].as_u64().expect("runs");
    assert_eq!(n, 8);
    assert_eq!(
        overall["completed"].as_u64(),
        fast["runs"].as_u64(),
        "exactly the fast runs complete"
    );
    // The 60 s runs end at the time limit; the cause table says so.
    let causes = table["by_cause"].as_array().expect("causes");
    let time_limit = causes
        .iter()
        .find(|g| g["label"] == "time-limit")
        .expect("a time-limit group");
    assert_eq!(time_limit["runs"], slow["runs"]);
    // The interval is Wilson's for 0 of n: [0, z²/(n + z²)].
    let z2 = 1.959_963_984_540_054f64.powi(2);
    let n_slow = slow["runs"].as_f64().expect("runs");
    let ci = slow["completion_ci95"].as_array().expect("ci");
    assert_eq!(ci[0].as_f64(), Some(0.0));
    assert!((ci[1].as_f64().expect("hi") - z2 / (n_slow + z2)).abs() < 1e-12);
    // The percentiles are those of the lines' own figures (nearest rank), recomputed here.
    let (_, runs) = read(&out);
    let mut sync: Vec<f64> = runs
        .iter()
        .filter(|r| r["set"][0][1] == "60")
        .flat_map(|r| {
            r["summary"]["handovers"]
                .as_array()
                .cloned()
                .unwrap_or_default()
        })
        .filter_map(|h| h["sync_time_s"].as_f64())
        .collect();
    sync.sort_by(f64::total_cmp);
    assert!(!sync.is_empty());
    let nearest = |p: f64| sync[((p / 100.0 * sync.len() as f64).ceil() as usize).max(1) - 1];
    assert_eq!(slow["sync_time_s"]["p50"].as_f64(), Some(nearest(50.0)));
    assert_eq!(slow["sync_time_s"]["p90"].as_f64(), Some(nearest(90.0)));
    // 60 s of latency shows in the sync time: the receiver hears the put-down that late.
    assert!(nearest(50.0) > 40.0, "{sync:?}");
    assert!(fast["sync_time_s"]["p99"].as_f64().expect("p99") < 40.0);
}

#[test]
fn a_run_that_cannot_be_planned_is_a_line_with_outcome_unflown() {
    let out = temp("unflown.jsonl");
    let o = sweep_ok(
        &short(),
        &out,
        &["--runs", "4", "--vary", "planner.max_iterations=1,20000"],
    );
    let (_, runs) = read(&out);
    assert_eq!(runs.len(), 4, "no run is missing: {}", stderr(&o));
    let unflown: Vec<&Value> = runs.iter().filter(|r| r["set"][0][1] == "1").collect();
    assert!(!unflown.is_empty());
    for r in &unflown {
        assert_eq!(r["outcome"], "unflown");
        assert_eq!(r["cause"], "planning");
        assert!(r["summary"].is_null());
        let msg = r["message"].as_str().expect("message");
        assert!(msg.contains("no path found within 1 iterations"), "{msg}");
    }
    // Its command fails the same way, exit code 1.
    let cmd = unflown[0]["command"].as_str().expect("command");
    let words: Vec<&str> = cmd.split_whitespace().skip(1).collect();
    let alone = skyrelay(&words);
    assert_eq!(code(&alone), 1);
    assert!(stdout(&alone).contains("no path found within 1 iterations"));
    let text = stdout(&o);
    assert!(text.contains("cause planning"), "{text}");
}

#[test]
fn bad_input_gets_one_message_and_exit_code_2() {
    let out = temp("bad.jsonl");
    let out_s = out.display().to_string();
    let s = short();
    let cases: &[(&[&str], &str)] = &[
        (
            &["--vary", "comms.latncy_s=0..1"],
            "--vary comms.latncy_s=0..1: the scenario refuses comms.latncy_s=0.0",
        ),
        (&["--vary", "comms.latency_s=0.5..0.5"], "is empty"),
        (
            &["--vary", "comms.latency_s=0.5..0.1"],
            "the upper end 0.1 is below the lower end 0.5",
        ),
        (&["--vary", "comms.loss=0..0.1/0"], "at least 1 step"),
        (
            &["--vary", "comms.link.0.latency_s=0..70"],
            "the scenario refuses comms.link.0.latency_s=70.0",
        ),
        (
            &["--shard", "3/3"],
            "--shard 3/3: shard index 3 is out of range",
        ),
        (&["--vary", "seed=1..9"], "seed of its own"),
        (
            &["--vary", "comms.loss=0..0.1", "--vary", "comms.loss=0,1"],
            "varied twice",
        ),
        (
            &["--vary", "comms.loss=0..0.1", "--set", "comms.loss=0"],
            "also fixed with --set",
        ),
    ];
    for (args, want) in cases {
        let mut all = vec!["sweep", s.as_str(), "--runs", "3", "--out", out_s.as_str()];
        all.extend_from_slice(args);
        let o = skyrelay(&all);
        let err = stderr(&o);
        assert_eq!(code(&o), 2, "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: want `{want}` in {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(
            err.lines().filter(|l| l.starts_with("error:")).count(),
            1,
            "{args:?}: one message: {err}"
        );
        assert!(
            !out.exists(),
            "{args:?}: nothing written before the input is valid"
        );
    }
}

#[test]
fn resume_refuses_another_sweeps_file_and_an_existing_file_needs_it() {
    let out = temp("resume-other.jsonl");
    let out_s = out.display().to_string();
    sweep_ok(
        &short(),
        &out,
        &["--runs", "2", "--vary", "comms.latency_s=0..0.2"],
    );
    let before = std::fs::read(&out).expect("file");
    // Without --resume an existing file is refused.
    let o = skyrelay(&[
        "sweep",
        &short(),
        "--runs",
        "2",
        "--vary",
        "comms.latency_s=0..0.2",
        "--out",
        &out_s,
    ]);
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).contains("the file exists; add --resume"),
        "{}",
        stderr(&o)
    );
    let (relay, short) = (relay(), short());
    let cases: &[(&str, &[&str], &str)] = &[
        (
            &relay,
            &["--vary", "comms.latency_s=0..0.2"],
            "holds another sweep: it holds scenario sweep-short, not relay",
        ),
        (
            &short,
            &["--vary", "comms.loss=0..0.01"],
            "holds another sweep: it varies [comms.latency_s=0..0.2], not \
             [comms.loss=0..0.01]",
        ),
        (
            &short,
            &["--vary", "comms.latency_s=0..0.2", "--shard", "1/2"],
            "holds shard 0/1, not 1/2",
        ),
    ];
    for (scenario, args, want) in cases {
        let mut all = vec![
            "sweep",
            scenario,
            "--runs",
            "2",
            "--out",
            out_s.as_str(),
            "--resume",
        ];
        all.extend_from_slice(args);
        let o = skyrelay(&all);
        let err = stderr(&o);
        assert_eq!(code(&o), 2, "{args:?}: {err}");
        assert!(err.contains(want), "want `{want}` in {err}");
        assert_eq!(
            std::fs::read(&out).expect("file"),
            before,
            "the file is untouched"
        );
    }
}

#[test]
fn resume_runs_only_what_is_missing_and_cuts_a_torn_last_line() {
    let full = temp("resume-full.jsonl");
    let args = [
        "--runs",
        "6",
        "--jobs",
        "2",
        "--vary",
        "comms.link.0.latency_s=0..0.3",
    ];
    sweep_ok(&short(), &full, &args);
    let (_, want) = read(&full);
    // An interrupted sweep: the header, three whole lines and half of the fourth.
    let text = std::fs::read_to_string(&full).expect("file");
    let lines: Vec<&str> = text.lines().collect();
    let cut = temp("resume-cut.jsonl");
    let mut partial = lines[..4].join("\n");
    partial.push('\n');
    partial.push_str(&lines[4][..lines[4].len() / 2]);
    std::fs::write(&cut, partial).expect("write");
    let o = sweep_ok(&short(), &cut, &[&args[..], &["--resume"]].concat());
    let err = stderr(&o);
    assert!(err.contains("cutting a torn last line"), "{err}");
    assert!(
        err.contains("3 runs on 2 threads") && err.contains("(3 already in the file)"),
        "{err}"
    );
    let (_, got) = read(&cut);
    let strip = |r: Vec<Value>| r.into_iter().map(without_wall).collect::<Vec<_>>();
    assert_eq!(strip(got), strip(want));
    // Resuming a complete file runs nothing and changes nothing.
    let before = std::fs::read(&cut).expect("file");
    let o = sweep_ok(&short(), &cut, &[&args[..], &["--resume"]].concat());
    assert!(stderr(&o).contains("0 runs"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&cut).expect("file"), before);
}

#[test]
fn a_panicking_run_is_a_line_and_the_sweep_goes_on() {
    use skyrelay_actors::sweep::{self, SweepConfig, run};
    let out = temp("panic.jsonl");
    let mut cfg = SweepConfig::new(
        Path::new(&short()),
        5,
        Some(2),
        &["comms.link.0.latency_s=0..0.2".to_owned()],
        &[],
        None,
        &out,
        false,
    )
    .expect("valid");
    cfg.progress = false;
    // Run 1 panics on the worker; run 3 panics in a tokio task (as an actor would), which
    // the runtime swallows and the run reports as an error.
    let runner = |req: &run::RunRequest<'_>| -> anyhow::Result<skyrelay_actors::ActorRun> {
        match req.run {
            1 => panic!("injected panic in run {}", req.run),
            3 => {
                let rt = tokio::runtime::Builder::new_current_thread().build()?;
                rt.block_on(async {
                    tokio::spawn(async { panic!("injected panic in a task") }).await
                })?;
                anyhow::bail!("unreachable: the task panicked")
            }
            _ => run::actor_run(req),
        }
    };
    let done = sweep::execute(&cfg, &runner).expect("the sweep goes on");
    assert_eq!((done.ran, done.panicked), (5, 2));
    let (_, runs) = read(&out);
    assert_eq!(indices(&runs), [0, 1, 2, 3, 4]);
    for r in &runs {
        let i = r["run"].as_u64().expect("index");
        match i {
            1 | 3 => {
                assert_eq!(r["outcome"], "panicked", "{r}");
                assert_eq!(r["cause"], "panicked");
                let msg = r["message"].as_str().expect("message");
                let want = if i == 1 {
                    "injected panic in run 1"
                } else {
                    "injected panic in a task"
                };
                assert!(
                    msg.contains(want) && msg.contains("sweep/main.rs:"),
                    "{msg}"
                );
            }
            _ => assert_eq!(r["outcome"], "completed", "{r}"),
        }
    }
    // The table counts them, and the report's exit code says a run broke.
    let o = skyrelay(&["sweep-report", &out.display().to_string()]);
    assert_eq!(code(&o), 1);
    assert!(
        stdout(&o).contains("3 completed, 0 failed, 0 unflown, 2 panicked, 0 error"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn the_slurm_array_script_runs_every_shard_and_the_report_merges_them() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("sweep-tests/slurm");
    let _ = std::fs::remove_dir_all(&dir);
    for i in 0..3 {
        let o = Command::new("bash")
            .arg(root.join("docs/cluster/sweep.slurm"))
            .env("SLURM_ARRAY_TASK_ID", i.to_string())
            .env("SLURM_ARRAY_TASK_COUNT", "3")
            .env("SKYRELAY", env!("CARGO_BIN_EXE_skyrelay"))
            .env("SCENARIO", short())
            .env("RUNS", "6")
            .env("OUT_DIR", &dir)
            .output()
            .expect("bash runs");
        assert_eq!(code(&o), 0, "task {i}: {}", stderr(&o));
    }
    let o = Command::new("bash")
        .arg(root.join("docs/cluster/sweep-report.slurm"))
        .env("SKYRELAY", env!("CARGO_BIN_EXE_skyrelay"))
        .env("OUT_DIR", &dir)
        .output()
        .expect("bash runs");
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(
        stdout(&o).contains("6 of 6 runs, shards 0/3 1/3 2/3"),
        "{}",
        stdout(&o)
    );
    let table: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sweep.json")).expect("json"))
            .expect("JSON table");
    assert_eq!(table["runs"], 6);
    assert!(dir.join("sweep.svg").exists());
}

#[test]
fn the_readme_shows_the_cluster_files_as_they_are() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let readme = std::fs::read_to_string(root.join("README.md")).expect("README");
    for file in ["docs/cluster/sweep.slurm", "docs/cluster/sweep-job.yaml"] {
        let text = std::fs::read_to_string(root.join(file)).expect("cluster file");
        assert!(
            readme.contains(text.trim_end()),
            "README.md must show {file} as it is (copy it into the Sweeps section)"
        );
    }
}

#[test]
fn drops_and_contacts_count_the_runs_that_have_them() {
    let bins_of = |out: &Path| -> Vec<Value> {
        let o = skyrelay(&["sweep-report", &out.display().to_string(), "--json"]);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        let table: Value = serde_json::from_slice(&o.stdout).expect("JSON table");
        table["by_key"][0]["bins"].as_array().expect("bins").clone()
    };
    // Without the 5 cm lift the gripped payload's weight comes on at once: UAV1 sags into
    // its pickup block (README, "The pickup"), a contact in every such run.
    let out = temp("contacts.jsonl");
    sweep_ok(
        &short(),
        &out,
        &["--runs", "4", "--vary", "payload.lift_m=0,0.05"],
    );
    let bins = bins_of(&out);
    let (_, runs) = read(&out);
    for (bin, value) in bins.iter().zip(["0", "0.05"]) {
        let mine: Vec<&Value> = runs.iter().filter(|r| r["set"][0][1] == value).collect();
        let contacts = |r: &&Value| r["summary"]["safety"]["contacts"].as_array().map(Vec::len);
        let with = mine.iter().filter(|r| contacts(r) > Some(0)).count() as u64;
        let episodes: u64 = mine.iter().map(|r| contacts(r).expect("list") as u64).sum();
        assert_eq!(bin["runs"].as_u64(), Some(mine.len() as u64));
        assert_eq!(bin["with_contact"].as_u64(), Some(with), "{bin}");
        assert_eq!(bin["contacts"].as_u64(), Some(episodes), "{bin}");
    }
    assert_eq!(
        bins[0]["with_contact"], bins[0]["runs"],
        "lift 0: every run touches"
    );
    assert_eq!(bins[0]["completed"], 0);
    assert_eq!(bins[1]["with_contact"], 0);
    // The article's distance trigger releases on distance alone: with the receiver's 1 s
    // radio the payload falls (scenarios/mid-air.toml); two-phase waits for the grip.
    let mid_air = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios/mid-air.toml")
        .display()
        .to_string();
    let out = temp("drops.jsonl");
    sweep_ok(
        &mid_air,
        &out,
        &[
            "--runs",
            "4",
            "--vary",
            "handover.protocol=two-phase,distance-trigger",
        ],
    );
    let bins = bins_of(&out);
    let (_, runs) = read(&out);
    for (bin, value) in bins.iter().zip(["two-phase", "distance-trigger"]) {
        let dropped = runs
            .iter()
            .filter(|r| r["set"][0][1] == value && r["summary"]["payload"]["dropped"] == true)
            .count() as u64;
        assert_eq!(bin["payload_dropped"].as_u64(), Some(dropped), "{bin}");
    }
    assert_eq!(bins[0]["payload_dropped"], 0, "two-phase never drops");
    assert!(bins[1]["payload_dropped"].as_u64() > Some(0), "{}", bins[1]);
}
