//! The results file: JSON Lines, one header line, then one line per finished run in the
//! order runs finish.
//!
//! ```text
//! {"type":"sweep","format":1,"scenario":"relay","scenario_file":"scenarios/relay.toml",
//!  "scenario_fnv1a":"…","seed":1,"runs":300,"vary":["comms.latency_s=0..0.6/3"],
//!  "set":["trajectory.total_time_s=60"],"shard":{"index":0,"count":1}}
//! {"type":"run","run":17,"seed":4437…,"set":[["comms.latency_s","0.2"]],"outcome":"completed",
//!  "cause":"delivered","message":null,"command":"skyrelay run scenarios/relay.toml --seed 4437… \
//!  --set trajectory.total_time_s=60 --set comms.latency_s=0.2","summary":{…}}
//! ```
//!
//! A line is written whole and flushed as its run ends, so an interrupted sweep keeps every
//! run it finished; `--resume` drops a torn last line, checks the header against the sweep
//! it is asked to continue and skips the runs already there.

use std::fs::{File, OpenOptions};
use std::io::{BufRead as _, BufReader, Write as _};
use std::path::Path;

use anyhow::Context as _;
use serde::{Deserialize, Serialize};
use skyrelay::mission::MissionSummary;

use super::spec::Shard;

/// The results format this build writes and reads.
pub const FORMAT: u32 = 1;

/// The first line of a results file: which sweep it holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// The results format ([`FORMAT`]).
    pub format: u32,
    /// The scenario's name.
    pub scenario: String,
    /// The scenario file as given on the command line.
    pub scenario_file: String,
    /// FNV-1a (64-bit, hex) of the scenario file's bytes: a changed file is another sweep.
    pub scenario_fnv1a: String,
    /// The scenario's seed (after the fixed `--set`s), which every run's seed derives from.
    pub seed: u64,
    /// Runs in the whole sweep (all shards).
    pub runs: u64,
    /// The `--vary KEY=SPEC`s, in order.
    pub vary: Vec<String>,
    /// The fixed `--set KEY=VALUE`s, in order.
    pub set: Vec<String>,
    /// The slice of the runs this file holds.
    pub shard: Shard,
}

impl Header {
    /// Why `self` (a file's header) is not the sweep `want` describes, if it is not: the
    /// first field that differs, by name. The shard and the file's path may differ.
    pub fn mismatch(&self, want: &Header) -> Option<String> {
        if self.format != want.format {
            return Some(format!(
                "it has results format {}, this build writes {}",
                self.format, want.format
            ));
        }
        if self.scenario != want.scenario {
            return Some(format!(
                "it holds scenario {}, not {}",
                self.scenario, want.scenario
            ));
        }
        if self.scenario_fnv1a != want.scenario_fnv1a {
            return Some(format!(
                "its scenario file ({}) had other contents (FNV-1a {}, now {})",
                self.scenario_file, self.scenario_fnv1a, want.scenario_fnv1a
            ));
        }
        if self.seed != want.seed {
            return Some(format!(
                "its scenario seed is {}, not {}",
                self.seed, want.seed
            ));
        }
        if self.vary != want.vary {
            return Some(format!(
                "it varies [{}], not [{}]",
                self.vary.join(" "),
                want.vary.join(" ")
            ));
        }
        if self.set != want.set {
            return Some(format!(
                "it was run with --set [{}], not [{}]",
                self.set.join(" "),
                want.set.join(" ")
            ));
        }
        if self.runs != want.runs {
            return Some(format!(
                "it is a sweep of {} runs, not {}",
                self.runs, want.runs
            ));
        }
        None
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RunOutcome {
    /// The mission completed (`skyrelay run` exit code 0).
    Completed,
    /// The mission was flown and failed (exit code 1, with a summary).
    Failed,
    /// The mission could not be planned or its trajectories built (exit code 1, no summary;
    /// `cause` is `planning` or `trajectory`).
    Unflown,
    /// The run panicked (a bug): `message` has the panic's text and place.
    Panicked,
    /// Any other error (exit code 2 for `skyrelay run`), e.g. a drawn value the scenario's
    /// validation refuses: `message` says which.
    Error,
}

impl RunOutcome {
    /// Every outcome, in table order.
    pub const ALL: [RunOutcome; 5] = [
        RunOutcome::Completed,
        RunOutcome::Failed,
        RunOutcome::Unflown,
        RunOutcome::Panicked,
        RunOutcome::Error,
    ];

    /// The name in the JSON and the tables.
    pub fn name(self) -> &'static str {
        match self {
            RunOutcome::Completed => "completed",
            RunOutcome::Failed => "failed",
            RunOutcome::Unflown => "unflown",
            RunOutcome::Panicked => "panicked",
            RunOutcome::Error => "error",
        }
    }
}

/// One finished run, as it is written (read back, a line is JSON: [`LineIn`] with the
/// fields a reader needs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunLine {
    /// Run index, 0-based.
    pub run: u64,
    /// The run's seed (`--seed`).
    pub seed: u64,
    /// The drawn values as `--set` pairs, in `--vary` order.
    pub set: Vec<(String, String)>,
    /// How it ended.
    pub outcome: RunOutcome,
    /// The summary's `cause.kind` for a flown run (`delivered`, `contact`, `time-limit`, …),
    /// `planning` or `trajectory` for an unflown one, `panicked` or `error`.
    pub cause: String,
    /// The error or panic text (null for a flown run).
    pub message: Option<String>,
    /// The `skyrelay run …` that reproduces this line alone (same summary outside `wall`).
    pub command: String,
    /// The mission summary, as `skyrelay run --json` writes it, field for field (null if
    /// unflown).
    pub summary: Option<MissionSummary>,
}

#[derive(Serialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
enum LineOut<'a> {
    Sweep(&'a Header),
    Run(&'a RunLine),
}

/// A line of a results file, read back.
#[derive(Debug, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
pub enum LineIn<R> {
    /// The header.
    Sweep(Header),
    /// A run: [`RunLine`] or any subset of its fields (the report reads only its figures).
    Run(R),
}

/// Just the run index of a line (what `--resume` needs).
#[derive(Debug, Deserialize)]
pub struct RunIndex {
    /// Run index.
    pub run: u64,
}

/// A results file being written.
#[derive(Debug)]
pub struct Writer {
    file: File,
}

impl Writer {
    /// Creates `path` with `header` as its first line (`path` must not exist).
    pub fn create(path: &Path, header: &Header) -> anyhow::Result<Writer> {
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
            .with_context(|| format!("creating {}", path.display()))?;
        let mut w = Writer { file };
        w.line(&LineOut::Sweep(header))
            .with_context(|| format!("writing {}", path.display()))?;
        Ok(w)
    }

    /// Opens `path` to append, after cutting it at `len` bytes (a torn last line).
    pub fn append(path: &Path, len: u64) -> anyhow::Result<Writer> {
        let file = OpenOptions::new()
            .write(true)
            .open(path)
            .with_context(|| format!("opening {} to resume", path.display()))?;
        file.set_len(len)
            .with_context(|| format!("cutting the torn last line of {}", path.display()))?;
        let mut file = file;
        std::io::Seek::seek(&mut file, std::io::SeekFrom::End(0))?;
        Ok(Writer { file })
    }

    /// Writes one run's line, whole, and hands it to the OS.
    pub fn run(&mut self, line: &RunLine) -> anyhow::Result<()> {
        self.line(&LineOut::Run(line))
    }

    fn line(&mut self, line: &LineOut<'_>) -> anyhow::Result<()> {
        let mut text = serde_json::to_string(line)?;
        text.push('\n');
        // One write per line: a line is either in the file or (killed mid-write) torn at
        // its end, which --resume cuts off.
        self.file.write_all(text.as_bytes())?;
        self.file.flush()?;
        Ok(())
    }
}

/// What a results file holds so far (for `--resume`).
#[derive(Debug)]
pub struct Existing {
    /// Its header.
    pub header: Header,
    /// The runs it holds.
    pub runs: std::collections::BTreeSet<u64>,
    /// Bytes of whole lines (a torn last line is past this).
    pub whole_len: u64,
    /// Whether a torn last line was found (and will be cut).
    pub torn: bool,
}

/// Reads every line of a results file, calling `on_run` for each run line; returns the
/// header and the length of the whole lines. A last line without its newline is torn (an
/// interrupted write) and skipped; a bad line elsewhere is an error naming file and line.
pub fn read<R: for<'de> Deserialize<'de>>(
    path: &Path,
    mut on_run: impl FnMut(R) -> anyhow::Result<()>,
) -> anyhow::Result<(Header, u64, bool)> {
    let file = File::open(path).with_context(|| format!("opening {}", path.display()))?;
    let mut reader = BufReader::new(file);
    let mut header: Option<Header> = None;
    let mut buf = String::new();
    let mut whole_len = 0u64;
    let mut line_no = 0usize;
    let mut torn = false;
    loop {
        buf.clear();
        let n = reader
            .read_line(&mut buf)
            .with_context(|| format!("reading {}", path.display()))?;
        if n == 0 {
            break;
        }
        line_no += 1;
        if !buf.ends_with('\n') {
            torn = true;
            break;
        }
        whole_len += n as u64;
        let text = buf.trim();
        if text.is_empty() {
            continue;
        }
        let parsed: LineIn<R> = serde_json::from_str(text).with_context(|| {
            format!(
                "{}:{line_no}: not a line of skyrelay sweep results",
                path.display()
            )
        })?;
        match (parsed, &header) {
            (LineIn::Sweep(h), None) => header = Some(h),
            (LineIn::Sweep(_), Some(_)) => anyhow::bail!(
                "{}:{line_no}: a second header line (give each results file to sweep-report \
                 as its own argument instead of concatenating them)",
                path.display()
            ),
            (LineIn::Run(_), None) => anyhow::bail!(
                "{}:{line_no}: a run line before the header line",
                path.display()
            ),
            (LineIn::Run(r), Some(_)) => {
                on_run(r).with_context(|| format!("{}:{line_no}", path.display()))?;
            }
        }
    }
    let header = header.with_context(|| {
        format!(
            "{} has no header line: it is empty or not skyrelay sweep results",
            path.display()
        )
    })?;
    if header.format != FORMAT {
        anyhow::bail!(
            "{} has results format {}; this build reads format {FORMAT}",
            path.display(),
            header.format
        );
    }
    Ok((header, whole_len, torn))
}

/// Reads what `--resume` needs from `path`.
pub fn existing(path: &Path) -> anyhow::Result<Existing> {
    let mut runs = std::collections::BTreeSet::new();
    let (header, whole_len, torn) = read(path, |r: RunIndex| {
        if !runs.insert(r.run) {
            anyhow::bail!("run {} appears twice", r.run);
        }
        Ok(())
    })?;
    Ok(Existing {
        header,
        runs,
        whole_len,
        torn,
    })
}
