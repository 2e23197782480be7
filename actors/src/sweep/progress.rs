//! Progress on stderr: an indicatif bar (ETA, running completion rate) on a terminal, plain
//! periodic lines otherwise (a batch job's log). Wall time is read here only, for the ETA.

use std::io::IsTerminal as _;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

use super::results::RunOutcome;

/// How often a plain progress line is written when stderr is not a terminal.
pub const LINE_EVERY: Duration = Duration::from_secs(10);

enum Mode {
    Bar(ProgressBar),
    Lines { last: Instant },
}

/// The sweep's progress display.
pub struct Progress {
    mode: Mode,
    /// Runs this invocation will run.
    total: u64,
    done: u64,
    completed: u64,
    started: Instant,
}

impl std::fmt::Debug for Progress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Progress")
            .field("total", &self.total)
            .field("done", &self.done)
            .field("completed", &self.completed)
            .finish_non_exhaustive()
    }
}

impl Progress {
    /// A bar if stderr is a terminal, else plain lines, for `total` runs.
    pub fn new(total: u64) -> Progress {
        let now = Instant::now();
        let mode = if std::io::stderr().is_terminal() {
            let bar = ProgressBar::new(total);
            let style = ProgressStyle::with_template(
                "{bar:40.cyan/blue} {pos}/{len} runs  {per_sec}  ETA {eta}  {msg}",
            )
            .map(|s| s.progress_chars("█▉▊▋▌▍▎▏ "));
            if let Ok(style) = style {
                bar.set_style(style);
            }
            Mode::Bar(bar)
        } else {
            Mode::Lines { last: now }
        };
        Progress {
            mode,
            total,
            done: 0,
            completed: 0,
            started: now,
        }
    }

    /// Prints a line above the bar (or as a plain line).
    pub fn note(&self, text: &str) {
        match &self.mode {
            Mode::Bar(bar) => bar.println(text),
            Mode::Lines { .. } => eprintln!("{text}"),
        }
    }

    fn rate_text(&self) -> String {
        if self.done == 0 {
            "completed -".to_owned()
        } else {
            format!(
                "completed {:.1} %",
                100.0 * self.completed as f64 / self.done as f64
            )
        }
    }

    fn line_text(&self) -> String {
        let elapsed = self.started.elapsed().as_secs_f64();
        let per_s = if elapsed > 0.0 {
            self.done as f64 / elapsed
        } else {
            0.0
        };
        let eta = if per_s > 0.0 {
            format!("{:.0} s", (self.total - self.done) as f64 / per_s)
        } else {
            "-".to_owned()
        };
        format!(
            "sweep: {}/{} runs, {}, {per_s:.1} runs/s, {:.0} s elapsed, ETA {eta}",
            self.done,
            self.total,
            self.rate_text(),
            elapsed
        )
    }

    /// One more run finished.
    pub fn finished(&mut self, outcome: RunOutcome) {
        self.done += 1;
        if outcome == RunOutcome::Completed {
            self.completed += 1;
        }
        let text = self.rate_text();
        let line = match &mut self.mode {
            Mode::Bar(bar) => {
                bar.set_message(text);
                bar.inc(1);
                false
            }
            Mode::Lines { last } => {
                let due = last.elapsed() >= LINE_EVERY;
                if due {
                    *last = Instant::now();
                }
                due
            }
        };
        if line && self.done < self.total {
            eprintln!("{}", self.line_text());
        }
    }

    /// The end: the bar stays with its final count; plain output gets a last line.
    pub fn end(&self) {
        match &self.mode {
            Mode::Bar(bar) => bar.finish(),
            Mode::Lines { .. } => eprintln!("{}", self.line_text()),
        }
    }
}
