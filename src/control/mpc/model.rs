//! One axis of the MPC's model: the quadruple integrator `(p, v, a, j)` under a snap held
//! over the step, exact, and its Riccati recursion (a step, and the discrete algebraic
//! Riccati solution used as the terminal cost). The QP and its solver: [`super::solver`].

/// Number of states per axis: `(p, v, a, j)`.
pub(crate) const NX: usize = 4;
/// One axis' state `(p, v, a, j)`.
pub(crate) type V4 = [f64; NX];
/// An `NX × NX` matrix, row-major.
pub(crate) type M4 = [[f64; NX]; NX];

pub(crate) fn mat_vec(m: &M4, v: V4) -> V4 {
    std::array::from_fn(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2] + m[i][3] * v[3])
}

pub(crate) fn mat_t_vec(m: &M4, v: V4) -> V4 {
    std::array::from_fn(|i| m[0][i] * v[0] + m[1][i] * v[1] + m[2][i] * v[2] + m[3][i] * v[3])
}

pub(crate) fn dot(a: V4, b: V4) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

/// The gains of one axis at one step: `δu = −K δx − d` with `K = H⁻¹ Bᵀ P⁺ A`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct StepGain {
    pub k: V4,
    /// `H = R + Bᵀ P⁺ B`.
    pub h: f64,
}

/// One axis over one step of `h`: `x⁺ = A x + B u + e d̂` for `x = (p, v, a, j)`, `u` the
/// snap (exact: a quadruple integrator under a constant snap).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct AxisModel {
    pub a: M4,
    pub b: V4,
    pub e: V4,
}

impl AxisModel {
    /// The model of step `h_s` [s].
    pub fn new(h_s: f64) -> Self {
        let h = h_s;
        let (h2, h3) = (h * h / 2.0, h * h * h / 6.0);
        Self {
            a: [
                [1.0, h, h2, h3],
                [0.0, 1.0, h, h2],
                [0.0, 0.0, 1.0, h],
                [0.0, 0.0, 0.0, 1.0],
            ],
            b: [h * h3 / 4.0, h3, h2, h],
            e: [h2, h, 0.0, 0.0],
        }
    }

    /// `A x + B u + e d`.
    #[inline]
    pub fn step(&self, x: V4, u: f64, d: f64) -> V4 {
        let ax = mat_vec(&self.a, x);
        std::array::from_fn(|i| ax[i] + self.b[i] * u + self.e[i] * d)
    }

    /// One Riccati step backwards from `P⁺` with stage weights `Q = diag(q)`, `R = r`: the
    /// gain and `P = Q + Aᵀ P⁺ A − Kᵀ H K` (symmetrised).
    // Index loops: the matrix products and the symmetrisation read as the formulas do.
    #[allow(clippy::needless_range_loop)]
    pub fn riccati_step(&self, p_next: &M4, q: V4, r: f64) -> (StepGain, M4) {
        let pb = mat_vec(p_next, self.b);
        let h = r + dot(self.b, pb);
        // Bᵀ P⁺ A = (P⁺ B)ᵀ A.
        let bpa = mat_t_vec(&self.a, pb);
        let k = bpa.map(|x| x / h);
        let mut pa = [[0.0; NX]; NX];
        for (i, row) in pa.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x = (0..NX).map(|l| p_next[i][l] * self.a[l][j]).sum();
            }
        }
        let mut p = [[0.0; NX]; NX];
        for i in 0..NX {
            for j in 0..NX {
                let apa: f64 = (0..NX).map(|l| self.a[l][i] * pa[l][j]).sum();
                p[i][j] = apa - k[i] * h * k[j] + if i == j { q[i] } else { 0.0 };
            }
        }
        for i in 0..NX {
            for j in 0..i {
                let mean = 0.5 * (p[i][j] + p[j][i]);
                p[i][j] = mean;
                p[j][i] = mean;
            }
        }
        (StepGain { k, h }, p)
    }

    /// The discrete algebraic Riccati solution of `Q = diag(q)`, `R = r` by fixed-point
    /// iteration from `Q` (capped; `None` if it does not settle to 1e-14 relative).
    pub fn dare(&self, q: V4, r: f64) -> Option<M4> {
        let mut p = [[0.0; NX]; NX];
        for i in 0..NX {
            p[i][i] = q[i];
        }
        for _ in 0..400_000 {
            let (_, next) = self.riccati_step(&p, q, r);
            let (mut change, mut size) = (0.0, 0.0);
            for i in 0..NX {
                for j in 0..NX {
                    change += (next[i][j] - p[i][j]).abs();
                    size += next[i][j].abs();
                }
            }
            p = next;
            if change <= 1e-14 * size {
                return Some(p);
            }
        }
        None
    }
}
