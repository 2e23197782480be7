//! The search tree shared by the planners, with a uniform-grid nearest-neighbour index.
//!
//! Why a grid: nodes are at most `delta` apart from their parent and spread through a
//! bounded box, so a grid of cells about `delta` wide holds a handful of nodes per cell and
//! nearest / radius queries look at a few cells instead of every node. For the report's
//! 22 m cube and `delta = 5` that is 5³ cells.

use glam::DVec3;

use crate::world::Bounds;

/// Index of the root node.
pub(crate) const ROOT: u32 = 0;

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
    grid: Grid,
}

impl Tree {
    pub fn new(root_ned: DVec3, bounds: &Bounds, cell_m: f64) -> Tree {
        let mut grid = Grid::new(bounds, cell_m);
        grid.insert(root_ned, ROOT);
        Tree {
            nodes: vec![Node {
                position_ned: root_ned,
                parent: ROOT,
                cost_m: 0.0,
            }],
            grid,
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
        self.grid.insert(position_ned, id);
        id
    }

    /// Nearest node to `q` (Euclidean).
    pub fn nearest(&self, q: DVec3) -> u32 {
        self.grid.nearest(q, &self.nodes)
    }

    /// Nodes within `radius_m` of `q`, appended to `out` (cleared first).
    pub fn within(&self, q: DVec3, radius_m: f64, out: &mut Vec<u32>) {
        self.grid.within(q, radius_m, &self.nodes, out);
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

/// Uniform grid of node indices over the bounds (points outside are clamped to the border cells).
#[derive(Debug, Clone)]
struct Grid {
    min: DVec3,
    inv_cell: f64,
    cell_m: f64,
    dims: [usize; 3],
    cells: Vec<Vec<u32>>,
}

impl Grid {
    fn new(bounds: &Bounds, cell_m: f64) -> Grid {
        let extent = bounds.extent();
        // At most 32 cells per axis: finer grids only cost memory for small deltas.
        let cell_m = cell_m.max(extent.max_element() / 32.0);
        let dim = |e: f64| ((e / cell_m).ceil() as usize).clamp(1, 32);
        let dims = [dim(extent.x), dim(extent.y), dim(extent.z)];
        Grid {
            min: bounds.min_ned,
            inv_cell: 1.0 / cell_m,
            cell_m,
            dims,
            cells: vec![Vec::new(); dims[0] * dims[1] * dims[2]],
        }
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
        let i = self.index(self.coords(p));
        self.cells[i].push(id);
    }

    fn nearest(&self, q: DVec3, nodes: &[Node]) -> u32 {
        let c = self.coords(q);
        let mut best = (f64::INFINITY, ROOT);
        let max_ring = self.dims.iter().copied().max().unwrap_or(1);
        for ring in 0..=max_ring {
            self.for_ring(c, ring, |cell| {
                for &id in cell {
                    let d = nodes[id as usize].position_ned.distance_squared(q);
                    // Ties go to the lower index, so the answer does not depend on cell order.
                    if d < best.0 || (d == best.0 && id < best.1) {
                        best = (d, id);
                    }
                }
            });
            // Anything in ring + 1 or beyond is at least `ring · cell` away from q (q may sit on
            // the edge of its own cell); a point clamped into the border cells is handled by
            // the same bound because clamping only moves cells closer.
            let reach = ring as f64 * self.cell_m;
            if best.0.is_finite() && best.0 <= reach * reach {
                break;
            }
        }
        best.1
    }

    /// Calls `f` on every cell at Chebyshev distance exactly `ring` from `c`.
    fn for_ring(&self, c: [usize; 3], ring: usize, mut f: impl FnMut(&[u32])) {
        let r = ring as i64;
        let range = |ci: usize, d: usize| {
            let lo = (ci as i64 - r).max(0) as usize;
            let hi = ((ci as i64 + r) as usize).min(d - 1);
            (lo, hi)
        };
        let (x0, x1) = range(c[0], self.dims[0]);
        let (y0, y1) = range(c[1], self.dims[1]);
        let (z0, z1) = range(c[2], self.dims[2]);
        for z in z0..=z1 {
            let dz = (z as i64 - c[2] as i64).abs();
            for y in y0..=y1 {
                let dy = (y as i64 - c[1] as i64).abs();
                for x in x0..=x1 {
                    let dx = (x as i64 - c[0] as i64).abs();
                    if dx.max(dy).max(dz) == r {
                        f(&self.cells[self.index([x, y, z])]);
                    }
                }
            }
        }
    }

    fn within(&self, q: DVec3, radius_m: f64, nodes: &[Node], out: &mut Vec<u32>) {
        out.clear();
        let lo = self.coords(q - DVec3::splat(radius_m));
        let hi = self.coords(q + DVec3::splat(radius_m));
        let r2 = radius_m * radius_m;
        for z in lo[2]..=hi[2] {
            for y in lo[1]..=hi[1] {
                for x in lo[0]..=hi[0] {
                    for &id in &self.cells[self.index([x, y, z])] {
                        if nodes[id as usize].position_ned.distance_squared(q) <= r2 {
                            out.push(id);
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

    #[test]
    fn grid_nearest_and_radius_match_brute_force() {
        let bounds = Bounds::default();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut tree = Tree::new(bounds.sample(&mut rng), &bounds, 2.5);
        for _ in 0..700 {
            let parent = rng.random_range(0..tree.len()) as u32;
            tree.add(bounds.sample(&mut rng), parent);
        }
        let mut out = Vec::new();
        for _ in 0..500 {
            // Some queries fall outside the bounds (clamped cells).
            let q = bounds.sample(&mut rng) * 1.3 - DVec3::splat(3.0);
            let brute = (0..tree.len() as u32)
                .min_by(|&a, &b| {
                    tree.position(a)
                        .distance(q)
                        .total_cmp(&tree.position(b).distance(q))
                })
                .expect("non-empty");
            assert_eq!(tree.nearest(q), brute);
            let r = rng.random_range(0.5..6.0);
            tree.within(q, r, &mut out);
            let brute: Vec<u32> = (0..tree.len() as u32)
                .filter(|&i| tree.position(i).distance(q) <= r)
                .collect();
            assert_eq!(out, brute);
        }
    }

    #[test]
    fn path_to_walks_back_to_the_root_and_costs_add_up() {
        let bounds = Bounds::default();
        let mut tree = Tree::new(DVec3::new(1.0, 1.0, -1.0), &bounds, 5.0);
        let a = tree.add(DVec3::new(4.0, 5.0, -1.0), ROOT);
        let b = tree.add(DVec3::new(4.0, 5.0, -13.0), a);
        assert_eq!(tree.path_to(b).len(), 3);
        assert!((tree.nodes[b as usize].cost_m - 17.0).abs() < 1e-12);
        assert_eq!(tree.edges().count(), 2);
    }
}
