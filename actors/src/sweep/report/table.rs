//! The sweep's table as data (what `sweep-report --json` prints and the picture draws).

use std::collections::BTreeMap;

use serde::Serialize;

use super::stats::Percentiles;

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
    /// The MPC's commands whose tilt set-point was clipped or whose thrust exceeded the
    /// limit, all UAVs (a PD run's summary has no controller counters: 0).
    pub commands_beyond_limits: u64,
    /// MPC solves, all UAVs (0 for PD runs).
    pub mpc_solves: u64,
    /// Solver iterations per MPC solve (null without a solve).
    pub mpc_mean_iterations: Option<f64>,
    /// MPC solves that fell back to the safe command.
    pub mpc_fallbacks: u64,
    /// A team carry's load: its largest distance from its path, over the runs where it flew
    /// [m] (`team.max_load_error_m`).
    pub team_max_load_error_m: Percentiles,
    /// The least distance two team members came while hooked, over the group's runs [m]
    /// (`team.min_member_distance_m`; null without a hooked team).
    pub team_min_member_distance_m: Option<f64>,
    /// The longest any member's thrust was at its limit while hooked, per team run [s]
    /// (the largest `team.cables[i].saturated_s`).
    pub team_saturated_s: Percentiles,
    /// An estimating team's settling time, over the runs where it settled [s]
    /// (`team.estimate_settled_s`).
    pub team_estimate_settled_s: Percentiles,
    /// A slung load's largest swing from the vertical per run, over its legs in the air
    /// [deg] (the largest `cable.legs[i].max_swing_deg`).
    pub cable_max_swing_deg: Percentiles,
    /// The least and the greatest cable tension while a load hung in the air, over the
    /// group's runs [N] (null without a slung load).
    pub cable_min_tension_n: Option<f64>,
    pub cable_max_tension_n: Option<f64>,
    /// Taut → slack switches per run, its legs summed (`cable.legs[i].slack_episodes`).
    pub cable_slack_episodes: Percentiles,
    /// The longest swing settling time per run among its legs that settled [s]
    /// (`cable.legs[i].settling_s`).
    pub cable_settling_s: Percentiles,
    /// Legs still swinging at their set-down (`settling_s` null), all runs together.
    pub cable_legs_still_swinging: u64,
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
