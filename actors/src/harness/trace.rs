//! Tracing in tests: a run's tracing events captured with their simulated timestamps and the
//! spans they were emitted in (one per actor: `uav{uav=uav1}`, `estimator{uav=uav2}`,
//! `coordinator`, `planner`, `radio`), for a test to assert on.
//!
//! The harness installs the capture for its own runtime only (thread-local dispatch, set on
//! every worker thread of a multi-thread runtime), so tests running side by side never see
//! each other's events and the process's global subscriber is left alone.

use std::fmt::Write as _;
use std::sync::{Arc, Mutex, OnceLock, PoisonError};

use tracing::field::{Field, Visit};
use tracing::span::{Attributes, Id};
use tracing::{Dispatch, Event, Level, Subscriber};
use tracing_subscriber::Layer;
use tracing_subscriber::layer::{Context, SubscriberExt as _};
use tracing_subscriber::registry::LookupSpan;

use crate::logging::{SimClock, build_filter};

/// One captured tracing event.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceRecord {
    /// Simulated time at the start of the tick it was emitted in [s].
    pub time_s: f64,
    /// Its level.
    pub level: Level,
    /// Its target (module path, e.g. `skyrelay_actors::uav`).
    pub target: String,
    /// Its spans, outermost first.
    pub spans: Vec<TraceSpan>,
    /// The message.
    pub message: String,
    /// The other fields, in the order written, values as `Debug` prints them.
    pub fields: Vec<(String, String)>,
}

/// A span around a captured event.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceSpan {
    /// Its name (`uav`, `estimator`, `coordinator`, `planner`, `radio`).
    pub name: String,
    /// Its fields (`uav = "uav1"`).
    pub fields: Vec<(String, String)>,
}

impl TraceRecord {
    /// Whether it was emitted inside a span called `name`.
    pub fn in_span(&self, name: &str) -> bool {
        self.spans.iter().any(|s| s.name == name)
    }

    /// Whether it was emitted inside the span of actor `name` for UAV `uav` (a span
    /// `name{uav=uav}`: `in_actor("uav", "uav1")`, `in_actor("estimator", "uav2")`).
    pub fn in_actor(&self, name: &str, uav: &str) -> bool {
        self.spans
            .iter()
            .any(|s| s.name == name && s.fields.iter().any(|(k, v)| k == "uav" && v == uav))
    }

    /// The value of field `name` (strings without their quotes).
    pub fn field(&self, name: &str) -> Option<&str> {
        self.fields
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }
}

/// The events captured so far; cheap to clone, every clone sees the same log.
#[derive(Debug, Clone, Default)]
pub struct TraceLog(Arc<Mutex<Vec<TraceRecord>>>);

impl TraceLog {
    /// A copy of every record so far, in emission order.
    pub fn records(&self) -> Vec<TraceRecord> {
        self.0
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone()
    }

    /// The records whose message contains `text`.
    pub fn containing(&self, text: &str) -> Vec<TraceRecord> {
        self.records()
            .into_iter()
            .filter(|r| r.message.contains(text))
            .collect()
    }

    fn push(&self, r: TraceRecord) {
        self.0
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .push(r);
    }
}

/// A dispatch that captures into a new [`TraceLog`], filtered by `directives` (`RUST_LOG`
/// syntax: `"info"`, `"debug,skyrelay_actors::planner=warn"`), stamped by `clock`.
pub fn capture(directives: &str, clock: SimClock) -> anyhow::Result<(Dispatch, TraceLog)> {
    // tracing-core asks only the current thread's dispatcher about a new callsite while a
    // single dispatcher is registered, and caches the answer for every thread: a callsite
    // first hit by another test's thread (no subscriber: "never") would stay silent here.
    // A second registered dispatcher, kept for the process, makes it ask all of them.
    static SECOND: OnceLock<Dispatch> = OnceLock::new();
    SECOND.get_or_init(|| Dispatch::new(tracing::subscriber::NoSubscriber::default()));
    let log = TraceLog::default();
    let layer = CaptureLayer {
        log: log.clone(),
        clock,
    }
    .with_filter(build_filter(Some(directives))?);
    let subscriber = tracing_subscriber::registry().with(layer);
    Ok((Dispatch::new(subscriber), log))
}

struct CaptureLayer {
    log: TraceLog,
    clock: SimClock,
}

/// A span's fields, kept in its extensions.
struct SpanFields(Vec<(String, String)>);

#[derive(Default)]
struct Fields {
    message: String,
    fields: Vec<(String, String)>,
}

impl Visit for Fields {
    fn record_str(&mut self, field: &Field, value: &str) {
        if field.name() == "message" {
            self.message = value.to_owned();
        } else {
            self.fields
                .push((field.name().to_owned(), value.to_owned()));
        }
    }

    fn record_debug(&mut self, field: &Field, value: &dyn std::fmt::Debug) {
        let mut text = String::new();
        let _ = write!(text, "{value:?}");
        if field.name() == "message" {
            self.message = text;
        } else {
            self.fields.push((field.name().to_owned(), text));
        }
    }
}

impl<S: Subscriber + for<'a> LookupSpan<'a>> Layer<S> for CaptureLayer {
    fn on_new_span(&self, attrs: &Attributes<'_>, id: &Id, ctx: Context<'_, S>) {
        let mut fields = Fields::default();
        attrs.record(&mut fields);
        if let Some(span) = ctx.span(id) {
            span.extensions_mut().insert(SpanFields(fields.fields));
        }
    }

    fn on_event(&self, event: &Event<'_>, ctx: Context<'_, S>) {
        let mut fields = Fields::default();
        event.record(&mut fields);
        let spans = ctx
            .event_scope(event)
            .map(|scope| {
                scope
                    .from_root()
                    .map(|span| TraceSpan {
                        name: span.name().to_owned(),
                        fields: span
                            .extensions()
                            .get::<SpanFields>()
                            .map(|f| f.0.clone())
                            .unwrap_or_default(),
                    })
                    .collect()
            })
            .unwrap_or_default();
        let meta = event.metadata();
        self.log.push(TraceRecord {
            time_s: self.clock.seconds(),
            level: *meta.level(),
            target: meta.target().to_owned(),
            spans,
            message: fields.message,
            fields: fields.fields,
        });
    }
}
