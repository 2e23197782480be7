//! A team carry (issue 31): several UAVs carry the payload together on cables, from the
//! pickup to the drop, with no handover. Each member has a seat ([`TeamSeat`]) in the team's
//! formation ([`TeamTask`]); its legs are a carrier's three (to its formation slot above the
//! resting load, the team's transport, home).
//!
//! The formation is a cone: member `i` of `N` hangs on its cable of length `L_i` leaning `β`
//! out from the vertical along the horizontal direction `u_i` of [`crate::team::Team::ring`]
//! (evenly around the load, the first due north, `Σ u_i = 0`), so at hover every cable pulls
//! `m_L g / (N cos β)` and the members sit at `L_i (sin β u_i − cos β e3)` from the load
//! (NED: up is `−e3`).

use glam::DVec3;

/// How the team splits the load's force among its cables.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TeamAllocation {
    /// The minimum-norm split plus the formation's null-space term
    /// ([`crate::team::allocate`]).
    #[default]
    MinNorm,
    /// The clarabel cone program with each member's thrust limit and the minimum member–member
    /// distance ([`crate::team::SeparatedAllocation`]).
    Cone,
}

impl TeamAllocation {
    /// Its name in the file and the summary: `min-norm` or `cone`.
    pub fn name(self) -> &'static str {
        match self {
            TeamAllocation::MinNorm => "min-norm",
            TeamAllocation::Cone => "cone",
        }
    }
}

/// What load mass the team's controller flies with.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum TeamMass {
    /// The load's true mass, known beforehand (as in RotorTM and col-trans).
    #[default]
    Known,
    /// The team's shared estimate: `initial_kg` until the load first leaves the ground,
    /// then the sum of the members' on-board payload estimates (each member's estimator
    /// sees its own cable's pull), held from the set-down on
    /// (`crate::mission::vehicle::TeamPlan`).
    Estimated {
        /// The guess the team hooks and lifts with [kg].
        initial_kg: f64,
    },
}

impl TeamMass {
    /// Its name in the file and the summary: `known` or `estimated`.
    pub fn name(self) -> &'static str {
        match self {
            TeamMass::Known => "known",
            TeamMass::Estimated { .. } => "estimated",
        }
    }
}

/// The fewest members of a team.
pub const MIN_TEAM: usize = 2;
/// The most members of a team.
pub const MAX_TEAM: usize = 6;

/// A team that carries the payload from the pickup to the drop.
#[derive(Debug, Clone, PartialEq)]
pub struct TeamTask {
    /// The members by UAV index, in seat order (seat `i` is `members[i]`).
    pub members: Vec<usize>,
    /// Each seat's cable length [m].
    pub cable_lengths_m: Vec<f64>,
    /// The cables' lean from the vertical at hover, `β` [rad].
    pub cone_rad: f64,
    /// How the load's force is split.
    pub allocation: TeamAllocation,
    /// The least distance two members' centres may come to [m]: the cone program's
    /// separation and the safety monitor's minimum.
    pub min_separation_m: f64,
    /// The load mass the team flies with.
    pub load_mass: TeamMass,
}

impl TeamTask {
    /// Number of members.
    pub fn len(&self) -> usize {
        self.members.len()
    }

    /// Whether the team has no member (never, for a checked team).
    pub fn is_empty(&self) -> bool {
        self.members.is_empty()
    }

    /// Seat `seat`'s horizontal direction from the load, `u_i` (world NED, unit).
    pub fn direction_ned(&self, seat: usize) -> DVec3 {
        let a = std::f64::consts::TAU * seat as f64 / self.members.len() as f64;
        DVec3::new(a.cos(), a.sin(), 0.0)
    }

    /// Where seat `seat` hangs from the load in the hover formation, its cable taut:
    /// `L_i (sin β u_i − cos β e3)`, NED [m].
    pub fn slot_offset_ned(&self, seat: usize) -> DVec3 {
        let (s, c) = self.cone_rad.sin_cos();
        self.cable_lengths_m[seat] * (s * self.direction_ned(seat) - c * DVec3::Z)
    }

    /// The least distance between two members' centres in the hover formation [m].
    pub fn formation_spacing_m(&self) -> f64 {
        let n = self.members.len();
        let mut least = f64::INFINITY;
        for a in 0..n {
            for b in a + 1..n {
                least = least.min(self.slot_offset_ned(a).distance(self.slot_offset_ned(b)));
            }
        }
        least
    }

    /// Each cable's tension at hover for a load of `weight_n`: `m_L g / (N cos β)` [N].
    pub fn hover_tension_n(&self, weight_n: f64) -> f64 {
        weight_n / (self.members.len() as f64 * self.cone_rad.cos())
    }

    /// The team's footprint in the hover formation as one sphere for planning, members of
    /// radius `uav_radius_m` and the load of `load_radius_m`: its centre's height above the
    /// load's centre and its radius, `(c, R)` [m]. The sphere is the least one centred on the
    /// load's vertical that holds every member's sphere and the load's; it holds the cables
    /// too (each a segment between two centres it holds, and a ball is convex). With
    /// `ρ_i = L_i sin β`, `h_i = L_i cos β`: `R(c) = max(max_i √(ρ_i² + (h_i − c)²) + r_u,
    /// c + r_L)`, least where the two meet (for equal cables `c = (L² − d²)/(2(h + d))`,
    /// `d = r_L − r_u`), found by bisection (60 halvings of `[0, max h_i]`: to 1e-18 of it).
    pub fn footprint_m(&self, uav_radius_m: f64, load_radius_m: f64) -> (f64, f64) {
        let (s, c) = self.cone_rad.sin_cos();
        let members = |at: f64| {
            self.cable_lengths_m
                .iter()
                .map(|l| (l * s).hypot(l * c - at) + uav_radius_m)
                .fold(0.0, f64::max)
        };
        let load = |at: f64| at + load_radius_m;
        let (mut lo, mut hi) = (
            0.0,
            self.cable_lengths_m.iter().fold(0.0, |m, l| l.max(m)) * c,
        );
        if members(lo) <= load(lo) {
            return (lo, load(lo));
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if members(mid) > load(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        (hi, members(hi).max(load(hi)))
    }
}

/// A member's place in its team.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TeamSeat {
    /// The team's index among the mission's teams.
    pub team: usize,
    /// Its seat in the team (`TeamTask::members[seat]` is the UAV).
    pub seat: usize,
}

#[cfg(test)]
mod tests {
    use super::super::{Leg, Roles, Task, Transit};
    use super::*;

    fn three(cone_deg: f64) -> TeamTask {
        TeamTask {
            members: vec![2, 0, 3],
            cable_lengths_m: vec![1.0; 3],
            cone_rad: cone_deg.to_radians(),
            allocation: TeamAllocation::MinNorm,
            min_separation_m: 0.6,
            load_mass: Default::default(),
        }
    }

    #[test]
    fn the_slots_lean_beta_out_evenly_around_the_load_and_balance() {
        let t = three(30.0);
        let sum: DVec3 = (0..3).map(|s| t.direction_ned(s)).sum();
        assert!(sum.length() < 1e-15, "{sum}");
        for s in 0..3 {
            let o = t.slot_offset_ned(s);
            assert!((o.length() - 1.0).abs() < 1e-15);
            // Above the load (NED: negative z), leaning 30° from the vertical.
            assert!((o.angle_between(-DVec3::Z) - 30f64.to_radians()).abs() < 1e-12);
        }
        // Three on a circle of radius L sin β: chord √3 L sin β.
        let chord = 3f64.sqrt() * 30f64.to_radians().sin();
        assert!((t.formation_spacing_m() - chord).abs() < 1e-12);
        // m_L g / (N cos β).
        assert!((t.hover_tension_n(9.81) - 9.81 / (3.0 * 30f64.to_radians().cos())).abs() < 1e-15);
    }

    #[test]
    fn the_footprint_sphere_is_the_closed_form_and_holds_every_member_and_the_load() {
        let t = three(30.0);
        let (r_u, r_l) = (0.2, 0.05);
        let (at, radius) = t.footprint_m(r_u, r_l);
        // Equal cables: c = (L² − d²)/(2(h + d)), d = r_L − r_u, R = c + r_L.
        let (d, h) = (r_l - r_u, 30f64.to_radians().cos());
        let c = (1.0 - d * d) / (2.0 * (h + d));
        assert!((at - c).abs() < 1e-12, "{at} against {c}");
        assert!((radius - (c + r_l)).abs() < 1e-12, "{radius}");
        let centre = -DVec3::Z * at;
        for s in 0..3 {
            let reach = centre.distance(t.slot_offset_ned(s)) + r_u;
            assert!(
                reach <= radius + 1e-12 && reach >= radius - 1e-12,
                "seat {s}: {reach}"
            );
        }
        assert!(centre.length() + r_l <= radius + 1e-12);
        // Unequal cables: the longest sets it; every member still inside, one on the surface.
        let mut uneven = three(30.0);
        uneven.cable_lengths_m = vec![1.2, 0.8, 1.0];
        let (at, radius) = uneven.footprint_m(r_u, r_l);
        let centre = -DVec3::Z * at;
        let reaches: Vec<f64> = (0..3)
            .map(|s| centre.distance(uneven.slot_offset_ned(s)) + r_u)
            .collect();
        assert!(
            reaches.iter().all(|&r| r <= radius + 1e-12),
            "{reaches:?} in {radius}"
        );
        assert!((reaches[0] - radius).abs() < 1e-12, "{reaches:?} {radius}");
        assert!((at + r_l - radius).abs() < 1e-12);
    }

    #[test]
    fn a_team_member_flies_a_carriers_legs_and_ranks_before_the_transits() {
        let transit = Transit {
            goal_ned: DVec3::new(4.0, 0.0, -5.0),
            depart_after_s: 0.0,
            arrive_by_s: None,
        };
        let r = Roles::with_team(4, three(20.0), vec![(1, transit)]).unwrap();
        assert!(r.carries_payload());
        assert_eq!(r.teams().len(), 1);
        assert_eq!(r.carrying_order(), &[] as &[usize]);
        assert_eq!(r.handover_count(), 0);
        assert_eq!(r.team_seat(0), Some(TeamSeat { team: 0, seat: 1 }));
        assert_eq!(r.team_seat(1), None);
        assert_eq!(r.task(3), &Task::TeamCarry(TeamSeat { team: 0, seat: 2 }));
        assert_eq!(r.task(3).name(), "team-carry");
        assert_eq!(r.legs(2), &[Leg::ToPickup, Leg::Transport, Leg::Return]);
        assert_eq!(r.legs(1), &[Leg::Transit]);
        assert_eq!((r.carrier(0), r.transit(0)), (None, None));
        assert_eq!([r.rank(2), r.rank(0), r.rank(3), r.rank(1)], [0, 1, 2, 3]);
        assert_eq!(
            r.leg_ends(0, Leg::ToPickup),
            ("home".into(), "team slot".into())
        );
        assert_eq!(
            r.leg_ends(0, Leg::Transport),
            ("pickup".into(), "drop".into())
        );
        assert_eq!(r.leg_ends(0, Leg::Return), ("drop".into(), "home".into()));
    }

    #[test]
    fn a_team_too_small_too_large_or_with_a_uav_twice_is_refused() {
        let mut one = three(20.0);
        one.members.truncate(1);
        one.cable_lengths_m.truncate(1);
        let e = Roles::with_team(4, one, vec![]).unwrap_err();
        assert!(e.to_string().contains("2 to 6 members, got 1"), "{e}");
        let mut twice = three(20.0);
        twice.members[2] = 0;
        let e = Roles::with_team(4, twice, vec![]).unwrap_err();
        assert!(e.to_string().contains("UAV index 0 has two tasks"), "{e}");
        let e = Roles::with_team(4, three(20.0), vec![]).unwrap_err();
        assert!(e.to_string().contains("UAV index 1 has no task"), "{e}");
    }
}
