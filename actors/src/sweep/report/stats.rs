//! The statistics of the sweep's table: the Wilson score interval of a completion rate and
//! nearest-rank percentiles.

use serde::Serialize;

/// z of a two-sided 95 % interval: Φ⁻¹(0.975).
pub const Z95: f64 = 1.959_963_984_540_054;

/// The Wilson score interval of `k` successes in `n` trials at `z` (None for n = 0):
/// `(p̂ + z²/2n ± z √(p̂(1 − p̂)/n + z²/4n²)) / (1 + z²/n)`. Unlike p̂ ± z√(p̂(1−p̂)/n) it stays
/// inside [0, 1] and is not zero-width at 0 or n successes.
pub fn wilson(k: u64, n: u64, z: f64) -> Option<(f64, f64)> {
    if n == 0 || k > n {
        return None;
    }
    let n_f = n as f64;
    let p = k as f64 / n_f;
    let z2 = z * z;
    let denom = 1.0 + z2 / n_f;
    let centre = (p + z2 / (2.0 * n_f)) / denom;
    let half = z * (p * (1.0 - p) / n_f + z2 / (4.0 * n_f * n_f)).sqrt() / denom;
    // The ends are exact at k = 0 and k = n (centre ∓ half is 0 or 1 up to rounding).
    let lo = if k == 0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if k == n {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    Some((lo, hi))
}

/// The nearest-rank `p`-th percentile (0 < p ≤ 100) of `sorted` (ascending): the value at
/// rank ⌈p·n/100⌉. None for no values.
pub fn percentile(sorted: &[f64], p: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let rank = ((p / 100.0) * sorted.len() as f64).ceil() as usize;
    Some(sorted[rank.clamp(1, sorted.len()) - 1])
}

/// p50, p90 and p99 of a figure, and how many values they come from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Percentiles {
    /// Values.
    pub n: usize,
    /// Median.
    pub p50: Option<f64>,
    /// 90th percentile.
    pub p90: Option<f64>,
    /// 99th percentile.
    pub p99: Option<f64>,
}

impl Percentiles {
    /// Of these values (any order).
    pub fn of(mut values: Vec<f64>) -> Percentiles {
        values.sort_by(f64::total_cmp);
        Percentiles {
            n: values.len(),
            p50: percentile(&values, 50.0),
            p90: percentile(&values, 90.0),
            p99: percentile(&values, 99.0),
        }
    }

    pub(super) fn text(&self, decimals: usize) -> String {
        match (self.p50, self.p90, self.p99) {
            (Some(a), Some(b), Some(c)) => {
                format!("{a:.decimals$} / {b:.decimals$} / {c:.decimals$}")
            }
            _ => "-".to_owned(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Wilson by hand (40-digit decimal arithmetic) for k = 8 of n = 10 at z = 1.959963984540054:
    /// z² = 3.841458820694125, z²/n = 0.3841458820694125, denominator 1.3841458820694125,
    /// centre (0.8 + 0.19207294103470625) / 1.3841458820694125 = 0.71674016004113324,
    /// half z · √(0.016 + 0.0096036470517353126) / 1.3841458820694125
    ///    = z · 0.16001139663078787 / 1.3841458820694125 = 0.22657768850449150,
    /// so (0.49016247153664174, 0.94331784854562474).
    #[test]
    fn wilson_matches_the_closed_form_by_hand() {
        let (lo, hi) = wilson(8, 10, Z95).expect("n > 0");
        assert!((lo - 0.490_162_471_536_641_7).abs() < 1e-14, "{lo}");
        assert!((hi - 0.943_317_848_545_624_7).abs() < 1e-14, "{hi}");
    }

    #[test]
    fn wilson_at_zero_and_all_successes_is_the_closed_form() {
        // k = 0: [0, z²/(n + z²)]; k = n: [n/(n + z²), 1].
        let z2 = Z95 * Z95;
        let (lo, hi) = wilson(0, 20, Z95).expect("n > 0");
        assert_eq!(lo, 0.0);
        assert!((hi - z2 / (20.0 + z2)).abs() < 1e-15, "{hi}");
        let (lo, hi) = wilson(20, 20, Z95).expect("n > 0");
        assert!((lo - 20.0 / (20.0 + z2)).abs() < 1e-15, "{lo}");
        assert_eq!(hi, 1.0);
        assert_eq!(wilson(0, 0, Z95), None);
        assert_eq!(wilson(3, 2, Z95), None);
    }

    #[test]
    fn wilson_narrows_with_more_runs_and_holds_the_rate() {
        let (a, b) = wilson(50, 100, Z95).expect("n > 0");
        let (c, d) = wilson(500, 1000, Z95).expect("n > 0");
        assert!(a < 0.5 && b > 0.5 && c < 0.5 && d > 0.5);
        assert!(d - c < b - a);
        // Symmetric about 1/2 at k = n/2.
        assert!((a + b - 1.0).abs() < 1e-15);
    }

    #[test]
    fn percentiles_are_nearest_rank() {
        let v: Vec<f64> = (1..=10).map(f64::from).collect();
        assert_eq!(percentile(&v, 50.0), Some(5.0));
        assert_eq!(percentile(&v, 90.0), Some(9.0));
        assert_eq!(percentile(&v, 99.0), Some(10.0));
        assert_eq!(percentile(&v, 100.0), Some(10.0));
        assert_eq!(percentile(&v, 1.0), Some(1.0));
        assert_eq!(percentile(&[], 50.0), None);
        assert_eq!(percentile(&[4.0], 99.0), Some(4.0));
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(percentile(&v, 99.0), Some(99.0));
        let p = Percentiles::of(vec![3.0, 1.0, 2.0]);
        assert_eq!(
            (p.n, p.p50, p.p90, p.p99),
            (3, Some(2.0), Some(3.0), Some(3.0))
        );
    }
}
