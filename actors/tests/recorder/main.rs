//! Behaviour tests of the Rerun recorder, one module per topic: a recording is written to a
//! `.rrd` file and read back with rerun's own decoder (`re_log_encoding::DecoderApp`, reached
//! through `rerun::external` with the `sdk` feature).
//!
//! * [`synthetic`]: what a recording of the synthetic mission holds, and that it is reproducible;
//! * [`layout`]: the viewer layout: plots, trails, event tabs, the tab it opens on;
//! * [`runs`]: recordings of the real simulator (`skyrelay run --save`);
//! * [`viewers`]: the live viewer: spawning, connecting, one that goes away.

mod layout;
mod runs;
mod synthetic;
mod viewers;

use std::collections::{BTreeMap, BTreeSet};
use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};

use rerun::external::arrow::array::{Array as _, AsArray as _};
use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};
use rerun::{StoreKind, TimelineName};
use skyrelay_actors::recorder::synthetic::SyntheticMission;
use skyrelay_actors::recorder::{
    RecordSink, Recorder, RecorderError, RecorderOptions, SIM_TIME, STEP, recording_id,
};

/// A fresh path in the system temp directory (removed by [`TempFile`]'s drop).
struct TempFile(PathBuf);

impl TempFile {
    fn new(tag: &str) -> Self {
        let name = format!("skyrelay-recorder-{tag}-{}.rrd", std::process::id());
        let path = std::env::temp_dir().join(name);
        let _ = std::fs::remove_file(&path);
        Self(path)
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// A recorder saving `mission`'s scene to `path`.
fn saving(path: &Path, mission: &SyntheticMission, options: RecorderOptions) -> Recorder {
    Recorder::start(&RecordSink::Save(path.to_owned()), &mission.scene, options)
        .expect("start recorder")
}

/// Records the synthetic mission (`duration_s` at 50 Hz) into `path`.
fn record(path: &Path, duration_s: f64, options: RecorderOptions) -> SyntheticMission {
    let mission = SyntheticMission::new(duration_s, 50.0);
    let mut recorder = saving(path, &mission, options);
    assert!(recorder.is_enabled());
    for plan in &mission.plans {
        recorder.record_plan(plan).expect("plan");
    }
    let events = mission.events();
    let mut next = 0;
    for k in 0..mission.frame_count() {
        let frame = mission.frame(k);
        while next < events.len() && events[next].step <= frame.step {
            recorder.record_event(&events[next]).expect("event");
            next += 1;
        }
        recorder.record_frame(&frame).expect("frame");
    }
    for event in &events[next..] {
        recorder.record_event(event).expect("event");
    }
    recorder.finish().expect("finish");
    mission
}

/// What a decoded file holds.
struct Decoded {
    recording_ids: BTreeSet<String>,
    blueprint_ids: BTreeSet<String>,
    chunks: Vec<Chunk>,
    blueprint_chunks: Vec<Chunk>,
    activations: usize,
    /// For each layout's activation, how many temporal chunks of the recording came before it.
    temporal_chunks_before_activation: Vec<usize>,
}

fn decode(path: &Path) -> Decoded {
    let reader = BufReader::new(File::open(path).expect("open rrd"));
    let mut out = Decoded {
        recording_ids: BTreeSet::new(),
        blueprint_ids: BTreeSet::new(),
        chunks: Vec::new(),
        blueprint_chunks: Vec::new(),
        activations: 0,
        temporal_chunks_before_activation: Vec::new(),
    };
    for msg in DecoderApp::decode_lazy(reader) {
        match msg.expect("decode message") {
            LogMsg::SetStoreInfo(info) => match info.info.store_id.kind() {
                StoreKind::Recording => {
                    out.recording_ids
                        .insert(info.info.store_id.recording_id().to_string());
                }
                StoreKind::Blueprint => {
                    // Only the newest blueprint counts (the end's, with the event tabs).
                    if out
                        .blueprint_ids
                        .insert(info.info.store_id.recording_id().to_string())
                    {
                        out.blueprint_chunks.clear();
                    }
                }
            },
            LogMsg::ArrowMsg(store_id, arrow_msg) => {
                let chunk = Chunk::from_arrow_msg(&arrow_msg).expect("chunk from arrow");
                match store_id.kind() {
                    StoreKind::Recording => out.chunks.push(chunk),
                    StoreKind::Blueprint => out.blueprint_chunks.push(chunk),
                }
            }
            LogMsg::BlueprintActivationCommand(_) => {
                out.activations += 1;
                let before = out.chunks.iter().filter(|c| !c.is_static()).count();
                out.temporal_chunks_before_activation.push(before);
            }
        }
    }
    out
}

fn entities(chunks: &[Chunk]) -> BTreeSet<String> {
    chunks
        .iter()
        .map(|c| {
            c.entity_path()
                .to_string()
                .trim_start_matches('/')
                .to_owned()
        })
        .collect()
}

/// `text` without the `"<source>: "` the recorder puts in front (the source is the entity's last
/// path part); panics if it is missing.
fn without_source(entity: &str, text: &str) -> String {
    let part = entity.rsplit('/').next().unwrap_or(entity);
    match text.split_once(": ") {
        Some((source, rest)) if skyrelay_actors::recorder::layout::sanitize(source) == part => {
            rest.to_owned()
        }
        _ => panic!("{entity}: {text:?} does not start with its source"),
    }
}

/// All texts of the `TextLog` rows, per entity, without the source in front.
fn event_texts(chunks: &[Chunk]) -> BTreeMap<String, Vec<String>> {
    let text = rerun::TextLog::descriptor_text().component;
    let mut out: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for chunk in chunks {
        let Some(column) = chunk.components().get(text) else {
            continue;
        };
        let strings = column.list_array.values().as_string::<i32>();
        let entry = out
            .entry(
                chunk
                    .entity_path()
                    .to_string()
                    .trim_start_matches('/')
                    .to_owned(),
            )
            .or_default();
        for i in 0..strings.len() {
            entry.push(without_source(
                chunk.entity_path().to_string().as_str(),
                strings.value(i),
            ));
        }
    }
    out
}

/// `(level, text)` of every `TextLog` row, per entity, without the source in front.
fn event_rows(chunks: &[Chunk]) -> BTreeMap<String, Vec<(String, String)>> {
    let text = rerun::TextLog::descriptor_text().component;
    let level = rerun::TextLog::descriptor_level().component;
    let mut out: BTreeMap<String, Vec<(String, String)>> = BTreeMap::new();
    for chunk in chunks {
        let (Some(texts), Some(levels)) =
            (chunk.components().get(text), chunk.components().get(level))
        else {
            continue;
        };
        let texts = texts.list_array.values().as_string::<i32>();
        let levels = levels.list_array.values().as_string::<i32>();
        assert_eq!(texts.len(), levels.len(), "one level per text");
        let entry = out
            .entry(
                chunk
                    .entity_path()
                    .to_string()
                    .trim_start_matches('/')
                    .to_owned(),
            )
            .or_default();
        for i in 0..texts.len() {
            entry.push((
                levels.value(i).to_owned(),
                without_source(chunk.entity_path().to_string().as_str(), texts.value(i)),
            ));
        }
    }
    out
}

/// A description of every row, independent of chunk boundaries, chunk ids and row ids: entity,
/// static or not, each timeline's value, and each component's cell.
fn canonical_rows(chunks: &[Chunk]) -> Vec<String> {
    let mut rows = Vec::new();
    for chunk in chunks {
        let timelines: BTreeMap<String, Vec<i64>> = chunk
            .timelines()
            .iter()
            .map(|(name, col)| (name.to_string(), col.times_raw().to_vec()))
            .collect();
        let components: BTreeMap<String, _> = chunk
            .components()
            .iter()
            .map(|(id, col)| (id.to_string(), col.list_array.clone()))
            .collect();
        for i in 0..chunk.num_rows() {
            let mut row = format!("{} static={}", chunk.entity_path(), chunk.is_static());
            for (name, times) in &timelines {
                row.push_str(&format!(" {name}={}", times[i]));
            }
            for (id, array) in &components {
                if array.is_valid(i) {
                    row.push_str(&format!(" {id}={:?}", array.value(i)));
                }
            }
            rows.push(row);
        }
    }
    rows.sort();
    rows
}

/// The cells of component `component` per entity of `chunks`, each as the list array's value.
fn cells(
    chunks: &[Chunk],
    component: rerun::ComponentIdentifier,
) -> BTreeMap<String, Vec<std::sync::Arc<dyn rerun::external::arrow::array::Array>>> {
    let mut out: BTreeMap<String, Vec<_>> = BTreeMap::new();
    for chunk in chunks {
        if let Some(column) = chunk.components().get(component) {
            for i in 0..column.list_array.len() {
                if column.list_array.is_valid(i) {
                    out.entry(chunk.entity_path().to_string())
                        .or_default()
                        .push(column.list_array.value(i));
                }
            }
        }
    }
    out
}

/// The rows of `entity` whose text starts with `prefix`, as `(level, text)`.
fn rows_starting<'a>(
    rows: &'a BTreeMap<String, Vec<(String, String)>>,
    entity: &str,
    prefix: &str,
) -> Vec<&'a (String, String)> {
    rows.get(entity)
        .map(|r| r.iter().filter(|(_, t)| t.starts_with(prefix)).collect())
        .unwrap_or_default()
}

// ---- `skyrelay run --save`: the real simulator's recording --------------------------------

fn skyrelay(args: &[&str], path_env: Option<&str>) -> std::process::Output {
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_skyrelay"));
    cmd.args(args).env("RUST_LOG", "warn");
    if let Some(p) = path_env {
        cmd.env("PATH", p);
    }
    cmd.output().expect("the skyrelay binary runs")
}

fn paper_test1() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios/paper-test1.toml")
        .display()
        .to_string()
}

fn save_run(file: &TempFile) {
    let path = file.0.display().to_string();
    let o = skyrelay(&["run", &paper_test1(), "--save", &path], None);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// The `rerun` CLI on PATH, if it is the pinned version (`pip install rerun-sdk==0.36.3`).
fn rerun_cli() -> Option<std::process::Command> {
    let out = std::process::Command::new("rerun")
        .arg("--version")
        .output()
        .ok()?;
    let version = String::from_utf8_lossy(&out.stdout).into_owned();
    if !version.contains(skyrelay_actors::recorder::RERUN_VERSION) {
        eprintln!(
            "SKIPPED: `rerun --version` says {version:?}, not {}",
            skyrelay_actors::recorder::RERUN_VERSION
        );
        return None;
    }
    Some(std::process::Command::new("rerun"))
}

/// `rerun rrd compare A B`: its exit status and output.
fn rrd_compare(a: &Path, b: &Path) -> Option<std::process::Output> {
    let mut cmd = rerun_cli()?;
    Some(
        cmd.args(["rrd", "compare"])
            .arg(a)
            .arg(b)
            .output()
            .expect("rerun rrd compare runs"),
    )
}

/// A headless Rerun gRPC server on a free port, killed on drop.
struct GrpcServer {
    child: std::process::Child,
    port: u16,
}

impl GrpcServer {
    fn start() -> Option<Self> {
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .ok()?
            .port();
        let mut cmd = rerun_cli()?;
        // Its own process group: `rerun` from pip is a wrapper that starts the server as a
        // child, and both must go.
        #[cfg(unix)]
        std::os::unix::process::CommandExt::process_group(&mut cmd, 0);
        let child = cmd
            .args(["--serve-grpc", "--port", &port.to_string()])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .ok()?;
        let server = Self { child, port };
        for _ in 0..100 {
            if std::net::TcpStream::connect(("127.0.0.1", port)).is_ok() {
                return Some(server);
            }
            std::thread::sleep(std::time::Duration::from_millis(100));
        }
        None
    }
}

impl GrpcServer {
    /// Kills the server's process group (the wrapper and the server it started).
    fn kill(&mut self) {
        let _ = std::process::Command::new("kill")
            .args(["-9", "--", &format!("-{}", self.child.id())])
            .stderr(std::process::Stdio::null())
            .status();
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for GrpcServer {
    fn drop(&mut self) {
        self.kill();
    }
}
