//! Each run's seed and drawn values, from the scenario's seed and the run index alone.
//!
//! Run `i` draws from a `ChaCha8Rng` keyed by the scenario's seed (and a constant, so the key
//! differs from the planner's and the radio's `seed_from_u64` streams) on stream `i`: the same
//! index gives the same seed and the same values whatever `--jobs`, `--shard` or the order in
//! which runs finish. The seed is the stream's first draw and the keys follow in `--vary`
//! order, so adding a key to a sweep keeps every run's seed (paired comparisons).

use rand::{Rng as _, RngCore as _, SeedableRng as _};
use rand_chacha::ChaCha8Rng;

use super::spec::{Values, Vary, float_text};

/// One run's inputs besides the scenario and the fixed `--set`s.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Draw {
    /// Run index, 0-based.
    pub run: u64,
    /// The run's scenario seed (0 to 2⁶³ − 1, like a seed in a file).
    pub seed: u64,
    /// The drawn `--set` pairs, in `--vary` order.
    pub set: Vec<(String, String)>,
}

/// The key of the sweep's random streams for a scenario seed.
fn key(base_seed: u64) -> [u8; 32] {
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&base_seed.to_le_bytes());
    key[8..16].copy_from_slice(b"skysweep");
    key
}

/// The grid cell of run `run`: the index of each grid key's point (0 for other keys), the
/// last grid key changing fastest.
fn grid_indices(run: u64, vary: &[Vary]) -> Vec<u64> {
    let cells: u64 = vary
        .iter()
        .map(Vary::grid_points)
        .fold(1u64, u64::saturating_mul);
    let mut rest = run % cells.max(1);
    let mut idx = vec![0u64; vary.len()];
    for (i, v) in vary.iter().enumerate().rev() {
        let n = v.grid_points();
        idx[i] = rest % n;
        rest /= n;
    }
    idx
}

/// Run `run`'s seed and values.
pub fn draw(base_seed: u64, run: u64, vary: &[Vary]) -> Draw {
    let mut rng = ChaCha8Rng::from_seed(key(base_seed));
    rng.set_stream(run);
    let seed = rng.next_u64() >> 1;
    let grid = grid_indices(run, vary);
    let set = vary
        .iter()
        .zip(grid)
        .map(|(v, cell)| {
            let value = match &v.values {
                Values::Range { lo, hi } => {
                    let u: f64 = rng.random();
                    float_text(lo + (hi - lo) * u)
                }
                Values::List(items) => items[rng.random_range(0..items.len())].clone(),
                Values::Grid { .. } => v.grid_value(cell),
            };
            (v.key.clone(), value)
        })
        .collect();
    Draw { run, seed, set }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vary(specs: &[&str]) -> Vec<Vary> {
        specs
            .iter()
            .map(|s| Vary::parse(s).expect("spec"))
            .collect()
    }

    #[test]
    fn the_same_run_index_draws_the_same_values() {
        let v = vary(&["a=0..1", "b=x,y,z", "c=0..1/2"]);
        for run in [0, 1, 17, 9999] {
            assert_eq!(draw(7, run, &v), draw(7, run, &v));
        }
        assert_ne!(draw(7, 1, &v), draw(7, 2, &v));
        assert_ne!(draw(7, 1, &v).seed, draw(8, 1, &v).seed);
    }

    #[test]
    fn seeds_fit_a_scenario_file_and_do_not_depend_on_the_keys() {
        let with = vary(&["a=0..1"]);
        for run in 0..200 {
            let d = draw(1, run, &with);
            assert!(d.seed <= i64::MAX as u64);
            assert_eq!(d.seed, draw(1, run, &[]).seed);
        }
    }

    #[test]
    fn ranges_stay_inside_and_lists_draw_every_value() {
        let v = vary(&["a=0.2..0.7", "b=x,y,z"]);
        let mut seen = std::collections::BTreeMap::new();
        for run in 0..600 {
            let d = draw(3, run, &v);
            let a: f64 = d.set[0].1.parse().expect("a float");
            assert!((0.2..=0.7).contains(&a), "{a}");
            *seen.entry(d.set[1].1.clone()).or_insert(0) += 1;
        }
        assert_eq!(seen.len(), 3);
        // 600 draws of 3 values: each near 200 (a binomial's 4.5 sigma is 52).
        assert!(seen.values().all(|&n| (148..=252).contains(&n)), "{seen:?}");
    }

    #[test]
    fn two_grids_walk_every_combination_the_last_key_fastest() {
        let v = vary(&["a=0..1/1", "b=0..2/2", "c=0.5..1"]);
        let cells: Vec<(String, String)> = (0..7)
            .map(|run| {
                let d = draw(5, run, &v);
                (d.set[0].1.clone(), d.set[1].1.clone())
            })
            .collect();
        let want = [
            ("0", "0"),
            ("0", "1"),
            ("0", "2"),
            ("1", "0"),
            ("1", "1"),
            ("1", "2"),
            ("0", "0"),
        ];
        for (got, want) in cells.iter().zip(want) {
            assert_eq!((got.0.as_str(), got.1.as_str()), want);
        }
    }
}
