//! The link actor: the radio between the ground and every UAV.
//!
//! A thin wrapper around [`skyrelay::mission::RadioLink`] (per-UAV latency, jitter, loss and
//! outages, seeded). Every radio message of the mission (UAV ↔ coordinator, coordinator →
//! estimator) is handed to it at the end of a tick and comes back out at the start of the tick
//! it is due in, sorted by `(due_tick, seq)`. The driver talks to it with one [`Exchange`] per
//! tick: "here is what was sent at the end of tick k; give me what is due at tick k + 1", which
//! performs exactly the calls of the plain loop (`outage_events(k)`, `send(k, ..)` per message,
//! then `deliver(k + 1)`).
//!
//! What the core reports about messages that do not arrive on time and about scheduled outages
//! ([`LinkEvent`]) goes to the tracing log (the wording of [`crate::recording`]) and, when a
//! recording is on, is collected for the recorder and handed out with [`LinkStatsRequest`].

use kameo::prelude::*;
use skyrelay::mission::{LinkEvent, LinkStats, RadioLink, RadioMessage};

use crate::logging::{story_enabled, story_event};
use crate::protocol::{Deliver, Exchange, LinkStatsRequest};
use crate::recording;

/// The radio, as an actor.
#[derive(Debug)]
pub struct LinkActor {
    /// Boxed: kameo moves the actor value around inside its task's future, and the core
    /// objects are large (legs, world, referee); a pointer keeps those moves cheap.
    link: Box<RadioLink>,
    span: tracing::Span,
    /// Messages dropped (lost or blacked out) per UAV link, for the recording's link series.
    dropped_per_uav: Vec<u64>,
    /// UAV names in relay order (log texts).
    names: Vec<String>,
    /// Keep link events for the recorder.
    collect_events: bool,
    /// Link events since the last [`LinkStatsRequest`], with their send tick.
    events: Vec<(u64, LinkEvent)>,
}

impl LinkActor {
    /// Wraps `link`.
    pub fn new(link: RadioLink) -> Self {
        Self {
            link: Box::new(link),
            span: tracing::info_span!("link"),
            dropped_per_uav: Vec::new(),
            names: Vec::new(),
            collect_events: false,
            events: Vec::new(),
        }
    }

    /// UAV names in relay order, for the log texts.
    pub fn with_names(mut self, names: Vec<String>) -> Self {
        self.names = names;
        self
    }

    /// Collect link events for the recorder (handed out by [`LinkStatsRequest`]); off by
    /// default, so that a run without a recording keeps nothing.
    pub fn collecting_events(mut self, on: bool) -> Self {
        self.collect_events = on;
        self
    }

    fn note(&mut self, k: u64, event: LinkEvent) {
        if story_enabled!(recording::link_event_level(&event)) {
            let (source, level, text) = recording::describe_link_event(&self.names, &event);
            story_event!(level, parent: &self.span, k, link = %source, "{text}");
        }
        if self.collect_events && recording::link_event_is_recorded(&event) {
            self.events.push((k, event));
        }
    }

    fn log_delivered(&self, k: u64, delivered: &[RadioMessage]) {
        if tracing::enabled!(tracing::Level::DEBUG) {
            for m in delivered {
                tracing::debug!(parent: &self.span, k, from = ?m.from, to = ?m.to, sent_tick = m.sent_tick, body = ?m.body, "delivered");
            }
        }
    }
}

impl Actor for LinkActor {
    type Args = Self;
    type Error = kameo::error::Infallible;

    async fn on_start(args: Self::Args, _me: ActorRef<Self>) -> Result<Self, Self::Error> {
        Ok(args)
    }
}

impl Message<Deliver> for LinkActor {
    type Reply = Vec<RadioMessage>;

    async fn handle(&mut self, msg: Deliver, _ctx: &mut Context<Self, Self::Reply>) -> Self::Reply {
        let delivered = self.link.deliver(msg.k);
        self.log_delivered(msg.k, &delivered);
        delivered
    }
}

impl Message<Exchange> for LinkActor {
    type Reply = Vec<RadioMessage>;

    async fn handle(
        &mut self,
        msg: Exchange,
        _ctx: &mut Context<Self, Self::Reply>,
    ) -> Self::Reply {
        if tracing::enabled!(tracing::Level::DEBUG) {
            for m in &msg.sent {
                tracing::debug!(parent: &self.span, k = msg.k, from = ?m.from, to = ?m.to, body = ?m.body, "sent");
            }
        }
        for event in self.link.outage_events(msg.k) {
            self.note(msg.k, event);
        }
        // The plain loop's calls (`outage_events(k)`, then `send` per message), counting each
        // drop against its UAV's link.
        for m in msg.sent {
            let before = dropped(self.link.stats());
            let uav = m.to.uav_index().or(m.from.uav_index());
            if let Some(event) = self.link.send(msg.k, m) {
                self.note(msg.k, event);
            }
            if dropped(self.link.stats()) > before
                && let Some(i) = uav
            {
                if self.dropped_per_uav.len() <= i {
                    self.dropped_per_uav.resize(i + 1, 0);
                }
                self.dropped_per_uav[i] += 1;
            }
        }
        match msg.deliver_tick {
            Some(next) => {
                let delivered = self.link.deliver(next);
                self.log_delivered(next, &delivered);
                delivered
            }
            None => Vec::new(),
        }
    }
}

impl Message<LinkStatsRequest> for LinkActor {
    type Reply = LinkStatsReply;

    async fn handle(
        &mut self,
        _msg: LinkStatsRequest,
        _ctx: &mut Context<Self, Self::Reply>,
    ) -> Self::Reply {
        LinkStatsReply {
            stats: self.link.stats(),
            in_flight: self.link.in_flight(),
            dropped_per_uav: self.dropped_per_uav.clone(),
            events: std::mem::take(&mut self.events),
        }
    }
}

/// What the radio did, and what is still travelling.
#[derive(Debug, Clone, PartialEq, Reply)]
pub struct LinkStatsReply {
    /// Counters.
    pub stats: LinkStats,
    /// Messages not yet delivered.
    pub in_flight: usize,
    /// Messages dropped (lost or blacked out) so far, per UAV link (index = UAV; a UAV whose
    /// link never dropped anything may be missing at the end).
    pub dropped_per_uav: Vec<u64>,
    /// Link events since the previous request, with the tick at whose end each message was
    /// sent (empty unless the actor collects them, see [`LinkActor::collecting_events`]).
    pub events: Vec<(u64, LinkEvent)>,
}

fn dropped(s: LinkStats) -> u64 {
    s.lost + s.blacked_out
}
