//! How a team carries the payload (issue 31): its [`TeamPlan`] built from the mission (members,
//! cables, slots, the team's controller and the load's one path), and the split of the load's
//! force among the members at each hooked step ([`split`]: the closed form, or the cone
//! program of [`ConeProgram`]). The hook that flies them is `team_world.rs`.

use glam::DVec3;

use super::HOOK_RAMP_S;
use crate::mission::planner::Leg;
use crate::mission::roles::{TeamAllocation, TeamMass};
use crate::team::{AllocationPath, SeparatedAllocation, Share, Team, TeamError};
use crate::trajectory::timing::MotionLimits;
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
    /// The load's drag coefficient `½ ρ C_D A` [kg/m].
    pub load_drag_kg_m: f64,
    /// The least distance two members' centres may come to [m]
    /// ([`crate::mission::TeamTask::min_separation_m`]).
    pub min_separation_m: f64,
    /// The load mass the team flies with: `team`'s (known), or the shared estimate.
    pub load_mass: TeamMass,
    /// The cone program that splits the load's force, keeping each member within its thrust
    /// and every pair `min_separation_m` apart (`task.allocation = "cone"`); `None`: the
    /// closed form alone (`"min-norm"`).
    pub cone: Option<ConeProgram>,
    /// The margin the load's path was planned with around the team's footprint
    /// ([`crate::mission::planner::team_load_margin_m`]) [m]:
    /// a load further than this from its reference may leave the space planned clear
    /// (`team_abort.rs`).
    pub load_margin_m: f64,
    /// How near an obstacle a member may come on a vertical the team lowers its load on
    /// ([`crate::mission::planner::team_member_clearance_m`]) [m].
    pub member_clearance_m: f64,
    /// The team's motion limits ([`crate::mission::planner::team_limits`]).
    pub limits: MotionLimits,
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
            load_drag_kg_m: setup.payload_drag_kg_m,
            min_separation_m: task.min_separation_m,
            load_mass: task.load_mass,
            cone,
            load_margin_m: crate::mission::planner::team_load_margin_m(setup),
            member_clearance_m: crate::mission::planner::team_member_clearance_m(setup),
            limits: crate::mission::planner::team_limits(setup),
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
    pub(super) fn set_max_thrust_n(
        &mut self,
        i: usize,
        max_thrust_n: f64,
    ) -> Result<(), TeamError> {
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
pub(super) fn split(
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
