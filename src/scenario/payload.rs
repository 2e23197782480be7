//! `[payload]`: its mass, the mass switch's reach, the lift-off climb, the pickup and drop
//! points (ENU in the file, NED out), each free for a UAV centre, and how it hangs (a rigid
//! grip or a cable, whose load must rest within the cable's reach below every point where a
//! UAV hooks or puts it).

use glam::DVec3;
use serde::Deserialize;

use super::checks::{Result, check_free, closed, field, non_negative, open_lo, point, positive};
use crate::mission::{HandoverMode, HandoverSetup, PayloadAttach};
use crate::world::World;

/// `payload.attach`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub(crate) enum RawAttach {
    #[default]
    Rigid,
    Cable,
}

/// Longest cable [m]: ten times the report's UAV-to-platform heights, still a sling.
pub const MAX_CABLE_LENGTH_M: f64 = 10.0;
/// Least slack a cable hangs with at a hook or put point: the load rests at most the cable's
/// length less this below the UAV there, so that the hook closes on a slack cable and a put
/// ends with the load resting [m].
pub const CABLE_HOOK_SLACK_M: f64 = 0.05;

/// `[payload]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(crate) struct RawPayload {
    pub mass_kg: f64,
    pub pickup: [f64; 3],
    pub drop: [f64; 3],
    pub attach_radius_m: f64,
    pub lift_m: f64,
    pub attach: RawAttach,
    pub cable_length_m: f64,
    pub radius_m: f64,
    /// `None`: a sphere of `radius_m`'s.
    pub drag_kg_m: Option<f64>,
}

impl Default for RawPayload {
    fn default() -> Self {
        Self {
            mass_kg: 0.1,
            pickup: [17.0, 10.0, 14.5],
            drop: [10.0, 3.0, 12.5],
            attach_radius_m: 0.3,
            lift_m: 0.05,
            attach: RawAttach::Rigid,
            cable_length_m: 1.0,
            radius_m: 0.05,
            drag_kg_m: None,
        }
    }
}

/// The payload's two points, NED [m]; its other values the mission copies as they are.
pub(super) struct PayloadPoints {
    /// Where the first UAV takes it, NED [m].
    pub pickup_ned: DVec3,
    /// Where the last UAV puts it down, NED [m].
    pub drop_ned: DVec3,
    /// Rigid or cable.
    pub attach: PayloadAttach,
}

/// Checks `[payload]` against the world (`clearance_m`: `planner.clearance_m`).
pub(super) fn payload(p: &RawPayload, world: &World, clearance_m: f64) -> Result<PayloadPoints> {
    positive("payload.mass_kg", p.mass_kg)?;
    closed(
        "payload.mass_kg",
        p.mass_kg,
        0.001,
        100.0,
        " kg",
        "a gram to what a 100 kg lifter carries",
    )?;
    positive("payload.attach_radius_m", p.attach_radius_m)?;
    open_lo(
        "payload.attach_radius_m",
        p.attach_radius_m,
        0.0,
        5.0,
        " m",
        "the mass switch's reach",
    )?;
    non_negative("payload.lift_m", p.lift_m)?;
    if p.lift_m > 1.0 {
        return field(
            "payload.lift_m",
            format!(
                "must be at most 1 m (a grip, not a sling), got {}",
                p.lift_m
            ),
        );
    }
    positive("payload.cable_length_m", p.cable_length_m)?;
    closed(
        "payload.cable_length_m",
        p.cable_length_m,
        0.0,
        MAX_CABLE_LENGTH_M,
        " m",
        "a sling, not a tether",
    )?;
    positive("payload.radius_m", p.radius_m)?;
    closed(
        "payload.radius_m",
        p.radius_m,
        0.0,
        1.0,
        " m",
        "the hanging load's sphere",
    )?;
    if let Some(c) = p.drag_kg_m {
        closed(
            "payload.drag_kg_m",
            c,
            0.0,
            1.0,
            " kg/m",
            "½ ρ C_D A of a load of up to about 1.5 m²",
        )?;
    }
    let points = PayloadPoints {
        pickup_ned: point("payload.pickup", p.pickup)?,
        drop_ned: point("payload.drop", p.drop)?,
        attach: match p.attach {
            RawAttach::Rigid => PayloadAttach::Rigid,
            RawAttach::Cable => PayloadAttach::Cable {
                length_m: p.cable_length_m,
            },
        },
    };
    check_free(world, "payload.pickup", points.pickup_ned, clearance_m)?;
    check_free(world, "payload.drop", points.drop_ned, clearance_m)?;
    Ok(points)
}

/// With `attach = "cable"`: every point where a UAV hooks or puts the load (the pickup, each
/// relay handover point, the drop) has a surface below whose resting load (its centre
/// `radius_m` above it) lies clear of the UAV's sphere and within the cable's length less
/// [`CABLE_HOOK_SLACK_M`]; a mid-air handover of a slung load is refused (not built).
pub(super) fn cable_reach(
    p: &RawPayload,
    points: &PayloadPoints,
    handover: &HandoverSetup,
    world: &World,
    uav_radius_m: f64,
) -> Result<()> {
    let Some(length_m) = points.attach.cable_length_m() else {
        return Ok(());
    };
    if handover.mode == HandoverMode::MidAir {
        return field(
            "payload.attach",
            "\"cable\" needs handover.mode = \"relay\" (a mid-air hold of a slung load is not built yet)",
        );
    }
    let mut named = vec![("payload.pickup".to_owned(), points.pickup_ned)];
    named.extend(
        handover
            .points_ned
            .iter()
            .enumerate()
            .map(|(h, &q)| (format!("handover.points[{h}]"), q)),
    );
    named.push(("payload.drop".to_owned(), points.drop_ned));
    for (key, q) in named {
        let Some(rest) = crate::mission::resting_load_below(world, q, p.radius_m) else {
            return field(key, "no surface below it for a cable's load to rest on");
        };
        let hang_m = rest.z - q.z;
        if hang_m > length_m - CABLE_HOOK_SLACK_M {
            return field(
                "payload.cable_length_m",
                format!(
                    "{length_m} m does not reach the load resting {hang_m:.3} m below {key} with {CABLE_HOOK_SLACK_M} m of slack"
                ),
            );
        }
        if hang_m < uav_radius_m + p.radius_m {
            return field(
                key,
                format!(
                    "a cable's load rests only {hang_m:.3} m below it, inside the UAV's sphere (sim.uav_radius_m + payload.radius_m = {} m)",
                    uav_radius_m + p.radius_m
                ),
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use crate::mission::PayloadAttach;
    use crate::scenario::{ScenarioError, from_toml_str};

    fn error(text: &str) -> String {
        match from_toml_str(text, "t") {
            Err(e @ ScenarioError::Field { .. }) => e.to_string(),
            Err(other) => panic!("expected a field error, got {other}"),
            Ok(_) => panic!("validated:\n{text}"),
        }
    }

    #[test]
    fn a_payload_is_gripped_rigidly_unless_the_file_hangs_it_on_a_cable() {
        let rigid = from_toml_str("", "t").expect("defaults");
        assert_eq!(rigid.attach, PayloadAttach::Rigid);
        let cable = from_toml_str("[payload]\nattach = \"cable\"\ncable_length_m = 1.5\n", "t")
            .expect("a cable on the paper scene");
        assert_eq!(cable.attach, PayloadAttach::Cable { length_m: 1.5 });
        assert_eq!(cable.payload_radius_m, 0.05);
    }

    #[test]
    fn a_bad_cable_length_names_its_key_and_place() {
        let e = error("[payload]\nattach = \"cable\"\ncable_length_m = -1.0\n");
        assert!(
            e.contains("t:3:18: payload.cable_length_m: must be > 0"),
            "{e}"
        );
        let e = error("[payload]\ncable_length_m = 11.0\n");
        assert!(e.contains("payload.cable_length_m"), "{e}");
        assert!(e.contains("11"), "{e}");
        let e = from_toml_str("[payload]\nattach = \"rope\"\n", "t").expect_err("a rope");
        assert!(
            e.to_string()
                .contains("t:2:10: payload.attach: unknown variant `rope`"),
            "{e}"
        );
    }

    #[test]
    fn a_cable_too_short_to_reach_the_resting_load_is_refused() {
        // The pickup is 0.5 m above block 7; the load's centre rests 0.05 m above its top.
        let e = error("[payload]\nattach = \"cable\"\ncable_length_m = 0.49\n");
        assert!(e.contains("payload.cable_length_m"), "{e}");
        assert!(e.contains("0.450 m below payload.pickup"), "{e}");
        // 0.45 m of hang plus 0.05 m of slack is just enough.
        from_toml_str("[payload]\nattach = \"cable\"\ncable_length_m = 0.5\n", "t")
            .expect("reaches");
    }

    #[test]
    fn a_slung_load_is_refused_for_a_mid_air_handover() {
        let e = error("[payload]\nattach = \"cable\"\n[handover]\nmode = \"mid-air\"\n");
        assert!(e.contains("payload.attach"), "{e}");
        assert!(e.contains("mid-air"), "{e}");
    }
}
