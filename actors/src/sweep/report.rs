//! The sweep's table: completion rate with a 95 % Wilson interval, payload drops, contacts,
//! and p50/p90/p99 of the handover (grip) error, the sync time and the mass convergence, for
//! all runs, per bin of each varied key, per outcome cause, and per cell of the first two
//! keys (the heat map).
//!
//! The table is a function of the set of run lines alone: the records are sorted by run
//! index, every figure is a count or an order statistic, so the K shard files of a sweep give
//! exactly the table of the unsharded file.
//!
//! What each figure counts: a run is one line; the completion rate is completed runs over
//! every run (failed, unflown, panicked and errored runs all count against it). Grip error
//! and sync time are taken over every handover with a value (a three-UAV relay adds two per
//! run), mass convergence over every UAV with a value (a UAV whose estimate never settled
//! within 5 % has none; `n` says how many there are). Percentiles are nearest-rank: the
//! smallest value with at least p % of the values at or below it, so always an observed value.

use std::collections::BTreeMap;
use std::io::{self, Write};
use std::path::Path;

use anyhow::Context as _;
use serde::{Deserialize, Serialize};

use super::results::{self, Header, RunOutcome};
use super::spec::{Values, Vary};
use crate::report::Table;

/// z of a two-sided 95 % interval: Φ⁻¹(0.975).
pub const Z95: f64 = 1.959_963_984_540_054;

/// The Wilson score interval of `k` successes in `n` trials at `z` (None for n = 0):
/// `(p̂ + z²/2n ± z √(p̂(1 − p̂)/n + z²/4n²)) / (1 + z²/n)`. Unlike p̂ ± z√(p̂(1−p̂)/n) it stays
/// inside [0, 1] and is not zero-width at 0 or n successes.
pub fn wilson(k: u64, n: u64, z: f64) -> Option<(f64, f64)> {
    if n == 0 || k > n {
        return None;
    }
    let n_f = n as f64;
    let p = k as f64 / n_f;
    let z2 = z * z;
    let denom = 1.0 + z2 / n_f;
    let centre = (p + z2 / (2.0 * n_f)) / denom;
    let half = z * (p * (1.0 - p) / n_f + z2 / (4.0 * n_f * n_f)).sqrt() / denom;
    // The ends are exact at k = 0 and k = n (centre ∓ half is 0 or 1 up to rounding).
    let lo = if k == 0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if k == n {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    Some((lo, hi))
}

/// The nearest-rank `p`-th percentile (0 < p ≤ 100) of `sorted` (ascending): the value at
/// rank ⌈p·n/100⌉. None for no values.
pub fn percentile(sorted: &[f64], p: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let rank = ((p / 100.0) * sorted.len() as f64).ceil() as usize;
    Some(sorted[rank.clamp(1, sorted.len()) - 1])
}

/// p50, p90 and p99 of a figure, and how many values they come from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Percentiles {
    /// Values.
    pub n: usize,
    /// Median.
    pub p50: Option<f64>,
    /// 90th percentile.
    pub p90: Option<f64>,
    /// 99th percentile.
    pub p99: Option<f64>,
}

impl Percentiles {
    /// Of these values (any order).
    pub fn of(mut values: Vec<f64>) -> Percentiles {
        values.sort_by(f64::total_cmp);
        Percentiles {
            n: values.len(),
            p50: percentile(&values, 50.0),
            p90: percentile(&values, 90.0),
            p99: percentile(&values, 99.0),
        }
    }

    fn text(&self, decimals: usize) -> String {
        match (self.p50, self.p90, self.p99) {
            (Some(a), Some(b), Some(c)) => {
                format!("{a:.decimals$} / {b:.decimals$} / {c:.decimals$}")
            }
            _ => "-".to_owned(),
        }
    }
}

/// The figures of one group of runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Group {
    /// What the group is (`all`, a bin's label, a cause).
    pub label: String,
    /// Runs.
    pub runs: u64,
    /// Runs by outcome (`completed`, `failed`, `unflown`, `panicked`, `error`).
    pub outcomes: BTreeMap<&'static str, u64>,
    /// Completed runs.
    pub completed: u64,
    /// completed / runs.
    pub completion_rate: Option<f64>,
    /// 95 % Wilson interval of the completion rate.
    pub completion_ci95: Option<[f64; 2]>,
    /// Runs whose payload fell.
    pub payload_dropped: u64,
    /// Runs with at least one contact.
    pub with_contact: u64,
    /// Contact episodes, all runs together.
    pub contacts: u64,
    /// Grip error over the handovers with one [m].
    pub grip_error_m: Percentiles,
    /// Sync time over the handovers with one [s].
    pub sync_time_s: Percentiles,
    /// Mass convergence over the UAVs with one [s].
    pub mass_convergence_s: Percentiles,
}

/// One varied key's breakdown.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KeyTable {
    /// The key.
    pub key: String,
    /// Its SPEC.
    pub spec: String,
    /// One group per bin, in order.
    pub bins: Vec<Group>,
}

/// A heat-map cell.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Cell {
    /// Runs.
    pub runs: u64,
    /// Completed runs.
    pub completed: u64,
    /// completed / runs.
    pub completion_rate: Option<f64>,
    /// Median grip error [m].
    pub grip_error_p50_m: Option<f64>,
}

/// The first two keys against each other.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HeatMap {
    /// The first varied key (columns).
    pub x_key: String,
    /// Its bin labels.
    pub x_bins: Vec<String>,
    /// The second varied key (rows).
    pub y_key: String,
    /// Its bin labels.
    pub y_bins: Vec<String>,
    /// `cells[y][x]`.
    pub cells: Vec<Vec<Cell>>,
}

/// The whole table (`sweep-report --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepTable {
    /// Scenario name.
    pub scenario: String,
    /// The scenario's seed.
    pub seed: u64,
    /// Runs of the whole sweep.
    pub runs_total: u64,
    /// Runs in the files.
    pub runs: u64,
    /// The shards the files hold (`0/1`: unsharded). Not in the JSON: the K shard files of a
    /// sweep give exactly the JSON of the unsharded file.
    #[serde(skip)]
    pub shards: Vec<String>,
    /// The varied keys.
    pub vary: Vec<String>,
    /// The fixed overrides.
    pub set: Vec<String>,
    /// Bins per range key.
    pub bins: usize,
    /// Every run.
    pub overall: Group,
    /// Per varied key, per bin.
    pub by_key: Vec<KeyTable>,
    /// Per outcome cause (`delivered`, `contact`, `time-limit`, …, `planning`, `panicked`).
    pub by_cause: Vec<Group>,
    /// Per set of fault kinds that acted in a run (`none`, `blackout`, `blackout+crash`, …;
    /// from its summary's `faults`, those that had started by its end), most runs first.
    pub by_fault_kinds: Vec<Group>,
    /// The first two varied keys, if there are two or more.
    pub heat_map: Option<HeatMap>,
}

/// How a key's values fall into bins.
#[derive(Debug, Clone)]
struct Binning {
    key: String,
    spec: String,
    values: Values,
    labels: Vec<String>,
}

/// A short number for a label, with enough decimals for a step of `step`.
fn short(v: f64, step: f64) -> String {
    let decimals = if step > 0.0 && step.is_finite() {
        (2.0 - step.log10().floor()).clamp(0.0, 12.0) as usize
    } else {
        3
    };
    let text = format!("{v:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        text
    }
}

impl Binning {
    fn new(v: &Vary, bins: usize) -> Binning {
        let labels = match &v.values {
            Values::Range { lo, hi } => {
                let w = (hi - lo) / bins as f64;
                (0..bins)
                    .map(|b| {
                        let a = lo + w * b as f64;
                        let z = if b + 1 == bins {
                            *hi
                        } else {
                            lo + w * (b + 1) as f64
                        };
                        let close = if b + 1 == bins { "]" } else { ")" };
                        format!("[{}, {}{close}", short(a, w), short(z, w))
                    })
                    .collect()
            }
            Values::Grid { .. } => (0..v.grid_points()).map(|i| v.grid_value(i)).collect(),
            Values::List(items) => items.clone(),
        };
        Binning {
            key: v.key.clone(),
            spec: v.spec.clone(),
            values: v.values.clone(),
            labels,
        }
    }

    fn bin_of(&self, value: &str) -> Option<u16> {
        let n = self.labels.len();
        let b = match &self.values {
            Values::Range { lo, hi } => {
                let x: f64 = value.parse().ok()?;
                if !(x >= *lo && x <= *hi) {
                    return None;
                }
                (((x - lo) / (hi - lo) * n as f64).floor() as usize).min(n - 1)
            }
            Values::Grid { lo, hi, steps, .. } => {
                let x: f64 = value.parse().ok()?;
                let i = ((x - lo) / (hi - lo) * f64::from(*steps)).round();
                if !(0.0..=f64::from(*steps)).contains(&i) {
                    return None;
                }
                i as usize
            }
            Values::List(items) => items.iter().position(|s| s == value)?,
        };
        u16::try_from(b).ok()
    }
}

/// The figures of one run the table needs (a subset of a [`results::RunLine`]).
#[derive(Debug, Deserialize)]
struct LineFigures {
    run: u64,
    set: Vec<(String, String)>,
    outcome: RunOutcome,
    cause: String,
    summary: Option<SummaryFigures>,
}

#[derive(Debug, Deserialize)]
struct SummaryFigures {
    #[serde(default)]
    faults: Vec<FaultFigures>,
    payload: PayloadFigures,
    safety: SafetyFigures,
    handovers: Vec<HandoverFigures>,
    uavs: Vec<UavFigures>,
}

#[derive(Debug, Deserialize)]
struct FaultFigures {
    kind: String,
    acted: bool,
}

#[derive(Debug, Deserialize)]
struct PayloadFigures {
    dropped: bool,
}

#[derive(Debug, Deserialize)]
struct SafetyFigures {
    contacts: Vec<serde::de::IgnoredAny>,
}

#[derive(Debug, Deserialize)]
struct HandoverFigures {
    grip_error_m: Option<f64>,
    sync_time_s: Option<f64>,
}

#[derive(Debug, Deserialize)]
struct UavFigures {
    mass_convergence_s: Option<f64>,
}

/// Samples are kept in chunks of this many: growing never copies the samples kept so far
/// nor doubles a buffer (a run's samples stay in one chunk).
const CHUNK: usize = 4096;

/// One run, compact: 32 bytes, plus 2 bytes a varied key and 8 a sample (a grip error and a
/// sync time per handover, a convergence per UAV), so about 70 bytes a run of two UAVs.
#[derive(Debug, Clone, Copy)]
struct Record {
    run: u64,
    /// Where this run's samples start: grip errors, then sync times, then convergences.
    samples_at: u32,
    /// Index of this run's first bin in [`Records::bins`] (one per key).
    bins_at: u32,
    contacts: u32,
    cause: u16,
    /// Index of its set of fault kinds in [`Records::fault_kinds`].
    fault_kinds: u16,
    /// The file it came from (to name both files of a run given twice).
    file: u16,
    /// How many grip errors, sync times and convergences it has.
    lens: [u8; 3],
    outcome: RunOutcome,
    dropped: bool,
}

/// Every run of the files, compact.
#[derive(Debug, Default)]
struct Records {
    list: Vec<Record>,
    bins: Vec<u16>,
    chunks: Vec<Vec<f64>>,
    causes: Vec<String>,
    fault_kinds: Vec<String>,
}

impl Records {
    /// Room for `runs` runs of `keys` varied keys, reserved once.
    fn with_capacity(runs: usize, keys: usize) -> Records {
        Records {
            list: Vec::with_capacity(runs),
            bins: Vec::with_capacity(runs * keys),
            ..Records::default()
        }
    }

    /// Stores one run's samples in one chunk; returns where they start and how many of each.
    fn store(&mut self, groups: [&[f64]; 3]) -> anyhow::Result<(u32, [u8; 3])> {
        let mut lens = [0u8; 3];
        for (len, g) in lens.iter_mut().zip(groups) {
            *len = u8::try_from(g.len())
                .map_err(|_| anyhow::anyhow!("{} values of one figure in one run", g.len()))?;
        }
        let total: usize = groups.iter().map(|g| g.len()).sum();
        if self.chunks.last().is_none_or(|c| c.len() + total > CHUNK) {
            self.chunks.push(Vec::with_capacity(CHUNK));
        }
        let index = self.chunks.len() - 1;
        let chunk = &mut self.chunks[index];
        let at = u32::try_from(index * CHUNK + chunk.len())
            .map_err(|_| anyhow::anyhow!("more than 2^32 samples"))?;
        for g in groups {
            chunk.extend_from_slice(g);
        }
        Ok((at, lens))
    }

    /// Run `r`'s values of figure `which` (0 grip, 1 sync, 2 convergence).
    fn samples(&self, r: &Record, which: usize) -> &[f64] {
        let at = r.samples_at as usize;
        let chunk = &self.chunks[at / CHUNK];
        let from = at % CHUNK
            + r.lens[..which]
                .iter()
                .map(|&l| usize::from(l))
                .sum::<usize>();
        &chunk[from..from + usize::from(r.lens[which])]
    }

    fn add(&mut self, l: LineFigures, file: u16, binnings: &[Binning]) -> anyhow::Result<()> {
        if l.set.len() != binnings.len() {
            anyhow::bail!(
                "run {} has {} drawn values, the sweep varies {} keys",
                l.run,
                l.set.len(),
                binnings.len()
            );
        }
        let bins_at = self.bins.len() as u32;
        for ((key, value), b) in l.set.iter().zip(binnings) {
            if key != &b.key {
                anyhow::bail!("run {} sets {key}, the sweep varies {}", l.run, b.key);
            }
            let bin = b.bin_of(value).with_context(|| {
                format!(
                    "run {}: {key} = {value} is not a value of {}={}",
                    l.run, b.key, b.spec
                )
            })?;
            self.bins.push(bin);
        }
        let cause = index_of(&mut self.causes, &l.cause)?;
        // The set of kinds that acted (had started by the end), each once, in name order: a
        // run hit by two blackouts and a crash is `blackout+crash`; one whose faults all came
        // after its end is `none`. A run with no summary (a panic, a bad setup) has `-`.
        let kinds = match &l.summary {
            Some(s) => {
                let set: std::collections::BTreeSet<&str> = s
                    .faults
                    .iter()
                    .filter(|f| f.acted)
                    .map(|f| f.kind.as_str())
                    .collect();
                if set.is_empty() {
                    "none".to_owned()
                } else {
                    set.into_iter().collect::<Vec<_>>().join("+")
                }
            }
            None => "-".to_owned(),
        };
        let fault_kinds = index_of(&mut self.fault_kinds, &kinds)?;
        let (dropped, contacts, grip, sync, conv): (bool, u32, Vec<f64>, Vec<f64>, Vec<f64>) =
            match &l.summary {
                Some(s) => (
                    s.payload.dropped,
                    s.safety.contacts.len() as u32,
                    s.handovers.iter().filter_map(|h| h.grip_error_m).collect(),
                    s.handovers.iter().filter_map(|h| h.sync_time_s).collect(),
                    s.uavs.iter().filter_map(|u| u.mass_convergence_s).collect(),
                ),
                None => (false, 0, Vec::new(), Vec::new(), Vec::new()),
            };
        let (samples_at, lens) = self.store([&grip, &sync, &conv])?;
        self.list.push(Record {
            run: l.run,
            samples_at,
            bins_at,
            contacts,
            cause,
            fault_kinds,
            file,
            lens,
            outcome: l.outcome,
            dropped,
        });
        Ok(())
    }

    fn bin(&self, r: &Record, key: usize) -> u16 {
        self.bins[r.bins_at as usize + key]
    }

    /// One group per label of `labels` (`label_of` gives a run's index into it), most runs
    /// first, then by label.
    fn groups_by(&self, labels: &[String], label_of: impl Fn(&Record) -> u16 + Copy) -> Vec<Group> {
        let mut groups: Vec<Group> = labels
            .iter()
            .enumerate()
            .map(|(i, label)| {
                let members = self
                    .list
                    .iter()
                    .filter(move |r| usize::from(label_of(r)) == i);
                self.group(label.clone(), members)
            })
            .collect();
        groups.sort_by(|a, b| b.runs.cmp(&a.runs).then_with(|| a.label.cmp(&b.label)));
        groups
    }

    fn group<'a>(&self, label: String, members: impl Iterator<Item = &'a Record> + Clone) -> Group {
        let mut outcomes: BTreeMap<&'static str, u64> =
            RunOutcome::ALL.iter().map(|o| (o.name(), 0)).collect();
        let (mut runs, mut dropped, mut with_contact, mut contacts) = (0u64, 0u64, 0u64, 0u64);
        let (mut grip, mut sync, mut conv) = (Vec::new(), Vec::new(), Vec::new());
        for r in members {
            runs += 1;
            *outcomes.entry(r.outcome.name()).or_default() += 1;
            dropped += u64::from(r.dropped);
            with_contact += u64::from(r.contacts > 0);
            contacts += u64::from(r.contacts);
            grip.extend_from_slice(self.samples(r, 0));
            sync.extend_from_slice(self.samples(r, 1));
            conv.extend_from_slice(self.samples(r, 2));
        }
        let completed = outcomes["completed"];
        Group {
            label,
            runs,
            outcomes,
            completed,
            completion_rate: (runs > 0).then(|| completed as f64 / runs as f64),
            completion_ci95: wilson(completed, runs, Z95).map(|(a, b)| [a, b]),
            payload_dropped: dropped,
            with_contact,
            contacts,
            grip_error_m: Percentiles::of(grip),
            sync_time_s: Percentiles::of(sync),
            mass_convergence_s: Percentiles::of(conv),
        }
    }
}

/// The index of `name` in `names`, appended if new.
fn index_of(names: &mut Vec<String>, name: &str) -> anyhow::Result<u16> {
    let i = match names.iter().position(|c| c == name) {
        Some(i) => i,
        None => {
            names.push(name.to_owned());
            names.len() - 1
        }
    };
    u16::try_from(i).map_err(|_| anyhow::anyhow!("more than 65536 distinct values of one label"))
}

/// Reads results files (the K shard files of one sweep, or one file) into the table, with
/// `bins` bins per range key. The headers must describe the same sweep and no run may
/// appear twice.
pub fn table_of_files(paths: &[impl AsRef<Path>], bins: usize) -> anyhow::Result<SweepTable> {
    let bins = bins.max(1);
    let files: Vec<&Path> = paths.iter().map(AsRef::as_ref).collect();
    if files.len() > usize::from(u16::MAX) {
        anyhow::bail!("{} results files; at most {}", files.len(), u16::MAX);
    }
    // The first file's header says what is varied; every other file must be of the same
    // sweep (another shard of it).
    let Some(first) = files.first() else {
        anyhow::bail!("no results file given");
    };
    let header = peek_header(first)?;
    let binnings: Vec<Binning> = header
        .vary
        .iter()
        .map(|v| Vary::parse(v).map(|v| Binning::new(&v, bins)))
        .collect::<Result<_, _>>()
        .with_context(|| format!("{}: its header's vary", first.display()))?;
    let mut shards = Vec::new();
    let mut lines = 0usize;
    for path in &files {
        let h = peek_header(path)?;
        if let Some(why) = h.mismatch(&header) {
            anyhow::bail!(
                "{} is not a shard of the sweep in {}: {why}",
                path.display(),
                first.display()
            );
        }
        shards.push(h.shard.to_string());
        lines += count_lines(path)?;
    }
    // Reserved once, from the line count: no buffer doubles while the records are read.
    let mut records = Records::with_capacity(lines, binnings.len());
    for (file_no, path) in files.iter().enumerate() {
        results::read(path, |l: LineFigures| {
            records.add(l, file_no as u16, &binnings)
        })?;
    }
    records.list.sort_by_key(|r| r.run);
    if let Some(w) = records.list.windows(2).find(|w| w[0].run == w[1].run) {
        anyhow::bail!(
            "run {} is in {} and in {}",
            w[0].run,
            files[usize::from(w[0].file)].display(),
            files[usize::from(w[1].file)].display()
        );
    }
    shards.sort();
    shards.dedup();
    Ok(build(&header, shards, &binnings, &records, bins))
}

/// Lines in a file (a bound on its runs).
fn count_lines(path: &Path) -> anyhow::Result<usize> {
    use std::io::Read as _;
    let mut file =
        std::fs::File::open(path).with_context(|| format!("opening {}", path.display()))?;
    let mut buf = vec![0u8; 1 << 16];
    let mut n = 0usize;
    loop {
        let got = file
            .read(&mut buf)
            .with_context(|| format!("reading {}", path.display()))?;
        if got == 0 {
            return Ok(n);
        }
        n += buf[..got].iter().filter(|&&b| b == b'\n').count();
    }
}

/// The header line of a results file.
fn peek_header(path: &Path) -> anyhow::Result<Header> {
    use std::io::BufRead as _;
    let file = std::fs::File::open(path).with_context(|| format!("opening {}", path.display()))?;
    let mut first = String::new();
    std::io::BufReader::new(file)
        .read_line(&mut first)
        .with_context(|| format!("reading {}", path.display()))?;
    match serde_json::from_str::<results::LineIn<serde::de::IgnoredAny>>(first.trim()) {
        Ok(results::LineIn::Sweep(h)) => Ok(h),
        _ => anyhow::bail!(
            "{}:1: not the header line of skyrelay sweep results",
            path.display()
        ),
    }
}

fn build(
    header: &Header,
    shards: Vec<String>,
    binnings: &[Binning],
    records: &Records,
    bins: usize,
) -> SweepTable {
    let all = records.list.iter();
    let overall = records.group("all".to_owned(), all.clone());
    let by_key = binnings
        .iter()
        .enumerate()
        .map(|(k, b)| KeyTable {
            key: b.key.clone(),
            spec: b.spec.clone(),
            bins: (0..b.labels.len())
                .map(|bin| {
                    records.group(
                        b.labels[bin].clone(),
                        all.clone()
                            .filter(move |r| usize::from(records.bin(r, k)) == bin),
                    )
                })
                .collect(),
        })
        .collect();
    let by_cause = records.groups_by(&records.causes, |r| r.cause);
    let by_fault_kinds = records.groups_by(&records.fault_kinds, |r| r.fault_kinds);
    let heat_map = (binnings.len() >= 2).then(|| {
        let (bx, by) = (&binnings[0], &binnings[1]);
        let cells = (0..by.labels.len())
            .map(|y| {
                (0..bx.labels.len())
                    .map(|x| {
                        let g = records.group(
                            String::new(),
                            all.clone().filter(move |r| {
                                usize::from(records.bin(r, 0)) == x
                                    && usize::from(records.bin(r, 1)) == y
                            }),
                        );
                        Cell {
                            runs: g.runs,
                            completed: g.completed,
                            completion_rate: g.completion_rate,
                            grip_error_p50_m: g.grip_error_m.p50,
                        }
                    })
                    .collect()
            })
            .collect();
        HeatMap {
            x_key: bx.key.clone(),
            x_bins: bx.labels.clone(),
            y_key: by.key.clone(),
            y_bins: by.labels.clone(),
            cells,
        }
    });
    SweepTable {
        scenario: header.scenario.clone(),
        seed: header.seed,
        runs_total: header.runs,
        runs: records.list.len() as u64,
        shards,
        vary: header.vary.clone(),
        set: header.set.clone(),
        bins,
        overall,
        by_key,
        by_cause,
        by_fault_kinds,
        heat_map,
    }
}

fn rate_text(g: &Group) -> String {
    match (g.completion_rate, g.completion_ci95) {
        (Some(r), Some([a, b])) => {
            format!("{:.1} % ({:.1}–{:.1})", 100.0 * r, 100.0 * a, 100.0 * b)
        }
        _ => "-".to_owned(),
    }
}

fn group_row(t: &mut Table, label: String, g: &Group) {
    t.row([
        label,
        g.runs.to_string(),
        rate_text(g),
        g.payload_dropped.to_string(),
        g.with_contact.to_string(),
        g.grip_error_m.text(3),
        g.sync_time_s.text(2),
        g.mass_convergence_s.text(2),
    ]);
}

/// Writes the table for people.
pub fn print(out: &mut dyn Write, t: &SweepTable) -> io::Result<()> {
    let shards = if t.shards == ["0/1"] {
        String::new()
    } else {
        format!(", shards {}", t.shards.join(" "))
    };
    writeln!(
        out,
        "sweep {}: {} of {} runs{shards}, scenario seed {}",
        t.scenario, t.runs, t.runs_total, t.seed
    )?;
    if !t.vary.is_empty() {
        writeln!(out, "vary: {}", t.vary.join("  "))?;
    }
    if !t.set.is_empty() {
        writeln!(out, "set:  {}", t.set.join("  "))?;
    }
    let outcomes: Vec<String> = RunOutcome::ALL
        .iter()
        .map(|o| format!("{} {}", t.overall.outcomes[o.name()], o.name()))
        .collect();
    writeln!(out, "outcomes: {}", outcomes.join(", "))?;
    writeln!(out)?;
    let mut table = Table::new([
        "group",
        "runs",
        "completed [95 % CI]",
        "dropped",
        "contact",
        "grip err p50 / p90 / p99 [m]",
        "sync p50 / p90 / p99 [s]",
        "convergence p50 / p90 / p99 [s]",
    ]);
    group_row(&mut table, "all".to_owned(), &t.overall);
    for k in &t.by_key {
        for g in &k.bins {
            group_row(&mut table, format!("{} = {}", k.key, g.label), g);
        }
    }
    for g in &t.by_cause {
        group_row(&mut table, format!("cause {}", g.label), g);
    }
    for g in &t.by_fault_kinds {
        group_row(&mut table, format!("faults {}", g.label), g);
    }
    table.write(out)?;
    if let Some(h) = &t.heat_map {
        writeln!(out)?;
        writeln!(
            out,
            "completion rate [%], {} (rows) × {} (columns):",
            h.y_key, h.x_key
        )?;
        let mut grid = Table::new(std::iter::once(String::new()).chain(h.x_bins.iter().cloned()));
        for (label, row) in h.y_bins.iter().zip(&h.cells) {
            grid.row(std::iter::once(label.clone()).chain(row.iter().map(
                |c| match c.completion_rate {
                    Some(r) => format!("{:.0} ({})", 100.0 * r, c.runs),
                    None => "-".to_owned(),
                },
            )));
        }
        grid.write(out)?;
    }
    writeln!(
        out,
        "\ncompleted: rate and 95 % Wilson interval over all runs of the group; grip error and \
         sync over its handovers, convergence over its UAVs (nearest-rank percentiles)"
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Wilson by hand (40-digit decimal arithmetic) for k = 8 of n = 10 at z = 1.959963984540054:
    /// z² = 3.841458820694125, z²/n = 0.3841458820694125, denominator 1.3841458820694125,
    /// centre (0.8 + 0.19207294103470625) / 1.3841458820694125 = 0.71674016004113324,
    /// half z · √(0.016 + 0.0096036470517353126) / 1.3841458820694125
    ///    = z · 0.16001139663078787 / 1.3841458820694125 = 0.22657768850449150,
    /// so (0.49016247153664174, 0.94331784854562474).
    #[test]
    fn wilson_matches_the_closed_form_by_hand() {
        let (lo, hi) = wilson(8, 10, Z95).expect("n > 0");
        assert!((lo - 0.490_162_471_536_641_7).abs() < 1e-14, "{lo}");
        assert!((hi - 0.943_317_848_545_624_7).abs() < 1e-14, "{hi}");
    }

    #[test]
    fn wilson_at_zero_and_all_successes_is_the_closed_form() {
        // k = 0: [0, z²/(n + z²)]; k = n: [n/(n + z²), 1].
        let z2 = Z95 * Z95;
        let (lo, hi) = wilson(0, 20, Z95).expect("n > 0");
        assert_eq!(lo, 0.0);
        assert!((hi - z2 / (20.0 + z2)).abs() < 1e-15, "{hi}");
        let (lo, hi) = wilson(20, 20, Z95).expect("n > 0");
        assert!((lo - 20.0 / (20.0 + z2)).abs() < 1e-15, "{lo}");
        assert_eq!(hi, 1.0);
        assert_eq!(wilson(0, 0, Z95), None);
        assert_eq!(wilson(3, 2, Z95), None);
    }

    #[test]
    fn wilson_narrows_with_more_runs_and_holds_the_rate() {
        let (a, b) = wilson(50, 100, Z95).expect("n > 0");
        let (c, d) = wilson(500, 1000, Z95).expect("n > 0");
        assert!(a < 0.5 && b > 0.5 && c < 0.5 && d > 0.5);
        assert!(d - c < b - a);
        // Symmetric about 1/2 at k = n/2.
        assert!((a + b - 1.0).abs() < 1e-15);
    }

    #[test]
    fn percentiles_are_nearest_rank() {
        let v: Vec<f64> = (1..=10).map(f64::from).collect();
        assert_eq!(percentile(&v, 50.0), Some(5.0));
        assert_eq!(percentile(&v, 90.0), Some(9.0));
        assert_eq!(percentile(&v, 99.0), Some(10.0));
        assert_eq!(percentile(&v, 100.0), Some(10.0));
        assert_eq!(percentile(&v, 1.0), Some(1.0));
        assert_eq!(percentile(&[], 50.0), None);
        assert_eq!(percentile(&[4.0], 99.0), Some(4.0));
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(percentile(&v, 99.0), Some(99.0));
        let p = Percentiles::of(vec![3.0, 1.0, 2.0]);
        assert_eq!(
            (p.n, p.p50, p.p90, p.p99),
            (3, Some(2.0), Some(3.0), Some(3.0))
        );
    }

    #[test]
    fn a_record_stays_small() {
        // The table holds one per run in memory (ARCHITECTURE.md, "Sweeps": memory).
        assert!(
            std::mem::size_of::<Record>() <= 48,
            "{}",
            std::mem::size_of::<Record>()
        );
    }

    #[test]
    fn range_bins_split_evenly_and_close_the_last() {
        let v = Vary::parse("x=0..1").expect("spec");
        let b = Binning::new(&v, 4);
        assert_eq!(
            b.labels,
            ["[0, 0.25)", "[0.25, 0.5)", "[0.5, 0.75)", "[0.75, 1]"]
        );
        assert_eq!(b.bin_of("0.0"), Some(0));
        assert_eq!(b.bin_of("0.2499"), Some(0));
        assert_eq!(b.bin_of("0.25"), Some(1));
        assert_eq!(b.bin_of("1.0"), Some(3));
        assert_eq!(b.bin_of("1.5"), None);
        assert_eq!(b.bin_of("x"), None);
        let g = Binning::new(&Vary::parse("x=0..0.6/3").expect("spec"), 4);
        assert_eq!(g.labels, ["0.0", "0.2", "0.4", "0.6"]);
        assert_eq!(g.bin_of("0.4"), Some(2));
        let l = Binning::new(&Vary::parse("x=rrt,rrt-connect").expect("spec"), 4);
        assert_eq!(l.bin_of("rrt-connect"), Some(1));
        assert_eq!(l.bin_of("rrt-star"), None);
    }
}
