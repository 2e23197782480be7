//! What can go wrong with a recording ([`RecorderError`]), and the viewer a recording needs
//! (its version, how to install it, where a running one listens), which the messages name.

use std::path::PathBuf;

use rerun::RecordingStreamError;

/// Version of the `rerun` crate this recorder is built against; the viewer must match it.
pub const RERUN_VERSION: &str = "0.36.3";

/// The command that installs a matching viewer (it puts `rerun` on `PATH`).
pub const VIEWER_INSTALL_COMMAND: &str = "pip install rerun-sdk==0.36.3";

/// Default address of a running viewer, as `rerun` prints it on start.
pub const DEFAULT_CONNECT_URL: &str = "rerun+http://127.0.0.1:9876/proxy";

/// Why a recording could not be started or written.
#[derive(Debug, thiserror::Error)]
pub enum RecorderError {
    /// `--spawn` but no `rerun` executable on `PATH`.
    #[error(
        "cannot spawn the Rerun viewer: no `rerun` executable on PATH. Install the viewer that \
         matches this build with `{VIEWER_INSTALL_COMMAND}` (or record with --save FILE.rrd and \
         open it later)"
    )]
    ViewerNotFound,
    /// The `.rrd` file could not be created.
    #[error("cannot write the recording to {path}: {source}")]
    Save {
        /// The requested file.
        path: PathBuf,
        /// What went wrong.
        #[source]
        source: RecordingStreamError,
    },
    /// The connect URL is not a Rerun proxy URL.
    #[error(
        "cannot connect to the Rerun viewer at {url:?}: {source} (expected something like \
         {DEFAULT_CONNECT_URL})"
    )]
    Connect {
        /// The URL given.
        url: String,
        /// What went wrong.
        #[source]
        source: RecordingStreamError,
    },
    /// Nothing accepts connections at the `--connect` address. (rerun's gRPC sink would wait
    /// for a viewer forever once its queue is full, so this is checked before the run.)
    #[error(
        "cannot connect to the Rerun viewer at {url:?}: nothing listens there. Start a viewer \
         with `rerun` (from `{VIEWER_INSTALL_COMMAND}`), or record with --save FILE.rrd"
    )]
    NoViewer {
        /// The URL given.
        url: String,
    },
    /// `--spawn` on a machine without a display: the viewer could not open a window.
    #[error(
        "cannot spawn the Rerun viewer: no display (neither DISPLAY nor WAYLAND_DISPLAY is set). \
         Record with --save FILE.rrd and open it where there is a screen, or start `rerun` \
         yourself and use --connect"
    )]
    NoDisplay,
    /// Spawning the viewer failed for another reason.
    #[error("cannot spawn the Rerun viewer: {0}")]
    Spawn(#[source] RecordingStreamError),
    /// The input records do not match the scene (wrong number of UAVs, links, …).
    #[error("recorder input: {field}: {problem}")]
    Input {
        /// Which field of the input is wrong, e.g. `frame.uavs`.
        field: &'static str,
        /// What is wrong with it.
        problem: String,
    },
    /// Rerun refused to serialise or send data.
    #[error("rerun: {0}")]
    Rerun(#[from] RecordingStreamError),
    /// Rerun could not serialise a component batch.
    #[error("rerun serialisation: {0}")]
    Serialization(#[from] rerun::SerializationError),
    /// Flushing the sink at the end failed.
    #[error("flushing the recording: {0}")]
    Flush(#[from] rerun::sink::SinkFlushError),
    /// A blueprint chunk's Arrow batch could not be cut down (to drop the wall clock).
    #[error("arrow: {0}")]
    Arrow(#[from] rerun::external::arrow::error::ArrowError),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viewer_not_found_error_names_the_install_command() {
        let text = RecorderError::ViewerNotFound.to_string();
        assert!(text.contains("pip install rerun-sdk==0.36.3"), "{text}");
    }

    #[test]
    fn install_command_matches_the_crate_version() {
        assert!(VIEWER_INSTALL_COMMAND.ends_with(RERUN_VERSION));
    }
}
