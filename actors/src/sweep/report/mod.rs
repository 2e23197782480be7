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

mod binning;
mod print;
mod records;
mod stats;
mod table;

use std::path::Path;

use anyhow::Context as _;

pub use print::print;
pub use stats::{Percentiles, Z95, percentile, wilson};
pub use table::{Cell, Group, HeatMap, KeyTable, SweepTable};

use super::results::{self, Header};
use super::spec::Vary;
use binning::Binning;
use records::{LineFigures, Records};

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
