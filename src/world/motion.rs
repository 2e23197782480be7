//! Moving obstacles: a shape whose centre is a pure function of time.
//!
//! Movers translate only (their yaw is constant), so between two instants where the motion
//! is linear the relative motion UAV–obstacle is a pure translation and parry's
//! `cast_shapes` answers the timed collision question exactly (see
//! [`super::World::is_timed_segment_free`]).

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::WorldError;
use super::shape::{Shape, positive_finite};

/// How a [`Motion::Waypoints`] path continues after its last point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WaypointMode {
    /// Goes back to the first point and starts over (closed polygon).
    #[default]
    Loop,
    /// Reverses along the same points.
    PingPong,
    /// Stops at the last point (and sits at the first point for `t < 0`).
    Stop,
}

/// A motion law: the obstacle centre [m, NED] as a function of time [s].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub enum Motion {
    /// Constant velocity: `c(t) = start + v t`.
    Linear {
        /// Centre at `t = 0`, NED [m].
        start_ned: DVec3,
        /// Velocity, NED [m/s].
        velocity_ned: DVec3,
    },
    /// Constant speed along a polyline through `points_ned`, starting at the first at `t = 0`.
    Waypoints {
        /// Centres to visit, NED [m] (at least 2, consecutive points distinct).
        points_ned: Vec<DVec3>,
        /// Speed along the polyline [m/s] (> 0).
        speed_m_s: f64,
        /// What happens after the last point.
        #[serde(default)]
        mode: WaypointMode,
    },
    /// A horizontal circle: `c(t) = centre + r (cos(φ0 + ω t), sin(φ0 + ω t), 0)`.
    Circular {
        /// Centre of the circle, NED [m].
        center_ned: DVec3,
        /// Radius of the circle [m] (> 0).
        radius_m: f64,
        /// Angular speed [rad/s] (sign gives the direction, positive turns north towards east).
        angular_speed_rad_s: f64,
        /// Angle at `t = 0` [rad], measured from north towards east.
        #[serde(default)]
        phase_rad: f64,
    },
}

impl Motion {
    /// Checks the parameters; `field` prefixes the error path.
    pub fn validate(&self, field: &str) -> Result<(), WorldError> {
        match self {
            Motion::Linear {
                start_ned,
                velocity_ned,
            } => {
                if !start_ned.is_finite() {
                    return Err(WorldError::invalid(
                        format!("{field}.start_ned"),
                        "must be finite",
                    ));
                }
                if !velocity_ned.is_finite() {
                    return Err(WorldError::invalid(
                        format!("{field}.velocity_ned"),
                        "must be finite",
                    ));
                }
            }
            Motion::Waypoints {
                points_ned,
                speed_m_s,
                ..
            } => {
                if points_ned.len() < 2 {
                    return Err(WorldError::invalid(
                        format!("{field}.points_ned"),
                        format!("needs at least 2 points, got {}", points_ned.len()),
                    ));
                }
                for (i, p) in points_ned.iter().enumerate() {
                    if !p.is_finite() {
                        return Err(WorldError::invalid(
                            format!("{field}.points_ned[{i}]"),
                            "must be finite",
                        ));
                    }
                    if i > 0 && p.distance(points_ned[i - 1]) <= 1e-9 {
                        return Err(WorldError::invalid(
                            format!("{field}.points_ned[{i}]"),
                            "repeats the previous point (zero-length leg)",
                        ));
                    }
                }
                positive_finite(&format!("{field}.speed_m_s"), *speed_m_s)?;
            }
            Motion::Circular {
                center_ned,
                radius_m,
                angular_speed_rad_s,
                phase_rad,
            } => {
                if !center_ned.is_finite() {
                    return Err(WorldError::invalid(
                        format!("{field}.center_ned"),
                        "must be finite",
                    ));
                }
                positive_finite(&format!("{field}.radius_m"), *radius_m)?;
                if !angular_speed_rad_s.is_finite() {
                    return Err(WorldError::invalid(
                        format!("{field}.angular_speed_rad_s"),
                        "must be finite",
                    ));
                }
                if !phase_rad.is_finite() {
                    return Err(WorldError::invalid(
                        format!("{field}.phase_rad"),
                        "must be finite",
                    ));
                }
            }
        }
        Ok(())
    }

    /// Centre at time `t_s`, NED [m]. A pure function of time.
    pub fn center_at(&self, t_s: f64) -> DVec3 {
        match self {
            Motion::Linear {
                start_ned,
                velocity_ned,
            } => *start_ned + *velocity_ned * t_s,
            Motion::Waypoints {
                points_ned,
                speed_m_s,
                mode,
            } => {
                let path = Polyline::new(points_ned, *mode);
                path.point_at(path.arc_at(*speed_m_s * t_s))
            }
            Motion::Circular {
                center_ned,
                radius_m,
                angular_speed_rad_s,
                phase_rad,
            } => {
                let a = phase_rad + angular_speed_rad_s * t_s;
                *center_ned + DVec3::new(a.cos(), a.sin(), 0.0) * *radius_m
            }
        }
    }

    /// Upper bound of the obstacle's speed [m/s].
    pub fn max_speed_m_s(&self) -> f64 {
        match self {
            Motion::Linear { velocity_ned, .. } => velocity_ned.length(),
            Motion::Waypoints { speed_m_s, .. } => *speed_m_s,
            Motion::Circular {
                radius_m,
                angular_speed_rad_s,
                ..
            } => radius_m * angular_speed_rad_s.abs(),
        }
    }

    /// An upper bound of how far the centre can get from where it is within `duration_s`
    /// [m]: the speed bound times the duration, and never more than the extent of everywhere
    /// the centre can be (the orbit's diameter, the waypoints' box diagonal).
    pub fn reach_within_m(&self, duration_s: f64) -> f64 {
        let travel = self.max_speed_m_s() * duration_s.max(0.0);
        let extent = match self {
            Motion::Linear { .. } => f64::INFINITY,
            Motion::Waypoints { points_ned, .. } => {
                let lo = points_ned.iter().fold(DVec3::INFINITY, |a, p| a.min(*p));
                let hi = points_ned
                    .iter()
                    .fold(DVec3::NEG_INFINITY, |a, p| a.max(*p));
                lo.distance(hi)
            }
            Motion::Circular { radius_m, .. } => 2.0 * radius_m,
        };
        travel.min(extent)
    }

    /// Splits `[t0_s, t1_s]` into pieces over which the centre is replaced by the chord between
    /// its end positions, each with the largest distance [m] between the true centre and the
    /// chord. Linear and waypoint motion are piecewise linear, so their pieces end at the
    /// waypoint arrival times and have zero error. A circle is cut into arcs of angle `θ`
    /// with `r θ² / 8 ≤ chord_tolerance_m`, the interpolation-error bound of a curve whose
    /// acceleration is `r ω²` (so the bound is rigorous, not an estimate).
    ///
    /// Work bound: an interval that would need more than [`MAX_MOVER_PIECES`] pieces (a fast
    /// mover over a long, slow segment) is one piece whose error is the diameter of
    /// everywhere the centre can be (the orbit's, or the waypoints' extent), still rigorous:
    /// the check becomes conservative, never unbounded.
    pub(crate) fn linear_pieces(
        &self,
        t0_s: f64,
        t1_s: f64,
        chord_tolerance_m: f64,
    ) -> Vec<(f64, f64, f64)> {
        debug_assert!(t1_s >= t0_s);
        match self {
            Motion::Linear { .. } => vec![(t0_s, t1_s, 0.0)],
            Motion::Waypoints {
                points_ned,
                speed_m_s,
                mode,
            } => {
                let path = Polyline::new(points_ned, *mode);
                if path.kinks_between(speed_m_s * t0_s, speed_m_s * t1_s) > MAX_MOVER_PIECES as f64
                {
                    let lo = points_ned.iter().fold(DVec3::INFINITY, |a, p| a.min(*p));
                    let hi = points_ned
                        .iter()
                        .fold(DVec3::NEG_INFINITY, |a, p| a.max(*p));
                    return vec![(t0_s, t1_s, lo.distance(hi))];
                }
                let mut cuts = path.kink_arcs_between(speed_m_s * t0_s, speed_m_s * t1_s);
                cuts.iter_mut().for_each(|s| *s /= speed_m_s);
                let mut pieces = Vec::with_capacity(cuts.len() + 1);
                let mut a = t0_s;
                for t in cuts {
                    if t > a && t < t1_s {
                        pieces.push((a, t, 0.0));
                        a = t;
                    }
                }
                pieces.push((a, t1_s, 0.0));
                pieces
            }
            Motion::Circular {
                radius_m,
                angular_speed_rad_s,
                ..
            } => {
                let omega = angular_speed_rad_s.abs();
                let sweep = omega * (t1_s - t0_s);
                if sweep <= 0.0 {
                    return vec![(t0_s, t1_s, 0.0)];
                }
                let max_angle = (8.0 * chord_tolerance_m / radius_m).sqrt().min(0.5);
                let pieces = (sweep / max_angle).ceil().max(1.0);
                if !pieces.is_finite() || pieces > MAX_MOVER_PIECES as f64 {
                    return vec![(t0_s, t1_s, 2.0 * radius_m)];
                }
                let n = pieces as usize;
                let dt = (t1_s - t0_s) / n as f64;
                let theta = omega * dt;
                let err = radius_m * theta * theta / 8.0;
                (0..n)
                    .map(|k| {
                        let a = t0_s + dt * k as f64;
                        let b = if k + 1 == n { t1_s } else { a + dt };
                        (a, b, err)
                    })
                    .collect()
            }
        }
    }
}

/// Most pieces [`Motion::linear_pieces`] cuts one interval into (each is a shape cast).
pub const MAX_MOVER_PIECES: usize = 4096;

/// Arc-length parametrisation of a waypoint polyline.
struct Polyline<'a> {
    points: &'a [DVec3],
    mode: WaypointMode,
    /// Cumulative arc length at each point of the traversal (closing leg included for `Loop`).
    cumulative: Vec<f64>,
}

impl<'a> Polyline<'a> {
    fn new(points: &'a [DVec3], mode: WaypointMode) -> Self {
        let mut cumulative = Vec::with_capacity(points.len() + 1);
        let mut s = 0.0;
        cumulative.push(0.0);
        for w in points.windows(2) {
            s += w[0].distance(w[1]);
            cumulative.push(s);
        }
        if mode == WaypointMode::Loop
            && let (Some(first), Some(last)) = (points.first(), points.last())
        {
            s += last.distance(*first);
            cumulative.push(s);
        }
        Polyline {
            points,
            mode,
            cumulative,
        }
    }

    fn length(&self) -> f64 {
        self.cumulative.last().copied().unwrap_or(0.0)
    }

    /// Length of one period of the motion in arc length (None: no period, `Stop`).
    fn period(&self) -> Option<f64> {
        match self.mode {
            WaypointMode::Loop => Some(self.length()),
            WaypointMode::PingPong => Some(2.0 * self.length()),
            WaypointMode::Stop => None,
        }
    }

    /// Arc position along one traversal for a travelled distance `d` (any sign).
    fn arc_at(&self, d: f64) -> f64 {
        let l = self.length();
        if l <= 0.0 {
            return 0.0;
        }
        match self.mode {
            WaypointMode::Loop => d.rem_euclid(l),
            WaypointMode::PingPong => {
                let u = d.rem_euclid(2.0 * l);
                if u <= l { u } else { 2.0 * l - u }
            }
            WaypointMode::Stop => d.clamp(0.0, l),
        }
    }

    fn point_at(&self, s: f64) -> DVec3 {
        let n = self.points.len();
        let legs = self.cumulative.len() - 1;
        // Last leg whose start is at or before s.
        let i = self.cumulative[..legs]
            .partition_point(|&c| c <= s)
            .saturating_sub(1);
        let a = self.points[i % n];
        let b = self.points[(i + 1) % n];
        let len = self.cumulative[i + 1] - self.cumulative[i];
        let f = if len > 0.0 {
            ((s - self.cumulative[i]) / len).clamp(0.0, 1.0)
        } else {
            0.0
        };
        a.lerp(b, f)
    }

    /// An upper bound on the number of [`Polyline::kink_arcs_between`] `d0` and `d1`,
    /// computed without listing them.
    fn kinks_between(&self, d0: f64, d1: f64) -> f64 {
        match self.period() {
            None => self.cumulative.len() as f64,
            Some(period) if period > 0.0 => {
                let periods = ((d1 - d0) / period).abs() + 2.0;
                periods * 2.0 * self.cumulative.len() as f64
            }
            Some(_) => 0.0,
        }
    }

    /// Travelled distances in `(d0, d1)` at which the motion changes direction (a vertex).
    fn kink_arcs_between(&self, d0: f64, d1: f64) -> Vec<f64> {
        let mut out = Vec::new();
        match self.period() {
            None => {
                out.extend(
                    self.cumulative
                        .iter()
                        .copied()
                        .filter(|&s| s > d0 && s < d1),
                );
            }
            Some(period) => {
                if period <= 0.0 {
                    return out;
                }
                // Kinks within one period, in travelled distance from the period's start.
                let mut kinks: Vec<f64> = self.cumulative.clone();
                if self.mode == WaypointMode::PingPong {
                    let l = self.length();
                    kinks.extend(self.cumulative.iter().rev().skip(1).map(|s| 2.0 * l - s));
                }
                let first = (d0 / period).floor() as i64;
                let last = (d1 / period).floor() as i64;
                for m in first..=last {
                    let base = m as f64 * period;
                    out.extend(kinks.iter().map(|k| base + k).filter(|&s| s > d0 && s < d1));
                }
                out.sort_by(f64::total_cmp);
                out.dedup();
            }
        }
        out
    }
}

/// An obstacle moving along a [`Motion`]; it keeps a constant yaw.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MovingObstacle {
    /// Name shown in errors and recordings.
    pub name: String,
    /// Geometry in the local frame.
    pub shape: Shape,
    /// How the centre moves.
    pub motion: Motion,
    /// Constant rotation about the NED down axis [rad].
    #[serde(default)]
    pub yaw_rad: f64,
}

impl MovingObstacle {
    /// Centre at time `t_s`, NED [m].
    pub fn center_at(&self, t_s: f64) -> DVec3 {
        self.motion.center_at(t_s)
    }

    /// The obstacle as a static one, where it is at time `t_s`.
    pub fn obstacle_at(&self, t_s: f64) -> super::Obstacle {
        super::Obstacle {
            name: self.name.clone(),
            shape: self.shape,
            center_ned: self.center_at(t_s),
            yaw_rad: self.yaw_rad,
        }
    }

    /// Checks shape, motion and yaw; `field` prefixes the error path.
    pub fn validate(&self, field: &str) -> Result<(), WorldError> {
        self.shape.validate(&format!("{field}.shape"))?;
        self.motion.validate(&format!("{field}.motion"))?;
        if !self.yaw_rad.is_finite() {
            return Err(WorldError::invalid(
                format!("{field}.yaw_rad"),
                "must be finite",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(mode: WaypointMode) -> Motion {
        Motion::Waypoints {
            points_ned: vec![DVec3::ZERO, DVec3::X * 2.0, DVec3::new(2.0, 2.0, 0.0)],
            speed_m_s: 1.0,
            mode,
        }
    }

    #[test]
    fn waypoint_motion_visits_points_at_constant_speed() {
        let m = square(WaypointMode::Loop);
        assert!(m.center_at(0.0).distance(DVec3::ZERO) < 1e-12);
        assert!(m.center_at(1.0).distance(DVec3::X) < 1e-12);
        assert!(m.center_at(3.0).distance(DVec3::new(2.0, 1.0, 0.0)) < 1e-12);
        // Loop closes with the diagonal back to the start (length 2√2), period 4 + 2√2.
        let period = 4.0 + 8f64.sqrt();
        assert!(m.center_at(period + 1.0).distance(DVec3::X) < 1e-9);
        assert!(m.center_at(-1.0).distance(m.center_at(period - 1.0)) < 1e-9);
    }

    #[test]
    fn ping_pong_reverses_and_stop_holds_the_last_point() {
        let p = square(WaypointMode::PingPong);
        assert!(p.center_at(5.0).distance(DVec3::new(2.0, 1.0, 0.0)) < 1e-12);
        assert!(p.center_at(8.0).distance(DVec3::ZERO) < 1e-12);
        let s = square(WaypointMode::Stop);
        assert!(s.center_at(100.0).distance(DVec3::new(2.0, 2.0, 0.0)) < 1e-12);
        assert!(s.center_at(-5.0).distance(DVec3::ZERO) < 1e-12);
    }

    #[test]
    fn waypoint_pieces_end_at_vertex_arrivals() {
        let p = square(WaypointMode::PingPong);
        let pieces = p.linear_pieces(1.0, 7.0, 0.01);
        let cuts: Vec<f64> = pieces.iter().map(|x| x.0).collect();
        assert_eq!(cuts, vec![1.0, 2.0, 4.0, 6.0]);
        // Inside each piece the motion is the chord: the midpoint is the mean of the ends.
        for (a, b, err) in pieces {
            assert_eq!(err, 0.0);
            let mid = p.center_at(0.5 * (a + b));
            let chord = 0.5 * (p.center_at(a) + p.center_at(b));
            assert!(mid.distance(chord) < 1e-9, "{a}..{b}");
        }
    }

    #[test]
    fn circular_pieces_bound_the_chord_error() {
        let m = Motion::Circular {
            center_ned: DVec3::new(5.0, 5.0, -3.0),
            radius_m: 4.0,
            angular_speed_rad_s: 1.3,
            phase_rad: 0.2,
        };
        assert!((m.center_at(0.0).distance(DVec3::new(5.0, 5.0, -3.0)) - 4.0).abs() < 1e-12);
        for (a, b, err) in m.linear_pieces(0.0, 10.0, 0.01) {
            assert!(err <= 0.01 + 1e-12);
            for k in 0..=10 {
                let f = k as f64 / 10.0;
                let t = a + (b - a) * f;
                let chord = m.center_at(a).lerp(m.center_at(b), f);
                assert!(m.center_at(t).distance(chord) <= err + 1e-12);
            }
        }
        assert!((m.max_speed_m_s() - 5.2).abs() < 1e-12);
    }

    #[test]
    fn a_long_interval_is_one_conservative_piece_not_millions() {
        let circle = Motion::Circular {
            center_ned: DVec3::ZERO,
            radius_m: 2.0,
            angular_speed_rad_s: 60.0,
            phase_rad: 0.0,
        };
        let p = circle.linear_pieces(0.0, 36_000.0, 0.01);
        assert_eq!(p.len(), 1);
        assert_eq!(p[0].2, 4.0, "the orbit's diameter bounds the chord error");
        assert!(
            circle.linear_pieces(0.0, 1.0, 0.01).len() > 1,
            "short: cut finely"
        );
        let shuttle = Motion::Waypoints {
            points_ned: vec![DVec3::ZERO, DVec3::X * 0.01],
            speed_m_s: 100.0,
            mode: WaypointMode::PingPong,
        };
        let p = shuttle.linear_pieces(0.0, 36_000.0, 0.01);
        assert_eq!(p.len(), 1);
        assert!(
            (p[0].2 - 0.01).abs() < 1e-12,
            "the waypoints' extent: {}",
            p[0].2
        );
        let short = shuttle.linear_pieces(0.0, 0.001, 0.01);
        assert!(short.len() > 1 && short.iter().all(|q| q.2 == 0.0));
        assert!(short.len() <= MAX_MOVER_PIECES);
    }

    #[test]
    fn invalid_motion_names_the_field() {
        let m = Motion::Waypoints {
            points_ned: vec![DVec3::ZERO],
            speed_m_s: 1.0,
            mode: WaypointMode::Loop,
        };
        let e = m.validate("moving[0].motion").expect_err("one point");
        assert!(e.to_string().contains("moving[0].motion.points_ned"), "{e}");
        let m = Motion::Circular {
            center_ned: DVec3::ZERO,
            radius_m: -1.0,
            angular_speed_rad_s: 1.0,
            phase_rad: 0.0,
        };
        assert!(
            m.validate("c")
                .expect_err("negative")
                .to_string()
                .contains("c.radius_m")
        );
    }
}
