//! Tests written the way a user of skyrelay writes their own: copy this file next to your
//! change (a new coordinator rule, an estimator of your own) and edit the scenarios and the
//! assertions. Each test builds a mission with `skyrelay_actors::harness`, drives it on the
//! simulated clock (nothing waits on the wall clock) and asserts on what it sees. See the
//! README, "Writing your own tests".

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use proptest::prelude::*;
use skyrelay::estimate::{Estimator, EstimatorInput, MassEstimator};
use skyrelay::fault::Direction;
use skyrelay::mission::{CoordinatorEvent, OutcomeKind, PayloadPhase, UavEvent};
use skyrelay_actors::harness::cases::{CaseSpace, cases};
use skyrelay_actors::harness::{Engine, SimBuilder, Stop, What};

/// A bundled scenario, by file name.
fn scenario(name: &str) -> String {
    format!("{}/../scenarios/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// A short relay (tens of ms of wall time per run) for tests that fly many missions.
fn short_relay() -> String {
    format!("{}/tests/data/sweep-short.toml", env!("CARGO_MANIFEST_DIR"))
}

/// The two-phase relay handover under 800 ms of latency: at every tick the receiver holds
/// the payload only after the giver has let go of it, and the mission completes.
#[test]
fn under_800_ms_of_latency_the_receiver_never_grips_before_the_giver_lets_go() {
    let mut sim = SimBuilder::from_file(scenario("relay.toml"))
        .set("comms.latency_s", "0.8")
        .build()
        .expect("relay.toml loads");
    let mut giver_released = false;
    let mut receiver_gripped_at = None;
    while sim.step().expect("a tick") {
        giver_released |= sim
            .events()
            .iter()
            .any(|e| matches!(e.uav_event(0), Some(UavEvent::Released { .. })));
        let receiver = sim.uav(1);
        if receiver.attached {
            assert!(
                giver_released,
                "t = {:.2} s: uav2 holds the payload before uav1 released it",
                sim.time_s()
            );
            receiver_gripped_at.get_or_insert(sim.time_s());
        }
        // The payload is never in two grippers in a relay, and never falls.
        assert!(
            !matches!(
                sim.payload().state,
                PayloadPhase::Shared(..) | PayloadPhase::Falling
            ),
            "t = {:.2} s: payload {:?}",
            sim.time_s(),
            sim.payload().state
        );
    }
    let summary = sim.summary();
    assert_eq!(
        summary.outcome,
        OutcomeKind::Completed,
        "{}",
        summary.reason
    );
    assert!(receiver_gripped_at.is_some(), "uav2 never gripped");
}

/// The README's example, as written there (but for the file's path).
#[test]
fn with_800_ms_of_latency_the_two_phase_handover_still_completes() -> anyhow::Result<()> {
    let mut sim = SimBuilder::from_file(scenario("relay.toml"))
        .set("comms.latency_s", "0.8") // any `--set` key
        .seed(7)
        .build()?;
    // Step until something happens (or 300 s of simulated time pass).
    let stop = sim.run_until(300.0, |sim| {
        sim.events()
            .iter()
            .any(|e| matches!(e.uav_event(0), Some(UavEvent::Released { .. })))
    })?;
    assert_eq!(stop, Stop::Met);
    assert!(!sim.uav(1).attached); // state, phase, estimate, carried mass
    sim.hold_link(1, Direction::Both)?; // poke it: hold uav2's radio for a second
    sim.run_until_time(sim.time_s() + 1.0)?;
    sim.release_link(1, Direction::Both)?;
    let summary = sim.run_to_end()?;
    assert_eq!(
        summary.outcome,
        OutcomeKind::Completed,
        "{}",
        summary.reason
    );
    Ok(())
}

/// The latency at which the handover's synchronization time first exceeds 3 s, found by
/// bisection over whole milliseconds (each probe is a full mission on the simulated clock).
#[test]
fn the_latency_that_costs_three_seconds_of_sync_is_found_by_bisection() {
    let sync_s = |latency_s: f64| -> f64 {
        // sweep-short.toml gives each UAV its own link: set both.
        let summary = SimBuilder::from_file(short_relay())
            .set("comms.link.0.latency_s", latency_s.to_string())
            .set("comms.link.1.latency_s", latency_s.to_string())
            .build()
            .expect("sweep-short loads")
            .run_to_end()
            .expect("runs");
        assert_eq!(
            summary.outcome,
            OutcomeKind::Completed,
            "{}",
            summary.reason
        );
        summary.handovers[0]
            .sync_time_s
            .expect("a completed handover has a sync time")
    };
    let bound_s = 3.0;
    let (mut ok_ms, mut slow_ms) = (0_u32, 4000_u32);
    assert!(sync_s(0.0) <= bound_s, "already slow without latency");
    assert!(sync_s(4.0) > bound_s, "still fast at 4 s of latency");
    while slow_ms - ok_ms > 1 {
        let mid = (ok_ms + slow_ms) / 2;
        if sync_s(f64::from(mid) / 1000.0) > bound_s {
            slow_ms = mid;
        } else {
            ok_ms = mid;
        }
    }
    let threshold_s = f64::from(slow_ms) / 1000.0;
    assert!(
        sync_s(threshold_s) > bound_s && sync_s(f64::from(ok_ms) / 1000.0) <= bound_s,
        "the bisection brackets the threshold"
    );
    // Pinned (the README quotes it): a change to the protocol or the radio that moves the
    // threshold shows here (350 ms until the receiver's clearance waited for the giver to be
    // seen moving out, about 0.3 s later).
    assert_eq!(
        slow_ms, 200,
        "sync time exceeds {bound_s} s from {threshold_s:.3} s of latency on"
    );
}

/// Hold UAV1's radio for 2 s in the middle of the mid-air handover, then release it: nothing
/// held is lost, the coordinator hears nothing of UAV1 meanwhile, the payload never falls,
/// and the mission completes.
#[test]
fn a_link_held_in_the_middle_of_a_mid_air_handover_delays_it_without_losing_anything() {
    let mut sim = SimBuilder::from_file(scenario("mid-air.toml"))
        .build()
        .expect("mid-air.toml loads");
    // The middle of the handover: the receiver has gripped, the giver not yet let go.
    let stop = sim
        .run_until(300.0, |sim| sim.uav(1).attached && sim.uav(0).attached)
        .expect("runs");
    assert_eq!(stop, Stop::Met, "the pair never held the payload together");
    sim.hold_link(0, Direction::Both).expect("hold");
    let heard_before = sim.coordinator().expect("coordinator").uavs[0].telemetry_sent_tick;
    let held_from = sim.time_s();
    sim.run_until_time(held_from + 2.0).expect("runs");
    let view = sim.coordinator().expect("coordinator");
    // Messages still in the air when the hold began may land in its first 0.1 s (uav1's
    // latency): nothing sent after that.
    let last_heard = view.uavs[0].telemetry_sent_tick.expect("heard before");
    let tick_s = sim.setup().lockstep_s;
    assert!(
        last_heard as f64 * tick_s <= held_from + 0.1 + tick_s,
        "heard uav1 at tick {last_heard} (before the hold: {heard_before:?})"
    );
    assert!(
        sim.uav(0).attached,
        "the giver lets go only on the coordinator's word"
    );
    let released = sim.release_link(0, Direction::Both).expect("release");
    assert!(released > 10, "only {released} messages were held in 2 s");
    let summary = sim.run_to_end().expect("runs");
    assert_eq!(
        summary.outcome,
        OutcomeKind::Completed,
        "{}",
        summary.reason
    );
    assert!(!summary.payload.dropped, "the payload fell");
    assert_eq!(summary.radio.lost, 0, "a hold loses nothing");
}

/// A payload-mass estimator of your own: the thrust that holds the UAV level, low-passed,
/// less the UAV's own mass. It flies through the public trait in place of the scenario's.
#[derive(Debug, Clone)]
struct ThrustBalance {
    uav_kg: f64,
    g: f64,
    alpha: f64,
    estimate_kg: f64,
    updates: Arc<AtomicUsize>,
}

impl MassEstimator for ThrustBalance {
    fn update(&mut self, input: &EstimatorInput) -> f64 {
        self.updates.fetch_add(1, Ordering::Relaxed);
        let (roll, pitch) = (input.attitude_rpy.x, input.attitude_rpy.y);
        let total_kg = input.thrust_n * roll.cos() * pitch.cos() / self.g;
        let payload_kg = (total_kg - self.uav_kg).max(0.0);
        self.estimate_kg += self.alpha * (payload_kg - self.estimate_kg);
        self.estimate_kg
    }
    fn payload_mass_kg(&self) -> f64 {
        self.estimate_kg
    }
    fn reset(&mut self, payload_mass_kg: f64, _input: &EstimatorInput) {
        self.estimate_kg = payload_mass_kg;
    }
}

#[test]
fn an_estimator_of_your_own_flies_the_relay_and_hands_its_estimate_over() {
    let updates = Arc::new(AtomicUsize::new(0));
    let mine = |updates: &Arc<AtomicUsize>| {
        Estimator::custom(ThrustBalance {
            uav_kg: 0.3,
            g: 9.81,
            alpha: 0.02,
            estimate_kg: 0.0,
            updates: updates.clone(),
        })
    };
    let mut sim = SimBuilder::from_file(scenario("relay.toml"))
        .estimator(0, mine(&updates))
        .estimator(1, mine(&updates))
        .build()
        .expect("relay.toml loads");
    let stop = sim
        .run_until(300.0, |sim| {
            sim.events()
                .iter()
                .any(|e| matches!(e.uav_event(0), Some(UavEvent::Released { .. })))
        })
        .expect("runs");
    assert_eq!(stop, Stop::Met);
    let released_kg = sim
        .events()
        .iter()
        .find_map(|e| match e.uav_event(0) {
            Some(UavEvent::Released {
                payload_estimate_kg,
                ..
            }) => Some(*payload_estimate_kg),
            _ => None,
        })
        .expect("released");
    // relay.toml carries 0.1 kg: the thrust balance finds it within 20 % at the put-down.
    assert!(
        (released_kg - 0.1).abs() < 0.02,
        "uav1 released with {released_kg:.4} kg"
    );
    let summary = sim.run_to_end().expect("runs");
    assert_eq!(
        summary.outcome,
        OutcomeKind::Completed,
        "{}",
        summary.reason
    );
    assert_eq!(
        summary.handovers[0].inherited_mass_kg,
        Some(released_kg),
        "uav2 starts from uav1's estimate"
    );
    assert!(
        updates.load(Ordering::Relaxed) > 1000,
        "the custom estimator ran"
    );
}

/// The same scenario and seed give the same run, tick for tick, on the actors over a
/// current-thread and a multi-thread runtime and on the plain loop.
#[test]
fn the_run_is_the_same_tick_for_tick_on_every_runtime() {
    let run = |engine| {
        let mut sim = SimBuilder::from_file(scenario("mid-air.toml"))
            .seed(11)
            .engine(engine)
            .build()
            .expect("mid-air.toml loads");
        let summary = sim.run_to_end().expect("runs");
        (sim.tick_digests().to_vec(), sim.digest(), summary)
    };
    let (ticks, digest, summary) = run(Engine::Actors);
    assert!(ticks.len() > 1000);
    for engine in [Engine::ActorsMultiThread, Engine::Plain] {
        let (t, d, s) = run(engine);
        let first_difference = ticks.iter().zip(&t).position(|(a, b)| a != b);
        assert_eq!(
            first_difference, None,
            "{engine:?} differs from tick {first_difference:?}"
        );
        assert_eq!((t.len(), d), (ticks.len(), digest), "{engine:?}");
        assert!(s.deterministic_eq(&summary), "{engine:?}");
    }
    // And the digest can tell runs apart: another seed flies another mission.
    let mut other = SimBuilder::from_file(scenario("mid-air.toml"))
        .seed(12)
        .build()
        .expect("loads");
    other.run_to_end().expect("runs");
    assert_ne!(other.digest(), digest);
}

/// The story the actors tell through tracing, captured with simulated timestamps and the
/// span of the actor that told it.
#[test]
fn the_estimator_actor_tells_when_it_inherits_the_givers_estimate() {
    let mut sim = SimBuilder::from_file(scenario("relay.toml"))
        .capture_tracing("info")
        .build()
        .expect("relay.toml loads");
    let summary = sim.run_to_end().expect("runs");
    assert_eq!(
        summary.outcome,
        OutcomeKind::Completed,
        "{}",
        summary.reason
    );
    let inherit_issued_s = sim
        .events()
        .iter()
        .find(|e| {
            matches!(
                e.what,
                What::Coordinator(CoordinatorEvent::Issued {
                    body: skyrelay::mission::RadioBody::InheritMass { .. },
                    ..
                })
            )
        })
        .map(|e| e.time_s)
        .expect("the coordinator sent the inheritance");
    let trace = sim.trace().expect("captured");
    let told = trace.containing("inherits the giver's estimate");
    assert_eq!(
        told.len(),
        1,
        "told once, though resent, in {} records: {told:#?}",
        trace.records().len()
    );
    let record = &told[0];
    assert!(record.in_actor("estimator", "uav2"), "{record:#?}");
    // It arrives one link latency (50 ms on relay.toml) or so after it was sent.
    assert!(
        // (The capture's clock counts whole microseconds.)
        record.time_s >= inherit_issued_s - 1e-6 && record.time_s < inherit_issued_s + 1.0,
        "told at {} s, sent at {inherit_issued_s} s",
        record.time_s
    );
}

proptest! {
    // Each case is a whole mission: a few are enough in CI; raise `cases` when you hunt,
    // and change the fixed seed to draw other cases (the same seed draws the same ones).
    #![proptest_config(ProptestConfig {
        cases: 6,
        rng_seed: proptest::test_runner::RngSeed::Fixed(20261220),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// The short relay completes, with the receiver starting from the giver's estimate,
    /// under any latency up to 0.8 s and loss up to 5 % on every link, whatever the seed.
    /// A failure prints the smallest failing scenario as TOML and the `skyrelay run`
    /// command that reproduces it.
    #[test]
    fn the_short_relay_completes_under_latency_and_loss(
        case in cases(short_relay(), CaseSpace { max_latency_s: 0.8, max_loss: 0.05, ..CaseSpace::default() })
    ) {
        case.check(Engine::Actors, |sim| {
            let summary = sim.run_to_end().map_err(|e| e.to_string())?;
            if summary.outcome != OutcomeKind::Completed {
                return Err(summary.reason);
            }
            let handover = &summary.handovers[0];
            match handover.inherited_mass_kg {
                Some(kg) if (kg - 0.1).abs() < 0.02 => Ok(()),
                other => Err(format!("inherited {other:?} kg of a 0.1 kg payload")),
            }
        })?;
    }
}

/// A team member short of its share (uav2 of `team-lift.toml` at 40 % thrust from 70 s under
/// the closed form) tells it once, at the instant its team gave its carry up, with the load's
/// error beyond the margin; no other member does, and a team without the fault never does.
#[test]
fn the_member_a_team_gives_its_carry_up_for_says_so_once_at_that_instant() {
    let gave_up = |fault: bool| {
        let mut b = SimBuilder::from_file(scenario("team-lift.toml"));
        if fault {
            b = b.set(
                "faults",
                r#"[{ kind = "thrust-loss", uav = "uav2", fraction = 0.4, at_s = 70 }]"#,
            );
        }
        let mut sim = b.build().expect("team-lift.toml loads");
        while sim.step().expect("a tick") {}
        // The run's whole event log.
        let mut told = Vec::new();
        for e in sim.events() {
            for uav in 0..3 {
                if let Some(UavEvent::TeamGaveUp {
                    time_s,
                    load_error_m,
                    margin_m,
                }) = e.uav_event(uav)
                {
                    told.push((uav, *time_s, *load_error_m, *margin_m));
                }
            }
        }
        told
    };
    let told = gave_up(true);
    assert_eq!(told.len(), 1, "{told:?}");
    let (uav, time_s, error_m, margin_m) = told[0];
    // Measured: the team gave up at 72.70 s, the load 0.21 m off its path (tests/team_lift.rs).
    assert_eq!(uav, 1, "uav2");
    assert!((time_s - 72.7).abs() < 0.01, "{time_s}");
    assert!(
        error_m > margin_m && margin_m == 0.2,
        "{error_m} {margin_m}"
    );
    assert!(gave_up(false).is_empty());
}
