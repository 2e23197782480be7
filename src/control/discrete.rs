//! Exact (zero-order-hold) discretisation of small linear systems, computed once.
//!
//! Used by the attitude-reference filter (`ω_n dt = 0.8` at 1 kHz: forward Euler would be
//! far off) and by the momentum observers at `Ts = 0.05 s`. Dense, heap-allocated and
//! unoptimised on purpose: it runs at construction, never in the step loop.

/// A dense square matrix, row-major.
pub type Matrix = Vec<Vec<f64>>;

fn identity(n: usize) -> Matrix {
    (0..n)
        .map(|i| (0..n).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
        .collect()
}

fn mul(a: &Matrix, b: &Matrix) -> Matrix {
    let n = a.len();
    let mut c = vec![vec![0.0; n]; n];
    for i in 0..n {
        for k in 0..n {
            let aik = a[i][k];
            for j in 0..n {
                c[i][j] += aik * b[k][j];
            }
        }
    }
    c
}

/// Matrix exponential `e^A` by scaling and squaring with a Taylor series.
///
/// The matrix is scaled by `2^-s` until its ∞-norm is at most 1/2, where 20 Taylor terms are
/// accurate to far below f64 rounding, then squared back `s` times.
pub fn expm(a: &Matrix) -> Matrix {
    let n = a.len();
    let norm = a
        .iter()
        .map(|row| row.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let mut squarings = 0u32;
    let mut scale = 1.0;
    while norm * scale > 0.5 {
        scale *= 0.5;
        squarings += 1;
    }
    let scaled: Matrix = a
        .iter()
        .map(|row| row.iter().map(|v| v * scale).collect())
        .collect();
    let mut result = identity(n);
    let mut term = identity(n);
    for k in 1..=20 {
        term = mul(&term, &scaled);
        let inv_k = 1.0 / f64::from(k);
        for row in term.iter_mut() {
            for v in row.iter_mut() {
                *v *= inv_k;
            }
        }
        for (r, t) in result.iter_mut().zip(&term) {
            for (rv, tv) in r.iter_mut().zip(t) {
                *rv += tv;
            }
        }
    }
    for _ in 0..squarings {
        result = mul(&result, &result);
    }
    result
}

/// Zero-order-hold discretisation of `ẋ = A x + B u` (single input) over `dt`:
/// `x[k+1] = Φ x[k] + Γ u[k]` with `Φ = e^{A dt}`, `Γ = ∫₀^dt e^{Aτ} dτ B`, both read off the
/// exponential of the augmented matrix `[[A, B], [0, 0]] dt` (valid for singular `A` too).
pub fn zoh(a: &Matrix, b: &[f64], dt: f64) -> (Matrix, Vec<f64>) {
    let n = a.len();
    debug_assert!(b.len() == n && a.iter().all(|r| r.len() == n));
    let mut aug = vec![vec![0.0; n + 1]; n + 1];
    for i in 0..n {
        for j in 0..n {
            aug[i][j] = a[i][j] * dt;
        }
        aug[i][n] = b[i] * dt;
    }
    let e = expm(&aug);
    let phi = (0..n).map(|i| e[i][..n].to_vec()).collect();
    let gamma = (0..n).map(|i| e[i][n]).collect();
    (phi, gamma)
}

/// Spectral radius bound check: `true` if every eigenvalue of `Φ` lies strictly inside the unit
/// circle, tested as `‖Φᵏ‖∞ < 1` for some `k ≤ 4096` (a power of a matrix with spectral
/// radius below one eventually contracts; one with radius ≥ 1 never does).
pub fn is_schur_stable(phi: &Matrix) -> bool {
    let mut p = phi.clone();
    for _ in 0..12 {
        let norm = p
            .iter()
            .map(|row| row.iter().map(|v| v.abs()).sum::<f64>())
            .fold(0.0, f64::max);
        if norm < 1.0 {
            return true;
        }
        p = mul(&p, &p);
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::golden::assert_golden;

    #[test]
    fn exponential_of_a_rotation_generator_is_a_rotation() {
        let w: f64 = 3.7; // large enough to need squarings
        let e = expm(&vec![vec![0.0, -w], vec![w, 0.0]]);
        assert!((e[0][0] - w.cos()).abs() < 1e-14);
        assert!((e[1][0] - w.sin()).abs() < 1e-14);
        assert!((e[0][1] + w.sin()).abs() < 1e-14);
    }

    #[test]
    fn zoh_of_a_first_order_lag_is_exact() {
        let k = 15.0;
        let dt = 0.05;
        let (phi, gamma) = zoh(&vec![vec![-k]], &[k], dt);
        assert!((phi[0][0] - (-k * dt).exp()).abs() < 1e-15);
        assert!((gamma[0] - (1.0 - (-k * dt).exp())).abs() < 1e-15);
    }

    #[test]
    fn zoh_of_an_integrator_is_dt() {
        let (phi, gamma) = zoh(&vec![vec![0.0]], &[2.0], 0.1);
        assert_eq!(phi[0][0], 1.0);
        assert!((gamma[0] - 0.2).abs() < 1e-15);
    }

    #[test]
    fn stability_check_separates_inside_from_outside_the_unit_circle() {
        assert!(is_schur_stable(&vec![vec![0.9, 5.0], vec![0.0, 0.95]]));
        assert!(!is_schur_stable(&vec![vec![1.0, 0.0], vec![0.0, 0.5]]));
        assert!(!is_schur_stable(&vec![vec![0.0, -1.01], vec![1.01, 0.0]]));
    }

    /// `expm` of a non-normal 3×3 matrix of ∞-norm 6.5 (three squarings), and the
    /// attitude-reference filter's ZOH at the controller's defaults (ω_n = 800 rad/s, ζ = 0.7,
    /// 1 kHz), against the values of the pre-nalgebra code ([`crate::golden`]).
    #[test]
    fn expm_and_zoh_reproduce_the_golden_values() {
        let m = vec![
            vec![-0.3, 1.2, 0.0],
            vec![-2.5, -0.7, 4.0],
            vec![0.1, 0.0, -5.0],
        ];
        let flat = |m: &Matrix| m.iter().flatten().copied().collect::<Vec<_>>();
        assert_golden("expm3", &flat(&expm(&m)), EXPM3, 1e-3);
        let (wn, zeta, dt) = (800.0, 0.7, 0.001);
        let a = vec![vec![0.0, 1.0], vec![-wn * wn, -2.0 * zeta * wn]];
        let (phi, gamma) = zoh(&a, &[0.0, wn * wn], dt);
        assert_golden("filter phi", &flat(&phi), FILTER_PHI, 1e-3);
        assert_golden("filter gamma", &gamma, FILTER_GAMMA, 1e-3);
    }

    const EXPM3: &str = "\
        -5.62649187242064870e-3 4.24066010272738048e-1 3.47356026387992345e-1 \
        -8.54524519202538135e-1 -1.46981828630000172e-1 5.30755975561581841e-2 \
        4.22152349213722466e-3 8.68390065969980654e-3 1.30594204896250388e-2";

    const FILTER_PHI: &str = "\
        7.83253492414222041e-1 5.40638491487364990e-4 -3.46008634551913474e2 \
        1.77738381948294721e-1";

    const FILTER_GAMMA: &str = "\
        2.16746507585513337e-1 3.46008634551975774e2";
}
