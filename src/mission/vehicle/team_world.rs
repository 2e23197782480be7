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
//! cones, [`crate::team::SeparatedAllocation`]), and each member's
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
//! rests (delivered near the drop), or dropped. A member short of its share (the load beyond
//! its path's planning margin with a member at its thrust limit) ends the carry: the team
//! stops on its path and lands the load below, or holds it (`team_abort.rs`).
//!
//! The team's controller runs here, beside the plants, with the load's true state and the
//! members' estimates: a centralised controller every member shares (as in RotorTM and
//! col-trans), not radio-borne.

#[path = "team_abort.rs"]
mod team_abort;
#[path = "team_figures.rs"]
mod team_figures;
#[path = "team_plan.rs"]
mod team_plan;

use glam::DVec3;

use super::super::PlantInput;
use super::super::sling::{SlingSample, SlingTrace};
use super::super::team::{HookedMember, TeamSling};
use super::super::{GRIP_MAX_RELATIVE_SPEED_M_S, HookedLoad, TeamLoadSample};
use super::PhysicalWorld;
use crate::dynamics::ActuatorCommand;
use crate::mission::planner::Leg;
use crate::mission::roles::TeamMass;
use crate::team::{Share, Team};
use team_abort::AbortFlight;
pub use team_abort::{AbortResponse, SHORT_PERSIST_S, STOP_S, TeamAbort};
pub use team_figures::TeamFigures;
use team_figures::{ESTIMATE_BAND, SATURATED};
use team_plan::split;
pub use team_plan::{AllocationPaths, ConeProgram, TeamPlan};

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
    /// Since when the load has been beyond the plan's margin with a member at its thrust
    /// limit, without a break [s] (`team_abort.rs`).
    short_since_s: Option<f64>,
    /// The load's reference once the team has given its carry up (`None`: it carries on).
    abort: Option<AbortFlight>,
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
            plan.load_drag_kg_m,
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
            short_since_s: None,
            abort: None,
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
        // A team that gave its carry up puts the load down where it landed it (not delivered).
        let landed = set_down && self.team_hook.as_ref().is_some_and(|h| h.abort.is_some());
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
        self.load.unhook_team(t_s, uav, &positions, landed);
        self.events.extend(self.load.take_events());
        if let Some(f) = self.team_figures.as_mut() {
            f.unhooked_s = Some(t_s);
            if let Some(a) = f.abort.as_mut() {
                a.ended_s.get_or_insert(t_s);
            }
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
        // How far along its path the load's reference is at the leader's leg clock after
        // physics step `i` [s].
        let leader = plan.members[0];
        let tau_at = |vehicles: &[Option<Box<super::Vehicle>>], i: u32| match vehicles[leader]
            .as_deref()
            .and_then(|v| v.leg_clock_at_step(i))
        {
            Some((Leg::Transport, tau)) => tau.clamp(0.0, duration_s),
            Some((Leg::Return, _)) => duration_s,
            _ => 0.0,
        };
        let figures = self.team_figures.get_or_insert_with(|| TeamFigures::new(0));
        // A team that gave its carry up and has stopped on its path lands the load, or holds
        // it (`team_abort.rs`).
        if let Some(abort) = hook.abort.as_mut()
            && let Some(a) = figures.abort.as_mut()
            && let Some(response) = abort.decide(
                plan,
                self.load.world(),
                t_s,
                load.position_ned,
                a.load_error_m,
            )
        {
            a.response = Some(response);
            if matches!(response, AbortResponse::Holding { .. }) {
                a.ended_s = Some(t_s);
            }
        }
        // The load's reference after physics step `i` (at `t`): its path at the leader's leg
        // clock, or the team's stop and landing once it has given up.
        let reference_at =
            |hook: &TeamHook, vehicles: &[Option<Box<super::Vehicle>>], i, t| match &hook.abort {
                Some(abort) => abort.reference(plan, t),
                None => plan.load_reference(tau_at(vehicles, i)),
            };
        let reference = reference_at(hook, &self.vehicles, step, t_s);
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
            commands.push(v.control_for_plant(step, flown).unwrap_or(PlantInput::calm(
                ActuatorCommand {
                    thrust_n: v.state().thrust_n,
                    torque_body_nm: DVec3::ZERO,
                },
            )));
        }
        let mut at_limit = Vec::with_capacity(plan.members.len());
        for (s, &m) in plan.members.iter().enumerate() {
            let v = self.vehicles[m].as_deref().expect("vehicle not lent");
            let limited = commands[s].command.thrust_n >= SATURATED * v.available_max_thrust_n(t_s);
            if let Some(n) = figures.saturated_steps.get_mut(s) {
                *n += u64::from(limited);
            }
            at_limit.push(limited);
        }
        let out = hook.sling.step(self.dt_s, &commands, self.load.world());
        // The load's reference at the step's end (the leader's leg clock is the segment's, not
        // its state's: the same before and after the members' plants take the step). For the
        // recorder (a sample taken at this step's end carries it), with the mass flown.
        let end_reference = reference_at(hook, &self.vehicles, step + 1, t_end_s);
        let team_sample = TeamLoadSample {
            reference_ned: end_reference.position_ned,
            flown_load_kg: hook.team.load_kg(),
        };
        for (s, &m) in plan.members.iter().enumerate() {
            let v = self.vehicles[m].as_deref_mut().expect("vehicle not lent");
            v.set_hooked_load(Some(HookedLoad {
                load_ned: out.load_ned,
                load_velocity_ned: out.load_velocity_ned,
                resting: hook.sling.supported(),
                tension_n: out.tensions_n[s],
                taut: out.taut[s],
                team: Some(team_sample),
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
        // the load itself within the put radius of a put point, level (one resting further off
        // is not let go: unhooked there it would count as dropped).
        // A team that gave its carry up sets the load down at its landing's end, wherever
        // that is.
        let (end_ned, put_there) = match hook.abort.as_ref() {
            Some(abort) => (abort.landing_end_ned(), true),
            // The same rule the unhook puts it down by (`LoadBody::put_point_level_with`).
            None => (
                Some(plan.load_reference(duration_s).position_ned),
                self.load.put_point_level_with(out.load_ned).is_some(),
            ),
        };
        let near_end =
            end_ned.is_some_and(|e| end_reference.position_ned.distance(e) <= SET_DOWN_REACH_M);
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
            // A member short of its share (`team_abort.rs`): the load beyond the plan's
            // margin with a member at its limit, at every step for `SHORT_PERSIST_S`.
            let short = error > plan.load_margin_m && at_limit.contains(&true);
            let carrying = hook.abort.is_none() && hook.set_down_s.is_none();
            hook.short_since_s = if short && carrying {
                Some(hook.short_since_s.unwrap_or(t_s))
            } else {
                None
            };
            if let Some(since_s) = hook.short_since_s
                && t_end_s - since_s >= SHORT_PERSIST_S - 1e-9
            {
                let seat = (0..plan.members.len())
                    .filter(|&s| at_limit[s])
                    .max_by_key(|&s| (figures.saturated_steps[s], std::cmp::Reverse(s)))
                    .expect("a member at its limit");
                hook.abort = Some(AbortFlight::new(t_end_s, tau_at(&self.vehicles, step + 1)));
                if let Some(v) = self.vehicles[plan.members[seat]].as_deref_mut() {
                    v.set_team_gave_up(super::super::TeamGaveUp {
                        time_s: t_end_s,
                        load_error_m: error,
                        margin_m: plan.load_margin_m,
                    });
                }
                figures.abort = Some(TeamAbort {
                    seat,
                    since_s,
                    at_s: t_end_s,
                    load_error_m: error,
                    margin_m: plan.load_margin_m,
                    response: None,
                    ended_s: None,
                });
            }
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
        } else {
            // A step the load rests (or before it first flew) breaks a streak short of the
            // share.
            hook.short_since_s = None;
        }
    }
}
