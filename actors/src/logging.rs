//! Diagnostics with `tracing`: filter from `RUST_LOG`, text or JSON on stderr, and timestamps
//! from the **simulated** clock, never the wall clock.
//!
//! * Filter: `RUST_LOG` (directive syntax, e.g. `info,skyrelay_actors::coordinator=debug`),
//!   default [`DEFAULT_FILTER`] = `info,kameo=warn`. kameo's own `actor.*` spans and events
//!   stay quiet unless `RUST_LOG` names `kameo` (`RUST_LOG=debug,kameo=debug`).
//! * Time: the driver writes the simulated time into a [`SimClock`] each step; every line is
//!   stamped with it (`t=  12.340s` in text, `"timestamp":"12.340000"` seconds in JSON).
//! * Conventions for the runtime: one span per actor (`info_span!("uav", uav = %name)`),
//!   info-level events for the story of the mission (phase changes, plans, handover, outcome),
//!   debug-level for every message.

use std::io::IsTerminal as _;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use anyhow::Context as _;
use tracing_subscriber::EnvFilter;
use tracing_subscriber::fmt::MakeWriter;
use tracing_subscriber::fmt::format::Writer;
use tracing_subscriber::fmt::time::FormatTime;

/// Filter used when `RUST_LOG` is unset or empty.
pub const DEFAULT_FILTER: &str = "info,kameo=warn";

/// Output format of the log (`--log-format`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum LogFormat {
    /// Human-readable lines.
    #[default]
    Text,
    /// One JSON object per line (fields flattened, current span included).
    Json,
}

/// Simulated time shared between the driver (writer) and the log formatter (reader), in whole
/// microseconds. Cheap to clone; all clones see the same time.
#[derive(Debug, Clone, Default)]
pub struct SimClock(Arc<AtomicU64>);

impl SimClock {
    /// A clock at `t = 0`.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets the simulated time [µs].
    pub fn set_micros(&self, t_us: u64) {
        self.0.store(t_us, Ordering::Relaxed);
    }

    /// Sets the simulated time [s] (rounded to the microsecond; negative or NaN gives 0).
    pub fn set_seconds(&self, t_s: f64) {
        let us = (t_s * 1e6).round();
        self.set_micros(if us.is_finite() && us > 0.0 {
            us as u64
        } else {
            0
        });
    }

    /// The simulated time [µs].
    pub fn micros(&self) -> u64 {
        self.0.load(Ordering::Relaxed)
    }

    /// The simulated time [s].
    pub fn seconds(&self) -> f64 {
        self.micros() as f64 * 1e-6
    }
}

/// `FormatTime` that prints the [`SimClock`].
#[derive(Debug, Clone)]
struct SimTimer {
    clock: SimClock,
    format: LogFormat,
}

impl FormatTime for SimTimer {
    fn format_time(&self, w: &mut Writer<'_>) -> std::fmt::Result {
        let us = self.clock.micros();
        let (s, frac) = (us / 1_000_000, us % 1_000_000);
        match self.format {
            // Milliseconds are enough to read; fixed width keeps the columns aligned.
            LogFormat::Text => write!(w, "t={s:>5}.{:03}s", frac / 1000),
            // Full microsecond resolution, seconds, for machines.
            LogFormat::Json => write!(w, "{s}.{frac:06}"),
        }
    }
}

/// The filter directives for a `RUST_LOG` value: [`DEFAULT_FILTER`] when unset or blank, and
/// `kameo=warn` appended when the value does not mention kameo.
pub fn filter_directives(rust_log: Option<&str>) -> String {
    match rust_log.map(str::trim) {
        None | Some("") => DEFAULT_FILTER.to_owned(),
        Some(dirs) if dirs.contains("kameo") => dirs.to_owned(),
        Some(dirs) => format!("{dirs},kameo=warn"),
    }
}

/// Parses the filter for a `RUST_LOG` value; a malformed value is an error naming `RUST_LOG`.
pub fn build_filter(rust_log: Option<&str>) -> anyhow::Result<EnvFilter> {
    let dirs = filter_directives(rust_log);
    EnvFilter::builder()
        .parse(&dirs)
        .with_context(|| format!("RUST_LOG: cannot parse the log filter {dirs:?}"))
}

/// A subscriber writing to `writer`; [`init_logging`] uses stderr. Public so tests and tools can
/// capture the output.
pub fn subscriber<W>(
    format: LogFormat,
    clock: SimClock,
    filter: EnvFilter,
    writer: W,
    ansi: bool,
) -> Box<dyn tracing::Subscriber + Send + Sync>
where
    W: for<'w> MakeWriter<'w> + Send + Sync + 'static,
{
    let timer = SimTimer { clock, format };
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(writer)
        .with_target(true)
        .with_timer(timer);
    match format {
        LogFormat::Text => Box::new(builder.with_ansi(ansi).finish()),
        LogFormat::Json => Box::new(
            builder
                .json()
                .flatten_event(true)
                .with_current_span(true)
                .with_span_list(false)
                .finish(),
        ),
    }
}

/// Installs the global subscriber: `RUST_LOG` filter (see [`filter_directives`]), `format` on
/// stderr, timestamps from `clock`. Fails if `RUST_LOG` is malformed or a subscriber is set.
pub fn init_logging(format: LogFormat, clock: SimClock) -> anyhow::Result<()> {
    let rust_log = std::env::var(EnvFilter::DEFAULT_ENV).ok();
    let filter = build_filter(rust_log.as_deref())?;
    let ansi = std::io::stderr().is_terminal();
    let sub = subscriber(format, clock, filter, std::io::stderr, ansi);
    tracing::subscriber::set_global_default(sub)
        .context("a global tracing subscriber is already installed")
}

/// Emits a tracing event at a dynamic [`EventLevel`](crate::story::EventLevel) (the level
/// of a recording event), from the caller's module (so `RUST_LOG` targets keep working):
/// `story_event!(level, parent: &span, k, "text {x}")`.
macro_rules! story_event {
    ($level:expr, $($arg:tt)+) => {
        match $level {
            $crate::story::EventLevel::Trace => ::tracing::trace!($($arg)+),
            $crate::story::EventLevel::Debug => ::tracing::debug!($($arg)+),
            $crate::story::EventLevel::Info => ::tracing::info!($($arg)+),
            $crate::story::EventLevel::Warn => ::tracing::warn!($($arg)+),
            $crate::story::EventLevel::Error | $crate::story::EventLevel::Critical => {
                ::tracing::error!($($arg)+)
            }
        }
    };
}

/// Whether the tracing filter lets an event of this [`EventLevel`](crate::story::EventLevel)
/// through in the caller's module (to skip formatting its text otherwise).
macro_rules! story_enabled {
    ($level:expr) => {
        match $level {
            $crate::story::EventLevel::Trace => ::tracing::enabled!(::tracing::Level::TRACE),
            $crate::story::EventLevel::Debug => ::tracing::enabled!(::tracing::Level::DEBUG),
            $crate::story::EventLevel::Info => ::tracing::enabled!(::tracing::Level::INFO),
            $crate::story::EventLevel::Warn => ::tracing::enabled!(::tracing::Level::WARN),
            $crate::story::EventLevel::Error | $crate::story::EventLevel::Critical => {
                ::tracing::enabled!(::tracing::Level::ERROR)
            }
        }
    };
}

pub(crate) use {story_enabled, story_event};

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    /// Captures everything written, for assertions.
    #[derive(Clone, Default)]
    struct Capture(Arc<Mutex<Vec<u8>>>);

    impl std::io::Write for Capture {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.0
                .lock()
                .map_err(|_| std::io::Error::other("poisoned"))?
                .extend_from_slice(buf);
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    impl<'a> MakeWriter<'a> for Capture {
        type Writer = Capture;
        fn make_writer(&'a self) -> Self::Writer {
            self.clone()
        }
    }

    impl Capture {
        fn text(&self) -> String {
            String::from_utf8(self.0.lock().expect("lock").clone()).expect("utf8")
        }
    }

    fn run_with(format: LogFormat, rust_log: Option<&str>, f: impl FnOnce(&SimClock)) -> String {
        let clock = SimClock::new();
        let out = Capture::default();
        let filter = build_filter(rust_log).expect("filter");
        let sub = subscriber(format, clock.clone(), filter, out.clone(), false);
        tracing::subscriber::with_default(sub, || f(&clock));
        out.text()
    }

    #[test]
    fn default_filter_is_info_with_kameo_quiet() {
        assert_eq!(filter_directives(None), "info,kameo=warn");
        assert_eq!(filter_directives(Some("  ")), "info,kameo=warn");
        assert_eq!(filter_directives(Some("debug")), "debug,kameo=warn");
        assert_eq!(
            filter_directives(Some("debug,kameo=trace")),
            "debug,kameo=trace"
        );
    }

    #[test]
    fn malformed_rust_log_is_an_error_naming_it() {
        let err = build_filter(Some("info,=[=")).expect_err("must not parse");
        assert!(err.to_string().contains("RUST_LOG"), "{err}");
    }

    #[test]
    fn text_lines_carry_the_simulated_time() {
        let out = run_with(LogFormat::Text, None, |clock| {
            clock.set_seconds(12.3456); // printed truncated to the millisecond
            tracing::info!(uav = "uav1", "phase changed");
        });
        assert!(out.contains("t=   12.345s"), "{out}");
        assert!(out.contains("phase changed"), "{out}");
        assert!(out.contains("uav=\"uav1\""), "{out}");
    }

    #[test]
    fn kameo_debug_is_hidden_unless_asked() {
        let quiet = run_with(LogFormat::Text, Some("debug"), |_| {
            tracing::debug!(target: "kameo::actor", "kameo internals");
            tracing::debug!(target: "skyrelay_actors::uav", "our message");
        });
        assert!(!quiet.contains("kameo internals"), "{quiet}");
        assert!(quiet.contains("our message"), "{quiet}");
        let loud = run_with(LogFormat::Text, Some("debug,kameo=debug"), |_| {
            tracing::debug!(target: "kameo::actor", "kameo internals");
        });
        assert!(loud.contains("kameo internals"), "{loud}");
    }

    #[test]
    fn json_lines_parse_and_carry_sim_seconds_and_the_span() {
        let out = run_with(LogFormat::Json, None, |clock| {
            clock.set_micros(1_500_000);
            let span = tracing::info_span!("uav", uav = "uav2");
            let _g = span.enter();
            tracing::info!(k = 75_u64, "attached payload");
        });
        let line = out.lines().next().expect("one line");
        let v: serde_json::Value = serde_json::from_str(line).expect("valid JSON");
        assert_eq!(v["timestamp"], "1.500000");
        assert_eq!(v["message"], "attached payload");
        assert_eq!(v["k"], 75);
        assert_eq!(v["span"]["uav"], "uav2");
        assert_eq!(v["level"], "INFO");
    }

    #[test]
    fn sim_clock_clones_share_the_time() {
        let a = SimClock::new();
        let b = a.clone();
        a.set_seconds(2.5);
        assert_eq!(b.micros(), 2_500_000);
        a.set_seconds(-1.0);
        assert_eq!(b.seconds(), 0.0);
    }
}
