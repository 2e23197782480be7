//! The live viewer: spawning one, connecting to one, one that goes away mid-run; the flags that
//! choose them.

use super::*;

#[test]
fn run_spawn_without_a_display_fails_at_once_and_says_so() {
    // A `rerun` on PATH that would never open a window (and never exit on its own).
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fake-rerun");
    std::fs::create_dir_all(&dir).expect("mkdir");
    let exe = dir.join("rerun");
    std::fs::write(&exe, "#!/bin/sh\nsleep 600\n").expect("write");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        std::fs::set_permissions(&exe, std::fs::Permissions::from_mode(0o755)).expect("chmod");
    }
    let t0 = std::time::Instant::now();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_skyrelay"))
        .args(["run", &paper_test1(), "--spawn"])
        .env("RUST_LOG", "warn")
        .env("PATH", format!("{}:/usr/bin:/bin", dir.display()))
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("skyrelay runs");
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no display"), "{err}");
    assert!(t0.elapsed().as_secs() < 30, "took {:?}", t0.elapsed());
}

#[test]
fn save_goes_with_connect_or_spawn_but_spawn_not_with_connect() {
    use clap::Parser as _;
    use skyrelay_actors::cli::{Cli, Command};
    use skyrelay_actors::commands::record_sink;
    let sink = |args: &[&str]| {
        let mut all = vec!["skyrelay", "run", "x.toml"];
        all.extend_from_slice(args);
        let cli = Cli::try_parse_from(all).expect("flags parse");
        let Command::Run(run) = cli.command else {
            panic!("run")
        };
        record_sink(&run.recording)
    };
    assert_eq!(
        sink(&["--connect", "--save", "a.rrd"]).expect("ok"),
        RecordSink::Connect {
            url: skyrelay_actors::recorder::DEFAULT_CONNECT_URL.to_owned(),
            save: Some("a.rrd".into())
        }
    );
    assert_eq!(
        sink(&["--spawn", "--save", "a.rrd"]).expect("ok"),
        RecordSink::Spawn {
            save: Some("a.rrd".into())
        }
    );
    assert_eq!(
        sink(&["--save", "a.rrd"]).expect("ok"),
        RecordSink::Save("a.rrd".into())
    );
    let err = sink(&["--spawn", "--connect"]).expect_err("two viewers");
    assert!(
        err.to_string().contains("only one of --spawn, --connect"),
        "{err}"
    );
}

#[test]
fn a_viewer_that_goes_away_mid_run_costs_the_live_view_only() {
    let Some(mut server) = GrpcServer::start() else {
        eprintln!(
            "SKIPPED: no `rerun` {} CLI to serve gRPC",
            skyrelay_actors::recorder::RERUN_VERSION
        );
        return;
    };
    let file = TempFile::new("run-viewer-gone");
    let path = file.0.display().to_string();
    let url = format!("--connect=rerun+http://127.0.0.1:{}/proxy", server.port);
    // Paced at 40× real time (about 5.5 s for the 220 s mission); the viewer dies after 2 s.
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_skyrelay"))
        .args([
            "run",
            &paper_test1(),
            &url,
            "--save",
            &path,
            "--realtime=40",
        ])
        .env("RUST_LOG", "warn")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("skyrelay runs");
    std::thread::sleep(std::time::Duration::from_secs(2));
    server.kill();
    let o = run.wait_with_output().expect("skyrelay finishes");
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert_eq!(o.status.code(), Some(0), "{out}\n{err}");
    assert!(out.contains("completed"), "the summary is there: {out}");
    assert!(err.contains("the Rerun viewer went away"), "{err}");
    assert!(err.contains("is complete"), "{err}");
    // The file has the whole run.
    let texts = event_texts(&decode(&file.0).chunks);
    assert!(
        texts["events/mission"]
            .iter()
            .any(|t| t.starts_with("mission completed:")),
        "{:?}",
        texts["events/mission"]
    );
}

#[test]
fn run_spawn_without_a_viewer_on_path_exits_2_and_says_how_to_install_it() {
    let empty = Path::new(env!("CARGO_TARGET_TMPDIR")).join("no-rerun-here");
    std::fs::create_dir_all(&empty).expect("mkdir");
    let o = skyrelay(
        &["run", &paper_test1(), "--spawn"],
        Some(&empty.display().to_string()),
    );
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no `rerun` executable on PATH"), "{err}");
    assert!(err.contains("pip install rerun-sdk==0.36.3"), "{err}");
}

#[test]
fn run_connect_with_no_viewer_listening_exits_2_at_once_and_says_so() {
    // A port that was free a moment ago.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free port")
        .port();
    let url = format!("--connect=rerun+http://127.0.0.1:{port}/proxy");
    let o = skyrelay(&["run", &paper_test1(), &url], None);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("nothing listens there"), "{err}");
    assert!(err.contains(&format!("127.0.0.1:{port}")), "{err}");
}

#[test]
fn record_tree_without_a_recording_is_refused() {
    let o = skyrelay(&["run", &paper_test1(), "--record-tree"], None);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--record-tree needs a recording"));
}
