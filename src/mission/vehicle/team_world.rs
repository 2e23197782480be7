//! A team's hook in the physical world (issue 31): once every member of a [`TeamPlan`] hovers
//! with its hook closed near its slot above the resting load, one [`TeamSling`] integrates
//! every member's plant and the load, and the team's controller flies each member on its
//! member reference ([`crate::team::Team::member_reference`]) until a member's hook opens.
//!
//! At each physics step while hooked (the cables' pull fed forward from nothing at the hook to
//! all of it [`HOOK_RAMP_S`] later): the load's reference is the plan's load path at the
//! time since the hook less `start_after_hook_s` (held at its ends before and after), the
//! load force `m_L (a_d − k_p e − k_d ė − g e3)` from the load's true state is split by the
//! team's minimum-norm allocation with its cone (`crate::team::allocate`; or, with
//! [`TeamPlan::cone`], the split nearest to it within each member's thrust and the separation
//! cones, [`SeparatedAllocation`]), and each member's
//! controller flies `p_L,d + L_i μ_i/|μ_i|` with the cable's pull `μ_i / m_i` fed forward in
//! the reference's acceleration, with its own mass. The load's mass the team flies with is
//! the known one, or the team's shared estimate ([`TeamMass::Estimated`]): the guess until
//! the load first leaves the ground (resting, its weight is not all on the cables, and the
//! members' observers only see what the team pulls), then at every step it hangs the sum of the
//! members' on-board payload estimates (each member's estimator sees its own cable's pull, so
//! its estimate is its share of the load, low-passed by the estimator), taken on no faster
//! than the hook's ramp takes the guess on ([`TeamPlan::mass_rate_kg_s`]), held from the
//! set-down on. The load lifts off when the taut cables' upward
//! pull reaches its weight and lands on the surface below it when lowered ([`super::sling`]'s
//! support); opening any member's hook unhooks the whole team: the load is put down where it
//! rests (delivered near the drop), or dropped.
//!
//! The team's controller runs here, beside the plants, with the load's true state and the
//! members' estimates: a centralised controller every member shares (as in RotorTM and
//! col-trans), not radio-borne.

use glam::DVec3;

use super::super::sling::{SlingSample, SlingTrace};
use super::super::team::{HookedMember, TeamSling};
use super::super::{GRIP_MAX_RELATIVE_SPEED_M_S, HookedLoad};
use super::PhysicalWorld;
use crate::dynamics::{ActuatorCommand, Disturbance};
use crate::mission::planner::Leg;
use crate::mission::roles::{TeamAllocation, TeamMass};
use crate::team::{AllocationPath, SeparatedAllocation, Share, Team, TeamError};
use crate::trajectory::{ReferenceSample, Trajectory};

/// How a team carries the payload in the world: its members, their cables and slots, its
/// controller and the load's one path.
#[derive(Debug, Clone)]
pub struct TeamPlan {
    /// The members by vehicle index, in seat order.
    pub members: Vec<usize>,
    /// Each seat's cable length [m].
    pub cable_lengths_m: Vec<f64>,
    /// Each seat's slot from the load in the hover formation, NED [m]
    /// ([`crate::mission::TeamTask::slot_offset_ned`]).
    pub slots_ned: Vec<DVec3>,
    /// The team's controller (load PD, allocation; the load's mass it flies with).
    pub team: Team,
    /// The load's reference from the pickup (resting) to the drop, timed by the leader's
    /// (seat 0's) transport leg: its path is the leader's transport leg less the leader's
    /// slot, and at each step the load's reference is the path at the leader's leg clock
    /// ([`TeamPlan::load_reference`]; at its start before the leader's transport leg starts,
    /// at its end once it is over).
    pub load_path: Trajectory,
    /// A member hooks within this level distance of its slot above the resting load [m].
    pub hook_radius_m: f64,
    /// The load's sphere [m].
    pub load_radius_m: f64,
    /// The least distance two members' centres may come to [m]
    /// ([`crate::mission::TeamTask::min_separation_m`]).
    pub min_separation_m: f64,
    /// The load mass the team flies with: `team`'s (known), or the shared estimate.
    pub load_mass: TeamMass,
    /// The cone program that splits the load's force, keeping each member within its thrust
    /// and every pair `min_separation_m` apart (`task.allocation = "cone"`); `None`: the
    /// closed form alone (`"min-norm"`).
    pub cone: Option<ConeProgram>,
}

/// The team's load PD gains, proportional [1/s²] and derivative [1/s] (each NED axis): a
/// load on 1 m cables swings at about 0.5 Hz (ω ≈ 3.1 rad/s), so its position loop is kept
/// well below that (ω_n = 1 rad/s, ζ = 0.75), as in `vehicle::tests_team_world`.
pub const TEAM_LOAD_KP: f64 = 1.0;
pub const TEAM_LOAD_KD: f64 = 1.5;

impl TeamPlan {
    /// The team of `setup` (its one team task; `None` without one) flying `legs` (every
    /// UAV's, as planned): its load path is its leader's transport leg less the leader's
    /// slot, its controller the control core's [`Team`] with the members' own masses and
    /// thrusts, [`TEAM_LOAD_KP`] and [`TEAM_LOAD_KD`], and the load's true mass or, when the
    /// team estimates it, its initial guess.
    pub fn for_mission(
        setup: &crate::mission::MissionSetup,
        legs: &[Vec<crate::mission::planner::LegTrajectory>],
    ) -> Result<Option<TeamPlan>, crate::mission::MissionError> {
        let Some(task) = setup.roles.teams().first() else {
            return Ok(None);
        };
        let bad = |problem: String| crate::mission::MissionError::InvalidConfig {
            field: "task",
            problem,
        };
        let leader = task.members[0];
        let transport = legs
            .get(leader)
            .and_then(|l| l.get(Leg::Transport.index()))
            .ok_or_else(|| bad("the team's leader has no transport leg".into()))?;
        let load_path = crate::mission::planner::team_load_path(
            setup,
            &transport.plan.waypoints_ned,
            task.slot_offset_ned(0),
        )
        .map_err(|e| bad(format!("the team's load path: {e}")))?;
        let members = task
            .members
            .iter()
            .enumerate()
            .map(|(s, &m)| {
                let v = &setup.uavs[m].vehicle;
                crate::team::Member {
                    direction_ned: task.direction_ned(s),
                    cable_m: task.cable_lengths_m[s],
                    mass_kg: v.mass_kg,
                    max_thrust_n: v.max_thrust_n,
                }
            })
            .collect();
        let flown_kg = match task.load_mass {
            TeamMass::Known => setup.payload_mass_kg,
            TeamMass::Estimated { initial_kg } => initial_kg,
        };
        let team = Team::new(
            members,
            task.cone_rad,
            flown_kg,
            DVec3::splat(TEAM_LOAD_KP),
            DVec3::splat(TEAM_LOAD_KD),
            setup.uavs[leader].vehicle.gravity_m_s2,
        )
        .map_err(|e| bad(format!("the team's controller: {e}")))?;
        let cone = match task.allocation {
            TeamAllocation::MinNorm => None,
            TeamAllocation::Cone => {
                Some(ConeProgram::new(&team, task.min_separation_m).map_err(|e| {
                    crate::mission::MissionError::InvalidConfig {
                        field: "task[0].min_separation_m",
                        problem: format!("the cone program cannot keep the members apart: {e}"),
                    }
                })?)
            }
        };
        Ok(Some(TeamPlan {
            members: task.members.clone(),
            cable_lengths_m: task.cable_lengths_m.clone(),
            slots_ned: (0..task.len()).map(|s| task.slot_offset_ned(s)).collect(),
            team,
            load_path,
            hook_radius_m: setup.attach_radius_m,
            load_radius_m: setup.payload_radius_m,
            min_separation_m: task.min_separation_m,
            load_mass: task.load_mass,
            cone,
        }))
    }

    /// How fast an estimating team's flown mass may change [kg/s]: its guess over
    /// [`HOOK_RAMP_S`], the rate at which the hook's ramp takes the guess on (infinite for a
    /// known mass). Each member tilts into its share with a lag, and while it lags its taut
    /// cable draws it in: the hook's 4 s ramp keeps `team-lift.toml`'s members 0.706 m apart,
    /// while the members' summed estimates, flown as they come, rise 0.4 kg in about 1.5 s
    /// after a lift-off from a 40 % low guess and drew two members to 0.450 m.
    pub fn mass_rate_kg_s(&self) -> f64 {
        match self.load_mass {
            TeamMass::Known => f64::INFINITY,
            TeamMass::Estimated { initial_kg } => initial_kg / HOOK_RAMP_S,
        }
    }

    /// The load's reference `tau_s` into its path [s].
    pub fn load_reference(&self, tau_s: f64) -> ReferenceSample {
        self.load_path.at(self.load_path.start_time_s() + tau_s)
    }
}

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
}

/// How near the true mass the flown mass must stay for the team's estimate to have settled:
/// 5 % of the load's mass (as a single UAV's figure, `estimate_settle_s`).
pub const ESTIMATE_BAND: f64 = 0.05;

impl TeamFigures {
    fn new(n: usize) -> TeamFigures {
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

/// A load that lands with its reference this near its path's end has been set down [m].
const SET_DOWN_REACH_M: f64 = 0.1;

/// Over how long after the hook the members take on their shares of the load (the planner's
/// hold at the load path's start lasts as long) [s].
pub use crate::mission::planner::HOOK_RAMP_S;

/// The share of the cables' pull fed forward at once when the load touches down, before it
/// is taken off over [`HOOK_RAMP_S`]: the cables then pull clearly less than the load's weight
/// (fed forward in full, they pull it within a fraction of a percent, and the load hops off the
/// ground again: three lift-offs at `vehicle::tests_team_world`'s set-down). A step in the
/// thrust's size keeps each member's tilt balanced against its cable's pull, which falls by as
/// much; only the tilt lags the ramp.
const SET_DOWN_PULL_STEP: f64 = 0.8;

/// How far below its slot each member holds once the load is set down [m].
const SET_DOWN_SINK_M: f64 = 0.1;

/// A team's hook while it holds the load.
#[derive(Debug, Clone)]
pub(super) struct TeamHook {
    sling: TeamSling,
    hooked_at_s: f64,
    /// The team's controller, flying the load's mass as the team knows or estimates it.
    team: Team,
    /// The split flown at the last step (again when the allocation refuses one).
    shares: Vec<Share>,
    /// The cone program, when the team splits by it.
    cone: Option<ConeProgram>,
    airborne: bool,
    /// When the load was set down [s]: the cables' pull is then taken off over
    /// [`HOOK_RAMP_S`].
    set_down_s: Option<f64>,
}

/// The cone program of a team ([`SeparatedAllocation`]) with what it was built from, so that a
/// copy of the world builds its own solver (clarabel's is not `Clone`; a solve depends only
/// on the force and the preferred split, so the copy solves as the original would).
#[derive(Debug)]
pub struct ConeProgram {
    team: Team,
    min_separation_m: f64,
    program: SeparatedAllocation,
}

impl ConeProgram {
    /// The cone program of `team` keeping its members `min_separation_m` apart; an error when
    /// the formation is too tight for that distance.
    pub fn new(team: &Team, min_separation_m: f64) -> Result<ConeProgram, TeamError> {
        Ok(ConeProgram {
            team: team.clone(),
            min_separation_m,
            program: SeparatedAllocation::new(team, min_separation_m)?,
        })
    }
}

impl ConeProgram {
    /// Member `i`'s largest thrust is now `max_thrust_n` [N] (a thrust loss, or its end): the
    /// program is built again with it (only when it changes: at a loss's start and end).
    fn set_max_thrust_n(&mut self, i: usize, max_thrust_n: f64) -> Result<(), TeamError> {
        if self.team.members()[i].max_thrust_n == max_thrust_n {
            return Ok(());
        }
        let mut team = self.team.clone();
        team.set_max_thrust_n(i, max_thrust_n);
        *self = ConeProgram::new(&team, self.min_separation_m)?;
        Ok(())
    }
}

impl Clone for ConeProgram {
    fn clone(&self) -> Self {
        ConeProgram::new(&self.team, self.min_separation_m).expect("built from the same team once")
    }
}

/// How many of the hooked steps' splits each path of the cone program found (all zero for
/// the closed form alone).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct AllocationPaths {
    /// The closed form met every constraint (it is then the program's optimum).
    pub closed_form: u64,
    /// The dual's Newton steps certified the optimum.
    pub dual: u64,
    /// clarabel solved the program.
    pub cone_program: u64,
}

/// The split of `force_ned` for `team`: its closed form, or with a cone program the nearest
/// split to it within the members' thrusts and separation cones (counted in `paths`).
fn split(
    team: &Team,
    cone: Option<&mut ConeProgram>,
    force_ned: DVec3,
    paths: &mut AllocationPaths,
) -> Result<Vec<Share>, TeamError> {
    let Some(cone) = cone else {
        return team.shares(force_ned);
    };
    team.check_pulls(force_ned)?;
    let allocation = cone
        .program
        .solve(force_ned, &team.closed_form(force_ned))?;
    match allocation.path {
        AllocationPath::ClosedForm => paths.closed_form += 1,
        AllocationPath::Dual => paths.dual += 1,
        AllocationPath::ConeProgram => paths.cone_program += 1,
    }
    team.shares_of(allocation.forces_on_load_ned)
}

/// The least distance between two of `points` [m].
fn min_pair_distance_m(points: impl Iterator<Item = DVec3> + Clone) -> f64 {
    let mut least = f64::INFINITY;
    for (a, p) in points.clone().enumerate() {
        for q in points.clone().skip(a + 1) {
            least = least.min(p.distance(q));
        }
    }
    least
}

impl PhysicalWorld {
    /// The team that will carry the payload: its hook closes once every member is ready
    /// (module docs).
    pub fn plan_team(&mut self, plan: TeamPlan) {
        self.team_figures = Some(TeamFigures::new(plan.members.len()));
        self.team_plan = Some(plan);
    }

    /// The team's figures so far (`None`: no team).
    pub fn team_figures(&self) -> Option<&TeamFigures> {
        self.team_figures.as_ref()
    }

    /// Whether vehicle `i` is a member of the planned team.
    pub(super) fn is_team_member(&self, i: usize) -> bool {
        self.team_plan
            .as_ref()
            .is_some_and(|p| p.members.contains(&i))
    }

    /// Whether the team's hook holds the load now.
    pub fn team_hooked(&self) -> bool {
        self.team_hook.is_some()
    }

    /// At `t_s`: hooks the team when every member is ready, unhooks it when a member's hook
    /// has opened.
    pub(super) fn sync_team(&mut self, t_s: f64) {
        let Some(plan) = self.team_plan.as_ref() else {
            return;
        };
        if self.team_hook.is_some() {
            let opened = plan.members.iter().copied().find(|&m| {
                !self.vehicles[m]
                    .as_deref()
                    .is_some_and(|v| v.gripper_closed())
            });
            if let Some(uav) = opened {
                self.unhook_team(t_s, uav);
            }
            return;
        }
        if self.team_unhooked {
            return;
        }
        let load = *self.load.payload();
        if load.state != crate::dynamics::payload::PayloadState::Resting {
            return;
        }
        let ready = plan.members.iter().enumerate().all(|(s, &m)| {
            let Some(v) = self.vehicles[m].as_deref() else {
                return false;
            };
            let p = v.state().position_ned;
            v.gripper_closed()
                && v.leg().is_some()
                && p.distance(load.position_ned) <= plan.cable_lengths_m[s]
                && (p - load.position_ned - plan.slots_ned[s])
                    .truncate()
                    .length()
                    <= plan.hook_radius_m
                && v.state().velocity_ned.length() <= GRIP_MAX_RELATIVE_SPEED_M_S
        });
        if !ready {
            return;
        }
        let hooked: Vec<HookedMember> = plan
            .members
            .iter()
            .zip(&plan.cable_lengths_m)
            .map(|(&m, &cable_m)| {
                let v = self.vehicles[m].as_deref().expect("checked ready");
                HookedMember {
                    params: v.plant_params().clone(),
                    state: *v.state(),
                    cable_m,
                }
            })
            .collect();
        let positions: Vec<DVec3> = hooked.iter().map(|h| h.state.position_ned).collect();
        let Ok(sling) = TeamSling::hook(
            plan.members.clone(),
            hooked,
            load.mass_kg,
            load.position_ned,
            load.velocity_ned,
            true,
            plan.load_radius_m,
        ) else {
            return;
        };
        let start = plan.load_reference(0.0);
        let weight = plan
            .team
            .load_force_ned(&start, start.position_ned, DVec3::ZERO);
        let mut cone = plan.cone.clone();
        let mut paths = AllocationPaths::default();
        let Ok(shares) = split(&plan.team, cone.as_mut(), weight, &mut paths) else {
            return;
        };
        self.load.hook_team(t_s, &plan.members, &positions);
        self.events.extend(self.load.take_events());
        if let Some(f) = self.team_figures.as_mut() {
            f.hooked_s = Some(t_s);
            f.flown_load_kg = Some(plan.team.load_kg());
        }
        self.team_hook = Some(TeamHook {
            team: plan.team.clone(),
            sling,
            hooked_at_s: t_s,
            shares,
            cone,
            airborne: false,
            set_down_s: None,
        });
    }

    /// The team lets go at `t_s` (`uav`'s hook opened first).
    fn unhook_team(&mut self, t_s: f64, uav: usize) {
        let Some(plan) = self.team_plan.as_ref() else {
            return;
        };
        let members = plan.members.clone();
        // Set down, the load is off every hook once one opens: a member whose cable still
        // pulled (a member short of thrust leans the others into theirs) lets go at its next
        // decision too, instead of waiting for a slack cable that no longer holds anything.
        let set_down = self
            .team_hook
            .as_ref()
            .is_some_and(|h| h.set_down_s.is_some());
        self.team_hook = None;
        self.team_unhooked = true;
        let mut positions = Vec::with_capacity(members.len());
        for &m in &members {
            if let Some(v) = self.vehicles[m].as_deref_mut() {
                v.set_team_reference(None);
                v.set_hooked_load(None);
                v.set_team_load_set_down(set_down);
                positions.push(v.state().position_ned);
            }
        }
        self.load.unhook_team(t_s, uav, &positions);
        self.events.extend(self.load.take_events());
        if let Some(f) = self.team_figures.as_mut() {
            f.unhooked_s = Some(t_s);
        }
    }

    /// Physics step `step` (from `t_s` to `t_end_s`) of the hooked team: its controller, every
    /// member's plant and the load in the team's body set.
    pub(super) fn fly_team_step(&mut self, step: u32, t_s: f64, t_end_s: f64) {
        let (Some(plan), Some(hook)) = (self.team_plan.as_ref(), self.team_hook.as_mut()) else {
            return;
        };
        let load = *self.load.payload();
        let duration_s = plan.load_path.duration_s();
        // The load's path at the leader's leg clock after physics step `i`.
        let leader = plan.members[0];
        let path_at = |vehicles: &[Option<Box<super::Vehicle>>], i: u32| {
            let tau = match vehicles[leader]
                .as_deref()
                .and_then(|v| v.leg_clock_at_step(i))
            {
                Some((Leg::Transport, tau)) => tau.clamp(0.0, duration_s),
                Some((Leg::Return, _)) => duration_s,
                _ => 0.0,
            };
            plan.load_reference(tau)
        };
        let reference = path_at(&self.vehicles, step);
        // The shared estimate, once the load has flown and until it is set down, while it
        // hangs: the members' shares summed (module docs). Resting again on the ground after
        // its lift-off (a guess too high lifts it during the hook's hold, its path still 2 cm
        // into the ground), the cables hold only what the team pulls: summed then, the flown
        // mass of a 10 % high guess took 7.05 s to come within 5 %, against 0.18 s.
        if matches!(plan.load_mass, TeamMass::Estimated { .. })
            && hook.airborne
            && !hook.sling.supported()
            && hook.set_down_s.is_none()
        {
            let sum: Option<f64> = plan
                .members
                .iter()
                .map(|&m| {
                    self.vehicles[m]
                        .as_deref()
                        .and_then(|v| v.segment_payload_estimate_kg())
                })
                .sum();
            if let Some(kg) = sum {
                let old = hook.team.load_kg();
                let step = plan.mass_rate_kg_s() * self.dt_s;
                hook.team
                    .set_load_kg(kg.max(0.0).clamp(old - step, old + step));
            }
        }
        let force = hook
            .team
            .load_force_ned(&reference, load.position_ned, load.velocity_ned);
        let figures = self.team_figures.get_or_insert_with(|| TeamFigures::new(0));
        figures.flown_load_kg = Some(hook.team.load_kg());
        // The cone program splits within each member's thrust as its rotors give it now: a
        // thrust loss is known to the team's controller at once (an ideal fault detection,
        // like the load's true state it flies on). The closed form has no limits to lower.
        if let Some(cone) = hook.cone.as_mut() {
            for (s, &m) in plan.members.iter().enumerate() {
                let v = self.vehicles[m].as_deref().expect("vehicle not lent");
                // Unchanged while the thrust is: the program is not rebuilt then. An error
                // (none is possible: the program's checks are on the formation's geometry)
                // would keep the program it had.
                let _ = cone.set_max_thrust_n(s, v.available_max_thrust_n(t_s));
            }
        }
        let started = self.allocation_times.start();
        let shares = split(
            &hook.team,
            hook.cone.as_mut(),
            force,
            &mut figures.allocation_paths,
        );
        self.allocation_times.stop(started);
        match shares {
            Ok(shares) => hook.shares = shares,
            Err(_) => figures.allocation_refusals += 1,
        }
        // The cables' pull is fed forward from nothing at the hook to all of it
        // `HOOK_RAMP_S` later (a member hovering level cannot tilt into its share at once).
        // After the set-down, taken off again over as long, the members at once
        // `SET_DOWN_SINK_M` lower (their cables slacken: the load stays down; the pull taken
        // off at once instead would leave them tilted into cables that no longer pull).
        let ramp_out = hook.set_down_s.map_or(1.0, |sd| {
            SET_DOWN_PULL_STEP * (1.0 - (t_s - sd) / HOOK_RAMP_S).clamp(0.0, 1.0)
        });
        let ramp = ((t_s - hook.hooked_at_s) / HOOK_RAMP_S).clamp(0.0, 1.0) * ramp_out;
        let mut commands = Vec::with_capacity(plan.members.len());
        for (s, &m) in plan.members.iter().enumerate() {
            let v = self.vehicles[m].as_deref_mut().expect("vehicle not lent");
            let share = Share {
                force_on_load_ned: hook.shares[s].force_on_load_ned * ramp,
                tension_n: hook.shares[s].tension_n * ramp,
                ..hook.shares[s]
            };
            let mut member = hook.team.member_reference(s, &reference, &share);
            if hook.set_down_s.is_some() {
                member.position_ned += DVec3::Z * SET_DOWN_SINK_M;
            }
            v.set_team_reference(Some(member));
            let flown = &mut self.flights[m].flown;
            // A member is never parked while hooked (it hooks in flight, lands after).
            commands.push(v.control_for_plant(step, flown).unwrap_or((
                ActuatorCommand {
                    thrust_n: v.state().thrust_n,
                    torque_body_nm: DVec3::ZERO,
                },
                Disturbance::default(),
            )));
        }
        for (s, &m) in plan.members.iter().enumerate() {
            let v = self.vehicles[m].as_deref().expect("vehicle not lent");
            let at_limit = commands[s].0.thrust_n >= SATURATED * v.available_max_thrust_n(t_s);
            if let Some(n) = figures.saturated_steps.get_mut(s) {
                *n += u64::from(at_limit);
            }
        }
        let out = hook.sling.step(self.dt_s, &commands, self.load.world());
        for (s, &m) in plan.members.iter().enumerate() {
            let v = self.vehicles[m].as_deref_mut().expect("vehicle not lent");
            v.set_hooked_load(Some(HookedLoad {
                load_ned: out.load_ned,
                tension_n: out.tensions_n[s],
                taut: out.taut[s],
            }));
            v.accept_plant_step(step, out.states[s], &mut self.flights[m].flown);
        }
        let resting = hook.sling.supported();
        figures.load_resting = resting;
        self.load.follow_team(
            t_end_s,
            out.load_ned,
            out.load_velocity_ned,
            resting,
            out.lifted_off,
        );
        // The figures.
        let closest_m = min_pair_distance_m(out.states.iter().map(|s| s.position_ned));
        figures.min_member_distance_m = figures.min_member_distance_m.min(closest_m);
        figures.steps_below_separation += u64::from(closest_m < plan.min_separation_m);
        if out.lifted_off {
            hook.airborne = true;
            figures.lift_off_s.get_or_insert(t_end_s);
        }
        // The set-down: the load rests with its reference within `SET_DOWN_REACH_M` of its
        // path's end (a touch on the way is no more than that; a load that sagged onto the
        // ground before its reference got there is set down once the reference arrives) and
        // the load itself within the put radius of it, level (one resting further off is not
        // let go: unhooked there it would count as dropped).
        let end_ned = plan.load_reference(duration_s).position_ned;
        let end_reference = path_at(&self.vehicles, step + 1);
        let near_end = end_reference.position_ned.distance(end_ned) <= SET_DOWN_REACH_M;
        let put_there = (out.load_ned - end_ned).truncate().length() <= self.load.attach_radius_m();
        if resting && hook.airborne && near_end && put_there {
            hook.airborne = false;
            figures.set_down_s = Some(t_end_s);
            hook.set_down_s = Some(t_end_s);
        }
        // After the set-down each member's hook feels the load resting once the pull is off
        // and its cable has gone slack: letting go while a cable still pulls (the member tilted
        // into it) would fling the member outward.
        if hook.set_down_s.is_some() {
            let off = ramp_out == 0.0;
            for (s, &m) in plan.members.iter().enumerate() {
                if let Some(v) = self.vehicles[m].as_deref_mut() {
                    v.set_team_load_set_down(off && !out.taut[s]);
                }
            }
        }
        // Each member's cable and the load for the safety monitor (the load's own contacts
        // judged once, with the first member's).
        if self.team_traces.len() != plan.members.len() {
            self.team_traces = plan
                .members
                .iter()
                .enumerate()
                .map(|(s, &m)| SlingTrace {
                    holder: Some(m),
                    load_radius_m: plan.load_radius_m,
                    samples: Vec::new(),
                    load_judged_elsewhere: s > 0,
                })
                .collect();
        }
        for (s, trace) in self.team_traces.iter_mut().enumerate() {
            trace.samples.push(SlingSample {
                step: step + 1,
                holder_ned: out.states[s].position_ned,
                load_ned: out.load_ned,
                tension_n: out.tensions_n[s],
                taut: out.taut[s],
                resting,
            });
        }
        if hook.airborne && !resting {
            let error = out.load_ned.distance(end_reference.position_ned);
            figures.airborne_steps += 1;
            figures.sum_sq_load_error_m2 += error * error;
            figures.max_load_error_m = figures.max_load_error_m.max(error);
            for (s, &t) in out.tensions_n.iter().enumerate() {
                figures.min_tension_n[s] = figures.min_tension_n[s].min(t);
                figures.max_tension_n[s] = figures.max_tension_n[s].max(t);
            }
            let off = (hook.team.load_kg() - load.mass_kg).abs() > ESTIMATE_BAND * load.mass_kg;
            figures.in_band = !off;
            if off {
                figures.last_off_band_s = Some(t_end_s);
            }
        }
    }
}
