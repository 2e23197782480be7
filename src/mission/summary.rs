//! The mission's result: outcome and figures, as the `--json` output of issue 4.
//!
//! Positions shown to people are **ENU**, like the scenario files. Every wall-clock figure is
//! in the one `wall` object ([`WallTimes`]), filled by the caller, who owns a clock; everything
//! else is a pure function of the scenario and seed, byte for byte in its JSON, on every
//! runtime. [`MissionSummary::deterministic_eq`] ignores `wall`.

use serde::Serialize;

pub use super::outcome::Cause;
pub use super::safety::ContactSummary;

/// How the mission ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum OutcomeKind {
    /// Payload delivered to the final drop point and every UAV landed.
    Completed,
    /// Anything else; `reason` says why.
    Failed,
}

/// Outcome: its cause as data, and the reason a person reads, rendered from it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcome {
    /// Completed or failed.
    pub kind: OutcomeKind,
    /// Why, as data ([`Cause`]).
    pub cause: Cause,
    /// One sentence rendered from `cause`: what happened (which UAV, which phase, how far off).
    pub reason: String,
    /// Simulated time at which the mission ended [s].
    pub time_s: f64,
}

impl Outcome {
    /// The outcome of `kind` for `cause` at `time_s`; the reason is the cause's sentence.
    pub fn new(kind: OutcomeKind, cause: Cause, time_s: f64) -> Outcome {
        Outcome {
            kind,
            reason: cause.to_string(),
            cause,
            time_s,
        }
    }
}

/// The whole summary (JSON field names of issue 4).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MissionSummary {
    /// Scenario name.
    pub scenario: String,
    /// Scenario seed.
    pub seed: u64,
    /// `completed` or `failed`.
    pub outcome: OutcomeKind,
    /// Why, in one sentence (rendered from `cause`).
    pub reason: String,
    /// Why, as data: `cause.kind` is `delivered`, `contact`, `time-limit`, `payload-fell`,
    /// `diverged` or `stopped`, with the details of each ([`Cause`]).
    pub cause: Cause,
    /// Simulated time when the mission ended [s].
    pub sim_time_s: f64,
    /// Per UAV, in relay order.
    pub uavs: Vec<UavSummary>,
    /// Per handover, in relay order.
    pub handovers: Vec<HandoverSummary>,
    /// Planning figures.
    pub planning: PlanningSummary,
    /// Where the payload ended.
    pub payload: PayloadSummary,
    /// Separation and collisions.
    pub safety: SafetySummary,
    /// Radio counters.
    pub radio: RadioSummary,
    /// Every injected fault (`[[faults]]`, in order) and what the radio's did.
    pub faults: Vec<crate::fault::FaultReport>,
    /// The cable's figures per carrying UAV (`payload.attach = "cable"`; absent for a rigid
    /// grip, so a rigid run's JSON is as before).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cable: Option<CableSummary>,
    /// The team carry's figures (`[[task]] kind = "team-carry"`; absent otherwise, so a run
    /// without a team has the JSON it had).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub team: Option<TeamSummary>,
    /// Wall-clock figures (the only fields that differ between two runs of one seed).
    pub wall: WallTimes,
}

/// Wall-clock figures, measured by the caller (the core never reads a clock).
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct WallTimes {
    /// The whole run, planning included [s].
    pub run_s: Option<f64>,
    /// Planning of all legs [ms].
    pub planning_total_ms: Option<f64>,
    /// The longest single leg's planning [ms].
    pub planning_max_ms: Option<f64>,
    /// Per UAV whose position loop solved with a clock lent
    /// (`PhysicalWorld::set_solve_clock`), the wall time of each solve alone: median, p99
    /// and slowest [µs]. Absent from the JSON when empty (a PD run's, an untimed run's).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub mpc_solves: Vec<crate::control::SolveTimeSummary>,
    /// A team's splits of its load's force, timed with the same clock, each call alone (the
    /// closed form, or the cone program's paths), its `uav` the team's leader: median, p99
    /// and slowest [µs]. Absent without a team or a clock.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub allocation_solves: Option<crate::control::SolveTimeSummary>,
}

/// Figures of one UAV.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UavSummary {
    /// The UAV's name from the scenario.
    pub id: String,
    /// RMS of ‖reference − position‖ while flying (not idle, not landed) [m].
    pub rms_position_error_m: f64,
    /// Largest ‖reference − position‖ while flying [m].
    pub max_position_error_m: f64,
    /// Largest vertical error (position below the reference, positive down) while flying [m].
    pub max_z_sag_m: f64,
    /// How smoothly it flew: `∫‖jerk‖² dt` of its motion over the whole mission, from the
    /// velocity at consecutive physics steps (differenced twice; parked steps not counted:
    /// [`super::JerkMeter`]) [m²/s⁵]. Grips and a cable snapping taut count.
    pub jerk_sq_integral_m2_s5: f64,
    /// Of that, what the physics steps right after its flight software's calls added (a tick's
    /// start or a wake-up: the controller gets a new mass estimate, the software may change
    /// its command): in the bundled missions most of the figure, the estimate stepping the
    /// thrust once a tick [m²/s⁵].
    pub jerk_sq_at_software_calls_m2_s5: f64,
    /// Largest ‖reference − position‖ in the first 5 s after the UAV took the payload's whole
    /// weight (its lift-off from a platform, or the giver letting go mid-air) [m].
    pub peak_error_after_pickup_m: Option<f64>,
    /// Largest vertical sag in the same 5 s [m].
    pub peak_z_sag_after_pickup_m: Option<f64>,
    /// True payload mass this UAV carried (null if it never carried) [kg].
    pub mass_true_kg: Option<f64>,
    /// The payload-mass estimate when it let go (or at the end if it never did) [kg].
    pub mass_estimate_kg: Option<f64>,
    /// Mass convergence: from the moment the UAV carried the payload's whole weight alone (its
    /// lift-off, or the giver letting go) until its estimate entered and then stayed within
    /// 5 % of the true payload mass for the rest of its carry (null if never) [s].
    pub mass_convergence_s: Option<f64>,
    /// From the same moment until the estimate was first within 5 % of the true payload mass
    /// (it may leave the band again, e.g. while the UAV accelerates) [s].
    pub mass_first_within_band_s: Option<f64>,
    /// Times the UAV held its reference (for a moving obstacle, or to give way to another UAV).
    pub holds: u32,
    /// Of those, times it gave way to another UAV ([`super::traffic`]).
    pub gave_way: u32,
    /// Times the UAV flew a new path around moving obstacles or UAVs after a long hold.
    pub replans: u32,
    /// Phase at the end.
    pub final_phase: String,
    /// What its controller counted: commands, commands beyond the limits, and the MPC's
    /// solves, iterations, fallbacks and constrained commands. In the JSON only when the
    /// position loop is not the PD (a PD run's summary is what it always was).
    #[serde(skip_serializing_if = "crate::control::ControlFigures::is_plain_pd")]
    pub control: crate::control::ControlFigures,
    /// A transit UAV's task and how it went (absent for a carrier, so a relay's JSON is as
    /// before).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub transit: Option<TransitSummary>,
}

/// How a transit UAV's task went (`task = "transit"`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TransitSummary {
    /// Its goal, ENU [m].
    pub goal: [f64; 3],
    /// Its earliest take-off [s].
    pub depart_after_s: f64,
    /// Its deadline (null: none) [s].
    pub arrive_by_s: Option<f64>,
    /// Arrival: when its software found itself at its goal (its leg's reference there, its
    /// sensed position within 0.3 m of it, slower than 0.3 m/s: its phase `done`; null if
    /// never) [s].
    pub arrived_s: Option<f64>,
    /// Its true distance from the goal at the end of the tick it arrived in [m].
    pub goal_error_m: Option<f64>,
    /// Arrived within 0.3 m of its goal (true position), by `arrive_by_s` if it has one.
    pub window_met: bool,
    /// How long after `arrive_by_s` it arrived (0 if in time; null without a deadline or an
    /// arrival) [s].
    pub late_s: Option<f64>,
}

/// One handover between consecutive UAVs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HandoverSummary {
    /// Giver's id.
    pub from: String,
    /// Receiver's id.
    pub to: String,
    /// `relay` or `mid-air`.
    pub mode: String,
    /// Protocol, `two-phase` or `distance-trigger`.
    pub protocol: String,
    /// Grip error: distance from the receiver's centre when it gripped to where it should
    /// have gripped (relay: the payload; mid-air: the payload plus the planned meeting offset)
    /// [m]. The handover position error of the article's < 0.5 m. After aborted holds, the
    /// grip of the last attempt.
    pub grip_error_m: Option<f64>,
    /// Relay: distance from where the giver put the payload to the planned handover point [m].
    pub put_error_m: Option<f64>,
    /// Sync time: from the giver holding the payload at the handover point (the first tick
    /// end at which it holds it alone, its reference has arrived at the point and it is within
    /// `payload.attach_radius_m` of it) to the receiver's grip (two-phase mid-air: the moment
    /// both held); 0 if the receiver gripped first. After aborted holds, to the grip of the
    /// last attempt [s].
    pub sync_time_s: Option<f64>,
    /// Both UAVs held the payload for this long (two-phase mid-air; the hold the giver let go
    /// of, not an aborted one) [s].
    pub shared_hold_s: Option<f64>,
    /// Shared holds the receiver let go of because the giver had not released within
    /// `handover.shared_hold_timeout_s` (two-phase mid-air; each one a retried attempt).
    pub aborted_holds: u32,
    /// Mass the receiver's estimator started from (null if inheritance was off or never sent) [kg].
    pub inherited_mass_kg: Option<f64>,
    /// The receiver took the payload: it held it alone (relay: gripped it on the platform;
    /// mid-air: the giver let go while it held it too).
    pub completed: bool,
}

/// Planning figures (their wall times are in [`WallTimes`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanningSummary {
    /// Legs planned.
    pub legs: usize,
    /// Total planner iterations (deterministic stand-in for time).
    pub iterations: usize,
    /// Sum of all planned path lengths [m].
    pub path_length_m: f64,
}

/// Where the payload ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PayloadSummary {
    /// Resting at the final drop point, released by the last UAV.
    pub delivered: bool,
    /// It fell (released or lost unsupported in mid-air).
    pub dropped: bool,
    /// Final position, ENU [m].
    pub final_position: [f64; 3],
    /// `resting`, `held by <id>`, `shared` or `falling`.
    pub state: String,
}

/// Separation and contacts (ground truth, at physics-step resolution: [`super::safety`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SafetySummary {
    /// Smallest distance between two UAV centres at any time, on the pads or flying [m].
    pub min_separation_m: Option<f64>,
    /// Every contact episode, in order of its start; any contact fails the mission.
    pub contacts: Vec<ContactSummary>,
}

/// Radio counters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RadioSummary {
    /// Messages sent.
    pub sent: u64,
    /// Messages delivered.
    pub delivered: u64,
    /// Messages lost (random loss, outages and radio faults).
    pub lost: u64,
    /// Messages that arrived later than their link's latency by a physics step or more.
    pub delayed: u64,
    /// Extra copies delivered (duplicate faults).
    pub duplicated: u64,
}

impl MissionSummary {
    /// Equal in every deterministic field (ignores `wall`).
    pub fn deterministic_eq(&self, other: &MissionSummary) -> bool {
        self.without_wall_times() == other.without_wall_times()
    }

    /// A copy with the wall-clock fields cleared.
    pub fn without_wall_times(&self) -> MissionSummary {
        MissionSummary {
            wall: WallTimes::default(),
            ..self.clone()
        }
    }
}

// The cable's figures (`payload.attach = "cable"`), measured by the referee
// (`referee/cable.rs`, where each is defined).

/// One UAV's cable figures over its carrying leg.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CableLegSummary {
    /// The UAV.
    pub uav: String,
    /// The leg (1: transport).
    pub leg: usize,
    /// Time the load hung on the hook in the air [s].
    pub carried_s: f64,
    /// Largest swing angle from the vertical [deg].
    pub max_swing_deg: f64,
    /// Smallest and largest cable tension while carrying [N].
    pub min_tension_n: f64,
    pub max_tension_n: f64,
    /// Taut → slack switches while carrying.
    pub slack_episodes: u32,
    /// Swing settling time after the leg's travel [s] (`None`: still swinging at set-down).
    pub settling_s: Option<f64>,
}

/// The cable's figures of a run, absent from a rigid run's summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CableSummary {
    /// The cable's length [m].
    pub length_m: f64,
    /// Per carrying UAV, in the order they carried.
    pub legs: Vec<CableLegSummary>,
}

// The team carry's figures, counted by the world at every physics step
// (`mission/vehicle/team_world.rs`: `TeamFigures`, where each is defined).

/// One member's cable over the steps the load flew on the team's cables.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TeamCableSummary {
    /// The member.
    pub uav: String,
    /// Its cable's least and greatest tension while the load flew [N] (`None`: it never flew).
    pub min_tension_n: Option<f64>,
    pub max_tension_n: Option<f64>,
    /// How long the member's rotors gave all they had while the hook held (its thrust at its
    /// largest, less any thrust loss) [s].
    pub saturated_s: f64,
}

/// Which path of the cone program (`crate::team::SeparatedAllocation`) found the split, counted
/// over the steps the hook held.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct AllocationSteps {
    /// The closed form met every constraint (and is then the optimum).
    pub closed_form: u64,
    /// The dual's Newton steps certified the optimum.
    pub dual: u64,
    /// clarabel solved the cone program.
    pub cone_program: u64,
}

/// A team carry's figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TeamSummary {
    /// When the team hooked the load, it left the ground, it was set down and the team let
    /// go [s] (`None`: it did not happen).
    pub hooked_s: Option<f64>,
    pub lift_off_s: Option<f64>,
    pub set_down_s: Option<f64>,
    pub unhooked_s: Option<f64>,
    /// How long the load flew on the cables [s].
    pub airborne_s: f64,
    /// The load's distance from its reference (the team's load path at that instant), RMS
    /// and largest over the steps it flew [m].
    pub rms_load_error_m: f64,
    pub max_load_error_m: f64,
    /// Per member, in seat order.
    pub cables: Vec<TeamCableSummary>,
    /// The least distance between two members' centres while the hook held [m] (`None`: it
    /// never held).
    pub min_member_distance_m: Option<f64>,
    /// The task's least distance [m].
    pub min_separation_m: f64,
    /// Physics steps the hook held with two members closer than `min_separation_m` (any
    /// fails the run: [`super::outcome::Cause::TeamTooClose`]).
    pub steps_below_separation: u64,
    /// Steps at which the allocation refused the load's force and the last split was flown.
    pub allocation_refusals: u64,
    /// How the load's force was split: `min-norm` or `cone` (`task[0].allocation`).
    pub allocation: &'static str,
    /// The cone program's splits by the path that found each (`None`: `min-norm`).
    pub allocation_steps: Option<AllocationSteps>,
    /// What load mass the team flew with: `known` or `estimated` (`task[0].load_mass`).
    pub load_mass: &'static str,
    /// The load mass the team flew with when the hook last held [kg] (the known mass, or the
    /// shared estimate as the set-down held it; `None`: the team never hooked).
    pub flown_load_kg: Option<f64>,
    /// An estimating team's settling time: from the lift-off to the last airborne instant
    /// its flown mass was more than 5 % off the true mass [s] (0: never off; `None`: a
    /// known mass, the load never flew, or it was still off when it was set down).
    pub estimate_settled_s: Option<f64>,
}
