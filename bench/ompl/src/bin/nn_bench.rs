//! skyrelay's nearest-neighbour grid (`src/plan/tree.rs`, compiled in here with the two types
//! it needs) against kiddo 6.3's mutable k-d tree and a scan, on RRT-like growth: per iteration
//! a uniform sample, the nearest node, a 5 m step towards the sample, the new node added if it
//! lies in the region the tree may grow in. Prints the mean wall time per iteration (best of 5
//! runs) while the tree grows from 1 to n nodes, and whether the three answered every query
//! with the same node. `cargo run --release --manifest-path bench/ompl/Cargo.toml --bin nn_bench`.
#![allow(dead_code)]
use glam::DVec3;
use kiddo::{MutableKdTree, SquaredEuclidean};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

mod world {
    use glam::DVec3;
    use rand::Rng;
    #[derive(Debug, Clone, Copy)]
    pub struct Bounds {
        pub min_ned: DVec3,
        pub max_ned: DVec3,
    }
    impl Bounds {
        pub fn extent(&self) -> DVec3 {
            self.max_ned - self.min_ned
        }
        pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> DVec3 {
            let e = self.extent();
            self.min_ned
                + DVec3::new(
                    rng.random::<f64>() * e.x,
                    rng.random::<f64>() * e.y,
                    rng.random::<f64>() * e.z,
                )
        }
    }
}
/// The two names `tree.rs` takes from its parent module (`src/plan/mod.rs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NeighbourIndex {
    Grid,
    BruteForce,
}
#[path = "../../../../src/plan/tree.rs"]
mod tree;
use tree::Tree;
use world::Bounds;

fn steer(a: DVec3, b: DVec3) -> DVec3 {
    let d = a.distance(b);
    if d <= 5.0 { b } else { a + (b - a) * (5.0 / d) }
}

/// Grows a tree to n nodes; nodes accepted only inside `region` (a stuck tree). Returns ns per iteration.
fn run<F: FnMut(DVec3) -> u32, G: FnMut(DVec3, u32)>(
    bounds: &Bounds,
    region: &Bounds,
    n: usize,
    seed: u64,
    pos: &mut Vec<DVec3>,
    mut nearest: F,
    mut add: G,
) -> (f64, u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let t0 = Instant::now();
    let mut it = 0u64;
    let mut h = 0u64;
    while pos.len() < n {
        it += 1;
        let q = bounds.sample(&mut rng);
        let i = nearest(q);
        h = h.wrapping_mul(31).wrapping_add(i as u64);
        let p = steer(pos[i as usize], q);
        let r = region;
        if p.cmpge(r.min_ned).all() && p.cmple(r.max_ned).all() && p != pos[i as usize] {
            add(p, i);
            pos.push(p);
        }
    }
    (t0.elapsed().as_secs_f64() * 1e9 / it as f64, h)
}

fn main() {
    for (label, side, region_side) in [
        ("22 m cube", 22.0, 22.0),
        ("40 m cube", 40.0, 40.0),
        ("40 m cube, tree held in 10 m", 40.0, 10.0),
    ] {
        let bounds = Bounds {
            min_ned: DVec3::new(0.0, 0.0, -side),
            max_ned: DVec3::new(side, side, 0.0),
        };
        let region = Bounds {
            min_ned: DVec3::new(0.0, 0.0, -region_side),
            max_ned: DVec3::new(region_side, region_side, 0.0),
        };
        let root = DVec3::new(1.0, 1.0, -1.0);
        for n in [100usize, 300, 1000, 5000] {
            let mut best = [f64::INFINITY; 3];
            let mut hs = [0u64; 3];
            for rep in 0..5 {
                let mut pos = vec![root];
                let mut grid = Tree::new(root, &bounds, 2.5, NeighbourIndex::Grid);
                let (t, h) = {
                    let g = std::cell::RefCell::new(&mut grid);
                    run(
                        &bounds,
                        &region,
                        n,
                        rep,
                        &mut pos,
                        |q| g.borrow().nearest(q),
                        |p, i| {
                            g.borrow_mut().add(p, i);
                        },
                    )
                };
                best[0] = best[0].min(t);
                hs[0] = h;
                let mut pos = vec![root];
                let mut kd: MutableKdTree<f64, 3> = MutableKdTree::default();
                kd.add(&root.to_array(), 0).unwrap();
                let kd = std::cell::RefCell::new(kd);
                let mut count = 1u32;
                let (t, h) = run(
                    &bounds,
                    &region,
                    n,
                    rep,
                    &mut pos,
                    |q| {
                        kd.borrow()
                            .query(&q.to_array())
                            .nearest_one::<SquaredEuclidean<f64>>()
                            .execute()
                            .item
                    },
                    |p, _| {
                        kd.borrow_mut().add(&p.to_array(), count).unwrap();
                        count += 1;
                    },
                );
                best[1] = best[1].min(t);
                hs[1] = h;
                let mut pos = vec![root];
                let mut brute = Tree::new(root, &bounds, 2.5, NeighbourIndex::BruteForce);
                let (t, h) = {
                    let g = std::cell::RefCell::new(&mut brute);
                    run(
                        &bounds,
                        &region,
                        n,
                        rep,
                        &mut pos,
                        |q| g.borrow().nearest(q),
                        |p, i| {
                            g.borrow_mut().add(p, i);
                        },
                    )
                };
                best[2] = best[2].min(t);
                hs[2] = h;
            }
            println!(
                "{label:<30} n={n:<5} grid {:>7.0} ns/it  kiddo {:>7.0} ns/it  scan {:>7.0} ns/it  same answers: {}",
                best[0],
                best[1],
                best[2],
                hs[0] == hs[1] && hs[1] == hs[2]
            );
        }
    }
}
