//! The cable tensions' small linear systems: a dense symmetric solve and the unilateral
//! (complementarity) problem an active set of cables poses.
//!
//! With `n` taut cables the constraint accelerations are `d̈ = b − A t`, where
//! `A_cc' = q_c·q_c' (δ_load / m_L + δ_vehicle / m_Q)` is `J M⁻¹ Jᵀ`: symmetric, positive
//! semi-definite, and definite unless more than three cables pin one load between fixed
//! points (a statically indeterminate hold). Impulses obey the same `A` with velocities.

// Dense matrix code: the indices are the algebra's.
#![allow(clippy::needless_range_loop)]

use nalgebra::{DMatrix, DVector};

/// Most cables one body set holds: the fixed size of the solver's stack arrays.
pub const MAX_CABLES: usize = 12;

/// A square system of at most [`MAX_CABLES`] unknowns, on the stack.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Small {
    pub(crate) n: usize,
    pub(crate) a: [[f64; MAX_CABLES]; MAX_CABLES],
    pub(crate) b: [f64; MAX_CABLES],
}

impl Small {
    pub(crate) fn new(n: usize) -> Self {
        debug_assert!(n <= MAX_CABLES);
        Self {
            n,
            a: [[0.0; MAX_CABLES]; MAX_CABLES],
            b: [0.0; MAX_CABLES],
        }
    }

    /// Solves `A x = b` (`A` symmetric positive semi-definite). Cholesky when `A` is definite;
    /// otherwise the minimum-norm solution from an SVD (the even share of an indeterminate
    /// hold, by symmetry), which allocates but only runs in that degenerate case.
    pub(crate) fn solve(&self, x: &mut [f64; MAX_CABLES]) {
        let n = self.n;
        if n == 1 {
            x[0] = self.b[0] / self.a[0][0];
            return;
        }
        let scale = (0..n).map(|i| self.a[i][i]).fold(0.0_f64, f64::max);
        let mut l = [[0.0; MAX_CABLES]; MAX_CABLES];
        let mut definite = true;
        'outer: for i in 0..n {
            for j in 0..=i {
                let mut s = self.a[i][j];
                for k in 0..j {
                    s -= l[i][k] * l[j][k];
                }
                if i == j {
                    if s <= 1e-12 * scale {
                        definite = false;
                        break 'outer;
                    }
                    l[i][i] = s.sqrt();
                } else {
                    l[i][j] = s / l[j][j];
                }
            }
        }
        if !definite {
            self.solve_min_norm(x);
            return;
        }
        // L y = b, then Lᵀ x = y.
        let mut y = [0.0; MAX_CABLES];
        for i in 0..n {
            let mut s = self.b[i];
            for k in 0..i {
                s -= l[i][k] * y[k];
            }
            y[i] = s / l[i][i];
        }
        for i in (0..n).rev() {
            let mut s = y[i];
            for k in i + 1..n {
                s -= l[k][i] * x[k];
            }
            x[i] = s / l[i][i];
        }
    }

    fn solve_min_norm(&self, x: &mut [f64; MAX_CABLES]) {
        let n = self.n;
        let a = DMatrix::from_fn(n, n, |i, j| self.a[i][j]);
        let b = DVector::from_fn(n, |i, _| self.b[i]);
        let scale = (0..n).map(|i| self.a[i][i]).fold(0.0_f64, f64::max);
        let svd = a.svd(true, true);
        match svd.solve(&b, 1e-10 * scale) {
            Ok(sol) => (0..n).for_each(|i| x[i] = sol[i]),
            // Only when U or Vᵀ were not computed, which cannot happen with `svd(true, true)`.
            Err(_) => x[..n].fill(0.0),
        }
    }

    /// The linear complementarity problem of unilateral cables: `x ≥ 0`, `y = A x − b ≥ 0`,
    /// `xᵢ yᵢ = 0` (a cable pulls or is not stretched, never pushes). Murty's least-index
    /// principal pivoting from the all-active set: each pass solves the active cables'
    /// equalities and flips the first cable that breaks a sign condition. It ends for a
    /// definite `A` (a P-matrix); the pass count is capped (`4·2ⁿ`) for the semi-definite case.
    /// Returns which cables are active (`x > 0` allowed).
    pub(crate) fn complementarity(&self, x: &mut [f64; MAX_CABLES]) -> [bool; MAX_CABLES] {
        let n = self.n;
        let scale = (0..n)
            .map(|i| self.b[i].abs())
            .fold(0.0_f64, f64::max)
            .max(1e-300);
        let tolerance = 1e-12 * scale;
        let mut active = [false; MAX_CABLES];
        active[..n].fill(true);
        let cap = 4usize << n.min(16);
        for _ in 0..cap {
            self.solve_active(&active, x);
            let flip = (0..n).find(|&i| {
                if active[i] {
                    x[i] < -tolerance
                } else {
                    let y: f64 = (0..n).map(|j| self.a[i][j] * x[j]).sum::<f64>() - self.b[i];
                    y < -tolerance
                }
            });
            match flip {
                Some(i) => active[i] = !active[i],
                None => break,
            }
        }
        for xi in &mut x[..n] {
            *xi = xi.max(0.0);
        }
        active
    }

    /// Solves the active rows with the inactive unknowns at zero.
    fn solve_active(&self, active: &[bool; MAX_CABLES], x: &mut [f64; MAX_CABLES]) {
        let mut index = [0usize; MAX_CABLES];
        let mut m = 0;
        for i in (0..self.n).filter(|&i| active[i]) {
            index[m] = i;
            m += 1;
        }
        let index = &index[..m];
        let mut sub = Small::new(m);
        for (r, &i) in index.iter().enumerate() {
            sub.b[r] = self.b[i];
            for (c, &j) in index.iter().enumerate() {
                sub.a[r][c] = self.a[i][j];
            }
        }
        let mut xs = [0.0; MAX_CABLES];
        if m > 0 {
            sub.solve(&mut xs);
        }
        x[..self.n].fill(0.0);
        for (r, &i) in index.iter().enumerate() {
            x[i] = xs[r];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn system(a: &[&[f64]], b: &[f64]) -> Small {
        let mut s = Small::new(b.len());
        for (i, row) in a.iter().enumerate() {
            s.a[i][..row.len()].copy_from_slice(row);
        }
        s.b[..b.len()].copy_from_slice(b);
        s
    }

    #[test]
    fn cholesky_solves_a_definite_system() {
        let s = system(
            &[&[4.0, 1.0, 0.5], &[1.0, 3.0, 0.2], &[0.5, 0.2, 2.0]],
            &[1.0, 2.0, 3.0],
        );
        let mut x = [0.0; MAX_CABLES];
        s.solve(&mut x);
        for i in 0..3 {
            let r: f64 = (0..3).map(|j| s.a[i][j] * x[j]).sum::<f64>() - s.b[i];
            assert!(r.abs() < 1e-14, "row {i} residual {r}");
        }
    }

    #[test]
    fn a_singular_system_gets_the_minimum_norm_solution() {
        // Rank one: x0 + x1 = 2 has the minimum-norm solution (1, 1).
        let s = system(&[&[1.0, 1.0], &[1.0, 1.0]], &[2.0, 2.0]);
        let mut x = [0.0; MAX_CABLES];
        s.solve(&mut x);
        assert!(
            (x[0] - 1.0).abs() < 1e-12 && (x[1] - 1.0).abs() < 1e-12,
            "{x:?}"
        );
    }

    #[test]
    fn complementarity_drops_a_cable_that_would_push() {
        // Alone each would carry b/a = 1 and −1: the second must go slack (x = 0, y ≥ 0),
        // and the first then carries b0/a00 = 1.
        let s = system(&[&[2.0, 0.5], &[0.5, 1.0]], &[2.0, -1.0]);
        let mut x = [0.0; MAX_CABLES];
        let active = s.complementarity(&mut x);
        assert_eq!(&active[..2], &[true, false]);
        assert!((x[0] - 1.0).abs() < 1e-15 && x[1] == 0.0, "{x:?}");
        let y1 = s.a[1][0] * x[0] - s.b[1];
        assert!(y1 >= 0.0);
    }
}
