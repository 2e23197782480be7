//! Golden values for the linear-algebra tests (issue 11).
//!
//! The matrix algebra moved from hand-rolled loops (`control::discrete::Matrix`, the EKF's
//! `[[f64; 4]; 4]`, `trajectory::linalg`'s Gaussian elimination) to nalgebra. Before the move,
//! the old code's results were printed with 17 significant digits (`{:.17e}`, which
//! round-trips an `f64`) and pasted next to the tests as whitespace-separated numbers; the
//! nalgebra code must reproduce them within [`TOLERANCE`].

/// Largest accepted deviation from a golden value, relative: `|got − golden| ≤ TOLERANCE ·
/// max(|golden|, floor)`, where `floor` is the quantity's natural size (1 for matrices of
/// order one and metres, the variance scale for a covariance), below which the comparison is
/// absolute (an entry that is zero up to rounding).
pub(crate) const TOLERANCE: f64 = 1e-9;

/// The numbers of a golden constant.
pub(crate) fn parse(text: &str) -> Vec<f64> {
    text.split_whitespace()
        .map(|s| s.parse().expect("a golden value is a number"))
        .collect()
}

/// The entries of `m` row by row (the order of the golden values of a matrix).
pub(crate) fn row_major(m: &nalgebra::DMatrix<f64>) -> Vec<f64> {
    m.transpose().as_slice().to_vec()
}

/// Asserts that `got` reproduces `golden` entry by entry within [`TOLERANCE`] and returns the
/// worst scaled deviation `|got − golden| / max(|golden|, floor)` (also printed, for
/// `--nocapture`). A NaN fails.
#[track_caller]
pub(crate) fn assert_golden(name: &str, got: &[f64], golden: &str, floor: f64) -> f64 {
    match compare(got, golden, floor) {
        Ok(worst) => {
            println!("golden {name}: worst scaled deviation {worst:.2e}");
            worst
        }
        Err(problem) => panic!("{name}{problem}"),
    }
}

/// The worst scaled deviation, or the first entry beyond the tolerance.
fn compare(got: &[f64], golden: &str, floor: f64) -> Result<f64, String> {
    let want = parse(golden);
    if got.len() != want.len() {
        return Err(format!(
            ": {} values, the golden has {}",
            got.len(),
            want.len()
        ));
    }
    let mut worst = 0.0_f64;
    for (i, (g, w)) in got.iter().zip(&want).enumerate() {
        let deviation = (g - w).abs() / w.abs().max(floor);
        // `is_nan` too: a NaN compares false with everything.
        if deviation.is_nan() || deviation > TOLERANCE {
            return Err(format!(
                "[{i}]: {g:e} against the golden {w:e} (scaled deviation {deviation:e})"
            ));
        }
        worst = worst.max(deviation);
    }
    Ok(worst)
}

#[test]
fn the_golden_check_accepts_rounding_and_rejects_a_wrong_digit() {
    assert_eq!(compare(&[0.25, -3.0], "2.5e-1 -3e0", 1.0), Ok(0.0));
    assert!(compare(&[1e6 * (1.0 + 1e-15)], "1e6", 1.0).is_ok_and(|d| d < 1e-14));
    assert!(compare(&[3e-16], "0", 1.0).is_ok_and(|d| d < 1e-15));
    let wrong = [
        (0.1 + 2e-9, "1e-1", 1.0),
        (1e6 * (1.0 + 2e-9), "1e6", 1.0),
        (1e-5 * (1.0 + 2e-9), "1e-5", 1e-10),
        (f64::NAN, "0", 1.0),
    ];
    for (got, golden, floor) in wrong {
        assert!(
            compare(&[got], golden, floor).is_err(),
            "{got} against {golden}"
        );
    }
    assert!(compare(&[1.0, 2.0], "1", 1.0).is_err());
}
