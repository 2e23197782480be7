//! A small dense linear solver (Gaussian elimination with partial pivoting).
//!
//! The minimum-snap systems are a few hundred unknowns at most (8 per segment), so a dense
//! O(n³) elimination is simpler than a banded solver and fast enough (≈ 1 ms for 40 segments).

/// Solves `A X = B` in place for `m` right-hand sides. `a` is `n × n` row-major, `b` is
/// `n × m` row-major and receives the solution. Returns `None` when a pivot is below
/// `1e-12` after row equilibration (singular for our purposes).
pub(crate) fn solve_in_place(n: usize, a: &mut [f64], b: &mut [f64], m: usize) -> Option<()> {
    debug_assert_eq!(a.len(), n * n);
    debug_assert_eq!(b.len(), n * m);
    // Row equilibration: every row scaled to a largest entry of 1, so that the pivot test
    // below is relative to the row's own size (the minimum-snap continuity rows carry powers
    // of duration ratios and can differ by many orders of magnitude).
    for row in 0..n {
        let max = a[row * n..(row + 1) * n]
            .iter()
            .fold(0.0_f64, |acc, v| acc.max(v.abs()));
        if max.is_nan() || max <= 0.0 {
            return None;
        }
        for v in &mut a[row * n..(row + 1) * n] {
            *v /= max;
        }
        for v in &mut b[row * m..(row + 1) * m] {
            *v /= max;
        }
    }
    let scale = 1.0;
    for col in 0..n {
        // Partial pivoting: the row with the largest entry in this column.
        let mut pivot_row = col;
        for row in col + 1..n {
            if a[row * n + col].abs() > a[pivot_row * n + col].abs() {
                pivot_row = row;
            }
        }
        let pivot = a[pivot_row * n + col];
        if pivot.is_nan() || pivot.abs() <= 1e-12 * scale {
            return None;
        }
        if pivot_row != col {
            for k in 0..n {
                a.swap(col * n + k, pivot_row * n + k);
            }
            for k in 0..m {
                b.swap(col * m + k, pivot_row * m + k);
            }
        }
        for row in col + 1..n {
            let factor = a[row * n + col] / pivot;
            if factor == 0.0 {
                continue;
            }
            for k in col..n {
                a[row * n + k] -= factor * a[col * n + k];
            }
            for k in 0..m {
                b[row * m + k] -= factor * b[col * m + k];
            }
        }
    }
    // Back substitution.
    for col in (0..n).rev() {
        let pivot = a[col * n + col];
        for k in 0..m {
            let mut sum = b[col * m + k];
            for j in col + 1..n {
                sum -= a[col * n + j] * b[j * m + k];
            }
            b[col * m + k] = sum / pivot;
        }
    }
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_system_that_needs_pivoting() {
        // First pivot is zero: only partial pivoting gets through.
        let mut a = vec![0.0, 1.0, 2.0, 1.0, 0.0, 3.0, 4.0, -3.0, 8.0];
        let x = [1.0, -2.0, 0.5];
        let mut b: Vec<f64> = (0..3)
            .map(|r| (0..3).map(|c| a[r * 3 + c] * x[c]).sum())
            .collect();
        solve_in_place(3, &mut a, &mut b, 1).expect("regular");
        for (got, want) in b.iter().zip(x) {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
    }

    #[test]
    fn reports_a_singular_matrix() {
        let mut a = vec![1.0, 2.0, 2.0, 4.0];
        let mut b = vec![1.0, 2.0];
        assert!(solve_in_place(2, &mut a, &mut b, 1).is_none());
    }
}
