//! The worker pool: J std threads take run indices from a shared counter; each run is
//! `skyrelay run` with its seed and `--set`s ([`load_setup`] and [`run_blocking`]: a fresh
//! current-thread tokio runtime with paused time per run), so a line reproduces alone.
//! Finished runs come back over a channel to the caller's thread, which writes them.
//!
//! A panic inside a run is caught (`catch_unwind` around the run, and a panic hook that
//! keeps the message of a panic on a worker thread, also one that an actor's task swallowed)
//! and becomes that run's line with outcome `panicked`; the sweep goes on.

use std::cell::RefCell;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Once, mpsc};

use skyrelay::mission::{MissionError, OutcomeKind};

use super::draw::{Draw, draw};
use super::results::{RunLine, RunOutcome};
use super::spec::Vary;
use crate::cli::RuntimeFlavor;
use crate::driver::{ActorRun, RunOptions};
use crate::launch::{is_mission_failure, load_setup, run_blocking};

/// What one run is given: the scenario file, its seed, and every `--set` (fixed, then drawn).
#[derive(Debug, Clone)]
pub struct RunRequest<'a> {
    /// The scenario file.
    pub scenario: &'a Path,
    /// Run index.
    pub run: u64,
    /// `--seed`.
    pub seed: u64,
    /// `--set` pairs, fixed first, then the drawn ones.
    pub overrides: &'a [(String, String)],
}

/// Runs one mission: [`actor_run`] in a sweep, something else in a test.
pub type Runner = dyn Fn(&RunRequest<'_>) -> anyhow::Result<ActorRun> + Sync;

/// `skyrelay run SCENARIO --seed S --set …`: the scenario loaded with the seed and the
/// overrides, flown by the actors on a current-thread runtime, no recording, no pacing.
pub fn actor_run(req: &RunRequest<'_>) -> anyhow::Result<ActorRun> {
    let setup = load_setup(req.scenario, Some(req.seed), req.overrides)?;
    run_blocking(&setup, RuntimeFlavor::CurrentThread, &RunOptions::default())
}

/// Everything a worker needs to turn a run index into a line.
#[derive(Debug, Clone)]
pub struct RunContext {
    /// The scenario file.
    pub scenario: PathBuf,
    /// The scenario's seed, which each run's seed derives from.
    pub base_seed: u64,
    /// The fixed `--set` pairs.
    pub fixed: Vec<(String, String)>,
    /// The varied keys.
    pub vary: Vec<Vary>,
}

impl RunContext {
    /// The overrides of a draw: the fixed ones, then the drawn ones (a later one wins).
    pub fn overrides(&self, d: &Draw) -> Vec<(String, String)> {
        self.fixed.iter().chain(&d.set).cloned().collect()
    }

    /// Runs run `run` and makes its line; never panics and never fails (a failure is the
    /// line's outcome).
    pub fn line(&self, run: u64, runner: &Runner) -> RunLine {
        let d = draw(self.base_seed, run, &self.vary);
        let overrides = self.overrides(&d);
        let command = reproduce_command(&self.scenario, d.seed, &overrides);
        let req = RunRequest {
            scenario: &self.scenario,
            run,
            seed: d.seed,
            overrides: &overrides,
        };
        let (result, panics) = capture_panics(|| runner(&req));
        let mut line = RunLine {
            run,
            seed: d.seed,
            set: d.set,
            outcome: RunOutcome::Error,
            cause: String::new(),
            message: None,
            command,
            summary: None,
        };
        match result {
            Ok(Ok(run)) => {
                line.outcome = match run.summary.outcome {
                    OutcomeKind::Completed => RunOutcome::Completed,
                    OutcomeKind::Failed => RunOutcome::Failed,
                };
                line.cause = cause_kind(&run.summary.cause);
                line.summary = Some(run.summary);
            }
            Ok(Err(e)) if is_mission_failure(&e) => {
                line.outcome = RunOutcome::Unflown;
                line.cause = match e.chain().find_map(|c| c.downcast_ref::<MissionError>()) {
                    Some(MissionError::Trajectory { .. }) => "trajectory",
                    _ => "planning",
                }
                .into();
                line.message = Some(format!("{e:#}"));
            }
            Ok(Err(e)) => {
                line.outcome = RunOutcome::Error;
                line.cause = "error".into();
                line.message = Some(format!("{e:#}"));
            }
            Err(payload) => {
                line.outcome = RunOutcome::Panicked;
                line.cause = "panicked".into();
                line.message = Some(panics.first().cloned().unwrap_or(payload));
            }
        }
        // A panic an actor's task swallowed (the run then failed or even finished) is a bug
        // all the same: the line says so, and keeps the summary if there is one.
        if line.outcome != RunOutcome::Panicked && !panics.is_empty() {
            let then = line
                .message
                .take()
                .map(|m| format!("; the run then ended with: {m}"))
                .unwrap_or_default();
            line.outcome = RunOutcome::Panicked;
            line.cause = "panicked".into();
            line.message = Some(format!("{}{then}", panics.join("; ")));
        }
        line
    }
}

/// The `kind` of a cause as its JSON spells it (`delivered`, `time-limit`, …).
fn cause_kind(cause: &skyrelay::mission::outcome::Cause) -> String {
    match serde_json::to_value(cause) {
        Ok(v) => v["kind"].as_str().unwrap_or("unknown").to_owned(),
        Err(_) => "unknown".to_owned(),
    }
}

/// Quotes `arg` for a POSIX shell if it needs it.
fn shell_quote(arg: &str) -> String {
    let safe = !arg.is_empty()
        && arg
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-./=:,+@%".contains(c));
    if safe {
        arg.to_owned()
    } else {
        format!("'{}'", arg.replace('\'', r"'\''"))
    }
}

/// The command that reproduces a run: `skyrelay run SCENARIO --seed S --set k=v …`.
pub fn reproduce_command(scenario: &Path, seed: u64, overrides: &[(String, String)]) -> String {
    let mut cmd = format!(
        "skyrelay run {} --seed {seed}",
        shell_quote(&scenario.display().to_string())
    );
    for (k, v) in overrides {
        cmd.push_str(" --set ");
        cmd.push_str(&shell_quote(&format!("{k}={v}")));
    }
    cmd
}

thread_local! {
    /// Panic messages of the run on this thread, while one is being captured.
    static CAPTURED: RefCell<Option<Vec<String>>> = const { RefCell::new(None) };
}

/// Installs (once) a panic hook that keeps the message of a panic on a thread that is
/// capturing (a sweep run) and leaves every other panic to the previous hook.
fn install_hook() {
    static HOOK: Once = Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let text = info.payload_as_str().unwrap_or("a panic without a message");
            // A crash fault panics on purpose and its supervisor restarts the actor: that is
            // the run's fault, not the run panicking.
            if text.starts_with(crate::supervisor::INJECTED_PANIC) {
                return previous(info);
            }
            let place = info
                .location()
                .map(|l| format!(" at {}:{}", l.file(), l.line()))
                .unwrap_or_default();
            let kept = CAPTURED.with(|c| match c.try_borrow_mut() {
                Ok(mut c) => match c.as_mut() {
                    Some(list) => {
                        list.push(format!("panicked{place}: {text}"));
                        true
                    }
                    None => false,
                },
                Err(_) => false,
            });
            if !kept {
                previous(info);
            }
        }));
    });
}

/// Runs `f`, catching a panic; returns its result (the panic's payload text if it panicked)
/// and the messages of every panic on this thread meanwhile.
fn capture_panics<T>(f: impl FnOnce() -> T) -> (Result<T, String>, Vec<String>) {
    install_hook();
    CAPTURED.with(|c| *c.borrow_mut() = Some(Vec::new()));
    let result = catch_unwind(AssertUnwindSafe(f)).map_err(|payload| {
        payload
            .downcast_ref::<&str>()
            .map(|s| (*s).to_owned())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic without a message".to_owned())
    });
    let panics = CAPTURED.with(|c| c.borrow_mut().take()).unwrap_or_default();
    (result, panics)
}

/// Hands the memory freed on this thread's heap back to the system (glibc keeps a
/// thread's freed pages; between thousands of runs of different shapes they fragment, and
/// the sweep's peak would grow with the number of runs). Elsewhere a no-op.
fn return_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: malloc_trim only releases free pages of the allocator's own heaps.
    unsafe {
        libc::malloc_trim(0);
    }
}

/// Runs `runs` on `jobs` threads and hands each line to `on_line` on the calling thread as
/// it finishes (completion order). `on_line` returning an error stops the pool: no new run
/// starts, the running ones finish (and are dropped), and the error is returned.
pub fn run_pool(
    ctx: &RunContext,
    runs: &[u64],
    jobs: usize,
    runner: &Runner,
    mut on_line: impl FnMut(RunLine) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let jobs = jobs.clamp(1, runs.len().max(1));
    std::thread::scope(|scope| {
        let (tx, rx) = mpsc::channel::<RunLine>();
        for w in 0..jobs {
            let tx = tx.clone();
            let (next, stop) = (&next, &stop);
            std::thread::Builder::new()
                .name(format!("sweep-worker-{w}"))
                .spawn_scoped(scope, move || {
                    while !stop.load(Ordering::Relaxed) {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(&run) = runs.get(i) else { break };
                        let line = ctx.line(run, runner);
                        return_freed_memory();
                        if tx.send(line).is_err() {
                            break;
                        }
                    }
                })
                .map_err(|e| anyhow::anyhow!("starting a sweep worker thread: {e}"))?;
        }
        drop(tx);
        for line in rx {
            if let Err(e) = on_line(line) {
                stop.store(true, Ordering::Relaxed);
                return Err(e);
            }
        }
        Ok(())
    })?;
    // The workers' heaps are idle now: what comes next (the table) starts from what is live.
    return_freed_memory();
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_command_quotes_what_a_shell_would_split() {
        let cmd = reproduce_command(
            Path::new("scenarios/relay.toml"),
            42,
            &[
                ("comms.latency_s".into(), "0.3".into()),
                ("name".into(), "\"a b\"".into()),
                ("uav.0.home".into(), "[1, 1, 0.5]".into()),
                ("x".into(), "it's".into()),
            ],
        );
        assert_eq!(
            cmd,
            "skyrelay run scenarios/relay.toml --seed 42 --set comms.latency_s=0.3 \
             --set 'name=\"a b\"' --set 'uav.0.home=[1, 1, 0.5]' --set 'x=it'\\''s'"
        );
    }

    #[test]
    fn a_panic_is_caught_with_its_message_and_place() {
        let (r, panics) = capture_panics(|| -> u32 { panic!("boom {}", 7) });
        assert_eq!(r, Err("boom 7".to_owned()));
        assert_eq!(panics.len(), 1);
        assert!(
            panics[0].contains("boom 7") && panics[0].contains("run.rs:"),
            "{panics:?}"
        );
        let (r, panics) = capture_panics(|| 3);
        assert_eq!(r, Ok(3));
        assert!(panics.is_empty());
    }
}
