//! Exact (zero-order-hold) discretisation of small linear systems, computed once.
//!
//! Used by the attitude-reference filter (`ω_n dt = 0.8` at 1 kHz: forward Euler would be
//! far off) and by the momentum observers at `Ts = 0.05 s`. Dense nalgebra matrices
//! ([`DMatrix`]), heap-allocated: it runs at construction, never in the step loop. The matrix
//! exponential is nalgebra's [`DMatrix::exp`] (scaling and squaring with a Padé approximant,
//! Higham 2005).

use nalgebra::{DMatrix, DVector, Schur};

/// Zero-order-hold discretisation of `ẋ = A x + B u` (single input) over `dt`:
/// `x[k+1] = Φ x[k] + Γ u[k]` with `Φ = e^{A dt}`, `Γ = ∫₀^dt e^{Aτ} dτ B`, both read off the
/// exponential of the augmented matrix `[[A, B], [0, 0]] dt` (valid for singular `A` too).
pub fn zoh(a: &DMatrix<f64>, b: &DVector<f64>, dt: f64) -> (DMatrix<f64>, DVector<f64>) {
    let n = a.nrows();
    assert!(
        a.is_square() && b.len() == n,
        "zoh: A must be square and B match it"
    );
    let mut aug = DMatrix::zeros(n + 1, n + 1);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * dt));
    aug.view_mut((0, n), (n, 1)).copy_from(&(b * dt));
    let e = aug.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, 1)).column(0).into_owned(),
    )
}

/// Largest eigenvalue modulus accepted as inside the unit circle: a pole on the circle up to
/// rounding (an undamped oscillation, an integrator) counts as unstable.
const MAX_STABLE_MODULUS: f64 = 1.0 - 1e-12;

/// `true` if every eigenvalue of `Φ` lies strictly inside the unit circle (modulus below
/// `1 − 1e-12`), from the eigenvalues of its real Schur form. A Schur iteration that does not
/// converge (not expected for the small, finite matrices used here) reports `false`.
pub fn is_schur_stable(phi: &DMatrix<f64>) -> bool {
    Schur::try_new(phi.clone(), f64::EPSILON, 10_000).is_some_and(|schur| {
        schur
            .complex_eigenvalues()
            .iter()
            .all(|lambda| lambda.norm() < MAX_STABLE_MODULUS)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::golden::{assert_golden, row_major};

    /// A matrix of `n` rows from its entries row by row.
    fn rows(n: usize, entries: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(n, entries.len() / n, entries)
    }

    #[test]
    fn exponential_of_a_rotation_generator_is_a_rotation() {
        let w: f64 = 3.7; // large enough to need squarings
        let e = rows(2, &[0.0, -w, w, 0.0]).exp();
        assert!((e[(0, 0)] - w.cos()).abs() < 1e-14);
        assert!((e[(1, 0)] - w.sin()).abs() < 1e-14);
        assert!((e[(0, 1)] + w.sin()).abs() < 1e-14);
    }

    #[test]
    fn zoh_of_a_first_order_lag_is_exact() {
        let k = 15.0;
        let dt = 0.05;
        let (phi, gamma) = zoh(&rows(1, &[-k]), &DVector::from_row_slice(&[k]), dt);
        assert!((phi[(0, 0)] - (-k * dt).exp()).abs() < 1e-15);
        assert!((gamma[0] - (1.0 - (-k * dt).exp())).abs() < 1e-15);
    }

    #[test]
    fn zoh_of_an_integrator_is_dt() {
        let (phi, gamma) = zoh(&rows(1, &[0.0]), &DVector::from_row_slice(&[2.0]), 0.1);
        assert_eq!(phi[(0, 0)], 1.0);
        assert!((gamma[0] - 0.2).abs() < 1e-15);
    }

    #[test]
    fn stability_check_separates_inside_from_outside_the_unit_circle() {
        assert!(is_schur_stable(&rows(2, &[0.9, 5.0, 0.0, 0.95])));
        assert!(!is_schur_stable(&rows(2, &[1.0, 0.0, 0.0, 0.5])));
        assert!(!is_schur_stable(&rows(2, &[0.0, -1.01, 1.01, 0.0])));
        // A complex pair just inside (modulus 0.999) and just outside (1.001) the circle,
        // with a large transient (non-normal) on the first.
        let (c, s) = (0.3_f64.cos(), 0.3_f64.sin());
        let rotation = |r: f64| rows(3, &[r * c, -r * s, 0.0, r * s, r * c, 0.0, 0.0, 0.0, 0.2]);
        let mut inside = rotation(0.999);
        inside[(0, 2)] = 1e3;
        assert!(is_schur_stable(&inside));
        assert!(!is_schur_stable(&rotation(1.001)));
        // On the circle: a pure rotation and an integrator.
        assert!(!is_schur_stable(&rotation(1.0)));
        assert!(!is_schur_stable(&rows(2, &[1.0, 0.05, 0.0, 0.5])));
    }

    /// The exponential of a non-normal 3×3 matrix of ∞-norm 6.5 (three squarings), and the
    /// attitude-reference filter's ZOH at the controller's defaults (ω_n = 800 rad/s, ζ = 0.7,
    /// 1 kHz), against the values of the pre-nalgebra code ([`crate::golden`]).
    #[test]
    fn expm_and_zoh_reproduce_the_golden_values() {
        let m = rows(3, &[-0.3, 1.2, 0.0, -2.5, -0.7, 4.0, 0.1, 0.0, -5.0]);
        assert_golden("expm3", &row_major(&m.exp()), EXPM3, 1e-3);
        let (wn, zeta, dt) = (800.0, 0.7, 0.001);
        let a = rows(2, &[0.0, 1.0, -wn * wn, -2.0 * zeta * wn]);
        let (phi, gamma) = zoh(&a, &DVector::from_row_slice(&[0.0, wn * wn]), dt);
        assert_golden("filter phi", &row_major(&phi), FILTER_PHI, 1e-3);
        assert_golden("filter gamma", gamma.as_slice(), FILTER_GAMMA, 1e-3);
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
