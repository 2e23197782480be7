//! The supervisor of the software agents that a crash fault can hit (each UAV's estimator
//! and its UAV actor, the coordinator and the planner), and the slots their restarts recover
//! from.
//!
//! A crash fault ([`skyrelay::fault::FaultKind::Crash`]) makes the agent's actor panic inside
//! a handler ([`Crash`]). kameo's supervision then restarts it in place (same `ActorRef`, same
//! mailbox) from a factory that takes its next incarnation out of a [`RestartSlot`]. The
//! driver fills the slot, before the crash, with what the core says a restarted agent is
//! ([`skyrelay::mission::FreshAgents`]: an estimator resuming from the last estimate its UAV
//! got, a coordinator that knows only the plan; a UAV's flight software as
//! [`skyrelay::mission::FlightSoftware::crashed`] of its own checkpoint), so the actor run and
//! the plain loop restart the same agent. A crash without restart stops the actor; the schedule
//! gives it no more work (a UAV's actor comes back anyway, its mission software down for good:
//! the schedule still calls it every tick, and its vehicle, the world's, flies on).

use std::sync::{Arc, Mutex};
use std::time::Duration;

use kameo::prelude::*;
use kameo::supervision::RestartPolicy;

/// Where a supervised actor's next incarnation waits (the first one too).
pub struct RestartSlot<A>(Arc<Mutex<Option<A>>>);

impl<A> Clone for RestartSlot<A> {
    fn clone(&self) -> Self {
        Self(Arc::clone(&self.0))
    }
}

impl<A> std::fmt::Debug for RestartSlot<A> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("RestartSlot")
    }
}

impl<A> RestartSlot<A> {
    /// A slot holding the first incarnation.
    pub fn new(first: A) -> Self {
        Self(Arc::new(Mutex::new(Some(first))))
    }

    /// Puts the next incarnation in (before the crash).
    pub fn fill(&self, next: A) {
        *self.0.lock().unwrap_or_else(|e| e.into_inner()) = Some(next);
    }

    fn take(&self) -> A {
        self.0
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take()
            .expect("the driver fills a restart slot before the crash it restarts from")
    }
}

/// The supervisor: an actor with no state of its own; its children restart one for one.
#[derive(Debug, Default)]
pub struct Supervisor;

impl Actor for Supervisor {
    type Args = ();
    type Error = kameo::error::Infallible;

    async fn on_start(_: (), _me: ActorRef<Self>) -> Result<Self, Self::Error> {
        Ok(Supervisor)
    }
}

/// Spawns `A` under `supervisor`, built from `slot` now and at every restart. Restarted on a
/// panic only (a graceful stop is final); the limit is per wall-clock second, and a
/// simulation is fast, so it is set far above any scenario's crash count (at most 1000
/// faults).
pub async fn spawn_supervised<A>(
    supervisor: &ActorRef<Supervisor>,
    slot: RestartSlot<A>,
) -> ActorRef<A>
where
    A: Actor<Args = A> + Send + Sync,
{
    A::supervise_with(supervisor, move || slot.take())
        .restart_policy(RestartPolicy::Transient)
        .restart_limit(10_000, Duration::from_secs(1))
        .spawn_with_mailbox(kameo::mailbox::unbounded())
        .await
}

/// The start of an injected crash's panic message.
pub const INJECTED_PANIC: &str = "injected fault:";

/// Installs a panic hook that keeps injected crashes (whose panics the supervisor catches)
/// out of stderr, where a backtrace would read like a bug; the tracing log says what happened.
/// Every other panic goes to the default hook.
pub fn quiet_injected_panics() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied());
        if !message.is_some_and(|m| m.starts_with(INJECTED_PANIC)) {
            default(info);
        }
    }));
}

/// What a [`Crash`] handler does: say so in the actor's span, then panic (the panic is the
/// fault; the supervisor catches it and restarts the actor).
pub fn crash_now(span: &tracing::Span, crash: Crash) -> ! {
    tracing::warn!(parent: span, fault = crash.fault, "crashes (injected fault)");
    panic!(
        "{INJECTED_PANIC} faults[{}] crashes this actor; its supervisor restarts it",
        crash.fault
    );
}

/// Implements the [`Crash`] handler of a supervised actor (one with a `span` field): it
/// [`crash_now`]s. One definition for the UAVs, the estimators, the coordinator and the
/// planner.
macro_rules! crash_handler {
    ($actor:ty) => {
        impl ::kameo::message::Message<$crate::supervisor::Crash> for $actor {
            type Reply = ();

            async fn handle(
                &mut self,
                msg: $crate::supervisor::Crash,
                _ctx: &mut ::kameo::message::Context<Self, Self::Reply>,
            ) -> Self::Reply {
                $crate::supervisor::crash_now(&self.span, msg)
            }
        }
    };
}
pub(crate) use crash_handler;

/// What a [`crate::protocol::Hang`] handler does: say so in the actor's span, then block
/// until the driver lets it go. Returns the tick from which it answers again (`None`: the
/// driver dropped the sender at the end of the run). `nothing` is what it stops giving
/// ("answers", "decisions").
pub async fn hang_now(
    span: &tracing::Span,
    hang: crate::protocol::Hang,
    nothing: &str,
) -> Option<u64> {
    tracing::warn!(parent: span, "hangs (a hang fault): no {nothing} until it resumes");
    let k = hang.resume_at.await.ok()?;
    tracing::info!(parent: span, k, "resumes");
    Some(k)
}

/// An injected crash: the handler panics (this panic is the fault).
#[derive(Debug, Clone, Copy)]
pub struct Crash {
    /// The crash fault (index in `[[faults]]`).
    pub fault: usize,
}
