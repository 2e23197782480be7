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
    /// A team carry's figures (absent without one).
    #[serde(default)]
    team: Option<TeamFigures>,
    /// A slung load's figures per carrying UAV (absent for a rigid grip).
    #[serde(default)]
    cable: Option<CableFigures>,
}

#[derive(Debug, Deserialize)]
struct TeamFigures {
    airborne_s: f64,
    max_load_error_m: f64,
    min_member_distance_m: Option<f64>,
    cables: Vec<TeamCableFigures>,
    estimate_settled_s: Option<f64>,
}

#[derive(Debug, Deserialize)]
struct TeamCableFigures {
    #[serde(default)]
    saturated_s: f64,
}

impl TeamFigures {
    /// The run's team figures in [`TEAM_FIGURES`] order, each where it has one: the load's
    /// largest error (if it flew), the closest members (if hooked), the longest any member was
    /// at its thrust limit, the shared estimate's settling time (if it settled).
    fn values(&self) -> [Option<f64>; TEAM_FIGURES] {
        let saturated = self
            .cables
            .iter()
            .map(|c| c.saturated_s)
            .fold(0.0, f64::max);
        [
            (self.airborne_s > 0.0).then_some(self.max_load_error_m),
            self.min_member_distance_m,
            Some(saturated),
            self.estimate_settled_s,
        ]
    }
}

/// How many team figures a run keeps: see [`TeamFigures::values`].
const TEAM_FIGURES: usize = 4;

#[derive(Debug, Deserialize)]
struct CableFigures {
    legs: Vec<CableLegFigures>,
}

#[derive(Debug, Deserialize)]
struct CableLegFigures {
    carried_s: f64,
    max_swing_deg: f64,
    min_tension_n: f64,
    max_tension_n: f64,
    slack_episodes: u32,
    settling_s: Option<f64>,
}

impl CableFigures {
    /// The run's cable figures in [`CABLE_FIGURES`] order, over its legs that carried the load
    /// in the air (none: no figure): the largest swing [deg], the least and the greatest
    /// tension [N], the slack episodes summed, the longest settling among the legs that
    /// settled [s], and the legs still swinging at their set-down.
    fn values(&self) -> [Option<f64>; CABLE_FIGURES] {
        let flown: Vec<&CableLegFigures> = self.legs.iter().filter(|l| l.carried_s > 0.0).collect();
        if flown.is_empty() {
            return [None; CABLE_FIGURES];
        }
        let fold = |f: fn(&CableLegFigures) -> f64, start: f64, pick: fn(f64, f64) -> f64| {
            Some(flown.iter().map(|l| f(l)).fold(start, pick))
        };
        [
            fold(|l| l.max_swing_deg, f64::NEG_INFINITY, f64::max),
            fold(|l| l.min_tension_n, f64::INFINITY, f64::min),
            fold(|l| l.max_tension_n, f64::NEG_INFINITY, f64::max),
            Some(flown.iter().map(|l| f64::from(l.slack_episodes)).sum()),
            flown.iter().filter_map(|l| l.settling_s).reduce(f64::max),
            Some(flown.iter().filter(|l| l.settling_s.is_none()).count() as f64),
        ]
    }
}

/// How many cable figures a run keeps: see [`CableFigures::values`].
const CABLE_FIGURES: usize = 6;

/// A run's optional figures: the team's, then the cable's.
const OPTIONAL_FIGURES: usize = TEAM_FIGURES + CABLE_FIGURES;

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
/// sync time per handover, a convergence per UAV, up to four team and six cable figures), so
/// about 70 bytes a run of two UAVs.
#[derive(Debug, Clone, Copy)]
pub(super) struct Record {
    pub(super) run: u64,
    /// Where this run's samples start: grip errors, then sync times, then convergences, then
    /// the optional figures it has.
    samples_at: u32,
    /// Index of this run's first bin in [`Records::bins`] (one per key).
    bins_at: u32,
    /// Contact episodes (saturating).
    contacts: u16,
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
    /// Which optional figures it has, bit `k` for figure `k` of [`TeamFigures::values`]
    /// followed by [`CableFigures::values`].
    optional: u16,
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

    /// Stores one run's samples in one chunk; returns where they start, how many of each
    /// group and which optional figures it has.
    fn store(
        &mut self,
        groups: [&[f64]; 3],
        optional: [Option<f64>; OPTIONAL_FIGURES],
    ) -> anyhow::Result<(u32, [u8; 3], u16)> {
        let mut lens = [0u8; 3];
        for (len, g) in lens.iter_mut().zip(groups) {
            *len = u8::try_from(g.len())
                .map_err(|_| anyhow::anyhow!("{} values of one figure in one run", g.len()))?;
        }
        let bits = optional
            .iter()
            .enumerate()
            .filter(|(_, v)| v.is_some())
            .fold(0u16, |b, (k, _)| b | 1 << k);
        let total: usize =
            groups.iter().map(|g| g.len()).sum::<usize>() + bits.count_ones() as usize;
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
        chunk.extend(optional.iter().flatten());
        Ok((at, lens, bits))
    }

    /// Run `r`'s optional figure `k` (the team's, then the cable's), if it has it.
    fn optional_sample(&self, r: &Record, k: usize) -> Option<f64> {
        if r.optional & (1 << k) == 0 {
            return None;
        }
        let at = r.samples_at as usize;
        let before = (r.optional & ((1u16 << k) - 1)).count_ones() as usize;
        let from = at % CHUNK + r.lens.iter().map(|&l| usize::from(l)).sum::<usize>() + before;
        Some(self.chunks[at / CHUNK][from])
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
        let (dropped, contacts, grip, sync, conv): (bool, u16, Vec<f64>, Vec<f64>, Vec<f64>) =
            match &l.summary {
                Some(s) => (
                    s.payload.dropped,
                    u16::try_from(s.safety.contacts.len()).unwrap_or(u16::MAX),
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
        let team = l
            .summary
            .as_ref()
            .and_then(|s| s.team.as_ref())
            .map_or([None; TEAM_FIGURES], TeamFigures::values);
        let cable = l
            .summary
            .as_ref()
            .and_then(|s| s.cable.as_ref())
            .map_or([None; CABLE_FIGURES], CableFigures::values);
        let mut optional = [None; OPTIONAL_FIGURES];
        optional[..TEAM_FIGURES].copy_from_slice(&team);
        optional[TEAM_FIGURES..].copy_from_slice(&cable);
        let (samples_at, lens, optional) = self.store([&grip, &sync, &conv], optional)?;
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
            optional,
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
        let mut optional: [Vec<f64>; OPTIONAL_FIGURES] = Default::default();
        let mut control = [0u64; 4];
        for r in members {
            for (k, values) in optional.iter_mut().enumerate() {
                values.extend(self.optional_sample(r, k));
            }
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
        let [
            load_error,
            closest,
            saturated,
            settled,
            swing,
            least_tension,
            greatest_tension,
            slack,
            swing_settling,
            still_swinging,
        ] = optional;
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
            team_max_load_error_m: Percentiles::of(load_error),
            team_min_member_distance_m: closest.into_iter().reduce(f64::min),
            team_saturated_s: Percentiles::of(saturated),
            team_estimate_settled_s: Percentiles::of(settled),
            cable_max_swing_deg: Percentiles::of(swing),
            cable_min_tension_n: least_tension.into_iter().reduce(f64::min),
            cable_max_tension_n: greatest_tension.into_iter().reduce(f64::max),
            cable_slack_episodes: Percentiles::of(slack),
            cable_settling_s: Percentiles::of(swing_settling),
            cable_legs_still_swinging: still_swinging.iter().sum::<f64>() as u64,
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
#[path = "tests_records.rs"]
mod tests;
