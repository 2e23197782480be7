//! The runs of a sweep held compactly in memory (one small record a run, samples in chunks),
//! and their figures summed into the table's groups.

use std::collections::BTreeMap;

use anyhow::Context as _;
use serde::Deserialize;

use super::binning::Binning;
use super::stats::{Percentiles, Z95, wilson};
use super::table::Group;
use crate::sweep::results::RunOutcome;

/// The figures of one run the table needs (a subset of a
/// [`RunLine`](crate::sweep::results::RunLine)).
#[derive(Debug, Deserialize)]
pub(super) struct LineFigures {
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
    /// The controller's counters (absent for the PD).
    #[serde(default)]
    control: Option<ControlFigures>,
}

#[derive(Debug, Deserialize)]
struct ControlFigures {
    beyond_limits: u64,
    loop_figures: LoopFigures,
}

#[derive(Debug, Deserialize)]
struct LoopFigures {
    solves: u64,
    iterations: u64,
    fallbacks: u64,
}

/// Samples are kept in chunks of this many: growing never copies the samples kept so far
/// nor doubles a buffer (a run's samples stay in one chunk).
const CHUNK: usize = 4096;

/// One run, compact: 48 bytes, plus 2 bytes a varied key and 8 a sample (a grip error and a
/// sync time per handover, a convergence per UAV), so about 70 bytes a run of two UAVs.
#[derive(Debug, Clone, Copy)]
pub(super) struct Record {
    pub(super) run: u64,
    /// Where this run's samples start: grip errors, then sync times, then convergences.
    samples_at: u32,
    /// Index of this run's first bin in [`Records::bins`] (one per key).
    bins_at: u32,
    contacts: u32,
    /// The MPC's counters summed over the UAVs (saturating): commands beyond the limits,
    /// solves, iterations, fallbacks.
    control: [u32; 4],
    pub(super) cause: u16,
    /// Index of its set of fault kinds in [`Records::fault_kinds`].
    pub(super) fault_kinds: u16,
    /// The file it came from (to name both files of a run given twice).
    pub(super) file: u16,
    /// How many grip errors, sync times and convergences it has.
    lens: [u8; 3],
    outcome: RunOutcome,
    dropped: bool,
}

/// Every run of the files, compact.
#[derive(Debug, Default)]
pub(super) struct Records {
    pub(super) list: Vec<Record>,
    bins: Vec<u16>,
    chunks: Vec<Vec<f64>>,
    pub(super) causes: Vec<String>,
    pub(super) fault_kinds: Vec<String>,
}

impl Records {
    /// Room for `runs` runs of `keys` varied keys, reserved once.
    pub(super) fn with_capacity(runs: usize, keys: usize) -> Records {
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

    pub(super) fn add(
        &mut self,
        l: LineFigures,
        file: u16,
        binnings: &[Binning],
    ) -> anyhow::Result<()> {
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
        let mut control = [0u64; 4];
        for c in l
            .summary
            .iter()
            .flat_map(|s| &s.uavs)
            .filter_map(|u| u.control.as_ref())
        {
            let f = &c.loop_figures;
            for (sum, v) in
                control
                    .iter_mut()
                    .zip([c.beyond_limits, f.solves, f.iterations, f.fallbacks])
            {
                *sum = sum.saturating_add(v);
            }
        }
        let control = control.map(|v| u32::try_from(v).unwrap_or(u32::MAX));
        let (samples_at, lens) = self.store([&grip, &sync, &conv])?;
        self.list.push(Record {
            run: l.run,
            samples_at,
            bins_at,
            contacts,
            control,
            cause,
            fault_kinds,
            file,
            lens,
            outcome: l.outcome,
            dropped,
        });
        Ok(())
    }

    pub(super) fn bin(&self, r: &Record, key: usize) -> u16 {
        self.bins[r.bins_at as usize + key]
    }

    /// One group per label of `labels` (`label_of` gives a run's index into it), most runs
    /// first, then by label.
    pub(super) fn groups_by(
        &self,
        labels: &[String],
        label_of: impl Fn(&Record) -> u16 + Copy,
    ) -> Vec<Group> {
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

    pub(super) fn group<'a>(
        &self,
        label: String,
        members: impl Iterator<Item = &'a Record> + Clone,
    ) -> Group {
        let mut outcomes: BTreeMap<&'static str, u64> =
            RunOutcome::ALL.iter().map(|o| (o.name(), 0)).collect();
        let (mut runs, mut dropped, mut with_contact, mut contacts) = (0u64, 0u64, 0u64, 0u64);
        let (mut grip, mut sync, mut conv) = (Vec::new(), Vec::new(), Vec::new());
        let mut control = [0u64; 4];
        for r in members {
            for (sum, v) in control.iter_mut().zip(r.control) {
                *sum += u64::from(v);
            }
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
            commands_beyond_limits: control[0],
            mpc_solves: control[1],
            mpc_mean_iterations: (control[1] > 0).then(|| control[2] as f64 / control[1] as f64),
            mpc_fallbacks: control[3],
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

#[cfg(test)]
mod tests {
    use super::*;

    fn line(run: u64, uavs: &str) -> LineFigures {
        serde_json::from_str(&format!(
            r#"{{"run": {run}, "set": [], "outcome": "completed", "cause": "delivered",
                "summary": {{"faults": [], "payload": {{"dropped": false}},
                "safety": {{"contacts": []}}, "handovers": [], "uavs": [{uavs}]}}}}"#
        ))
        .expect("a line")
    }

    #[test]
    fn a_group_sums_the_mpc_counters_of_its_runs_and_a_pd_run_adds_none() {
        let mpc = |beyond: u64, solves: u64, iterations: u64, fallbacks: u64| {
            format!(
                r#"{{"mass_convergence_s": null, "control": {{"beyond_limits": {beyond},
                    "loop_figures": {{"solves": {solves}, "iterations": {iterations},
                    "fallbacks": {fallbacks}}}}}}}"#
            )
        };
        let mut records = Records::default();
        let two = format!("{}, {}", mpc(2, 10, 30, 1), mpc(0, 30, 50, 4));
        records.add(line(0, &two), 0, &[]).expect("added");
        records
            .add(line(1, r#"{"mass_convergence_s": 1.5}"#), 0, &[])
            .expect("added");
        let g = records.group("all".to_owned(), records.list.iter());
        assert_eq!(g.runs, 2);
        assert_eq!(
            (g.commands_beyond_limits, g.mpc_solves, g.mpc_fallbacks),
            (2, 40, 5)
        );
        assert_eq!(g.mpc_mean_iterations, Some(2.0));
        let pd = records.group("pd".to_owned(), records.list[1..].iter());
        assert_eq!((pd.mpc_solves, pd.mpc_mean_iterations), (0, None));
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
}
