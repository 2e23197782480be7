//! Why a mission ended, as data: [`Cause`] and the parts it is made of. The referee decides
//! a cause; the outcome's one-sentence reason is rendered from it ([`std::fmt::Display`]), so
//! a sweep can count causes by kind and the sentence never says what the data does not.
//!
//! UAVs are named by their scenario names, positions in the sentences are ENU, offsets are
//! kept in NED (as the referee measures them) and rendered by [`describe_offset`].

use glam::DVec3;
use serde::Serialize;

use super::safety::{ContactSummary, describe_contact};

mod stuck;
pub use stuck::{AbortNote, Bound, EstimateNote, HoldNote, NoPickup, PickupAt, Stuck};

/// Why the mission ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum Cause {
    /// The payload reached the final drop point and every UAV landed.
    Delivered {
        /// Number of UAVs.
        uavs: usize,
    },
    /// A mission with transit tasks: the payload (if any) delivered, every carrier landed and
    /// every transit UAV at its goal, at rest (`arrive_by_s` is judged in the summary, not
    /// here).
    TasksDone {
        /// Number of carriers.
        carriers: usize,
        /// Number of transit UAVs.
        transits: usize,
    },
    /// A UAV's state stopped being a finite, bounded number.
    Diverged {
        /// The UAV.
        uav: String,
        /// When [s].
        time_s: f64,
        /// What diverged.
        what: Divergence,
    },
    /// The payload fell to a support surface.
    PayloadFell {
        /// Who let go of it, and how it fell (`None`: it fell without a release on record).
        fall: Option<Fall>,
    },
    /// The time limit came first.
    TimeLimit {
        /// The limit [s].
        limit_s: f64,
        /// Where the mission was stuck.
        stuck: Stuck,
    },
    /// A UAV touched something (the first contact); `otherwise` is how the mission would
    /// have ended without it.
    Contact {
        /// The first contact.
        first: ContactSummary,
        /// Further contacts (listed in the summary's `safety.contacts`).
        more: usize,
        /// The mission's end apart from its contacts.
        otherwise: Box<Cause>,
    },
    /// Two members of a carrying team came closer than the task's `min_separation_m` while
    /// their hook held the load (a safety violation, as a contact); `otherwise` is how the
    /// mission would have ended without it.
    TeamTooClose {
        /// The least distance between two members' centres while hooked [m].
        closest_m: f64,
        /// The task's least distance [m].
        min_separation_m: f64,
        /// Physics steps the hook held with two members closer than that.
        steps: u64,
        /// The mission's end apart from it.
        otherwise: Box<Cause>,
    },
    /// A member of the carrying team could not give its share of the load, and the team
    /// gave its carry up (`vehicle::team_abort`: the load beyond the plan's margin from its
    /// path with the member at its thrust limit, for `SHORT_PERSIST_S`): it stopped on its path
    /// and landed the load below, or holds it there.
    TeamShortOfShare {
        /// The member short of its share.
        member: String,
        /// How long its rotors gave all they had while the team was hooked [s].
        saturated_s: f64,
        /// Since when the load was beyond the margin with a member at its limit [s].
        since_s: f64,
        /// When the team gave up [s].
        at_s: f64,
        /// The load's distance from its path then [m].
        load_error_m: f64,
        /// The plan's margin [m].
        margin_m: f64,
        /// How the team ended it.
        ended: TeamEnd,
    },
    /// The run was stopped before the mission ended (no outcome).
    Stopped,
}

/// How a team that gave its carry up ended it.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum TeamEnd {
    /// It landed the load and let go of it.
    Landed {
        /// Where the load rests, ENU [m].
        at_enu: DVec3,
        /// Its distance from the drop point [m].
        from_drop_m: f64,
    },
    /// It holds the load where it stopped.
    Held {
        /// Where the load's reference stopped, ENU [m].
        at_enu: DVec3,
        /// Why it could not lower it.
        why: String,
    },
}

/// What diverged in a UAV's state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum Divergence {
    /// A value is NaN or infinite.
    NotFinite,
    /// Distance from the origin [m].
    Distance {
        /// [m]
        m: f64,
    },
    /// Speed [m/s].
    Speed {
        /// [m/s]
        m_s: f64,
    },
    /// Turn rate [rad/s].
    Rate {
        /// [rad/s]
        rad_s: f64,
    },
}

/// A payload that fell after a UAV let go of it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fall {
    /// Who let go.
    pub giver: String,
    /// When [s].
    pub let_go_s: f64,
    /// How far from its put point it let go [m].
    pub from_put_point_m: f64,
    /// The receiver that had not gripped it yet (`None` at the final drop).
    pub receiver: Option<String>,
    /// Height it fell [m].
    pub fell_m: f64,
    /// Where it landed, ENU [m].
    pub landed_enu: DVec3,
}

impl std::fmt::Display for Divergence {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Divergence::NotFinite => write!(f, "a value is no longer a finite number"),
            Divergence::Distance { m } => write!(f, "it is {m:.3e} m from the origin"),
            Divergence::Speed { m_s } => write!(f, "it moves at {m_s:.3e} m/s"),
            Divergence::Rate { rad_s } => write!(f, "it turns at {rad_s:.3e} rad/s"),
        }
    }
}

impl std::fmt::Display for Cause {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Cause::Delivered { uavs } => write!(
                f,
                "payload delivered to the drop point and all {uavs} UAVs landed"
            ),
            Cause::TasksDone { carriers, transits } => {
                if *carriers > 0 {
                    write!(
                        f,
                        "payload delivered to the drop point, all {carriers} carriers landed and "
                    )?;
                }
                match transits {
                    1 => write!(f, "the transit UAV reached its goal"),
                    n => write!(f, "all {n} transit UAVs reached their goals"),
                }
            }
            Cause::Diverged { uav, time_s, what } => write!(
                f,
                "{uav}'s state diverged at t = {time_s:.2} s ({what}); the simulation cannot go on"
            ),
            Cause::PayloadFell { fall: None } => write!(f, "the payload fell"),
            Cause::PayloadFell { fall: Some(d) } => {
                let receiver = d
                    .receiver
                    .as_ref()
                    .map(|r| format!(" while {r} had not gripped it"))
                    .unwrap_or_default();
                write!(
                    f,
                    "the payload fell: {} let go of it at t = {:.2} s, {:.2} m from its put point{receiver}; it fell {:.2} m and landed at ENU [{:.2}, {:.2}, {:.2}]",
                    d.giver,
                    d.let_go_s,
                    d.from_put_point_m,
                    d.fell_m,
                    d.landed_enu.x,
                    d.landed_enu.y,
                    d.landed_enu.z
                )
            }
            Cause::TimeLimit { limit_s, stuck } => {
                write!(f, "time limit ({limit_s:.0} s) reached: {stuck}")
            }
            Cause::Contact {
                first,
                more,
                otherwise,
            } => {
                write!(f, "{}", describe_contact(first))?;
                if *more > 0 {
                    write!(f, " and {more} more contacts (summary: safety.contacts)")?;
                }
                write_otherwise(f, otherwise)
            }
            Cause::TeamTooClose {
                closest_m,
                min_separation_m,
                steps,
                otherwise,
            } => {
                write!(
                    f,
                    "two team members came {closest_m:.3} m apart while carrying, closer than the task's min_separation_m ({min_separation_m} m), for {steps} physics steps"
                )?;
                write_otherwise(f, otherwise)
            }
            Cause::TeamShortOfShare {
                member,
                saturated_s,
                since_s,
                at_s,
                load_error_m,
                margin_m,
                ended,
            } => {
                write!(
                    f,
                    "{member} could not give its share of the team's load: at its thrust limit with the load {load_error_m:.2} m off its path (beyond the plan's {margin_m:.2} m margin) from t = {since_s:.2} s ({saturated_s:.2} s at its limit while hooked); the team gave its carry up at t = {at_s:.2} s, stopped on its path and "
                )?;
                match ended {
                    TeamEnd::Landed {
                        at_enu,
                        from_drop_m,
                    } => write!(
                        f,
                        "landed the load at ENU [{:.2}, {:.2}, {:.2}], {from_drop_m:.2} m from the drop point",
                        at_enu.x, at_enu.y, at_enu.z
                    ),
                    TeamEnd::Held { at_enu, why } => write!(
                        f,
                        "holds the load at ENU [{:.2}, {:.2}, {:.2}]: it cannot lower it there ({why})",
                        at_enu.x, at_enu.y, at_enu.z
                    ),
                }
            }
            Cause::Stopped => write!(f, "the run was stopped before the mission ended"),
        }
    }
}

/// How the mission would have ended without a safety violation, after the violation's
/// sentence: "; otherwise the payload delivered …" for a mission that met its tasks, "; …"
/// for one that failed anyway.
fn write_otherwise(f: &mut std::fmt::Formatter<'_>, otherwise: &Cause) -> std::fmt::Result {
    match otherwise {
        Cause::Delivered { .. } | Cause::TasksDone { carriers: 1.., .. } => {
            write!(f, "; otherwise the {otherwise}")
        }
        Cause::TasksDone { .. } => write!(f, "; otherwise {otherwise}"),
        _ => write!(f, "; {otherwise}"),
    }
}

/// "1.09 m below", "0.40 m above" or "2.31 m from" (NED offset of a UAV from a point).
pub fn describe_offset(d_ned: DVec3) -> String {
    let len = d_ned.length();
    if d_ned.z.abs() >= 0.7 * len && len > 0.0 {
        let dir = if d_ned.z > 0.0 { "below" } else { "above" };
        format!("{:.2} m {dir}", d_ned.z.abs())
    } else {
        format!("{len:.2} m from")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mission::planner::NoPlanner;

    #[test]
    fn a_contact_reads_first_and_keeps_the_rest_of_the_story() {
        let first = ContactSummary {
            uav: "uav1".into(),
            kind: "obstacle",
            with: "block7".into(),
            start_s: 71.7,
            end_s: 73.15,
            duration_s: 1.451,
            max_depth_m: 0.089,
            at_enu: [1.0, 2.0, 3.0],
            body: None,
        };
        let c = Cause::Contact {
            first,
            more: 2,
            otherwise: Box::new(Cause::Delivered { uavs: 2 }),
        };
        assert_eq!(
            c.to_string(),
            "uav1 touched obstacle block7 at t = 71.700 s (8.9 cm deep, for 1.451 s) and 2 more contacts (summary: safety.contacts); otherwise the payload delivered to the drop point and all 2 UAVs landed"
        );
        let json = serde_json::to_value(&c).expect("json");
        assert_eq!(json["kind"], "contact");
        assert_eq!(json["otherwise"]["kind"], "delivered");
    }

    #[test]
    fn a_team_that_gave_up_says_who_was_short_and_where_the_load_is() {
        let short = |ended| Cause::TeamShortOfShare {
            member: "uav2".into(),
            saturated_s: 9.46,
            since_s: 72.2,
            at_s: 72.7,
            load_error_m: 0.214,
            margin_m: 0.2,
            ended,
        };
        let head = "uav2 could not give its share of the team's load: at its thrust limit with the load 0.21 m off its path (beyond the plan's 0.20 m margin) from t = 72.20 s (9.46 s at its limit while hooked); the team gave its carry up at t = 72.70 s, stopped on its path and ";
        let landed = short(TeamEnd::Landed {
            at_enu: DVec3::new(6.36, 14.17, 0.05),
            from_drop_m: 13.24,
        });
        assert_eq!(
            landed.to_string(),
            format!(
                "{head}landed the load at ENU [6.36, 14.17, 0.05], 13.24 m from the drop point"
            )
        );
        let held = short(TeamEnd::Held {
            at_enu: DVec3::new(6.0, 14.0, 2.6),
            why: "an obstacle is within the planner's clearance below uav3".into(),
        });
        assert_eq!(
            held.to_string(),
            format!(
                "{head}holds the load at ENU [6.00, 14.00, 2.60]: it cannot lower it there (an obstacle is within the planner's clearance below uav3)"
            )
        );
        let json = serde_json::to_value(&held).expect("json");
        assert_eq!(json["kind"], "team-short-of-share");
        assert_eq!(json["ended"]["kind"], "held");
        // Behind a safety violation it is told as the run's end, not as a success.
        let too_close = Cause::TeamTooClose {
            closest_m: 0.593,
            min_separation_m: 0.6,
            steps: 148,
            otherwise: Box::new(landed),
        };
        assert_eq!(
            too_close.to_string(),
            format!(
                "two team members came 0.593 m apart while carrying, closer than the task's min_separation_m (0.6 m), for 148 physics steps; {head}landed the load at ENU [6.36, 14.17, 0.05], 13.24 m from the drop point"
            )
        );
    }

    #[test]
    fn a_time_limit_names_who_was_stuck_where_and_the_hold() {
        let c = Cause::TimeLimit {
            limit_s: 600.0,
            stuck: Stuck::NeverPickedUp {
                uav: "uav2".into(),
                at: PickupAt::HandoverPoint,
                why: NoPickup::Waited {
                    offset_ned: DVec3::new(1.0, 0.0, 0.0),
                },
                hold: Some(HoldNote {
                    since_s: 80.0,
                    giving_way_to: Some("uav1".into()),
                    unanswered_replan: None,
                }),
            },
        };
        assert_eq!(
            c.to_string(),
            "time limit (600 s) reached: uav2 never picked up the payload at the handover point: it waited 1.00 m from the handover point for clearance or a grip command; it had held since t = 80.00 s, giving way to uav1"
        );
        let Cause::TimeLimit { limit_s, mut stuck } = c else {
            unreachable!()
        };
        if let Stuck::NeverPickedUp { hold: Some(h), .. } = &mut stuck {
            h.unanswered_replan = Some(NoPlanner::Hung);
        }
        assert!(
            Cause::TimeLimit { limit_s, stuck }.to_string().ends_with(
                "giving way to uav1, and its replans went unanswered: the planner hangs: no answer by the tick's deadline"
            )
        );
    }
}
