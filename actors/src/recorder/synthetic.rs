//! A synthetic two-UAV relay mission, made of closed-form curves, to feed the recorder without
//! the simulator: used by the recorder's tests, its cost/size example
//! (`examples/record_synthetic.rs`) and for screenshots of the default layout.
//!
//! It is *not* a simulation: positions follow smooth rest-to-rest curves between the mission
//! points, the "errors", thrust and torques are plausible analytic signals, and the estimated mass
//! is a first-order lag of the true one. Every value is a pure function of the frame index, so
//! two runs give identical records.

use std::borrow::Cow;

use skyrelay::DVec3;
use skyrelay::frames::enu_to_ned;

use super::records::{
    EventKind, EventLevel, EventRecord, FrameRecord, HandoverZoneRecord, LinkInfo, LinkSample,
    MovingObstacleRecord, NamedPoint, ObstacleRecord, PayloadSample, PlanRecord, PointKind,
    SceneRecord, ShapeRecord, UavInfo, UavSample,
};

const GRAVITY: f64 = 9.81;
const UAV_MASS_KG: f64 = 1.5;
const PAYLOAD_MASS_KG: f64 = 0.5;
/// Time constant of the fake estimator [s].
const ESTIMATOR_TAU_S: f64 = 2.0;

/// One piece of a UAV's schedule: fly `path` (ENU) between `t0` and `t1`, in `phase`.
#[derive(Debug, Clone)]
struct Piece {
    t0: f64,
    t1: f64,
    path_enu: Vec<DVec3>,
    phase: &'static str,
}

/// The synthetic mission. Build with [`SyntheticMission::new`], then ask for frames by index.
#[derive(Debug, Clone)]
pub struct SyntheticMission {
    /// The scene (paper-like 22 m cube, nine blocks, a wall, a moving box, two UAVs).
    pub scene: SceneRecord,
    /// One plan per leg.
    pub plans: Vec<PlanRecord>,
    duration_s: f64,
    rate_hz: f64,
    schedules: [Vec<Piece>; 2],
    /// Attach/release times [s] of each UAV.
    attach_s: [f64; 2],
    release_s: [f64; 2],
}

fn p(x: f64, y: f64, z: f64) -> DVec3 {
    DVec3::new(x, y, z)
}

/// Rest-to-rest seventh-order time law `s(τ)`, `τ ∈ [0, 1]`, zero velocity, acceleration and
/// jerk at both ends.
fn septic(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    t.powi(4) * (35.0 - 84.0 * t + 70.0 * t * t - 20.0 * t.powi(3))
}

/// Point at arc-length fraction `s` of a polyline.
fn along(path: &[DVec3], s: f64) -> DVec3 {
    let lengths: Vec<f64> = path.windows(2).map(|w| w[0].distance(w[1])).collect();
    let total: f64 = lengths.iter().sum();
    if path.len() < 2 || total <= 0.0 {
        return path.first().copied().unwrap_or(DVec3::ZERO);
    }
    let mut remaining = s.clamp(0.0, 1.0) * total;
    for (w, &len) in path.windows(2).zip(&lengths) {
        if remaining <= len {
            return w[0].lerp(w[1], if len > 0.0 { remaining / len } else { 0.0 });
        }
        remaining -= len;
    }
    path[path.len() - 1]
}

impl SyntheticMission {
    /// A mission of `duration_s` seconds recorded at `rate_hz` (the schedule is laid out for
    /// 300 s and scaled to `duration_s`).
    pub fn new(duration_s: f64, rate_hz: f64) -> Self {
        let k = duration_s / 300.0;
        let home1 = p(2.0, 3.0, 0.0);
        let home2 = p(20.0, 19.0, 0.0);
        let pickup = p(17.0, 10.0, 14.5);
        let handover = p(11.0, 16.0, 12.0);
        let drop = p(4.0, 18.0, 6.0);

        let up = |q: DVec3, h: f64| q + p(0.0, 0.0, h);
        let legs1 = [
            vec![
                home1,
                up(home1, 5.0),
                p(9.0, 4.0, 12.0),
                up(pickup, 2.0),
                pickup,
            ],
            vec![pickup, up(pickup, 2.0), p(15.0, 15.0, 15.0), handover],
            vec![
                handover,
                up(handover, 2.0),
                p(6.0, 8.0, 9.0),
                up(home1, 3.0),
                home1,
            ],
        ];
        let legs2 = [
            vec![
                home2,
                up(home2, 6.0),
                p(16.0, 19.0, 13.0),
                up(handover, 1.2),
            ],
            vec![up(handover, 1.2), p(7.0, 19.0, 11.0), up(drop, 2.0), drop],
        ];
        let hover = |at: DVec3, t0: f64, t1: f64, phase| Piece {
            t0: t0 * k,
            t1: t1 * k,
            path_enu: vec![at],
            phase,
        };
        let fly = |path: &Vec<DVec3>, t0: f64, t1: f64, phase| Piece {
            t0: t0 * k,
            t1: t1 * k,
            path_enu: path.clone(),
            phase,
        };
        let uav1 = vec![
            hover(home1, 0.0, 5.0, "idle"),
            fly(&legs1[0], 5.0, 85.0, "to_pickup"),
            hover(pickup, 85.0, 100.0, "attach"),
            fly(&legs1[1], 100.0, 165.0, "to_handover"),
            hover(handover, 165.0, 190.0, "handover"),
            fly(&legs1[2], 190.0, 265.0, "return_home"),
            hover(home1, 265.0, 300.0, "landed"),
        ];
        let uav2 = vec![
            hover(home2, 0.0, 95.0, "idle"),
            fly(&legs2[0], 95.0, 170.0, "to_handover"),
            hover(up(handover, 1.2), 170.0, 195.0, "handover"),
            fly(&legs2[1], 195.0, 270.0, "to_drop"),
            hover(drop, 270.0, 300.0, "release"),
        ];

        let plan = |uav: usize, leg: usize, label: &str, path: &Vec<DVec3>, t: f64| {
            let waypoints_ned: Vec<DVec3> = path.iter().map(|&q| enu_to_ned(q)).collect();
            let trajectory_ned = (0..=200)
                .map(|i| enu_to_ned(along(path, septic(f64::from(i) / 200.0))))
                .collect();
            // A fan of "tree" edges around the path, so --record-tree has something to draw.
            let tree_edges_ned = (0..120)
                .map(|i| {
                    let f = f64::from(i) / 120.0;
                    let a = along(path, f);
                    let b = a + p(
                        (f * 17.0).sin() * 2.5,
                        (f * 23.0).cos() * 2.5,
                        (f * 11.0).sin(),
                    );
                    (enu_to_ned(a), enu_to_ned(b))
                })
                .collect();
            PlanRecord {
                uav,
                leg,
                label: label.to_owned(),
                step: (t * k * rate_hz).round() as u64,
                time_s: t * k,
                waypoints_ned,
                trajectory_ned,
                tree_edges_ned,
            }
        };
        let plans = vec![
            plan(0, 0, "home -> pickup", &legs1[0], 0.0),
            plan(0, 1, "pickup -> handover", &legs1[1], 100.0),
            plan(0, 2, "handover -> home", &legs1[2], 190.0),
            plan(1, 0, "home -> handover", &legs2[0], 95.0),
            plan(1, 1, "handover -> drop", &legs2[1], 195.0),
        ];

        let mut obstacles: Vec<ObstacleRecord> = [
            (p(6.0, 6.0, 4.0), p(1.5, 1.5, 4.0), 0.0),
            (p(12.0, 5.0, 3.0), p(2.0, 1.0, 3.0), 0.3),
            (p(17.0, 10.0, 6.5), p(1.5, 1.5, 6.5), 0.0),
            (p(5.0, 13.0, 5.0), p(1.0, 2.0, 5.0), 0.0),
            (p(14.0, 16.0, 2.5), p(2.0, 2.0, 2.5), 0.6),
            (p(19.0, 4.0, 8.0), p(1.0, 1.0, 8.0), 0.0),
            (p(9.0, 19.0, 1.5), p(1.5, 1.0, 1.5), 0.0),
        ]
        .iter()
        .enumerate()
        .map(|(i, &(c, h, yaw))| ObstacleRecord {
            name: format!("block{}", i + 1),
            shape: ShapeRecord::Cuboid {
                // ENU half extents → NED body axes: swap x and y.
                half_extents_m: p(h.y, h.x, h.z),
            },
            center_ned: enu_to_ned(c),
            yaw_rad: yaw,
        })
        .collect();
        obstacles.push(ObstacleRecord {
            name: "tower".into(),
            shape: ShapeRecord::Cylinder {
                radius_m: 1.2,
                half_height_m: 5.0,
            },
            center_ned: enu_to_ned(p(10.0, 11.0, 5.0)),
            yaw_rad: 0.0,
        });
        obstacles.push(ObstacleRecord {
            name: "wall".into(),
            shape: ShapeRecord::Cuboid {
                half_extents_m: p(0.1, 3.0, 3.5),
            },
            center_ned: enu_to_ned(p(15.0, 20.0, 3.5)),
            yaw_rad: 0.0,
        });

        let scene = SceneRecord {
            scenario: "synthetic".into(),
            seed: 0,
            input_fingerprint: 0,
            bounds_ned: Some((
                enu_to_ned(p(0.0, 0.0, 0.0)),
                enu_to_ned(p(22.0, 22.0, 22.0)),
            )),
            obstacles,
            moving_obstacles: vec![MovingObstacleRecord {
                name: "mover1".into(),
                shape: ShapeRecord::Cuboid {
                    half_extents_m: p(0.6, 0.6, 0.6),
                },
            }],
            points: vec![
                NamedPoint {
                    name: "home uav1".into(),
                    kind: PointKind::Home,
                    position_ned: enu_to_ned(home1),
                },
                NamedPoint {
                    name: "home uav2".into(),
                    kind: PointKind::Home,
                    position_ned: enu_to_ned(home2),
                },
                NamedPoint {
                    name: "pickup".into(),
                    kind: PointKind::Pickup,
                    position_ned: enu_to_ned(pickup),
                },
                NamedPoint {
                    name: "handover".into(),
                    kind: PointKind::Handover,
                    position_ned: enu_to_ned(handover),
                },
                NamedPoint {
                    name: "drop".into(),
                    kind: PointKind::Drop,
                    position_ned: enu_to_ned(drop),
                },
            ],
            handover_zones: vec![HandoverZoneRecord {
                name: "handover".into(),
                center_ned: enu_to_ned(handover),
                radius_m: 1.5,
                radius_name: "dsync",
            }],
            uavs: vec![
                UavInfo {
                    name: "uav1".into(),
                    arm_length_m: 0.25,
                    clearance_radius_m: 0.25,
                },
                UavInfo {
                    name: "uav2".into(),
                    arm_length_m: 0.25,
                    clearance_radius_m: 0.25,
                },
            ],
            payload_half_extents_m: Some(p(0.15, 0.15, 0.1)),
            cable_length_m: None,
            team_members: Vec::new(),
            links: vec![
                LinkInfo {
                    name: "uav1->coordinator".into(),
                },
                LinkInfo {
                    name: "coordinator->uav2".into(),
                },
            ],
        };

        Self {
            scene,
            plans,
            duration_s,
            rate_hz,
            schedules: [uav1, uav2],
            attach_s: [92.0 * k, 182.0 * k],
            release_s: [182.0 * k, 280.0 * k],
        }
    }

    /// Number of frames: `duration · rate + 1` (both ends included).
    pub fn frame_count(&self) -> u64 {
        (self.duration_s * self.rate_hz).round() as u64 + 1
    }

    /// Recording rate [Hz].
    pub fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    /// Position (ENU) and phase of UAV `u` at `t`.
    fn pose_enu(&self, u: usize, t: f64) -> (DVec3, &'static str) {
        let schedule = &self.schedules[u];
        let piece = schedule
            .iter()
            .find(|piece| t < piece.t1)
            .unwrap_or(&schedule[schedule.len() - 1]);
        let tau = if piece.t1 > piece.t0 {
            (t - piece.t0) / (piece.t1 - piece.t0)
        } else {
            1.0
        };
        (along(&piece.path_enu, septic(tau)), piece.phase)
    }

    fn holds(&self, u: usize, t: f64) -> bool {
        t >= self.attach_s[u] && t < self.release_s[u]
    }

    /// The frame with index `k` (time `k / rate`).
    pub fn frame(&self, k: u64) -> FrameRecord {
        let t = k as f64 / self.rate_hz;
        let h = 0.05;
        let mut uavs = Vec::with_capacity(2);
        for u in 0..2 {
            let (pos, phase) = self.pose_enu(u, t);
            let (before, _) = self.pose_enu(u, t - h);
            let (after, _) = self.pose_enu(u, t + h);
            let vel = (after - before) / (2.0 * h);
            let acc = (after - 2.0 * pos + before) / (h * h);
            let wobble = (0.7 * t + u as f64).sin() * 0.02 + (3.1 * t).sin() * 0.005;
            let err_enu = vel * 0.08 + DVec3::splat(wobble);
            let holds = self.holds(u, t);
            let true_mass = UAV_MASS_KG + if holds { PAYLOAD_MASS_KG } else { 0.0 };
            let since = |t0: f64| ((t - t0) / ESTIMATOR_TAU_S).max(0.0);
            let est_payload = if t < self.attach_s[u] {
                0.0
            } else if t < self.release_s[u] {
                PAYLOAD_MASS_KG * (1.0 - (-since(self.attach_s[u])).exp())
            } else {
                PAYLOAD_MASS_KG * (-since(self.release_s[u])).exp()
            };
            let noise = 0.004 * (0.9 * t + 1.7 * u as f64).sin();
            // Small-angle attitude that produces the ENU acceleration (NED: pitch forward = north).
            let acc_ned = enu_to_ned(acc);
            let roll = (acc_ned.y / GRAVITY).clamp(-0.5, 0.5);
            let pitch = (-acc_ned.x / GRAVITY).clamp(-0.5, 0.5);
            let yaw = 0.2 * (0.05 * t).sin();
            let thrust = true_mass * (GRAVITY + acc.z);
            uavs.push(UavSample {
                position_ned: enu_to_ned(pos),
                attitude_rpy_rad: p(roll, pitch, yaw),
                desired_position_ned: enu_to_ned(pos + err_enu),
                position_error_ned: enu_to_ned(err_enu),
                velocity_error_ned: enu_to_ned(acc * 0.05 + DVec3::splat(wobble * 0.5)),
                velocity_ned: enu_to_ned(vel),
                desired_velocity_ned: enu_to_ned(vel + acc * 0.05),
                desired_acceleration_ned: acc_ned,
                yaw_reference: p(yaw + 0.01 * wobble, 0.01 * (0.05 * t).cos(), 0.0),
                yaw_and_rate: [yaw, 0.01 * (0.05 * t).cos() + 0.1 * wobble],
                attitude_error_rpy_rad: p(0.01 * wobble, -0.01 * wobble, 0.002 * (t * 0.3).cos()),
                true_mass_kg: true_mass,
                estimated_mass_kg: UAV_MASS_KG + est_payload + noise,
                thrust_n: thrust,
                torque_body_nm: p(0.02 * roll.sin(), 0.02 * pitch.sin(), 0.001 * yaw.cos()),
                phase: Cow::Borrowed(phase),
                holds_payload: holds,
            });
        }
        let holder = (0..2).find(|&u| self.holds(u, t));
        let payload_enu = match holder {
            Some(u) => self.pose_enu(u, t).0 - p(0.0, 0.0, 0.35),
            None if t < self.attach_s[0] => {
                self.pose_enu(0, self.attach_s[0]).0 - p(0.0, 0.0, 0.35)
            }
            None => self.pose_enu(1, self.release_s[1]).0 - p(0.0, 0.0, 0.35),
        };
        let angle = 2.0 * std::f64::consts::PI * t / 60.0;
        let mover = p(11.0 + 4.0 * angle.cos(), 11.0 + 4.0 * angle.sin(), 8.0);
        FrameRecord {
            step: k,
            time_s: t,
            uavs,
            payload: Some(PayloadSample {
                position_ned: enu_to_ned(payload_enu),
                holder,
                cables: Vec::new(),
                team: None,
            }),
            moving_obstacles_ned: vec![enu_to_ned(mover)],
            links: (0..2)
                .map(|l| LinkSample {
                    latency_s: 0.02 + 0.01 * (0.4 * t + l as f64).sin().abs(),
                    dropped_total: (t / (37.0 + 11.0 * l as f64)) as u64,
                })
                .collect(),
        }
    }

    /// The mission's events, in time order.
    pub fn events(&self) -> Vec<EventRecord> {
        let k = self.duration_s / 300.0;
        let ev = |t: f64, level, source: Option<&str>, text: &str| EventRecord {
            step: (t * k * self.rate_hz).round() as u64,
            time_s: t * k,
            level,
            source: source.map(str::to_owned),
            text: text.to_owned(),
            // Markers for the attach and release events of a UAV.
            kind: if text.starts_with("attached") {
                EventKind::Attach
            } else if text.starts_with("released") {
                EventKind::Release
            } else {
                EventKind::Other
            },
            uav: match source {
                Some("uav1") => Some(0),
                Some("uav2") => Some(1),
                _ => None,
            },
        };
        use EventLevel::{Info, Warn};
        vec![
            ev(
                0.0,
                Info,
                None,
                "mission synthetic (seed 0) started: 2 UAVs, 1 payload",
            ),
            ev(
                0.0,
                Info,
                Some("planner"),
                "uav1 leg 0 planned: 5 waypoints, 812 iterations",
            ),
            ev(92.0, Info, Some("uav1"), "attached payload (0.50 kg)"),
            ev(
                95.0,
                Info,
                Some("planner"),
                "uav2 leg 0 planned: 4 waypoints, 455 iterations",
            ),
            ev(
                150.0,
                Info,
                Some("coordinator"),
                "handover requested by uav1",
            ),
            ev(
                151.0,
                Warn,
                Some("link uav1->coordinator"),
                "message delayed 120 ms",
            ),
            ev(
                171.0,
                Info,
                Some("coordinator"),
                "handover granted: uav2 within dsync",
            ),
            ev(182.0, Info, Some("uav1"), "released payload to uav2"),
            ev(182.0, Info, Some("uav2"), "attached payload (0.50 kg)"),
            ev(183.0, Info, Some("coordinator"), "handover confirmed"),
            ev(
                230.0,
                Warn,
                Some("link coordinator->uav2"),
                "message dropped",
            ),
            ev(280.0, Info, Some("uav2"), "released payload at drop"),
            ev(300.0, Info, None, "outcome: delivered in 280.0 s"),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn septic_law_is_rest_to_rest() {
        assert_eq!(septic(0.0), 0.0);
        assert!((septic(1.0) - 1.0).abs() < 1e-12);
        let h = 1e-4;
        assert!(((septic(h) - septic(0.0)) / h).abs() < 1e-6);
        assert!(((septic(1.0) - septic(1.0 - h)) / h).abs() < 1e-6);
    }

    #[test]
    fn frames_are_a_pure_function_of_the_index() {
        let m = SyntheticMission::new(30.0, 50.0);
        assert_eq!(m.frame_count(), 1501);
        assert_eq!(m.frame(700), m.frame(700));
        let f = m.frame(0);
        assert_eq!(f.uavs.len(), m.scene.uavs.len());
        assert_eq!(f.links.len(), m.scene.links.len());
    }

    #[test]
    fn the_payload_changes_hands_once_per_uav() {
        let m = SyntheticMission::new(300.0, 10.0);
        let holders: Vec<Option<usize>> = (0..m.frame_count())
            .filter_map(|k| m.frame(k).payload.map(|p| p.holder))
            .collect();
        let changes = holders.windows(2).filter(|w| w[0] != w[1]).count();
        assert_eq!(changes, 3, "none -> uav1 -> uav2 -> none");
    }
}
