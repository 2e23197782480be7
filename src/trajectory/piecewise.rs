//! The piecewise trajectory: a chain of septic-degree [`Piece`]s in time, sampled for the
//! controller, and the route builder that times a UAV's legs.

use glam::DVec3;

use super::*;

/// One polynomial piece: `p(τ) = Σₖ coeffs[k] τᵏ`, `τ = (t − start_time_s)/duration_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Piece {
    /// Start time [s].
    pub start_time_s: f64,
    /// Duration `T` [s], > 0.
    pub duration_s: f64,
    /// Coefficients in normalised time, NED [m].
    pub coeffs: [DVec3; 8],
}

impl Piece {
    /// A piece that holds `position_ned` at rest.
    pub fn hold(position_ned: DVec3, start_time_s: f64, duration_s: f64) -> Self {
        let mut coeffs = [DVec3::ZERO; 8];
        coeffs[0] = position_ned;
        Self {
            start_time_s,
            duration_s,
            coeffs,
        }
    }

    /// End time [s].
    pub fn end_time_s(&self) -> f64 {
        self.start_time_s + self.duration_s
    }

    /// Position and its first three time derivatives at normalised time `tau` (clamped to [0, 1]).
    pub fn eval_tau(&self, tau: f64) -> [DVec3; 4] {
        let tau = tau.clamp(0.0, 1.0);
        // Horner for the polynomial and its three derivatives at once.
        let mut d = [DVec3::ZERO; 4];
        for k in (0..8).rev() {
            d[3] = d[3] * tau + d[2];
            d[2] = d[2] * tau + d[1];
            d[1] = d[1] * tau + d[0];
            d[0] = d[0] * tau + self.coeffs[k];
        }
        // d[m] is the m-th derivative divided by m!; chain rule dτ/dt = 1/T.
        let inv_t = 1.0 / self.duration_s;
        [
            d[0],
            d[1] * inv_t,
            d[2] * (2.0 * inv_t * inv_t),
            d[3] * (6.0 * inv_t * inv_t * inv_t),
        ]
    }

    /// Position, velocity, acceleration, jerk at time `t_s` (clamped to the piece).
    pub fn eval(&self, t_s: f64) -> [DVec3; 4] {
        self.eval_tau((t_s - self.start_time_s) / self.duration_s)
    }

    /// Snap and crackle (the fourth and fifth time derivatives) at time `t_s` (clamped to
    /// the piece) [m/s⁴], [m/s⁵]: what a reference for a UAV whose slung load follows this
    /// piece needs (`control::slung`).
    pub fn snap_crackle(&self, t_s: f64) -> [DVec3; 2] {
        let tau = ((t_s - self.start_time_s) / self.duration_s).clamp(0.0, 1.0);
        // Σ_k c_k k!/(k−m)! τ^(k−m) for m = 4, 5, by Horner on the shifted coefficients.
        let derivative = |m: usize| {
            let mut d = DVec3::ZERO;
            for k in (m..8).rev() {
                let falling: f64 = ((k - m + 1)..=k).map(|j| j as f64).product();
                d = d * tau + self.coeffs[k] * falling;
            }
            d / self.duration_s.powi(m as i32)
        };
        [derivative(4), derivative(5)]
    }
}

/// A piecewise-polynomial reference trajectory in the world NED frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    pub(super) pieces: Vec<Piece>,
    pub(super) waypoints: Vec<DVec3>,
    pub(super) start_time_s: f64,
    pub(super) start_point: DVec3,
    pub(super) end_point: DVec3,
    pub(super) law: TimeLaw,
    pub(super) refinements: usize,
    pub(super) straight_segments: usize,
}

impl Trajectory {
    /// Builds from pieces that are contiguous in time. `waypoints` are the points it passes.
    pub(super) fn from_pieces(
        pieces: Vec<Piece>,
        waypoints: Vec<DVec3>,
        start_time_s: f64,
        law: TimeLaw,
    ) -> Self {
        let start_point = waypoints.first().copied().unwrap_or(DVec3::ZERO);
        let end_point = waypoints.last().copied().unwrap_or(start_point);
        debug_assert!(
            pieces
                .windows(2)
                .all(|w| (w[0].end_time_s() - w[1].start_time_s).abs() < 1e-9),
            "pieces must be contiguous"
        );
        Self {
            pieces,
            waypoints,
            start_time_s,
            start_point,
            end_point,
            law,
            refinements: 0,
            straight_segments: 0,
        }
    }

    /// A trajectory that holds `position_ned` for `duration_s` (≥ 0) from `start_time_s`.
    pub fn hold(position_ned: DVec3, start_time_s: f64, duration_s: f64) -> Self {
        let pieces = if duration_s > 0.0 {
            vec![Piece::hold(position_ned, start_time_s, duration_s)]
        } else {
            Vec::new()
        };
        Self::from_pieces(pieces, vec![position_ned], start_time_s, TimeLaw::Septic)
    }

    /// The reference at time `t_s`: at rest at the start point before the start, at rest at
    /// the end point after the end. Yaw is 0.
    pub fn at(&self, t_s: f64) -> ReferenceSample {
        if self.pieces.is_empty() || t_s <= self.start_time_s {
            return ReferenceSample::hold(self.start_point);
        }
        if t_s >= self.end_time_s() {
            return ReferenceSample::hold(self.end_point);
        }
        // Last piece that starts at or before t.
        let index = self
            .pieces
            .partition_point(|p| p.start_time_s <= t_s)
            .saturating_sub(1);
        let [p, v, a, j] = self.pieces[index].eval(t_s);
        ReferenceSample {
            position_ned: p,
            velocity_ned: v,
            acceleration_ned: a,
            jerk_ned: j,
            ..ReferenceSample::default()
        }
    }

    /// Snap and crackle at time `t_s` [m/s⁴], [m/s⁵]; zero outside the trajectory, where
    /// [`Trajectory::at`] holds still.
    pub fn snap_crackle_at(&self, t_s: f64) -> [DVec3; 2] {
        if self.pieces.is_empty() || t_s <= self.start_time_s || t_s >= self.end_time_s() {
            return [DVec3::ZERO; 2];
        }
        let index = self
            .pieces
            .partition_point(|p| p.start_time_s <= t_s)
            .saturating_sub(1);
        self.pieces[index].snap_crackle(t_s)
    }

    /// Start time [s].
    pub fn start_time_s(&self) -> f64 {
        self.start_time_s
    }

    /// Duration [s].
    pub fn duration_s(&self) -> f64 {
        self.pieces.iter().map(|p| p.duration_s).sum()
    }

    /// End time [s].
    pub fn end_time_s(&self) -> f64 {
        self.pieces
            .last()
            .map_or(self.start_time_s, Piece::end_time_s)
    }

    /// First point (NED) [m].
    pub fn start_point(&self) -> DVec3 {
        self.start_point
    }

    /// Last point (NED) [m].
    pub fn end_point(&self) -> DVec3 {
        self.end_point
    }

    /// The waypoints the trajectory passes through (after any refinement), NED [m].
    pub fn waypoints(&self) -> &[DVec3] {
        &self.waypoints
    }

    /// The polynomial pieces (holds included).
    pub fn pieces(&self) -> &[Piece] {
        &self.pieces
    }

    /// The law that produced this trajectory (septic when minimum snap fell back).
    pub fn law(&self) -> TimeLaw {
        self.law
    }

    /// Midpoint-insertion rounds the minimum-snap law needed (0 for septic).
    pub fn refinements(&self) -> usize {
        self.refinements
    }

    /// Minimum snap: segments that still collided after the refinements and are flown
    /// straight, rest to rest, with the septic law (0 for a fully smooth curve).
    pub fn straight_segments(&self) -> usize {
        self.straight_segments
    }

    /// `n` (≥ 2) positions evenly spaced in time from start to end, for drawing.
    pub fn sample_polyline(&self, n: usize) -> Vec<DVec3> {
        let n = n.max(2);
        let t0 = self.start_time_s;
        let span = self.end_time_s() - t0;
        (0..n)
            .map(|i| self.at(t0 + span * i as f64 / (n - 1) as f64).position_ned)
            .collect()
    }

    /// Largest speed [m/s] and acceleration norm [m/s²] over `samples_per_piece` samples of
    /// every piece.
    pub fn peak_speed_and_acceleration(&self, samples_per_piece: usize) -> (f64, f64) {
        timing::peaks(&self.pieces, samples_per_piece)
    }

    /// The same trajectory delayed by `dt_s`.
    pub fn shifted(mut self, dt_s: f64) -> Self {
        self.start_time_s += dt_s;
        for p in &mut self.pieces {
            p.start_time_s += dt_s;
        }
        self
    }

    /// Appends a hold at the end point for `duration_s` (≥ 0).
    pub fn append_hold(&mut self, duration_s: f64) {
        if duration_s > 0.0 {
            let t = self.end_time_s();
            self.pieces.push(Piece::hold(self.end_point, t, duration_s));
        }
    }

    /// Appends `next`, moved in time to start where `self` ends. Its start point must be
    /// `self`'s end point (within 1 mm).
    pub fn append(&mut self, next: Trajectory) -> Result<(), TrajectoryError> {
        let gap_m = next.start_point.distance(self.end_point);
        if gap_m.is_nan() || gap_m > 1e-3 {
            return Err(TrajectoryError::Discontinuous { gap_m });
        }
        let dt = self.end_time_s() - next.start_time_s;
        let next = next.shifted(dt);
        self.pieces.extend(next.pieces);
        self.waypoints.extend(next.waypoints.into_iter().skip(1));
        self.end_point = next.end_point;
        self.refinements += next.refinements;
        self.straight_segments += next.straight_segments;
        if next.law == TimeLaw::MinimumSnap {
            self.law = TimeLaw::MinimumSnap;
        }
        Ok(())
    }

    /// Builds one leg with the configured law: `waypoints` (NED) flown in `leg_duration_s`
    /// (split as configured), starting at `start_time_s`.
    ///
    /// * Septic: every straight segment is checked with `is_segment_free` (error if not);
    ///   segments too fast for the limits are slowed down, so the leg can last longer than
    ///   `leg_duration_s`.
    /// * Minimum snap: see [`Trajectory::minimum_snap_with`]: refined where it would collide,
    ///   and segments that still collide are flown straight with the septic law.
    pub fn build(
        config: &TrajectoryConfig,
        waypoints: &[DVec3],
        leg_duration_s: f64,
        start_time_s: f64,
        is_segment_free: &dyn Fn(DVec3, DVec3) -> bool,
    ) -> Result<Trajectory, TrajectoryError> {
        config.validate()?;
        match config.law {
            TimeLaw::Septic => {
                septic::check_segments(waypoints, is_segment_free)?;
                let durations = split_durations(waypoints, leg_duration_s, config.split)?;
                let durations =
                    timing::stretch_septic_durations(waypoints, &durations, &config.limits());
                Trajectory::septic(waypoints, &durations, start_time_s)
            }
            TimeLaw::MinimumSnap => Trajectory::minimum_snap_with(
                waypoints,
                leg_duration_s,
                start_time_s,
                &config.minimum_snap_options(),
                is_segment_free,
            ),
        }
    }

    /// Builds one UAV's whole route: `legs` (each a waypoint list, NED, each leg starting
    /// where the previous ended) flown in `config.total_time_s`, with a hold of
    /// `config.pause_s` at every junction between legs (take and put, in the paper's
    /// mission). The motion time `total − pauses` is split over all segments of all legs as
    /// configured (the report: equally over every segment), so each leg receives the sum of
    /// its segments' shares.
    pub fn build_route(
        config: &TrajectoryConfig,
        legs: &[Vec<DVec3>],
        start_time_s: f64,
        is_segment_free: &dyn Fn(DVec3, DVec3) -> bool,
    ) -> Result<Route, TrajectoryError> {
        config.validate()?;
        let Some(first_leg) = legs.first() else {
            return Err(TrajectoryError::TooFewWaypoints { got: 0 });
        };
        let pauses = config.pause_s * (legs.len() - 1) as f64;
        let motion_s = config.total_time_s - pauses;
        if motion_s.is_nan() || motion_s <= 0.0 {
            return Err(TrajectoryError::InvalidConfig {
                field: "pause_s",
                problem: format!(
                    "pauses ({pauses} s) leave no time for motion in total_time_s = {} s",
                    config.total_time_s
                ),
            });
        }
        // Shares over the concatenated route, then summed per leg.
        let mut all: Vec<DVec3> = Vec::new();
        let mut segments_per_leg = Vec::with_capacity(legs.len());
        for leg in legs {
            if leg.len() < 2 {
                return Err(TrajectoryError::TooFewWaypoints { got: leg.len() });
            }
            if let Some(last) = all.last()
                && last.distance(leg[0]) > 1e-3
            {
                return Err(TrajectoryError::Discontinuous {
                    gap_m: last.distance(leg[0]),
                });
            }
            let skip = usize::from(!all.is_empty());
            all.extend(leg.iter().skip(skip));
            segments_per_leg.push(leg.len() - 1);
        }
        let shares = split_durations(&all, motion_s, config.split)?;
        let mut route = Trajectory::hold(first_leg[0], start_time_s, 0.0);
        let mut leg_times = Vec::with_capacity(legs.len());
        let mut offset = 0;
        for (i, leg) in legs.iter().enumerate() {
            let n = segments_per_leg[i];
            let leg_s: f64 = shares[offset..offset + n].iter().sum();
            offset += n;
            let t0 = route.end_time_s();
            let leg_traj = Trajectory::build(config, leg, leg_s, t0, is_segment_free)?;
            route.append(leg_traj)?;
            let t1 = route.end_time_s();
            if i + 1 < legs.len() {
                route.append_hold(config.pause_s);
            }
            leg_times.push(LegTiming {
                start_time_s: t0,
                arrival_time_s: t1,
                departure_time_s: route.end_time_s(),
            });
        }
        Ok(Route {
            trajectory: route,
            legs: leg_times,
        })
    }
}

/// When each leg of a route starts and ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegTiming {
    /// Time the leg's motion starts [s].
    pub start_time_s: f64,
    /// Time the leg's last waypoint is reached [s].
    pub arrival_time_s: f64,
    /// Time the pause after the leg ends (= arrival for the last leg) [s].
    pub departure_time_s: f64,
}

/// A whole route: the trajectory and the timing of each leg.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    /// The route's trajectory, pauses included.
    pub trajectory: Trajectory,
    /// Timing per leg, in order.
    pub legs: Vec<LegTiming>,
}

/// Rejects NaN/infinite waypoints and lists with fewer than two points.
pub(crate) fn check_waypoints(waypoints: &[DVec3]) -> Result<(), TrajectoryError> {
    if waypoints.len() < 2 {
        return Err(TrajectoryError::TooFewWaypoints {
            got: waypoints.len(),
        });
    }
    if let Some((index, point)) = waypoints.iter().enumerate().find(|(_, p)| !p.is_finite()) {
        return Err(TrajectoryError::NonFiniteWaypoint {
            index,
            point: *point,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn free(_: DVec3, _: DVec3) -> bool {
        true
    }

    fn paper_like_legs() -> Vec<Vec<DVec3>> {
        let home = DVec3::new(0.0, 0.0, -0.5);
        let take = DVec3::new(10.0, 17.0, -14.5);
        let put = DVec3::new(15.0, 10.0, -16.5);
        vec![
            vec![
                home,
                DVec3::new(3.0, 4.0, -5.0),
                DVec3::new(10.0, 17.0, -19.5),
                take,
            ],
            vec![take, DVec3::new(15.0, 10.0, -21.5), put],
            vec![put, DVec3::new(5.0, 5.0, -8.0), home],
        ]
    }

    #[test]
    fn route_lasts_total_time_with_pauses_at_take_and_put() {
        let config = TrajectoryConfig::default();
        let route =
            Trajectory::build_route(&config, &paper_like_legs(), 10.0, &free).expect("route");
        let t = &route.trajectory;
        assert!(
            (t.duration_s() - 180.0).abs() < 1e-9,
            "duration {}",
            t.duration_s()
        );
        assert!((t.end_time_s() - 190.0).abs() < 1e-9);
        assert_eq!(route.legs.len(), 3);
        for leg in &route.legs[..2] {
            assert!((leg.departure_time_s - leg.arrival_time_s - 5.0).abs() < 1e-9);
            // At rest at the take/put point during the pause.
            let mid = t.at(0.5 * (leg.arrival_time_s + leg.departure_time_s));
            assert_eq!(mid.velocity_ned, DVec3::ZERO);
        }
        let take = t.at(route.legs[0].arrival_time_s + 1.0).position_ned;
        assert!(take.distance(DVec3::new(10.0, 17.0, -14.5)) < 1e-12);
        // Equal split: the 7 segments of the route share 170 s, every one the same.
        for piece in t.pieces().iter().filter(|p| p.coeffs[4] != DVec3::ZERO) {
            assert!((piece.duration_s - 170.0 / 7.0).abs() < 1e-9);
        }
        assert_eq!(t.pieces().len(), 7 + 2);
    }

    #[test]
    fn reference_is_at_rest_before_start_and_after_end() {
        let w = [DVec3::ZERO, DVec3::new(1.0, 2.0, -3.0)];
        let t = Trajectory::septic(&w, &[4.0], 2.0).expect("septic");
        assert_eq!(t.at(-100.0), ReferenceSample::hold(w[0]));
        assert_eq!(t.at(2.0), ReferenceSample::hold(w[0]));
        assert_eq!(t.at(6.0), ReferenceSample::hold(w[1]));
        assert_eq!(t.at(1e9), ReferenceSample::hold(w[1]));
    }

    #[test]
    fn append_rejects_a_gap_and_shifts_time() {
        let a = Trajectory::septic(&[DVec3::ZERO, DVec3::X], &[2.0], 0.0).expect("a");
        let b = Trajectory::septic(&[DVec3::X, DVec3::Y], &[3.0], 50.0).expect("b");
        let c = Trajectory::septic(&[DVec3::Z, DVec3::Y], &[3.0], 50.0).expect("c");
        let mut ab = a.clone();
        ab.append(b).expect("append");
        assert!((ab.end_time_s() - 5.0).abs() < 1e-12);
        assert_eq!(ab.waypoints(), &[DVec3::ZERO, DVec3::X, DVec3::Y]);
        let mut ac = a;
        assert!(matches!(
            ac.append(c),
            Err(TrajectoryError::Discontinuous { .. })
        ));
    }

    #[test]
    fn config_validation_names_the_field() {
        let config = TrajectoryConfig {
            total_time_s: -1.0,
            ..TrajectoryConfig::default()
        };
        match config.validate() {
            Err(TrajectoryError::InvalidConfig { field, .. }) => assert_eq!(field, "total_time_s"),
            other => panic!("unexpected {other:?}"),
        }
        let config = TrajectoryConfig {
            pause_s: 100.0,
            ..TrajectoryConfig::default()
        };
        let err = Trajectory::build_route(&config, &paper_like_legs(), 0.0, &free);
        assert!(matches!(
            err,
            Err(TrajectoryError::InvalidConfig {
                field: "pause_s",
                ..
            })
        ));
    }

    #[test]
    fn sample_polyline_starts_and_ends_at_the_endpoints() {
        let w = [
            DVec3::ZERO,
            DVec3::new(4.0, 0.0, 0.0),
            DVec3::new(4.0, 4.0, 0.0),
        ];
        let t = Trajectory::septic(&w, &[2.0, 2.0], 0.0).expect("septic");
        let line = t.sample_polyline(11);
        assert_eq!(line.len(), 11);
        assert_eq!(line[0], w[0]);
        assert_eq!(line[10], w[2]);
        assert_eq!(line[5], w[1]);
    }
}
