//! How a varied key's values fall into the table's bins, and the bins' labels.

use crate::sweep::spec::{Values, Vary};

/// How a key's values fall into bins.
#[derive(Debug, Clone)]
pub(super) struct Binning {
    pub(super) key: String,
    pub(super) spec: String,
    values: Values,
    pub(super) labels: Vec<String>,
}

/// A short number for a label, with enough decimals for a step of `step`.
fn short(v: f64, step: f64) -> String {
    let decimals = if step > 0.0 && step.is_finite() {
        (2.0 - step.log10().floor()).clamp(0.0, 12.0) as usize
    } else {
        3
    };
    let text = format!("{v:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        text
    }
}

impl Binning {
    pub(super) fn new(v: &Vary, bins: usize) -> Binning {
        let labels = match &v.values {
            Values::Range { lo, hi } => {
                let w = (hi - lo) / bins as f64;
                (0..bins)
                    .map(|b| {
                        let a = lo + w * b as f64;
                        let z = if b + 1 == bins {
                            *hi
                        } else {
                            lo + w * (b + 1) as f64
                        };
                        let close = if b + 1 == bins { "]" } else { ")" };
                        format!("[{}, {}{close}", short(a, w), short(z, w))
                    })
                    .collect()
            }
            Values::Grid { .. } => (0..v.grid_points()).map(|i| v.grid_value(i)).collect(),
            Values::List(items) => items.clone(),
        };
        Binning {
            key: v.key.clone(),
            spec: v.spec.clone(),
            values: v.values.clone(),
            labels,
        }
    }

    pub(super) fn bin_of(&self, value: &str) -> Option<u16> {
        let n = self.labels.len();
        let b = match &self.values {
            Values::Range { lo, hi } => {
                let x: f64 = value.parse().ok()?;
                if !(x >= *lo && x <= *hi) {
                    return None;
                }
                (((x - lo) / (hi - lo) * n as f64).floor() as usize).min(n - 1)
            }
            Values::Grid { lo, hi, steps, .. } => {
                let x: f64 = value.parse().ok()?;
                let i = ((x - lo) / (hi - lo) * f64::from(*steps)).round();
                if !(0.0..=f64::from(*steps)).contains(&i) {
                    return None;
                }
                i as usize
            }
            Values::List(items) => items.iter().position(|s| s == value)?,
        };
        u16::try_from(b).ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_bins_split_evenly_and_close_the_last() {
        let v = Vary::parse("x=0..1").expect("spec");
        let b = Binning::new(&v, 4);
        assert_eq!(
            b.labels,
            ["[0, 0.25)", "[0.25, 0.5)", "[0.5, 0.75)", "[0.75, 1]"]
        );
        assert_eq!(b.bin_of("0.0"), Some(0));
        assert_eq!(b.bin_of("0.2499"), Some(0));
        assert_eq!(b.bin_of("0.25"), Some(1));
        assert_eq!(b.bin_of("1.0"), Some(3));
        assert_eq!(b.bin_of("1.5"), None);
        assert_eq!(b.bin_of("x"), None);
        let g = Binning::new(&Vary::parse("x=0..0.6/3").expect("spec"), 4);
        assert_eq!(g.labels, ["0.0", "0.2", "0.4", "0.6"]);
        assert_eq!(g.bin_of("0.4"), Some(2));
        let l = Binning::new(&Vary::parse("x=rrt,rrt-connect").expect("spec"), 4);
        assert_eq!(l.bin_of("rrt-connect"), Some(1));
        assert_eq!(l.bin_of("rrt-star"), None);
    }
}
