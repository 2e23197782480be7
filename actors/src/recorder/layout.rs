//! Entity paths, shared by the recorder and the blueprint so the two cannot drift apart.
//!
//! ```text
//! world/                      ViewCoordinates (ENU, z up)
//!   bounds                    Boxes3D (wireframe)
//!   obstacles/<name>          Boxes3D | Cylinders3D
//!   movers/<name>             Transform3D (moving) + shape/ (static)
//!   points/<name>             Points3D with label (pickup, handover, drop, homes)
//!   handover_zones/<name>     Ellipsoids3D (the referee's zone: dsync in a relay)
//!   uavs/<uav>                Transform3D (pose) + TransformAxes3D (body axes) + body/,
//!                             rotors/, heading/, label/, clearance/ (sphere, wireframe)
//!   trails/<uav>              LineStrips3D (flown trail: a piece per 0.2 s, each row the
//!                             piece since the sample before; the 3D view shows the rows
//!                             from the start up to the time cursor)
//!   payload_trail             the payload's trail, the same way
//!   payload                   Transform3D + shape/ (label = holder)
//!   payload_cable             LineStrips3D: the cable, holder to load, per frame (a cable
//!                             mission; taut: solid dark, slack: thin grey)
//!   plans/<uav>/legK/         path, waypoints, trajectory, tree (planned: thin, light)
//!   contacts/NNN              Points3D (a safety contact, labelled)
//! plots/<uav>/position       desired and actual x, y, z (ENU) [m]        6 series
//! plots/<uav>/errors         e_p xyz, e_v xyz (ENU), e_η roll-pitch-yaw  9 series
//! plots/<uav>/mass           true and estimated total mass [kg]         2 series
//! plots/<uav>/inputs         u_T [N], τ_b x y z [N m]                   4 series
//! plots/<uav>/velocity       v_d xyz, v xyz (ENU) [m/s]                 6 series
//! plots/<uav>/acceleration   a_d xyz, a xyz, e_a xyz (ENU) [m/s²]       9 series, from frame 2
//! plots/<uav>/yaw            ψ_d, ψ [rad], e_ψ̇ [rad/s], e_ψ̈ [rad/s²]    4 series, from frame 2
//! plots/<uav>/marks/<plot>/<kind>  SeriesPoints on that plot at attach, release, hold,
//!                             fault, contact (plot: position, errors, mass, inputs)
//! plots/distance             one series per UAV pair [m]
//! plots/cable/tension        the cable's tension [N] (a cable mission)
//! plots/cable/swing          its angle from the vertical [deg]
//! plots/team/load_error      a hooked team's load from its path [m] (a team carry)
//! plots/team/load_mass       the load's mass the team flies [kg]
//! plots/links/latency        one series per link [ms], from the first message on every link
//! plots/links/dropped        one series per link
//! events/<source>             TextLog: the story (info and above)
//! details/<source>            TextLog: resends, delays, lost telemetry (debug, trace)
//! ```

use std::collections::BTreeSet;

use super::records::SceneRecord;

/// Root of the 3D scene.
pub const WORLD: &str = "world";
/// Root of the time series.
pub const PLOTS: &str = "plots";
/// Root of the text-log events.
pub const EVENTS: &str = "events";
/// Root of the debug-level text log (kept apart so the story stays readable).
pub const DETAILS: &str = "details";
/// The plots that carry event markers, and the value each marker sits at.
pub const MARK_PLOTS: [&str; 4] = ["position", "errors", "mass", "inputs"];
/// Event source used when an event has none.
pub const MISSION_SOURCE: &str = "mission";

/// Makes `name` a safe single entity-path part: keeps ASCII letters, digits, `_`, `-`;
/// replaces anything else by `_`.
pub fn sanitize(name: &str) -> String {
    let cleaned: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if cleaned.is_empty() {
        "_".to_owned()
    } else {
        cleaned
    }
}

/// Sanitised names, made unique by a numeric suffix where two collide.
fn unique_parts<'a>(names: impl IntoIterator<Item = &'a str>) -> Vec<String> {
    let mut seen = BTreeSet::new();
    names
        .into_iter()
        .map(|name| {
            let base = sanitize(name);
            let mut part = base.clone();
            let mut k = 2;
            while !seen.insert(part.clone()) {
                part = format!("{base}_{k}");
                k += 1;
            }
            part
        })
        .collect()
}

/// All entity-path parts of a scene.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Layout {
    /// One part per UAV, in scene order.
    pub uavs: Vec<String>,
    /// One part per moving obstacle.
    pub movers: Vec<String>,
    /// One part per static obstacle.
    pub obstacles: Vec<String>,
    /// One part per named point.
    pub points: Vec<String>,
    /// One part per handover zone.
    pub zones: Vec<String>,
    /// UAV index pairs `(a, b)`, `a < b`, whose distance is plotted.
    pub pairs: Vec<(usize, usize)>,
}

impl Layout {
    /// Entity names for `scene`.
    pub fn new(scene: &SceneRecord) -> Self {
        let n = scene.uavs.len();
        let pairs = (0..n)
            .flat_map(|a| (a + 1..n).map(move |b| (a, b)))
            .collect();
        Self {
            uavs: unique_parts(scene.uavs.iter().map(|u| u.name.as_str())),
            movers: unique_parts(scene.moving_obstacles.iter().map(|m| m.name.as_str())),
            obstacles: unique_parts(scene.obstacles.iter().map(|o| o.name.as_str())),
            points: unique_parts(scene.points.iter().map(|p| p.name.as_str())),
            zones: unique_parts(scene.handover_zones.iter().map(|z| z.name.as_str())),
            pairs,
        }
    }

    /// `world/uavs/<uav>`.
    pub fn uav(&self, i: usize) -> String {
        format!("{WORLD}/uavs/{}", self.uavs[i])
    }

    /// `world/trails/<uav>`.
    pub fn trail(&self, i: usize) -> String {
        format!("{WORLD}/trails/{}", self.uavs[i])
    }

    /// `world/movers/<name>`.
    pub fn mover(&self, i: usize) -> String {
        format!("{WORLD}/movers/{}", self.movers[i])
    }

    /// `world/plans/<uav>/leg<k>`.
    pub fn plan(&self, uav: usize, leg: usize) -> String {
        format!("{WORLD}/plans/{}/leg{leg}", self.uavs[uav])
    }

    /// `plots/<uav>/<what>`.
    pub fn uav_plot(&self, i: usize, what: &str) -> String {
        format!("{PLOTS}/{}/{what}", self.uavs[i])
    }

    /// `world/payload_cable`: the payload's cable, holder to load (a cable mission).
    pub fn payload_cable(&self) -> String {
        format!("{WORLD}/payload_cable")
    }

    /// `plots/cable/<what>`: the cable's `tension` [N] or `swing` angle [deg].
    pub fn cable_plot(&self, what: &str) -> String {
        format!("{PLOTS}/cable/{what}")
    }

    /// `plots/team/<what>`: a hooked team's `load_error` [m] or `load_mass` [kg].
    pub fn team_plot(&self, what: &str) -> String {
        format!("{PLOTS}/team/{what}")
    }

    /// `plots/distance`: one series per UAV pair.
    pub fn distance(&self) -> String {
        format!("{PLOTS}/distance")
    }

    /// `plots/links/<what>`: one series per link.
    pub fn link_plot(&self, what: &str) -> String {
        format!("{PLOTS}/links/{what}")
    }

    /// `events/<source>`.
    pub fn events(source: Option<&str>) -> String {
        format!("{EVENTS}/{}", sanitize(source.unwrap_or(MISSION_SOURCE)))
    }

    /// `details/<source>` (debug-level events).
    pub fn details(source: Option<&str>) -> String {
        format!("{DETAILS}/{}", sanitize(source.unwrap_or(MISSION_SOURCE)))
    }

    /// `plots/<uav>/marks/<plot>`: the event markers shown on that plot.
    pub fn marks(&self, i: usize, plot: &str) -> String {
        format!("{PLOTS}/{}/marks/{plot}", self.uavs[i])
    }

    /// `world/payload_trail`.
    pub fn payload_trail(&self) -> String {
        format!("{WORLD}/payload_trail")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recorder::records::UavInfo;

    #[test]
    fn sanitize_replaces_path_separators_and_spaces() {
        assert_eq!(sanitize("uav1->coordinator"), "uav1-_coordinator");
        assert_eq!(sanitize("a b/c"), "a_b_c");
        assert_eq!(sanitize(""), "_");
    }

    #[test]
    fn colliding_names_get_unique_parts() {
        let scene = SceneRecord {
            uavs: vec![
                UavInfo {
                    name: "uav 1".into(),
                    arm_length_m: 0.2,
                    clearance_radius_m: 0.2,
                },
                UavInfo {
                    name: "uav/1".into(),
                    arm_length_m: 0.2,
                    clearance_radius_m: 0.2,
                },
            ],
            ..SceneRecord::default()
        };
        let layout = Layout::new(&scene);
        assert_eq!(layout.uavs, vec!["uav_1", "uav_1_2"]);
        assert_eq!(layout.pairs, vec![(0, 1)]);
    }
}
