//! Where a recording goes: nowhere, a `.rrd` file, a spawned viewer, or a running viewer.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use rerun::log::LogMsg;
use rerun::sink::{FileSink, GrpcSink, GrpcSinkConnectionState, LogSink, SinkFlushError};
use rerun::{RecordingStream, RecordingStreamBuilder, RecordingStreamError};

use super::buffers::send_static;
use super::error::{DEFAULT_CONNECT_URL, RecorderError};

/// Application id of every skyrelay recording (the viewer groups recordings by it).
pub const APPLICATION_ID: &str = "skyrelay";

/// Destination of a recording, as chosen on the command line.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum RecordSink {
    /// Record nothing. The recorder does no work at all (`--save`/`--spawn`/`--connect` absent).
    #[default]
    None,
    /// Write a `.rrd` file (`--save PATH`).
    Save(PathBuf),
    /// Start a viewer (the `rerun` binary on `PATH`) and stream to it (`--spawn`), and also
    /// write `save` if given (`--spawn --save PATH`).
    Spawn {
        /// Also write this `.rrd` file.
        save: Option<PathBuf>,
    },
    /// Stream to a viewer that is already running (`--connect [URL]`), e.g.
    /// [`DEFAULT_CONNECT_URL`], and also write `save` if given (`--connect --save PATH`).
    Connect {
        /// The viewer's proxy URL.
        url: String,
        /// Also write this `.rrd` file.
        save: Option<PathBuf>,
    },
}

impl RecordSink {
    /// `--connect` without a URL.
    pub fn connect_default() -> Self {
        Self::Connect {
            url: DEFAULT_CONNECT_URL.to_owned(),
            save: None,
        }
    }

    /// Whether anything is recorded.
    pub fn is_enabled(&self) -> bool {
        !matches!(self, Self::None)
    }

    /// The `.rrd` file written, if any.
    pub fn file(&self) -> Option<&Path> {
        match self {
            Self::None => None,
            Self::Save(path) => Some(path),
            Self::Spawn { save } | Self::Connect { save, .. } => save.as_deref(),
        }
    }

    /// Whether a live viewer is fed (`--spawn`, `--connect`).
    pub fn is_live(&self) -> bool {
        matches!(self, Self::Spawn { .. } | Self::Connect { .. })
    }
}

/// The recording id of a run: `<scenario>-seed<seed>-<input fingerprint, 16 hex digits>`.
///
/// `input_fingerprint` stands for the whole effective input (the validated scenario after
/// command-line overrides, seed included; see `from_mission::input_fingerprint`), so two runs of
/// the same input land in the same viewer slot and two runs that differ in any setting (a
/// `--set`, another seed) get recordings of their own in a running viewer.
pub fn recording_id(scenario: &str, seed: u64, input_fingerprint: u64) -> String {
    format!("{scenario}-seed{seed}-{input_fingerprint:016x}")
}

/// 64-bit FNV-1a of `bytes`: a fixed, documented hash (std's `DefaultHasher` may change
/// between Rust releases, and a recording id must not).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// Whether the machine has a display a viewer window can open on. Linux and the BSDs need
/// `DISPLAY` (X11) or `WAYLAND_DISPLAY`; macOS and Windows always have one.
fn has_display() -> bool {
    if cfg!(any(target_os = "macos", target_os = "windows")) {
        return true;
    }
    ["DISPLAY", "WAYLAND_DISPLAY"]
        .iter()
        .any(|v| std::env::var_os(v).is_some_and(|x| !x.is_empty()))
}

/// A live viewer's gRPC sink that stops sending once the viewer has gone away, and remembers
/// that it did (the run goes on; the `.rrd` file, if any, stays complete).
struct LiveSink {
    inner: GrpcSink,
    lost: Arc<AtomicBool>,
}

impl LogSink for LiveSink {
    fn send(&self, msg: LogMsg) {
        if self.lost.load(Ordering::Relaxed) {
            return;
        }
        if matches!(
            self.inner.status(),
            GrpcSinkConnectionState::Disconnected(_)
        ) {
            self.lost.store(true, Ordering::Relaxed);
            return;
        }
        self.inner.send(msg);
    }

    fn flush_blocking(&self, timeout: Duration) -> Result<(), SinkFlushError> {
        if self.lost.load(Ordering::Relaxed) {
            return Ok(());
        }
        let result = self.inner.flush_blocking(timeout);
        if result.is_err() {
            self.lost.store(true, Ordering::Relaxed);
        }
        // A viewer that went away costs the live view, never the run: reported by `lost`.
        Ok(())
    }

    fn default_batcher_config(&self) -> rerun::log::ChunkBatcherConfig {
        self.inner.default_batcher_config()
    }
}

/// An open recording stream and, for a live viewer, the flag its sink raises when the viewer
/// goes away.
#[derive(Debug)]
pub(crate) struct OpenStream {
    pub(crate) rec: RecordingStream,
    pub(crate) viewer_lost: Option<Arc<AtomicBool>>,
}

/// Looks for an executable called `name` in `PATH`.
fn find_on_path(name: &str) -> Option<PathBuf> {
    find_in(&std::env::var_os("PATH")?, name)
}

/// Looks for an executable called `name` in the directories of the `PATH`-style list `dirs`.
fn find_in(dirs: &std::ffi::OsStr, name: &str) -> Option<PathBuf> {
    std::env::split_paths(dirs)
        .map(|dir| dir.join(name))
        .find(|candidate| is_executable(candidate))
}

#[cfg(unix)]
fn is_executable(path: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt as _;
    path.metadata()
        .map(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
        .unwrap_or(false)
}

#[cfg(not(unix))]
fn is_executable(path: &Path) -> bool {
    path.is_file() || path.with_extension("exe").is_file()
}

/// Runs `f` on a short-lived thread of its own, outside any tokio runtime.
///
/// rerun 0.36's gRPC sink (`--spawn`, `--connect`) hands its first message over with tokio's
/// `blocking_send` on the thread that creates the stream, and that panics on a thread that
/// drives a tokio runtime (as `skyrelay run` does: "Cannot block the current thread from within
/// a runtime", then an abort). Later messages go through the stream's own sink thread.
fn outside_runtime<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    std::thread::scope(|scope| match scope.spawn(f).join() {
        Ok(value) => value,
        Err(panic) => std::panic::resume_unwind(panic),
    })
}

/// Whether something accepts TCP connections at `host:port` (within 2 s).
fn accepts_connections(host: &str, port: u16) -> bool {
    use std::net::{TcpStream, ToSocketAddrs as _};
    (host, port).to_socket_addrs().is_ok_and(|mut addrs| {
        addrs.any(|a| TcpStream::connect_timeout(&a, std::time::Duration::from_secs(2)).is_ok())
    })
}

/// Opens the stream for `sink`; `None` for [`RecordSink::None`].
///
/// The builder is `enabled(true)` so that a stray `RERUN=off` in the environment cannot turn an
/// explicit `--save` into a silent no-op. (The recorder sends chunks only, never rows, so they
/// reach the sink in the order they were made, whatever the batcher's wall-clock tick does:
/// `rerun rrd compare` of two runs needs the same order.) The wall-clock `log_time` timeline
/// is switched off before anything is logged. A gRPC stream is created off the caller's thread
/// ([`outside_runtime`]), so this can be called from async code.
pub(crate) fn open_stream(
    sink: &RecordSink,
    id: &str,
) -> Result<Option<OpenStream>, RecorderError> {
    let builder = || {
        RecordingStreamBuilder::new(APPLICATION_ID)
            .recording_id(id.to_owned())
            .enabled(true)
    };
    let (stream, viewer_lost) = match sink {
        RecordSink::None => return Ok(None),
        RecordSink::Save(path) => (
            builder().save(path).map_err(|source| RecorderError::Save {
                path: path.clone(),
                source,
            })?,
            None,
        ),
        RecordSink::Spawn { save } => {
            if find_on_path("rerun").is_none() {
                return Err(RecorderError::ViewerNotFound);
            }
            if !has_display() {
                return Err(RecorderError::NoDisplay);
            }
            let file = open_file(save.as_deref())?;
            let spawned = outside_runtime(|| rerun::spawn(&rerun::SpawnOptions::default()))
                .map_err(|err| match err {
                    rerun::SpawnError::ExecutableNotFoundInPath { .. } => {
                        RecorderError::ViewerNotFound
                    }
                    other => RecorderError::Spawn(RecordingStreamError::SpawnViewer(other)),
                })?;
            let url = format!("rerun+http://127.0.0.1:{}/proxy", spawned.port);
            live_stream(builder(), &url, file)?
        }
        RecordSink::Connect { url, save } => {
            if let Ok(uri) = url.parse::<rerun::external::re_uri::ProxyUri>() {
                let host = uri.origin.host.to_string();
                let host = host.trim_start_matches('[').trim_end_matches(']');
                if !accepts_connections(host, uri.origin.port) {
                    return Err(RecorderError::NoViewer { url: url.clone() });
                }
            }
            let file = open_file(save.as_deref())?;
            live_stream(builder(), url, file)?
        }
    };
    stream.set_log_time_enabled(false);
    stream.set_log_tick_enabled(false);
    // The builder does not send its `RecordingInfo` once an id is set (it would carry the wall
    // clock start time); the name alone is deterministic.
    // Sent as a chunk, like everything else, so that it has a fixed place in the file.
    send_static(
        &stream,
        rerun::EntityPath::properties(),
        &rerun::RecordingInfo::update_fields().with_name(id),
    )?;
    Ok(Some(OpenStream {
        rec: stream,
        viewer_lost,
    }))
}

fn open_file(path: Option<&Path>) -> Result<Option<FileSink>, RecorderError> {
    path.map(|p| {
        FileSink::new(p).map_err(|e| RecorderError::Save {
            path: p.to_owned(),
            source: RecordingStreamError::from(e),
        })
    })
    .transpose()
}

/// A stream to the viewer at `url` (and to `file`), with the viewer watched by a [`LiveSink`].
fn live_stream(
    builder: RecordingStreamBuilder,
    url: &str,
    file: Option<FileSink>,
) -> Result<(RecordingStream, Option<Arc<AtomicBool>>), RecorderError> {
    let uri = url
        .parse::<rerun::external::re_uri::ProxyUri>()
        .map_err(|e| RecorderError::Connect {
            url: url.to_owned(),
            source: RecordingStreamError::from(e),
        })?;
    let lost = Arc::new(AtomicBool::new(false));
    let stream = outside_runtime(|| {
        let mut sinks: Vec<Box<dyn LogSink>> = vec![Box::new(LiveSink {
            inner: GrpcSink::new(uri),
            lost: Arc::clone(&lost),
        })];
        if let Some(file) = file {
            sinks.push(Box::new(file));
        }
        builder.set_sinks(sinks)
    })
    .map_err(|source| RecorderError::Connect {
        url: url.to_owned(),
        source,
    })?;
    Ok((stream, Some(lost)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_blocking_send_inside_a_runtime_works_through_outside_runtime() {
        // What rerun's gRPC sink does when a stream is created (it would panic in place).
        let rt = tokio::runtime::Builder::new_current_thread()
            .build()
            .expect("runtime");
        rt.block_on(async {
            let (tx, mut rx) = tokio::sync::mpsc::channel(1);
            outside_runtime(|| tx.blocking_send(7)).expect("sent");
            assert_eq!(rx.recv().await, Some(7));
        });
    }

    #[test]
    fn recording_id_names_scenario_seed_and_input() {
        assert_eq!(
            recording_id("paper-test1", 42, 0xabc),
            "paper-test1-seed42-0000000000000abc"
        );
        assert_ne!(
            recording_id("paper-test1", 42, 1),
            recording_id("paper-test1", 42, 2)
        );
    }

    #[test]
    fn fnv1a64_matches_the_reference_values() {
        // From the FNV reference test suite.
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[cfg(unix)]
    #[test]
    fn the_viewer_is_found_only_as_an_executable_file_on_the_path() {
        use std::os::unix::fs::PermissionsExt as _;
        let dir = std::env::temp_dir().join(format!("skyrelay-path-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let exe = dir.join("rerun");
        std::fs::write(&exe, "#!/bin/sh\n").expect("write");
        let list = std::env::join_paths([Path::new("/nonexistent"), &dir]).expect("join");
        std::fs::set_permissions(&exe, std::fs::Permissions::from_mode(0o644)).expect("chmod");
        assert_eq!(find_in(&list, "rerun"), None, "not executable");
        std::fs::set_permissions(&exe, std::fs::Permissions::from_mode(0o755)).expect("chmod");
        assert_eq!(find_in(&list, "rerun"), Some(exe));
        assert_eq!(find_in(&list, "rerun-other"), None);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn none_sink_opens_no_stream() {
        let stream = open_stream(&RecordSink::None, "x");
        assert!(matches!(stream, Ok(None)));
    }

    #[test]
    fn a_bad_connect_url_is_a_connect_error() {
        let err = open_stream(
            &RecordSink::Connect {
                url: "not a url".into(),
                save: None,
            },
            "x",
        );
        assert!(matches!(err, Err(RecorderError::Connect { .. })), "{err:?}");
    }
}
