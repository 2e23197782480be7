//! The mission as data: who carries the payload from where to where, and who hands it to whom.
//!
//! The planner, the coordinator, the referee, the UAVs' software and the recorder look these
//! roles up instead of doing arithmetic on the UAVs' order. A scenario expands into them once
//! ([`Roles::relay`]: the report's relay, the only expansion a file can ask for today); a
//! mission set up in code may give any chain ([`Roles::chain`]), for example the relay flown
//! by the UAVs in another order.
//!
//! Handover `h` is made at `HandoverSetup::points_ned[h]`; in a chain, handover `h` is between
//! the chain's `h`-th and `(h + 1)`-th carriers.

use std::fmt;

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
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Roles {
    /// The UAVs in the order they carry the payload.
    chain: Vec<usize>,
    /// By UAV index.
    carriers: Vec<Carrier>,
}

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
        let n = chain.len();
        if n == 0 {
            return Err(RolesError("there is no UAV to carry the payload".into()));
        }
        let mut seen = vec![false; n];
        for &u in &chain {
            if u >= n {
                return Err(RolesError(format!(
                    "UAV index {u} is out of range for {n} UAVs"
                )));
            }
            if std::mem::replace(&mut seen[u], true) {
                return Err(RolesError(format!("UAV index {u} carries twice")));
            }
        }
        let mut carriers = vec![
            Carrier {
                pickup: Pickup::Start,
                delivery: Delivery::Drop,
            };
            n
        ];
        for (h, pair) in chain.windows(2).enumerate() {
            carriers[pair[0]].delivery = Delivery::Handover(h);
            carriers[pair[1]].pickup = Pickup::Handover(h);
        }
        Ok(Roles { chain, carriers })
    }

    /// Number of UAVs.
    pub fn uav_count(&self) -> usize {
        self.carriers.len()
    }

    /// Number of handovers.
    pub fn handover_count(&self) -> usize {
        self.chain.len() - 1
    }

    /// The UAVs in the order they carry the payload.
    pub fn carrying_order(&self) -> &[usize] {
        &self.chain
    }

    /// Where `uav` comes in the carrying order (0: the first carrier). Things that belong to
    /// a part of the mission rather than to a vehicle (a leg's random stream, the right of
    /// way) go by it, so a relay flown by the UAVs in another order is the same relay.
    pub fn rank(&self, uav: usize) -> usize {
        self.chain
            .iter()
            .position(|&u| u == uav)
            .expect("every UAV has a place in the chain")
    }

    /// The UAV that takes the payload at its start.
    pub fn first_carrier(&self) -> usize {
        self.chain[0]
    }

    /// The UAV that drops it at the end.
    pub fn last_carrier(&self) -> usize {
        self.chain[self.chain.len() - 1]
    }

    /// The giver and receiver of handover `h`.
    pub fn handover(&self, h: usize) -> Handover {
        Handover {
            giver: self.chain[h],
            receiver: self.chain[h + 1],
        }
    }

    /// UAV `uav`'s part.
    pub fn carrier(&self, uav: usize) -> Carrier {
        self.carriers[uav]
    }

    /// Where UAV `uav` takes the payload.
    pub fn pickup(&self, uav: usize) -> Pickup {
        self.carriers[uav].pickup
    }

    /// Where UAV `uav` leaves it.
    pub fn delivery(&self, uav: usize) -> Delivery {
        self.carriers[uav].delivery
    }

    /// The handover at which UAV `uav` receives the payload, if it takes it from a giver.
    pub fn receives_at(&self, uav: usize) -> Option<usize> {
        match self.pickup(uav) {
            Pickup::Handover(h) => Some(h),
            Pickup::Start => None,
        }
    }

    /// The handover at which UAV `uav` gives the payload on, if it does not drop it.
    pub fn gives_at(&self, uav: usize) -> Option<usize> {
        match self.delivery(uav) {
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
    /// after the last.
    pub fn next_carrier(&self, holder: Option<usize>) -> usize {
        holder
            .and_then(|g| self.receiver_of(g))
            .unwrap_or_else(|| match holder {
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
        assert_eq!(r.carrier(0).pickup, Pickup::Start);
        assert_eq!(r.carrier(0).delivery, Delivery::Handover(0));
        assert_eq!(r.carrier(1).pickup, Pickup::Handover(0));
        assert_eq!(r.carrier(1).delivery, Delivery::Handover(1));
        assert_eq!(r.carrier(2).pickup, Pickup::Handover(1));
        assert_eq!(r.carrier(2).delivery, Delivery::Drop);
        assert_eq!(
            r.handover(1),
            Handover {
                giver: 1,
                receiver: 2
            }
        );
        assert_eq!((r.first_carrier(), r.last_carrier()), (0, 2));
        assert_eq!(r.handover_count(), 2);
    }

    #[test]
    fn a_reordered_chain_gives_each_uav_its_place() {
        let r = Roles::chain(vec![2, 0, 1]).unwrap();
        assert_eq!(r.pickup(2), Pickup::Start);
        assert_eq!(r.giver_of(0), Some(2));
        assert_eq!(r.receiver_of(0), Some(1));
        assert_eq!(r.delivery(1), Delivery::Drop);
        assert_eq!(r.receives_at(1), Some(1));
        assert_eq!(r.gives_at(2), Some(0));
        assert_eq!(r.next_carrier(None), 2);
        assert_eq!(r.next_carrier(Some(2)), 0);
        assert_eq!(r.next_carrier(Some(1)), 1);
    }

    #[test]
    fn a_chain_that_repeats_or_skips_a_uav_is_refused() {
        assert!(Roles::chain(vec![0, 0]).unwrap_err().0.contains("twice"));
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
            Carrier {
                pickup: Pickup::Start,
                delivery: Delivery::Drop
            }
        );
        assert_eq!(alone.handover_count(), 0);
    }
}
