//! The search tree shared by the planners, with an exact nearest-neighbour index.
//!
//! Two indexes, both exact (the same node as a scan of every node, ties to the lower index),
//! so the choice never changes a plan ([`NeighbourIndex`]):
//! - `Grid` (default): a uniform grid over the bounds, each cell holding the positions of its
//!   nodes. A nearest query scans shells of cells outward from the query's cell, clipped to
//!   the box of cells that hold nodes, skips cells farther than the best so far, and stops as
//!   soon as the best distance is below the distance to the unscanned cells. The cell size
//!   follows the tree's density: the grid is built when the tree reaches [`SCAN_BELOW`] nodes
//!   and rebuilt each time it doubles, with cells holding about [`NODES_PER_CELL`] nodes of
//!   the box the nodes occupy (no smaller than the planner's minimum). A smaller tree is
//!   scanned directly (faster than any index for so few points), so short plans build none.
//! - `BruteForce`: a scan of every node (the reference the grid is tested against).

use glam::DVec3;

use super::NeighbourIndex;
use crate::world::Bounds;

/// Index of the root node.
pub(crate) const ROOT: u32 = 0;

/// Trees with fewer nodes than this answer queries by scanning every node.
pub(crate) const SCAN_BELOW: usize = 128;

/// Target mean number of nodes per cell of the occupied box when the grid is (re)built.
pub(crate) const NODES_PER_CELL: f64 = 6.0;

/// A tree node.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Node {
    /// Position, NED [m].
    pub position_ned: DVec3,
    /// Parent index (the root is its own parent).
    pub parent: u32,
    /// Path length from the root [m].
    pub cost_m: f64,
}

/// A rooted tree of collision-free nodes with a spatial index.
#[derive(Debug, Clone)]
pub(crate) struct Tree {
    pub nodes: Vec<Node>,
    index: NeighbourIndex,
    bounds: Bounds,
    /// Smallest grid cell [m].
    min_cell_m: f64,
    /// `None` while the tree is scanned (brute force, or fewer than `SCAN_BELOW` nodes).
    grid: Option<Grid>,
    /// Node count at which the grid is next rebuilt.
    rebuild_at: usize,
}

impl Tree {
    pub fn new(root_ned: DVec3, bounds: &Bounds, min_cell_m: f64, index: NeighbourIndex) -> Tree {
        Tree {
            nodes: vec![Node {
                position_ned: root_ned,
                parent: ROOT,
                cost_m: 0.0,
            }],
            index,
            bounds: *bounds,
            min_cell_m,
            grid: None,
            rebuild_at: SCAN_BELOW,
        }
    }

    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    pub fn position(&self, i: u32) -> DVec3 {
        self.nodes[i as usize].position_ned
    }

    pub fn add(&mut self, position_ned: DVec3, parent: u32) -> u32 {
        let id = self.nodes.len() as u32;
        let cost_m =
            self.nodes[parent as usize].cost_m + self.position(parent).distance(position_ned);
        self.nodes.push(Node {
            position_ned,
            parent,
            cost_m,
        });
        if self.index == NeighbourIndex::Grid && self.nodes.len() >= self.rebuild_at {
            self.grid = Some(Grid::build(&self.bounds, self.min_cell_m, &self.nodes));
            self.rebuild_at *= 2;
        } else if let Some(g) = &mut self.grid {
            g.insert(position_ned, id);
        }
        id
    }

    /// Nearest node to `q` (Euclidean; of equally near nodes, the lowest index).
    pub fn nearest(&self, q: DVec3) -> u32 {
        match &self.grid {
            Some(g) => g.nearest(q),
            None => scan_nearest(&self.nodes, q),
        }
    }

    /// Nodes within `radius_m` of `q`, in increasing index order, into `out` (cleared first).
    pub fn within(&self, q: DVec3, radius_m: f64, out: &mut Vec<u32>) {
        out.clear();
        match &self.grid {
            Some(g) => g.within(q, radius_m, out),
            None => {
                let r2 = radius_m * radius_m;
                out.extend(
                    (0..self.nodes.len() as u32)
                        .filter(|&i| self.nodes[i as usize].position_ned.distance_squared(q) <= r2),
                );
            }
        }
    }

    /// Positions from the root to node `i`.
    pub fn path_to(&self, mut i: u32) -> Vec<DVec3> {
        let mut path = vec![self.position(i)];
        while i != ROOT {
            i = self.nodes[i as usize].parent;
            path.push(self.position(i));
        }
        path.reverse();
        path
    }

    /// Every parent–child edge, for drawing.
    pub fn edges(&self) -> impl Iterator<Item = (DVec3, DVec3)> + '_ {
        self.nodes
            .iter()
            .skip(1)
            .map(|n| (self.nodes[n.parent as usize].position_ned, n.position_ned))
    }
}

/// The nearest of `nodes` to `q` by a scan (ties to the lower index).
fn scan_nearest(nodes: &[Node], q: DVec3) -> u32 {
    let mut best = (f64::INFINITY, ROOT);
    for (i, n) in nodes.iter().enumerate() {
        let d = n.position_ned.distance_squared(q);
        // Strict: an equal distance later in the scan has a higher index.
        if d < best.0 {
            best = (d, i as u32);
        }
    }
    best.1
}

/// A node's position and index, stored in its cell so a scan needs no lookup in the node list.
#[derive(Debug, Clone, Copy)]
struct Entry {
    position_ned: DVec3,
    id: u32,
}

/// Uniform grid of nodes over the bounds (points outside are clamped to the border cells).
#[derive(Debug, Clone)]
struct Grid {
    min: DVec3,
    inv_cell: f64,
    cell_m: f64,
    dims: [usize; 3],
    cells: Vec<Vec<Entry>>,
    /// Smallest and largest cell coordinates that hold a node (inclusive).
    occupied_lo: [usize; 3],
    occupied_hi: [usize; 3],
}

impl Grid {
    /// A grid over `bounds` holding `nodes`, its cell sized so that the box the nodes occupy
    /// has about `NODES_PER_CELL` nodes a cell (at least `min_cell_m`, at most 32 cells an axis).
    fn build(bounds: &Bounds, min_cell_m: f64, nodes: &[Node]) -> Grid {
        let extent = bounds.extent();
        let (lo, hi) = nodes.iter().fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), n| (lo.min(n.position_ned), hi.max(n.position_ned)),
        );
        let occupied = (hi - lo).max(DVec3::splat(min_cell_m));
        let volume = occupied.x * occupied.y * occupied.z;
        let cell_m = (volume * NODES_PER_CELL / nodes.len() as f64)
            .cbrt()
            .max(min_cell_m)
            .max(extent.max_element() / 32.0)
            .min(extent.max_element());
        let dim = |e: f64| ((e / cell_m).ceil() as usize).clamp(1, 32);
        let dims = [dim(extent.x), dim(extent.y), dim(extent.z)];
        let mut grid = Grid {
            min: bounds.min_ned,
            inv_cell: 1.0 / cell_m,
            cell_m,
            dims,
            cells: vec![Vec::new(); dims[0] * dims[1] * dims[2]],
            occupied_lo: dims,
            occupied_hi: [0; 3],
        };
        for (i, n) in nodes.iter().enumerate() {
            grid.insert(n.position_ned, i as u32);
        }
        grid
    }

    fn coords(&self, p: DVec3) -> [usize; 3] {
        let c = (p - self.min) * self.inv_cell;
        let f = |v: f64, d: usize| (v.floor().max(0.0) as usize).min(d - 1);
        [
            f(c.x, self.dims[0]),
            f(c.y, self.dims[1]),
            f(c.z, self.dims[2]),
        ]
    }

    fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    fn insert(&mut self, p: DVec3, id: u32) {
        let c = self.coords(p);
        self.occupied_lo = [0, 1, 2].map(|k| self.occupied_lo[k].min(c[k]));
        self.occupied_hi = [0, 1, 2].map(|k| self.occupied_hi[k].max(c[k]));
        let i = self.index(c);
        self.cells[i].push(Entry {
            position_ned: p,
            id,
        });
    }

    /// Exact nearest node (ties to the lower index). Needs at least one node.
    fn nearest(&self, q: DVec3) -> u32 {
        let c = self.coords(q);
        let (lo, hi) = (self.occupied_lo, self.occupied_hi);
        let qi = [q.x, q.y, q.z];
        // Rings nearer than the occupied box are empty: start at its Chebyshev distance.
        let first_ring = (0..3)
            .map(|k| lo[k].saturating_sub(c[k]).max(c[k].saturating_sub(hi[k])))
            .max()
            .unwrap_or(0);
        let mut best = (f64::INFINITY, u32::MAX);
        let mut ring = first_ring;
        loop {
            self.scan_ring(c, ring, q, &mut best);
            // Every node not yet scanned lies in a cell outside [c - ring, c + ring] on some
            // axis, hence beyond one of the box's faces; faces at the occupied box's edge
            // have nothing beyond them. The nearest face that does bounds their distance.
            let mut bound = f64::INFINITY;
            for k in 0..3 {
                if c[k] > lo[k] + ring {
                    let face = self.min[k] + (c[k] - ring) as f64 * self.cell_m;
                    bound = bound.min((qi[k] - face).max(0.0));
                }
                if c[k] + ring < hi[k] {
                    let face = self.min[k] + (c[k] + ring + 1) as f64 * self.cell_m;
                    bound = bound.min((face - qi[k]).max(0.0));
                }
            }
            // Margin: a node's cell comes from a rounded division, its face from a rounded
            // product; 1 nm covers both by orders of magnitude.
            let bound = (bound - 1e-9).max(0.0);
            // Strict: a node at exactly `bound` could have a lower index than the best.
            if bound == f64::INFINITY || best.0 < bound * bound {
                return best.1;
            }
            ring += 1;
        }
    }

    /// Squared distance along axis `k` from `q` to the slab of cells `j` [m²].
    fn slab_d2(&self, k: usize, j: usize, q: f64) -> f64 {
        let lo = self.min[k] + j as f64 * self.cell_m;
        let d = (lo - q).max(q - (lo + self.cell_m)).max(0.0);
        d * d
    }

    /// Updates `best` with the nodes in the cells at Chebyshev distance exactly `ring` from
    /// `c`, clipped to the occupied box. Rows and cells farther from `q` than the best so far
    /// are skipped (strictly farther: an equally near node may have a lower index).
    fn scan_ring(&self, c: [usize; 3], ring: usize, q: DVec3, best: &mut (f64, u32)) {
        let range = |k: usize| {
            let lo = c[k].saturating_sub(ring).max(self.occupied_lo[k]);
            let hi = (c[k] + ring).min(self.occupied_hi[k]);
            (lo, hi)
        };
        let (x0, x1) = range(0);
        let (y0, y1) = range(1);
        let (z0, z1) = range(2);
        let scan = |x: usize, y: usize, z: usize, d2_yz: f64, best: &mut (f64, u32)| {
            if d2_yz + self.slab_d2(0, x, q.x) > best.0 {
                return;
            }
            for e in &self.cells[self.index([x, y, z])] {
                let d = e.position_ned.distance_squared(q);
                if d < best.0 || (d == best.0 && e.id < best.1) {
                    *best = (d, e.id);
                }
            }
        };
        let on_shell = |v: usize, ck: usize| v.abs_diff(ck) == ring;
        for z in z0..=z1 {
            let dz2 = self.slab_d2(2, z, q.z);
            if dz2 > best.0 {
                continue;
            }
            let z_face = on_shell(z, c[2]);
            for y in y0..=y1 {
                let d2_yz = dz2 + self.slab_d2(1, y, q.y);
                if d2_yz > best.0 {
                    continue;
                }
                if z_face || on_shell(y, c[1]) {
                    for x in x0..=x1 {
                        scan(x, y, z, d2_yz, best);
                    }
                } else {
                    // Only the two x ends of this row are on the shell.
                    if let Some(xl) = c[0].checked_sub(ring)
                        && (x0..=x1).contains(&xl)
                    {
                        scan(xl, y, z, d2_yz, best);
                    }
                    let xr = c[0] + ring;
                    if ring > 0 && (x0..=x1).contains(&xr) {
                        scan(xr, y, z, d2_yz, best);
                    }
                }
            }
        }
    }

    /// Nodes within `radius_m` of `q`, appended to `out` in increasing index order.
    fn within(&self, q: DVec3, radius_m: f64, out: &mut Vec<u32>) {
        let lo = self.coords(q - DVec3::splat(radius_m));
        let hi = self.coords(q + DVec3::splat(radius_m));
        let lo = [0, 1, 2].map(|k| lo[k].max(self.occupied_lo[k]));
        let hi = [0, 1, 2].map(|k| hi[k].min(self.occupied_hi[k]));
        let r2 = radius_m * radius_m;
        for z in lo[2]..=hi[2] {
            for y in lo[1]..=hi[1] {
                for x in lo[0]..=hi[0] {
                    for e in &self.cells[self.index([x, y, z])] {
                        if e.position_ned.distance_squared(q) <= r2 {
                            out.push(e.id);
                        }
                    }
                }
            }
        }
        // Deterministic order independent of the grid layout.
        out.sort_unstable();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The reference: nearest by a scan, ties to the lower index.
    fn brute_nearest(tree: &Tree, q: DVec3) -> u32 {
        (0..tree.len() as u32)
            .min_by(|&a, &b| {
                tree.position(a)
                    .distance_squared(q)
                    .total_cmp(&tree.position(b).distance_squared(q))
            })
            .expect("non-empty")
    }

    fn check_against_brute_force(bounds: &Bounds, cell_m: f64, spread: f64, seed: u64) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        // Nodes in a cluster (a fraction `spread` of the bounds) like a young tree, queries
        // anywhere, some outside the bounds (clamped cells).
        let centre = bounds.sample(&mut rng);
        let cluster = |rng: &mut ChaCha8Rng| {
            let p = bounds.sample(rng);
            (centre + (p - centre) * spread).clamp(bounds.min_ned, bounds.max_ned)
        };
        let mut tree = Tree::new(cluster(&mut rng), bounds, cell_m, NeighbourIndex::Grid);
        let mut out = Vec::new();
        for step in 0..600 {
            let parent = rng.random_range(0..tree.len()) as u32;
            // Every 50th node repeats an existing position: a tie.
            let p = if step % 50 == 49 {
                tree.position(parent)
            } else {
                cluster(&mut rng)
            };
            tree.add(p, parent);
            for _ in 0..3 {
                let q = if rng.random::<f64>() < 0.1 {
                    tree.position(rng.random_range(0..tree.len()) as u32)
                } else {
                    bounds.sample(&mut rng) * 1.3 - DVec3::splat(3.0)
                };
                assert_eq!(
                    tree.nearest(q),
                    brute_nearest(&tree, q),
                    "n = {}",
                    tree.len()
                );
                if let Some(g) = &tree.grid {
                    assert_eq!(
                        g.nearest(q),
                        brute_nearest(&tree, q),
                        "grid, n = {}",
                        tree.len()
                    );
                }
                let r = rng.random_range(0.5..6.0);
                tree.within(q, r, &mut out);
                let brute: Vec<u32> = (0..tree.len() as u32)
                    .filter(|&i| tree.position(i).distance_squared(q) <= r * r)
                    .collect();
                assert_eq!(out, brute);
            }
        }
    }

    #[test]
    fn grid_nearest_and_radius_match_brute_force() {
        let big =
            Bounds::new(DVec3::new(0.0, 0.0, -40.0), DVec3::new(40.0, 40.0, 0.0)).expect("bounds");
        for (seed, spread) in [(3, 1.0), (4, 0.2), (5, 0.05)] {
            check_against_brute_force(&Bounds::default(), 2.5, spread, seed);
            check_against_brute_force(&big, 2.5, spread, seed + 10);
            check_against_brute_force(&big, 0.3, spread, seed + 20);
        }
    }

    #[test]
    fn brute_force_index_answers_the_same() {
        let bounds = Bounds::default();
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let root = bounds.sample(&mut rng);
        let mut grid = Tree::new(root, &bounds, 2.5, NeighbourIndex::Grid);
        let mut brute = Tree::new(root, &bounds, 2.5, NeighbourIndex::BruteForce);
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for _ in 0..300 {
            let p = bounds.sample(&mut rng);
            let q = bounds.sample(&mut rng);
            let n = grid.nearest(p);
            assert_eq!(n, brute.nearest(p));
            grid.add(p, n);
            brute.add(p, n);
            grid.within(q, 4.0, &mut a);
            brute.within(q, 4.0, &mut b);
            assert_eq!(a, b);
        }
    }

    #[test]
    fn path_to_walks_back_to_the_root_and_costs_add_up() {
        let bounds = Bounds::default();
        let mut tree = Tree::new(
            DVec3::new(1.0, 1.0, -1.0),
            &bounds,
            5.0,
            NeighbourIndex::Grid,
        );
        let a = tree.add(DVec3::new(4.0, 5.0, -1.0), ROOT);
        let b = tree.add(DVec3::new(4.0, 5.0, -13.0), a);
        assert_eq!(tree.path_to(b).len(), 3);
        assert!((tree.nodes[b as usize].cost_m - 17.0).abs() < 1e-12);
        assert_eq!(tree.edges().count(), 2);
    }
}
