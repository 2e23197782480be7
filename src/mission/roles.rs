//! The mission as data: each UAV's task ([`Task`]): carrying the payload in the relay (from
//! where to where, and who hands it to whom), or a transit from its home to a goal.
//!
//! The planner, the coordinator, the referee, the UAVs' software and the recorder look these
//! roles up instead of doing arithmetic on the UAVs' order. A scenario expands into them once
//! ([`Roles::relay`]: the report's relay; [`Roles::with_transits`]: a carrying order and the
//! UAVs that fly transits); a mission set up in code may give any chain ([`Roles::chain`]),
//! for example the relay flown by the UAVs in another order.
//!
//! Handover `h` is made at `HandoverSetup::points_ned[h]`; in a chain, handover `h` is between
//! the chain's `h`-th and `(h + 1)`-th carriers. A UAV's legs come from its task
//! ([`Roles::legs`]): a carrier's three, a transit's one, a team member's three
//! ([`Roles::with_team`]: a team carries the payload from the pickup to the drop; `team.rs`).

use std::fmt;

mod team;
pub use team::{MAX_TEAM, MIN_TEAM, TeamAllocation, TeamMass, TeamSeat, TeamTask};

use glam::DVec3;
use serde::Serialize;

/// A leg a UAV flies. Its legs come from its task ([`crate::mission::Roles::legs`]): a
/// carrier flies the report's three in order, a transit UAV one. Texts and JSON show a leg by
/// its index, its place in its UAV's list (`leg 0`, `"leg": 1`), as the report numbers them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(into = "usize")]
pub enum Leg {
    /// 0: home → pickup (a receiver's ends at its standoff or meeting point).
    ToPickup,
    /// 1: pickup → drop (the handover point, or the final drop).
    Transport,
    /// 2: drop → home.
    Return,
    /// 0 of a transit: home → its goal (where it then hovers).
    Transit,
}

impl Leg {
    /// A carrier's three legs, in flying order.
    pub const CARRY: [Leg; 3] = [Leg::ToPickup, Leg::Transport, Leg::Return];

    /// Its place in its UAV's legs: 0, 1 or 2 for a carrier's, 0 for a transit.
    pub fn index(self) -> usize {
        match self {
            Leg::ToPickup | Leg::Transit => 0,
            Leg::Transport => 1,
            Leg::Return => 2,
        }
    }

    /// The leg flown after this one, if any.
    pub fn next(self) -> Option<Leg> {
        match self {
            Leg::ToPickup => Some(Leg::Transport),
            Leg::Transport => Some(Leg::Return),
            Leg::Return | Leg::Transit => None,
        }
    }
}

impl From<Leg> for usize {
    fn from(leg: Leg) -> usize {
        leg.index()
    }
}

impl std::fmt::Display for Leg {
    /// The leg's index.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.index())
    }
}

/// Where a carrier takes the payload.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pickup {
    /// At the payload's start (`MissionSetup::pickup_ned`).
    Start,
    /// From its giver at handover `h`.
    Handover(usize),
}

impl Pickup {
    /// Its name in logs, plans and recordings: `pickup`, or `handover1` for handover 0.
    pub fn name(self) -> String {
        match self {
            Pickup::Start => "pickup".into(),
            Pickup::Handover(h) => handover_name(h),
        }
    }
}

/// The name of handover `h` in logs, plans and recordings: `handover1` for handover 0.
pub fn handover_name(h: usize) -> String {
    format!("handover{}", h + 1)
}

/// Where a carrier leaves the payload.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Delivery {
    /// At the final drop point (`MissionSetup::drop_ned`).
    Drop,
    /// To its receiver at handover `h`.
    Handover(usize),
}

impl Delivery {
    /// Its name in logs, plans and recordings: `drop`, or `handover1` for handover 0.
    pub fn name(self) -> String {
        match self {
            Delivery::Drop => "drop".into(),
            Delivery::Handover(h) => handover_name(h),
        }
    }
}

/// The two UAVs of one handover.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Handover {
    /// The UAV that brings the payload and lets go.
    pub giver: usize,
    /// The UAV that takes it on.
    pub receiver: usize,
}

/// One UAV's part in the mission.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Carrier {
    /// Where it takes the payload.
    pub pickup: Pickup,
    /// Where it leaves it.
    pub delivery: Delivery,
}

/// A UAV that carries nothing: it flies from its home to `goal_ned` and hovers there until
/// the mission ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transit {
    /// Where it goes, world NED [m].
    pub goal_ned: DVec3,
    /// It takes off no earlier than this [s].
    pub depart_after_s: f64,
    /// It should have arrived by then (`None`: no deadline) [s]; a late arrival is a figure
    /// of the summary, not a failure of the mission.
    pub arrive_by_s: Option<f64>,
}

/// One UAV's task.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Task {
    /// It carries the payload in the relay.
    Carry(Carrier),
    /// It flies a transit.
    Transit(Transit),
    /// It carries the payload with its team, in its seat.
    TeamCarry(TeamSeat),
}

impl Task {
    /// Its name in the summary and the logs: `carry`, `transit` or `team-carry`.
    pub fn name(&self) -> &'static str {
        match self {
            Task::Carry(_) => "carry",
            Task::Transit(_) => "transit",
            Task::TeamCarry(_) => "team-carry",
        }
    }
}

/// A chain that cannot be flown.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RolesError(String);

impl fmt::Display for RolesError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for RolesError {}

/// Every UAV's part, by UAV index (the scenario's `[[uav]]` order).
#[derive(Debug, Clone, PartialEq)]
pub struct Roles {
    /// The UAVs in the order they carry the payload (empty: a mission without payload).
    chain: Vec<usize>,
    /// By UAV index.
    tasks: Vec<Task>,
    /// The carriers in the carrying order (or the team's members in seat order), then the
    /// transit UAVs by index: [`Roles::rank`].
    ranked: Vec<usize>,
    /// The teams that carry the payload (at most one today, and then no relay).
    teams: Vec<TeamTask>,
}

/// The legs of a carrier, in flying order.
const CARRY_LEGS: [Leg; 3] = [Leg::ToPickup, Leg::Transport, Leg::Return];
/// The legs of a transit.
const TRANSIT_LEGS: [Leg; 1] = [Leg::Transit];

impl Roles {
    /// The report's relay of `n_uavs` UAVs: UAV 0 takes the payload at its start, UAV `i`
    /// hands it to UAV `i + 1` at handover `i`, the last UAV drops it.
    pub fn relay(n_uavs: usize) -> Result<Roles, RolesError> {
        Roles::chain((0..n_uavs).collect())
    }

    /// The relay flown by the UAVs in `chain` order: `chain[0]` takes the payload at its
    /// start, `chain[h]` hands it to `chain[h + 1]` at handover `h`. `chain` must hold every
    /// UAV index `0..chain.len()` exactly once (every UAV of the mission carries); a chain
    /// of one carries the payload from its start to the drop with no handover (the mission
    /// itself asks for two: [`crate::mission::MissionSetup::validate`]).
    pub fn chain(chain: Vec<usize>) -> Result<Roles, RolesError> {
        if chain.is_empty() {
            return Err(RolesError("there is no UAV to carry the payload".into()));
        }
        Roles::with_transits(chain.len(), chain, Vec::new())
    }

    /// `n_uavs` UAVs: the relay flown by those in `chain` (as [`Roles::chain`]) and a transit
    /// for each of `transits` (by UAV index). Every UAV has exactly one task; `chain` may be
    /// empty when every UAV flies a transit (a mission without payload).
    pub fn with_transits(
        n_uavs: usize,
        chain: Vec<usize>,
        transits: Vec<(usize, Transit)>,
    ) -> Result<Roles, RolesError> {
        if n_uavs == 0 {
            return Err(RolesError("there is no UAV".into()));
        }
        let mut seen = vec![false; n_uavs];
        for u in chain.iter().copied().chain(transits.iter().map(|t| t.0)) {
            if u >= n_uavs {
                return Err(RolesError(format!(
                    "UAV index {u} is out of range for {n_uavs} UAVs"
                )));
            }
            if std::mem::replace(&mut seen[u], true) {
                return Err(RolesError(format!("UAV index {u} has two tasks")));
            }
        }
        if let Some(u) = seen.iter().position(|s| !s) {
            return Err(RolesError(format!("UAV index {u} has no task")));
        }
        let carry = Task::Carry(Carrier {
            pickup: Pickup::Start,
            delivery: Delivery::Drop,
        });
        let mut tasks = vec![carry; n_uavs];
        for (h, pair) in chain.windows(2).enumerate() {
            if let Task::Carry(c) = &mut tasks[pair[0]] {
                c.delivery = Delivery::Handover(h);
            }
            if let Task::Carry(c) = &mut tasks[pair[1]] {
                c.pickup = Pickup::Handover(h);
            }
        }
        let mut transits = transits;
        transits.sort_by_key(|t| t.0);
        let mut ranked = chain.clone();
        for (u, t) in transits {
            tasks[u] = Task::Transit(t);
            ranked.push(u);
        }
        Ok(Roles {
            chain,
            tasks,
            ranked,
            teams: Vec::new(),
        })
    }

    /// `n_uavs` UAVs: `team` carries the payload from its start to the drop (no relay, no
    /// handover), each of `transits` (by UAV index) flies its transit. Every UAV has exactly
    /// one task; a team has [`MIN_TEAM`] to [`MAX_TEAM`] members, each with its cable.
    pub fn with_team(
        n_uavs: usize,
        team: TeamTask,
        transits: Vec<(usize, Transit)>,
    ) -> Result<Roles, RolesError> {
        let n = team.members.len();
        if !(MIN_TEAM..=MAX_TEAM).contains(&n) {
            return Err(RolesError(format!(
                "a team has {MIN_TEAM} to {MAX_TEAM} members, got {n}"
            )));
        }
        if team.cable_lengths_m.len() != n {
            return Err(RolesError(format!(
                "a team of {n} needs {n} cable lengths, got {}",
                team.cable_lengths_m.len()
            )));
        }
        // The members as a chain for the checks (each UAV once, every UAV a task).
        let mut roles = Roles::with_transits(n_uavs, team.members.clone(), transits)?;
        roles.chain.clear();
        for (seat, &u) in team.members.iter().enumerate() {
            roles.tasks[u] = Task::TeamCarry(TeamSeat { team: 0, seat });
        }
        roles.teams.push(team);
        Ok(roles)
    }

    /// The teams that carry the payload (empty: a relay, or no payload).
    pub fn teams(&self) -> &[TeamTask] {
        &self.teams
    }

    /// UAV `uav`'s seat in a team (`None`: it is no team member).
    pub fn team_seat(&self, uav: usize) -> Option<TeamSeat> {
        match self.tasks[uav] {
            Task::TeamCarry(s) => Some(s),
            Task::Carry(_) | Task::Transit(_) => None,
        }
    }

    /// Number of UAVs.
    pub fn uav_count(&self) -> usize {
        self.tasks.len()
    }

    /// Number of handovers.
    pub fn handover_count(&self) -> usize {
        self.chain.len().saturating_sub(1)
    }

    /// Whether the mission carries a payload (some UAV or team carries).
    pub fn carries_payload(&self) -> bool {
        !self.chain.is_empty() || !self.teams.is_empty()
    }

    /// The UAVs in the order they carry the payload.
    pub fn carrying_order(&self) -> &[usize] {
        &self.chain
    }

    /// Where `uav` comes among the mission's parts: the carriers in the carrying order
    /// (0: the first carrier), then the transit UAVs by index. Things that belong to a part of
    /// the mission rather than to a vehicle (a leg's random stream, the right of way) go by
    /// it, so a relay flown by the UAVs in another order is the same relay.
    pub fn rank(&self, uav: usize) -> usize {
        self.ranked
            .iter()
            .position(|&u| u == uav)
            .expect("every UAV has a task")
    }

    /// The UAV that takes the payload at its start (`None`: no payload).
    pub fn first_carrier(&self) -> Option<usize> {
        self.chain.first().copied()
    }

    /// The UAV that drops it at the end (`None`: no payload).
    pub fn last_carrier(&self) -> Option<usize> {
        self.chain.last().copied()
    }

    /// The giver and receiver of handover `h`.
    pub fn handover(&self, h: usize) -> Handover {
        Handover {
            giver: self.chain[h],
            receiver: self.chain[h + 1],
        }
    }

    /// UAV `uav`'s task.
    pub fn task(&self, uav: usize) -> &Task {
        &self.tasks[uav]
    }

    /// UAV `uav`'s legs, in flying order (a leg's [`Leg::index`] is its place here).
    pub fn legs(&self, uav: usize) -> &'static [Leg] {
        match self.tasks[uav] {
            Task::Carry(_) | Task::TeamCarry(_) => &CARRY_LEGS,
            Task::Transit(_) => &TRANSIT_LEGS,
        }
    }

    /// The names of where leg `leg` of UAV `uav` starts and ends, for logs, plans and
    /// recordings: `home` → `pickup`, `pickup` → `handover1`, `handover1` → `home`; a
    /// transit `home` → `goal`; a team member `home` → `team slot`, `pickup` → `drop`,
    /// `drop` → `home`.
    pub fn leg_ends(&self, uav: usize, leg: Leg) -> (String, String) {
        if self.team_seat(uav).is_some() {
            let (from, to) = match leg {
                Leg::ToPickup | Leg::Transit => ("home", "team slot"),
                Leg::Transport => ("pickup", "drop"),
                Leg::Return => ("drop", "home"),
            };
            return (from.into(), to.into());
        }
        let Some(c) = self.carrier(uav) else {
            return ("home".into(), "goal".into());
        };
        let (pickup, drop) = (c.pickup.name(), c.delivery.name());
        match leg {
            Leg::ToPickup | Leg::Transit => ("home".into(), pickup),
            Leg::Transport => (pickup, drop),
            Leg::Return => (drop, "home".into()),
        }
    }

    /// UAV `uav`'s part in the relay (`None`: it flies a transit or carries in a team).
    pub fn carrier(&self, uav: usize) -> Option<Carrier> {
        match self.tasks[uav] {
            Task::Carry(c) => Some(c),
            Task::Transit(_) | Task::TeamCarry(_) => None,
        }
    }

    /// UAV `uav`'s transit (`None`: it carries).
    pub fn transit(&self, uav: usize) -> Option<&Transit> {
        match &self.tasks[uav] {
            Task::Transit(t) => Some(t),
            Task::Carry(_) | Task::TeamCarry(_) => None,
        }
    }

    /// Where UAV `uav` takes the payload (`None`: it does not carry).
    pub fn pickup(&self, uav: usize) -> Option<Pickup> {
        self.carrier(uav).map(|c| c.pickup)
    }

    /// Where UAV `uav` leaves it (`None`: it does not carry).
    pub fn delivery(&self, uav: usize) -> Option<Delivery> {
        self.carrier(uav).map(|c| c.delivery)
    }

    /// The handover at which UAV `uav` receives the payload, if it takes it from a giver.
    pub fn receives_at(&self, uav: usize) -> Option<usize> {
        match self.pickup(uav)? {
            Pickup::Handover(h) => Some(h),
            Pickup::Start => None,
        }
    }

    /// The handover at which UAV `uav` gives the payload on, if it does not drop it.
    pub fn gives_at(&self, uav: usize) -> Option<usize> {
        match self.delivery(uav)? {
            Delivery::Handover(h) => Some(h),
            Delivery::Drop => None,
        }
    }

    /// The UAV that hands the payload to `uav`, if any.
    pub fn giver_of(&self, uav: usize) -> Option<usize> {
        self.receives_at(uav).map(|h| self.handover(h).giver)
    }

    /// The UAV that `uav` hands the payload to, if any.
    pub fn receiver_of(&self, uav: usize) -> Option<usize> {
        self.gives_at(uav).map(|h| self.handover(h).receiver)
    }

    /// The UAV that carries after `holder` (the first carrier if `None`); the last carrier
    /// after the last; `None` without payload.
    pub fn next_carrier(&self, holder: Option<usize>) -> Option<usize> {
        holder
            .and_then(|g| self.receiver_of(g))
            .or_else(|| match holder {
                None => self.first_carrier(),
                Some(_) => self.last_carrier(),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_relay_hands_each_uav_to_the_next() {
        let r = Roles::relay(3).unwrap();
        assert_eq!(r.pickup(0), Some(Pickup::Start));
        assert_eq!(r.delivery(0), Some(Delivery::Handover(0)));
        assert_eq!(r.pickup(1), Some(Pickup::Handover(0)));
        assert_eq!(r.delivery(1), Some(Delivery::Handover(1)));
        assert_eq!(r.pickup(2), Some(Pickup::Handover(1)));
        assert_eq!(r.delivery(2), Some(Delivery::Drop));
        assert_eq!(
            r.handover(1),
            Handover {
                giver: 1,
                receiver: 2
            }
        );
        assert_eq!((r.first_carrier(), r.last_carrier()), (Some(0), Some(2)));
        assert_eq!(r.handover_count(), 2);
    }

    #[test]
    fn a_reordered_chain_gives_each_uav_its_place() {
        let r = Roles::chain(vec![2, 0, 1]).unwrap();
        assert_eq!(r.pickup(2), Some(Pickup::Start));
        assert_eq!(r.giver_of(0), Some(2));
        assert_eq!(r.receiver_of(0), Some(1));
        assert_eq!(r.delivery(1), Some(Delivery::Drop));
        assert_eq!(r.receives_at(1), Some(1));
        assert_eq!(r.gives_at(2), Some(0));
        assert_eq!(r.next_carrier(None), Some(2));
        assert_eq!(r.next_carrier(Some(2)), Some(0));
        assert_eq!(r.next_carrier(Some(1)), Some(1));
    }

    #[test]
    fn a_chain_that_repeats_or_skips_a_uav_is_refused() {
        assert!(
            Roles::chain(vec![0, 0])
                .unwrap_err()
                .0
                .contains("two tasks")
        );
        assert!(
            Roles::chain(vec![0, 2])
                .unwrap_err()
                .0
                .contains("out of range")
        );
        assert!(Roles::chain(vec![]).unwrap_err().0.contains("no UAV"));
        let alone = Roles::relay(1).unwrap();
        assert_eq!(
            alone.carrier(0),
            Some(Carrier {
                pickup: Pickup::Start,
                delivery: Delivery::Drop
            })
        );
        assert_eq!(alone.handover_count(), 0);
    }

    fn transit_to(x: f64) -> Transit {
        Transit {
            goal_ned: DVec3::new(x, 0.0, -5.0),
            depart_after_s: 0.0,
            arrive_by_s: None,
        }
    }

    #[test]
    fn a_transit_uav_is_no_carrier_and_ranks_after_the_relay() {
        let r = Roles::with_transits(3, vec![2, 0], vec![(1, transit_to(4.0))]).unwrap();
        assert_eq!(r.handover_count(), 1);
        assert_eq!(
            r.handover(0),
            Handover {
                giver: 2,
                receiver: 0
            }
        );
        assert_eq!(r.carrier(1), None);
        assert_eq!(
            (r.pickup(1), r.receives_at(1), r.gives_at(1)),
            (None, None, None)
        );
        assert_eq!(r.transit(1).map(|t| t.goal_ned.x), Some(4.0));
        assert_eq!([r.rank(2), r.rank(0), r.rank(1)], [0, 1, 2]);
        assert_eq!(r.legs(1), &[Leg::Transit]);
        assert_eq!(r.legs(0), &[Leg::ToPickup, Leg::Transport, Leg::Return]);
        assert_eq!(r.task(1).name(), "transit");
        assert_eq!(r.task(2).name(), "carry");
    }

    #[test]
    fn a_mission_of_transits_only_carries_no_payload() {
        let r = Roles::with_transits(2, vec![], vec![(1, transit_to(1.0)), (0, transit_to(2.0))])
            .unwrap();
        assert!(!r.carries_payload());
        assert_eq!(r.handover_count(), 0);
        assert_eq!((r.first_carrier(), r.next_carrier(None)), (None, None));
        assert_eq!([r.rank(0), r.rank(1)], [0, 1]);
    }

    #[test]
    fn a_uav_with_no_task_or_two_is_refused() {
        let none = Roles::with_transits(3, vec![0], vec![(2, transit_to(1.0))]).unwrap_err();
        assert!(none.0.contains("UAV index 1 has no task"), "{none}");
        let two = Roles::with_transits(2, vec![0, 1], vec![(1, transit_to(1.0))]).unwrap_err();
        assert!(two.0.contains("UAV index 1 has two tasks"), "{two}");
    }
}
