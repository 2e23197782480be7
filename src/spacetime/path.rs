//! Motions in time as chords with a rigorous error bound: another UAV's [`TimedPath`] (an
//! intent's samples, or a trajectory from a start time) cut into [`Chord`]s, and the
//! Bernstein bounds of a trajectory piece's derivatives that size the cuts (the guarantee is
//! [`super`]'s).

use glam::DVec3;

use crate::trajectory::{Piece, Trajectory};

/// Largest distance [m] between a trajectory and the chords it is replaced with.
pub const TRAJECTORY_CHORD_TOLERANCE_M: f64 = 0.01;

/// Most chords one trajectory piece is cut into; past it, the chords' error grows instead
/// (still a rigorous bound).
const MAX_CHORDS_PER_PIECE: f64 = 4096.0;

/// How another UAV will move, as the asker knows it, world time [s] and NED [m].
#[derive(Debug, Clone, PartialEq)]
pub enum TimedPath {
    /// Positions at `start_s + j · step_s`; straight lines at constant speed between, at rest
    /// at the first before `start_s` and at the last after the last sample.
    Samples {
        /// Time of the first sample [s].
        start_s: f64,
        /// Time between samples [s] (> 0).
        step_s: f64,
        /// The samples, NED [m] (at least one).
        points_ned: Vec<DVec3>,
    },
    /// A trajectory whose own time `trajectory.start_time_s()` is world time `start_s`; at
    /// rest at its ends outside its span.
    Trajectory {
        /// The trajectory.
        trajectory: Trajectory,
        /// World time of its start [s].
        start_s: f64,
    },
}

/// One straight piece of a [`TimedPath`]: from `p0` at `t0` to `p1` at `t1`, within `err_m`
/// of the truth at every instant in between.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chord {
    /// Start time [s].
    pub t0_s: f64,
    /// End time [s].
    pub t1_s: f64,
    /// Position at `t0_s`, NED [m].
    pub p0_ned: DVec3,
    /// Position at `t1_s`, NED [m].
    pub p1_ned: DVec3,
    /// Largest distance between the chord and the true path over the piece [m].
    pub err_m: f64,
}

impl Chord {
    /// The chord's position at `t_s` (linear in time).
    pub fn at(&self, t_s: f64) -> DVec3 {
        let dt = self.t1_s - self.t0_s;
        if dt <= 0.0 {
            return self.p0_ned;
        }
        self.p0_ned
            .lerp(self.p1_ned, ((t_s - self.t0_s) / dt).clamp(0.0, 1.0))
    }
}

impl TimedPath {
    /// Position at world time `t_s`, NED [m].
    pub fn at(&self, t_s: f64) -> DVec3 {
        match self {
            TimedPath::Samples {
                start_s,
                step_s,
                points_ned,
            } => {
                let Some(&last) = points_ned.last() else {
                    return DVec3::ZERO;
                };
                let u = (t_s - start_s) / step_s;
                if u.is_nan() || u <= 0.0 {
                    return points_ned[0];
                }
                let j = u.floor() as usize;
                if j + 1 >= points_ned.len() {
                    return last;
                }
                points_ned[j].lerp(points_ned[j + 1], u - j as f64)
            }
            TimedPath::Trajectory {
                trajectory,
                start_s,
            } => {
                trajectory
                    .at(t_s - start_s + trajectory.start_time_s())
                    .position_ned
            }
        }
    }

    /// Upper bound of the speed over all time [m/s].
    pub fn max_speed_m_s(&self) -> f64 {
        match self {
            TimedPath::Samples {
                step_s, points_ned, ..
            } => points_ned
                .windows(2)
                .map(|w| w[0].distance(w[1]) / step_s)
                .fold(0.0, f64::max),
            TimedPath::Trajectory { trajectory, .. } => trajectory
                .pieces()
                .iter()
                .map(|p| derivative_bound(p, 1))
                .fold(0.0, f64::max),
        }
    }

    /// The chords covering `[t0_s, t1_s]` in order, each within its `err_m` of the truth
    /// (trajectories within about [`TRAJECTORY_CHORD_TOLERANCE_M`]).
    pub fn chords(&self, t0_s: f64, t1_s: f64) -> Vec<Chord> {
        // The end time of each chord and its error, in order.
        let mut ends: Vec<(f64, f64)> = Vec::new();
        match self {
            TimedPath::Samples {
                start_s,
                step_s,
                points_ned,
            } => {
                for j in 0..points_ned.len() {
                    let t = start_s + j as f64 * step_s;
                    if t > t0_s && t < t1_s {
                        ends.push((t, 0.0));
                    }
                }
            }
            TimedPath::Trajectory {
                trajectory,
                start_s,
            } => {
                let offset = start_s - trajectory.start_time_s();
                for piece in trajectory.pieces() {
                    let (a, b) = (piece.start_time_s + offset, piece.end_time_s() + offset);
                    if b.min(t1_s) <= a.max(t0_s) {
                        continue;
                    }
                    // Each of the piece's spans cut by its own acceleration bound; before
                    // the first, at rest: one exact chord up to it.
                    for k in 0..BOUND_SPANS {
                        let n = BOUND_SPANS as f64;
                        let (u0, u1) = (k as f64 / n, (k + 1) as f64 / n);
                        let (sa, sb) = (
                            a + u0 * piece.duration_s,
                            if k + 1 == BOUND_SPANS {
                                b
                            } else {
                                a + u1 * piece.duration_s
                            },
                        );
                        let (lo, hi) = (sa.max(t0_s), sb.min(t1_s));
                        if hi <= lo {
                            continue;
                        }
                        if lo > ends.last().map_or(t0_s, |e| e.0) {
                            ends.push((lo, 0.0));
                        }
                        let accel = span_derivative_bound(piece, 2, u0, u1);
                        let span = hi - lo;
                        let m = (span * (accel / (8.0 * TRAJECTORY_CHORD_TOLERANCE_M)).sqrt())
                            .ceil()
                            .clamp(1.0, MAX_CHORDS_PER_PIECE)
                            as usize;
                        let dt = span / m as f64;
                        let err = accel * dt * dt / 8.0;
                        ends.extend((1..=m).map(|j| {
                            let t = if j == m { hi } else { lo + dt * j as f64 };
                            (t, err)
                        }));
                    }
                }
            }
        }
        if ends.last().is_none_or(|e| e.0 < t1_s) {
            ends.push((t1_s, 0.0));
        }
        let mut out = Vec::with_capacity(ends.len());
        let (mut t, mut p) = (t0_s, self.at(t0_s));
        for (tc, err) in ends {
            if tc <= t {
                continue;
            }
            let q = self.at(tc);
            out.push(Chord {
                t0_s: t,
                t1_s: tc,
                p0_ned: p,
                p1_ned: q,
                err_m: err,
            });
            (t, p) = (tc, q);
        }
        if out.is_empty() {
            out.push(Chord {
                t0_s,
                t1_s,
                p0_ned: p,
                p1_ned: p,
                err_m: 0.0,
            });
        }
        out
    }
}

/// Sub-spans of a piece with their own derivative bounds: the Bernstein bound of a short span
/// is close to the true peak (about 1.3 times for the septic's acceleration at 8 spans,
/// against 5.6 times over the whole piece).
const BOUND_SPANS: usize = 8;

/// Upper bound of the norm of a piece's `order`-th time derivative over the whole piece.
pub(crate) fn derivative_bound(piece: &Piece, order: usize) -> f64 {
    (0..BOUND_SPANS)
        .map(|k| {
            let n = BOUND_SPANS as f64;
            span_derivative_bound(piece, order, k as f64 / n, (k + 1) as f64 / n)
        })
        .fold(0.0, f64::max)
}

/// Upper bound of the norm of a piece's `order`-th time derivative for normalised time in
/// `[u0, u1]`: the polynomial re-expanded on the span (`τ = u0 + h s`), differentiated in
/// `s`, and the largest norm of its Bernstein coefficients (it is a convex combination of
/// them), divided by `(h T)^order`.
pub(crate) fn span_derivative_bound(piece: &Piece, order: usize, u0: f64, u1: f64) -> f64 {
    let c = &piece.coeffs;
    let n = c.len() - 1;
    let h = u1 - u0;
    let binom =
        |n: usize, k: usize| -> f64 { (0..k).map(|i| (n - i) as f64 / (i + 1) as f64).product() };
    // Coefficients in s of p(u0 + h s).
    let shifted: Vec<DVec3> = (0..=n)
        .map(|j| {
            (j..=n)
                .map(|k| c[k] * (binom(k, j) * u0.powi((k - j) as i32) * h.powi(j as i32)))
                .sum()
        })
        .collect();
    let degree = n - order;
    // Power-basis coefficients of the derivative in s.
    let a: Vec<DVec3> = (0..=degree)
        .map(|m| {
            let k = m + order;
            let factor: f64 = (m + 1..=k).map(|i| i as f64).product();
            shifted[k] * factor
        })
        .collect();
    let mut best: f64 = 0.0;
    for i in 0..=degree {
        let b: DVec3 = (0..=i)
            .map(|m| a[m] * (binom(i, m) / binom(degree, m)))
            .sum();
        best = best.max(b.length());
    }
    best / (h * piece.duration_s).powi(order as i32)
}
