//! Path shortcutting (seeded): random "partial" shortcuts between two points anywhere on the
//! path (Geraerts & Overmars 2007), then one greedy pass that drops every vertex the path can
//! skip. Both ends stay where they are.
//!
//! Why points on segments and not only vertices: an RRT path zig-zags by up to `delta`
//! around the straight line; joining two interior points of segments removes the corner
//! between them, which a vertex-to-vertex shortcut cannot do when the vertices themselves
//! do not see each other. New points lie on already-checked segments, so every kept piece
//! of the old path stays collision-free (a sub-segment of a free capsule is free).

use glam::DVec3;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Shortens `path` (at least its two ends are kept) with `iterations` random shortcut attempts
/// and a final greedy pass; `edge_free(a, b)` decides whether a straight piece may be used.
pub fn shortcut_path(
    path: &[DVec3],
    iterations: usize,
    rng: &mut ChaCha8Rng,
    mut edge_free: impl FnMut(DVec3, DVec3) -> bool,
) -> Vec<DVec3> {
    let mut p = path.to_vec();
    p.dedup();
    let mut cumulative = Vec::with_capacity(p.len());
    for _ in 0..iterations {
        if p.len() < 3 {
            break;
        }
        cumulative.clear();
        cumulative.push(0.0);
        for w in p.windows(2) {
            let last = cumulative.last().copied().unwrap_or(0.0);
            cumulative.push(last + w[0].distance(w[1]));
        }
        let total = cumulative.last().copied().unwrap_or(0.0);
        let (mut s1, mut s2) = (rng.random::<f64>() * total, rng.random::<f64>() * total);
        if s1 > s2 {
            std::mem::swap(&mut s1, &mut s2);
        }
        let (i, a) = locate(&p, &cumulative, s1);
        let (j, b) = locate(&p, &cumulative, s2);
        // Same segment: nothing to gain; and only worth a collision check if it is shorter.
        if i >= j || a.distance(b) >= (s2 - s1) - 1e-9 {
            continue;
        }
        if !edge_free(a, b) {
            continue;
        }
        let mut next = Vec::with_capacity(p.len() + 2);
        next.extend_from_slice(&p[..=i]);
        next.push(a);
        next.push(b);
        next.extend_from_slice(&p[j + 1..]);
        next.dedup();
        p = next;
    }
    // Greedy pass: from each kept vertex jump to the farthest vertex it sees.
    let mut out = Vec::with_capacity(p.len());
    let mut i = 0;
    out.push(p[0]);
    while i + 1 < p.len() {
        let mut j = p.len() - 1;
        while j > i + 1 && !edge_free(p[i], p[j]) {
            j -= 1;
        }
        out.push(p[j]);
        i = j;
    }
    out
}

/// Segment index and point at arc length `s` along `p`.
fn locate(p: &[DVec3], cumulative: &[f64], s: f64) -> (usize, DVec3) {
    let segments = p.len() - 1;
    let i = cumulative[1..segments]
        .partition_point(|&c| c <= s)
        .min(segments - 1);
    let len = cumulative[i + 1] - cumulative[i];
    let f = if len > 0.0 {
        ((s - cumulative[i]) / len).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (i, p[i].lerp(p[i + 1], f))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::path_length;
    use rand::SeedableRng;

    #[test]
    fn shortcut_straightens_a_zigzag_in_free_space_and_keeps_the_ends() {
        let zigzag: Vec<DVec3> = (0..10)
            .map(|k| DVec3::new(k as f64 * 2.0, if k % 2 == 0 { 0.0 } else { 3.0 }, -5.0))
            .collect();
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let out = shortcut_path(&zigzag, 50, &mut rng, |_, _| true);
        assert_eq!(out, vec![zigzag[0], zigzag[9]]);
    }

    #[test]
    fn shortcut_never_uses_a_blocked_piece_and_never_lengthens() {
        // Block any piece crossing the plane x = 5 below y = 2.5 (a wall with a gap above).
        let blocked = |a: DVec3, b: DVec3| {
            if (a.x - 5.0) * (b.x - 5.0) >= 0.0 {
                return false;
            }
            let f = (5.0 - a.x) / (b.x - a.x);
            a.lerp(b, f).y < 2.5
        };
        let path = vec![
            DVec3::new(0.0, 0.0, -5.0),
            DVec3::new(2.0, 1.0, -5.0),
            DVec3::new(4.0, 4.0, -5.0),
            DVec3::new(6.0, 4.0, -5.0),
            DVec3::new(8.0, 1.0, -5.0),
            DVec3::new(10.0, 0.0, -5.0),
        ];
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let out = shortcut_path(&path, 200, &mut rng, |a, b| !blocked(a, b));
        assert_eq!(out.first(), path.first());
        assert_eq!(out.last(), path.last());
        assert!(path_length(&out) < path_length(&path));
        for w in out.windows(2) {
            assert!(!blocked(w[0], w[1]), "{} {}", w[0], w[1]);
        }
    }
}
