//! The MPC's QP, the very one [`super::solver::Qp`] solves by ADMM, written for clarabel
//! (an interior-point solver, pure Rust, already the team allocation's): the baseline the
//! issue asks the own solver to beat (`examples/mpc_bench.rs` times both on the same
//! problems; the test that both agree is in `tests.rs`).
//!
//! Variables per axis, absolute NED: the states `x_k = (p, v, a, j)`, k = 0..N, then the
//! snaps `u_k`, k < N. The cost is the same sum of squares (`½ xᵀPx + qᵀx` with the
//! reference in `q`); the rows, in clarabel's `A x + s = b`: the start and the dynamics
//! (zero cone), the dive cap, the vertical speed and the jerk and snap boxes (non-negative
//! cone), and per step the tilt cone, the thrust ball and the horizontal speed disk
//! (second-order cones). Only `q` and `b` change between solves (the references, the start,
//! the disturbance, the thrust at the estimated mass, the boxes), so the solver is set up
//! once and updated, as an embedded user would; an interior-point solver has no warm start.

use crate::sparse::csc;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus,
    SupportedConeT::{NonnegativeConeT, SecondOrderConeT, ZeroConeT},
};
use glam::DVec3;

use super::solver::{Limits, NX, Qp};

/// clarabel's iteration cap (it converges in about 10–20 here).
const MAX_ITERATIONS: u32 = 200;

/// The QP of one horizon for clarabel, set up once for a horizon, weights and tilt limit.
pub(crate) struct ClarabelQp {
    solver: DefaultSolver<f64>,
    n: usize,
    q: Vec<f64>,
    b: Vec<f64>,
    /// The snaps `u_k` of the last solve (absolute NED) [m/s⁴].
    pub u: Vec<DVec3>,
    /// Interior-point iterations of the last solve.
    pub iterations: u32,
}

/// Index helpers: the variables of axis `j`.
struct Layout {
    n: usize,
}

impl Layout {
    fn per_axis(&self) -> usize {
        NX * (self.n + 1) + self.n
    }
    fn x(&self, j: usize, k: usize, i: usize) -> usize {
        j * self.per_axis() + NX * k + i
    }
    fn u(&self, j: usize, k: usize) -> usize {
        j * self.per_axis() + NX * (self.n + 1) + k
    }
}

impl ClarabelQp {
    /// The QP of `qp`'s horizon, weights and model with `limits`' tilt; `None` if clarabel
    /// refuses the data.
    #[allow(clippy::needless_range_loop)]
    pub fn new(qp: &Qp, limits: &Limits) -> Option<Self> {
        let n = qp.n;
        let l = Layout { n };
        let vars = 3 * l.per_axis();
        // P (upper triangle): the stage weights, the snap weight, the terminal cost (×2).
        let mut p = Vec::new();
        for j in 0..3 {
            for k in 0..n {
                for i in 0..NX {
                    if qp.q[j][i] != 0.0 {
                        p.push((l.x(j, k, i), l.x(j, k, i), 2.0 * qp.q[j][i]));
                    }
                }
                p.push((l.u(j, k), l.u(j, k), 2.0 * qp.r[j]));
            }
            for r in 0..NX {
                for c in r..NX {
                    p.push((l.x(j, n, r), l.x(j, n, c), 2.0 * qp.terminal[j][r][c]));
                }
            }
        }
        // Rows: equalities, then the non-negative rows, then the cones.
        let mut a = Vec::new();
        let mut row = 0;
        for j in 0..3 {
            for i in 0..NX {
                a.push((row, l.x(j, 0, i), 1.0));
                row += 1;
            }
            for k in 0..n {
                for i in 0..NX {
                    a.push((row, l.x(j, k + 1, i), 1.0));
                    for c in 0..NX {
                        if qp.model.a[i][c] != 0.0 {
                            a.push((row, l.x(j, k, c), -qp.model.a[i][c]));
                        }
                    }
                    a.push((row, l.u(j, k), -qp.model.b[i]));
                    row += 1;
                }
            }
        }
        let equalities = row;
        for k in 1..=n {
            a.push((row, l.x(2, k, 2), 1.0)); // a_z ≤ 0.9 g
            a.push((row + 1, l.x(2, k, 1), 1.0)); // v_z ≤ v_z,max
            a.push((row + 2, l.x(2, k, 1), -1.0)); // −v_z ≤ v_z,max
            row += 3;
            for j in 0..3 {
                a.push((row, l.x(j, k, 3), 1.0));
                a.push((row + 1, l.x(j, k, 3), -1.0));
                row += 2;
            }
        }
        for k in 0..n {
            for j in 0..3 {
                a.push((row, l.u(j, k), 1.0));
                a.push((row + 1, l.u(j, k), -1.0));
                row += 2;
            }
        }
        let nonnegative = row - equalities;
        let mut cones = vec![ZeroConeT(equalities), NonnegativeConeT(nonnegative)];
        for k in 1..=n {
            // (tan θ (g − a_z), a_x, a_y) ∈ SOC.
            a.push((row, l.x(2, k, 2), limits.tan_tilt));
            a.push((row + 1, l.x(0, k, 2), -1.0));
            a.push((row + 2, l.x(1, k, 2), -1.0));
            // (f/m̂, a_x, a_y, g − a_z) ∈ SOC.
            a.push((row + 4, l.x(0, k, 2), -1.0));
            a.push((row + 5, l.x(1, k, 2), -1.0));
            a.push((row + 6, l.x(2, k, 2), 1.0));
            // (v_max, v_x, v_y) ∈ SOC.
            a.push((row + 8, l.x(0, k, 1), -1.0));
            a.push((row + 9, l.x(1, k, 1), -1.0));
            row += 10;
            cones.extend([
                SecondOrderConeT(3),
                SecondOrderConeT(4),
                SecondOrderConeT(3),
            ]);
        }
        let p = csc(vars, vars, &mut p);
        let a = csc(row, vars, &mut a);
        let q = vec![0.0; vars];
        let b = vec![0.0; row];
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(MAX_ITERATIONS)
            .time_limit(f64::INFINITY)
            // Presolve would drop rows and forbid the per-solve updates of q and b.
            .presolve_enable(false)
            .build()
            .ok()?;
        let solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).ok()?;
        Some(Self {
            solver,
            n,
            q,
            b,
            u: vec![DVec3::ZERO; n],
            iterations: 0,
        })
    }

    /// Solves `qp`'s problem of now (its references, disturbance and jerk and snap boxes,
    /// which [`Qp::set_boxes`] must have set) from `x0`; `Err` with clarabel's status if it
    /// did not solve.
    // Index loops: `i` and `k` pick the variable, as the layout's formulas do.
    #[allow(clippy::needless_range_loop)]
    pub fn solve(&mut self, qp: &Qp, x0: [DVec3; NX], limits: &Limits) -> Result<(), String> {
        let n = self.n;
        let l = Layout { n };
        self.q.fill(0.0);
        for j in 0..3 {
            for k in 0..n {
                let r = qp.reference_state(k, j);
                for i in 0..NX {
                    self.q[l.x(j, k, i)] = -2.0 * qp.q[j][i] * r[i];
                }
                self.q[l.u(j, k)] = -2.0 * qp.r[j] * qp.nominal_input(k, j);
            }
            let r = qp.reference_state(n, j);
            for i in 0..NX {
                self.q[l.x(j, n, i)] =
                    -2.0 * (0..NX).map(|c| qp.terminal[j][i][c] * r[c]).sum::<f64>();
            }
        }
        let mut row = 0;
        for j in 0..3 {
            for x in x0 {
                self.b[row] = x[j];
                row += 1;
            }
            for _ in 0..n {
                for i in 0..NX {
                    self.b[row] = qp.model.e[i] * qp.disturbance[j];
                    row += 1;
                }
            }
        }
        for k in 1..=n {
            self.b[row] = limits.max_down_m_s2;
            self.b[row + 1] = limits.max_vertical_speed_m_s;
            self.b[row + 2] = limits.max_vertical_speed_m_s;
            row += 3;
            for j in 0..3 {
                self.b[row] = qp.jerk_box(k)[j];
                self.b[row + 1] = qp.jerk_box(k)[j];
                row += 2;
            }
        }
        for k in 0..n {
            for j in 0..3 {
                self.b[row] = qp.snap_box(k)[j];
                self.b[row + 1] = qp.snap_box(k)[j];
                row += 2;
            }
        }
        for _ in 1..=n {
            self.b[row] = limits.tan_tilt * limits.g;
            self.b[row + 3] = limits.max_specific_thrust;
            self.b[row + 6] = limits.g;
            self.b[row + 7] = limits.max_speed_m_s;
            row += 10;
        }
        self.solver
            .update_q(&self.q)
            .and_then(|()| self.solver.update_b(&self.b))
            .map_err(|e| e.to_string())?;
        self.solver.solve();
        let s = &self.solver.solution;
        self.iterations = s.iterations;
        match s.status {
            SolverStatus::Solved => {
                for k in 0..n {
                    self.u[k] = DVec3::new(s.x[l.u(0, k)], s.x[l.u(1, k)], s.x[l.u(2, k)]);
                }
                Ok(())
            }
            status => Err(format!("{status:?}")),
        }
    }
}
