//! Where a mission stood at its time limit ([`Stuck`]) and the notes its sentence is made of:
//! what a UAV knew of the payload's weight, a hold in progress, a mid-air handover's aborted
//! holds, where a carrier was bound and why a pickup did not happen.

use glam::DVec3;
use serde::Serialize;

use super::describe_offset;
use crate::mission::planner::NoPlanner;
use crate::mission::protocol::Phase;

/// What a UAV knew of the payload's weight when the time ran out.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum EstimateNote {
    /// The estimator is off.
    EstimatorOff,
    /// Its estimate against the true mass [kg].
    Estimate {
        /// Estimate [kg].
        estimate_kg: f64,
        /// True mass [kg].
        true_kg: f64,
    },
}

/// A hold in progress when the time ran out.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HoldNote {
    /// Since when [s].
    pub since_s: f64,
    /// The UAV it gave way to (`None`: a moving obstacle).
    pub giving_way_to: Option<String>,
    /// Why its last replan got no planner's answer, if it did not.
    pub unanswered_replan: Option<NoPlanner>,
}

/// A mid-air handover whose shared holds the receiver let go of, because no `Release` reached
/// the giver in time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AbortNote {
    /// The receiver.
    pub receiver: String,
    /// Holds let go of.
    pub holds: u32,
    /// The shared-hold timeout (`handover.shared_hold_timeout_s`) [s].
    pub timeout_s: f64,
}

impl std::fmt::Display for AbortNote {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let times = if self.holds == 1 { "once" } else { "times" };
        let n = if self.holds == 1 {
            String::new()
        } else {
            format!("{} ", self.holds)
        };
        write!(
            f,
            "; the handover to {} was aborted {n}{times}: each time no Release reached the giver within the {:.1} s shared-hold timeout, and the receiver let go",
            self.receiver, self.timeout_s
        )
    }
}

/// The point a carrier was bound for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Bound {
    /// The handover point.
    HandoverPoint,
    /// The final drop point.
    DropPoint,
}

/// Where a pickup was to happen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum PickupAt {
    /// The payload's platform (the first UAV).
    Platform,
    /// The handover point.
    HandoverPoint,
}

/// Why the next UAV never picked the payload up.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum NoPickup {
    /// It never departed.
    NeverDeparted,
    /// Its gripper was closed, this far from the pickup point (NED) [m].
    GripperClosed {
        /// Offset, NED [m].
        offset_ned: DVec3,
    },
    /// It waited for clearance or a grip command, this far from the pickup point [m].
    Waited {
        /// Offset, NED [m].
        offset_ned: DVec3,
    },
    /// It was still in this phase, this far from the pickup point [m].
    InPhase {
        /// The phase.
        phase: Phase,
        /// Offset, NED [m].
        offset_ned: DVec3,
    },
}

/// Where a mission stood at its time limit.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum Stuck {
    /// A team still hooked to its load: it never set the load down at the drop point.
    TeamNeverSetDown {
        /// The members, seat order.
        members: Vec<String>,
        /// The load's offset from the drop point, NED [m].
        load_offset_ned: DVec3,
        /// Whether the load rested on a surface at the end (else it hung from the cables).
        resting: bool,
        /// The member longest at its thrust limit while hooked, and for how long [s]
        /// (`None`: none reached it).
        saturated: Option<(String, f64)>,
    },
    /// The carrier hovered at its put point without releasing.
    NeverReleased {
        /// The carrier.
        uav: String,
        /// Its put point.
        at: Bound,
        /// Offset from the put point, NED [m].
        offset_ned: DVec3,
        /// Its estimate.
        estimate: EstimateNote,
        /// A hold in progress.
        hold: Option<HoldNote>,
        /// Its mid-air handover's holds that the receiver let go of (two-phase), if any.
        aborted: Option<AbortNote>,
    },
    /// The carrier held the payload but never left the pickup.
    NeverLeftPickup {
        /// The carrier.
        uav: String,
        /// Offset from its reference, NED [m].
        offset_ned: DVec3,
        /// Its estimate.
        estimate: EstimateNote,
        /// A hold in progress.
        hold: Option<HoldNote>,
    },
    /// The carrier was still on its way.
    StillCarrying {
        /// The carrier.
        uav: String,
        /// Its phase.
        phase: Phase,
        /// Where it was bound.
        towards: Bound,
        /// Offset from that point, NED [m].
        offset_ned: DVec3,
        /// Its estimate.
        estimate: EstimateNote,
        /// A hold in progress.
        hold: Option<HoldNote>,
    },
    /// Nobody held the payload and the next UAV had not picked it up.
    NeverPickedUp {
        /// The next UAV.
        uav: String,
        /// Where.
        at: PickupAt,
        /// Why not.
        why: NoPickup,
        /// A hold in progress.
        hold: Option<HoldNote>,
    },
    /// Delivered, but a UAV had not landed.
    NeverLanded {
        /// The UAV.
        uav: String,
        /// Its phase.
        phase: Phase,
        /// Offset from its reference, NED [m].
        offset_ned: DVec3,
        /// A hold in progress.
        hold: Option<HoldNote>,
    },
    /// A transit UAV had not reached its goal.
    NeverReachedGoal {
        /// The UAV.
        uav: String,
        /// Its phase.
        phase: Phase,
        /// Offset from its reference, NED [m].
        offset_ned: DVec3,
        /// A hold in progress.
        hold: Option<HoldNote>,
    },
    /// None of the above.
    Unfinished,
}

impl std::fmt::Display for EstimateNote {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EstimateNote::EstimatorOff => write!(
                f,
                "; the estimator is off, so the controller does not know the payload's weight"
            ),
            EstimateNote::Estimate {
                estimate_kg,
                true_kg,
            } => write!(
                f,
                "; its payload estimate was {estimate_kg:.3} kg for a true {true_kg:.3} kg"
            ),
        }
    }
}

/// "; it had held since t = … s, giving way to uav2" (or "for a moving obstacle"), or nothing.
struct Hold<'a>(&'a Option<HoldNote>);

impl std::fmt::Display for Hold<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let Some(h) = self.0 else { return Ok(()) };
        write!(f, "; it had held since t = {:.2} s, ", h.since_s)?;
        match &h.giving_way_to {
            Some(j) => write!(f, "giving way to {j}"),
            None => write!(f, "for a moving obstacle"),
        }?;
        match &h.unanswered_replan {
            Some(why) => write!(f, ", and its replans went unanswered: {why}"),
            None => Ok(()),
        }
    }
}

impl Bound {
    fn text(self) -> &'static str {
        match self {
            Bound::HandoverPoint => "the handover point",
            Bound::DropPoint => "the drop point",
        }
    }
}

impl PickupAt {
    fn text(self) -> &'static str {
        match self {
            PickupAt::Platform => "the payload's platform",
            PickupAt::HandoverPoint => "the handover point",
        }
    }
}

impl std::fmt::Display for Stuck {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Stuck::TeamNeverSetDown {
                members,
                load_offset_ned,
                resting,
                saturated,
            } => {
                write!(
                    f,
                    "the team ({}) never set the load down at the drop point: the load {} {:.2} m from it (level)",
                    members.join(", "),
                    if *resting { "rested" } else { "hung" },
                    load_offset_ned.truncate().length()
                )?;
                match saturated {
                    Some((uav, s)) => write!(
                        f,
                        "; {uav}'s rotors gave all they had for {s:.2} s while hooked"
                    ),
                    None => Ok(()),
                }
            }
            Stuck::NeverReleased {
                uav,
                at,
                offset_ned,
                estimate,
                hold,
                aborted,
            } => write!(
                f,
                "{uav} never released the payload at {}: it hovered {} the put point{estimate}{}{}",
                at.text(),
                describe_offset(*offset_ned),
                Hold(hold),
                aborted
                    .as_ref()
                    .map_or_else(String::new, ToString::to_string)
            ),
            Stuck::NeverLeftPickup {
                uav,
                offset_ned,
                estimate,
                hold,
            } => write!(
                f,
                "{uav} held the payload but never left the pickup (phase pickup), {} its reference{estimate}{}",
                describe_offset(*offset_ned),
                Hold(hold)
            ),
            Stuck::StillCarrying {
                uav,
                phase,
                towards,
                offset_ned,
                estimate,
                hold,
            } => write!(
                f,
                "{uav} was still carrying the payload towards {} (phase {phase}), {} it{estimate}{}",
                towards.text(),
                describe_offset(*offset_ned),
                Hold(hold)
            ),
            Stuck::NeverPickedUp { uav, at, why, hold } => {
                let what = at.text();
                write!(f, "{uav} never picked up the payload at {what}: ")?;
                match why {
                    NoPickup::NeverDeparted => write!(f, "it never departed")?,
                    NoPickup::GripperClosed { offset_ned } => write!(
                        f,
                        "its gripper was closed {} {what}",
                        describe_offset(*offset_ned)
                    )?,
                    NoPickup::Waited { offset_ned } => write!(
                        f,
                        "it waited {} {what} for clearance or a grip command",
                        describe_offset(*offset_ned)
                    )?,
                    NoPickup::InPhase { phase, offset_ned } => write!(
                        f,
                        "it was in phase {phase}, {} {what}",
                        describe_offset(*offset_ned)
                    )?,
                }
                write!(f, "{}", Hold(hold))
            }
            Stuck::NeverLanded {
                uav,
                phase,
                offset_ned,
                hold,
            } => write!(
                f,
                "{uav} never landed: it was in phase {phase}, {} its reference{}",
                describe_offset(*offset_ned),
                Hold(hold)
            ),
            Stuck::NeverReachedGoal {
                uav,
                phase,
                offset_ned,
                hold,
            } => write!(
                f,
                "{uav} never reached its goal: it was in phase {phase}, {} its reference{}",
                describe_offset(*offset_ned),
                Hold(hold)
            ),
            Stuck::Unfinished => write!(f, "the mission did not finish"),
        }
    }
}
