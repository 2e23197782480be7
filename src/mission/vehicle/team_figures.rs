//! The team's figures over a run (issue 31), counted by the hook at every physics step
//! (`team_world.rs`) and judged by the referee.

use super::team_abort::TeamAbort;
use super::team_plan::AllocationPaths;

/// The team's figures over a run (the world counts them at every physics step).
#[derive(Debug, Clone, PartialEq)]
pub struct TeamFigures {
    /// When the team hooked the load and when it unhooked [s].
    pub hooked_s: Option<f64>,
    pub unhooked_s: Option<f64>,
    /// When the load left the ground and when it was set down on a surface [s].
    pub lift_off_s: Option<f64>,
    pub set_down_s: Option<f64>,
    /// Physics steps the load flew on the cables (off any surface, from its lift-off to its
    /// set-down).
    pub airborne_steps: u64,
    /// Load tracking error: the distance from the load's centre to its reference (the load
    /// path at that instant) after each airborne step (every figure below that says
    /// airborne counts those steps); its square summed [m²] and its
    /// largest [m] (the RMS: [`TeamFigures::rms_load_error_m`]).
    pub sum_sq_load_error_m2: f64,
    pub max_load_error_m: f64,
    /// Each cable's least and greatest tension over the airborne steps, seat order [N].
    pub min_tension_n: Vec<f64>,
    pub max_tension_n: Vec<f64>,
    /// The least distance between two members' centres after any step the hook held [m]
    /// (infinite if it never held).
    pub min_member_distance_m: f64,
    /// Physics steps the hook held with two members' centres closer than the plan's
    /// `min_separation_m` (a safety violation once a referee judges the team).
    pub steps_below_separation: u64,
    /// Steps at which the allocation refused the load force (a member short of thrust, or a
    /// push asked of the cables, or the cone program found no split within the thrusts and
    /// the separation cones) and the last split was flown again.
    pub allocation_refusals: u64,
    /// Which path of the cone program found each hooked step's split (all zero without one).
    pub allocation_paths: AllocationPaths,
    /// Per member (seat order), the hooked steps its rotors gave all they had: the thrust
    /// delivered at least [`SATURATED`] of its largest at that instant (less a thrust loss).
    pub saturated_steps: Vec<u64>,
    /// Whether the load rested on a surface at the last hooked step's end.
    pub load_resting: bool,
    /// The load's mass the team flew with at the last step the hook held [kg] (the known
    /// mass, or the shared estimate: [`TeamPlan::load_mass`]; `None` before the hook).
    pub flown_load_kg: Option<f64>,
    /// The last instant an airborne step ended with the flown mass more than
    /// [`ESTIMATE_BAND`] of the true mass off [s] (`None`: never; the known mass never is).
    pub last_off_band_s: Option<f64>,
    /// Whether the last airborne step's flown mass was within [`ESTIMATE_BAND`].
    pub in_band: bool,
    /// The team gave its carry up, a member short of its share (`None`: it carried on).
    pub abort: Option<TeamAbort>,
}

/// How near the true mass the flown mass must stay for the team's estimate to have settled:
/// 5 % of the load's mass (as a single UAV's figure, `estimate_settle_s`).
pub const ESTIMATE_BAND: f64 = 0.05;

impl TeamFigures {
    pub(super) fn new(n: usize) -> TeamFigures {
        TeamFigures {
            hooked_s: None,
            unhooked_s: None,
            lift_off_s: None,
            set_down_s: None,
            airborne_steps: 0,
            sum_sq_load_error_m2: 0.0,
            max_load_error_m: 0.0,
            min_tension_n: vec![f64::INFINITY; n],
            max_tension_n: vec![0.0; n],
            min_member_distance_m: f64::INFINITY,
            steps_below_separation: 0,
            allocation_refusals: 0,
            allocation_paths: AllocationPaths::default(),
            saturated_steps: vec![0; n],
            load_resting: true,
            flown_load_kg: None,
            last_off_band_s: None,
            in_band: false,
            abort: None,
        }
    }

    /// How long after the lift-off the flown mass came within [`ESTIMATE_BAND`] of the true
    /// mass for good [s]: the last airborne instant it was off the band less the lift-off (0
    /// if it never was; `None` if the load never flew or the last airborne step was off).
    pub fn estimate_settled_s(&self) -> Option<f64> {
        let lift_off_s = self.lift_off_s?;
        if self.airborne_steps == 0 || !self.in_band {
            return None;
        }
        Some(
            self.last_off_band_s
                .map_or(0.0, |t| (t - lift_off_s).max(0.0)),
        )
    }

    /// The load tracking error's root mean square over the airborne steps [m] (0 if it never
    /// flew).
    pub fn rms_load_error_m(&self) -> f64 {
        if self.airborne_steps == 0 {
            0.0
        } else {
            (self.sum_sq_load_error_m2 / self.airborne_steps as f64).sqrt()
        }
    }
}

/// A member delivering this share of its largest thrust is at its limit (the controller's
/// command clamped there).
pub const SATURATED: f64 = 0.999;
