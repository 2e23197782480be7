//! The narrow phase of [`super::World::is_segment_free`] before GJK: the segment's slab test
//! against a box grown by a margin (the broad phase's node test and the leaves' exact
//! pre-test), and closed-form answers for a capsule against a box or a vertical cylinder when
//! it is more than [`DECIDED_M`] clear of the obstacle or into it. Only the thin band around
//! touching is left to parry's GJK, which decides it as before; outside the band both give the
//! same answer (pinned by the world tests against the GJK-only query on random and grazing
//! segments), so no plan changes.

use glam::DVec3;

use super::shape::{Obstacle, Shape};

/// The band around touching [m] that the closed forms leave to GJK (far above GJK's own
/// error, far below any clearance).
pub(crate) const DECIDED_M: f64 = 1e-5;

/// What the closed form says about a capsule and an obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Verdict {
    /// The capsule is into the obstacle by more than [`DECIDED_M`].
    Hit,
    /// The capsule is clear of the obstacle by more than [`DECIDED_M`].
    Miss,
    /// Within the band, or a case the closed form does not decide: ask GJK.
    Unsure,
}

/// The segment `a`–`b` against boxes grown by a margin: parry's ray–box slab test
/// (`Aabb::loosened(margin).intersects_local_ray(&Ray::new(a, b - a), 1.0)`), operation for
/// operation, with the reciprocals of the direction computed once instead of per box.
pub(crate) struct SegmentSlab {
    origin: DVec3,
    dir: DVec3,
    denom: DVec3,
    margin: f64,
}

impl SegmentSlab {
    pub(crate) fn new(a: DVec3, b: DVec3, margin: f64) -> SegmentSlab {
        let dir = b - a;
        SegmentSlab {
            origin: a,
            dir,
            denom: DVec3::ONE / dir,
            margin,
        }
    }

    /// True if the segment meets the box `[mins, maxs]` grown by the margin.
    #[inline]
    pub(crate) fn hits(&self, mins: DVec3, maxs: DVec3) -> bool {
        let m = DVec3::splat(self.margin);
        let (mins, maxs) = (mins - m, maxs + m);
        let (mut tmin, mut tmax) = (0.0f64, 1.0f64);
        for i in 0..3 {
            let (o, d) = (self.origin[i], self.dir[i]);
            if d == 0.0 {
                if o < mins[i] || o > maxs[i] {
                    return false;
                }
            } else {
                let mut near = (mins[i] - o) * self.denom[i];
                let mut far = (maxs[i] - o) * self.denom[i];
                if near > far {
                    std::mem::swap(&mut near, &mut far);
                }
                tmin = tmin.max(near);
                tmax = tmax.min(far);
                if tmin > tmax {
                    return false;
                }
            }
        }
        true
    }
}

/// Distance [m] from the origin to the 2D segment `a`–`b` (x, y only).
fn distance_xy_to_origin(a: DVec3, b: DVec3) -> f64 {
    let (ax, ay, dx, dy) = (a.x, a.y, b.x - a.x, b.y - a.y);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (-(ax * dx + ay * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (x, y) = (ax + t * dx, ay + t * dy);
    // Not `hypot`: its overflow care is not needed at arena sizes and costs a tenth of a
    // forest's planning time.
    (x * x + y * y).sqrt()
}

/// Distance [m] from the segment `a`–`b` to the solid box `[-h, h]` (same frame). The squared
/// distance along the segment, `Σ_i max(0, |a_i + t d_i| − h_i)²`, is convex and quadratic
/// between the (at most six) parameters where a coordinate crosses a face's plane: each
/// piece's minimum is its vertex clamped into the piece, and the least of them is the
/// distance.
pub(crate) fn segment_box_distance(a: DVec3, b: DVec3, h: DVec3) -> f64 {
    let d = b - a;
    let (a, d, h) = (a.to_array(), d.to_array(), h.to_array());
    let mut cuts = [0.0; 8];
    let mut n = 0;
    cuts[n] = 0.0;
    n += 1;
    for i in 0..3 {
        if d[i] != 0.0 {
            for face in [-h[i], h[i]] {
                let t = (face - a[i]) / d[i];
                if t > 0.0 && t < 1.0 {
                    cuts[n] = t;
                    n += 1;
                }
            }
        }
    }
    cuts[n] = 1.0;
    n += 1;
    let cuts = &mut cuts[..n];
    cuts.sort_by(f64::total_cmp);
    let mut best = f64::INFINITY;
    for w in cuts.windows(2) {
        let (t0, t1) = (w[0], w[1]);
        let mid = 0.5 * (t0 + t1);
        // f(t) = qa t² + qb t + c on this piece: each axis outside a face adds (o + t d)².
        let (mut qa, mut qb) = (0.0, 0.0);
        for i in 0..3 {
            let x = a[i] + mid * d[i];
            let o = if x > h[i] {
                a[i] - h[i]
            } else if x < -h[i] {
                a[i] + h[i]
            } else {
                continue;
            };
            qa += d[i] * d[i];
            qb += 2.0 * o * d[i];
        }
        let t = if qa > 0.0 {
            (-qb / (2.0 * qa)).clamp(t0, t1)
        } else {
            t0
        };
        let f = |t: f64| {
            (0..3)
                .map(|i| {
                    let x = (a[i] + t * d[i]).abs() - h[i];
                    if x > 0.0 { x * x } else { 0.0 }
                })
                .sum::<f64>()
        };
        // Evaluated directly (not from the coefficients): no cancellation near touching.
        best = best.min(f(t));
    }
    best.sqrt()
}

/// Closed-form verdict for the capsule of radius `r` around `a`–`b` (NED) against `o`.
pub(crate) fn decide(o: &Obstacle, a: DVec3, b: DVec3, r: f64) -> Verdict {
    if r <= DECIDED_M {
        return Verdict::Unsure;
    }
    // The obstacle's own frame: centred, yaw undone (boxes and cylinders turn about z only;
    // a vertical cylinder is the same at any yaw, and an unturned box needs no turn).
    let (la, lb) = match o.shape {
        Shape::Cuboid { .. } if o.yaw_rad != 0.0 => {
            let (s, c) = (-o.yaw_rad).sin_cos();
            let local = |p: DVec3| {
                let q = p - o.center_ned;
                DVec3::new(c * q.x - s * q.y, s * q.x + c * q.y, q.z)
            };
            (local(a), local(b))
        }
        _ => (a - o.center_ned, b - o.center_ned),
    };
    match o.shape {
        Shape::Cuboid { half_extents: h } => {
            // The segment against the box `[-h - grow, h + grow]` (a per-axis margin).
            let slab = SegmentSlab::new(la, lb, 0.0);
            let meets = |grow: DVec3| slab.hits(-h - grow, h + grow);
            if !meets(DVec3::splat(r + DECIDED_M)) {
                return Verdict::Miss;
            }
            // The exact distance between the segment and the box, beside the edges and
            // corners too (where the box grown by r per axis is not the capsule's reach).
            let d = segment_box_distance(la, lb, h);
            if d > r + DECIDED_M {
                Verdict::Miss
            } else if d < r - DECIDED_M {
                Verdict::Hit
            } else {
                Verdict::Unsure
            }
        }
        Shape::Cylinder {
            radius_m,
            half_height_m: hh,
        } => {
            // Every point's distance to the solid cylinder is at least its horizontal
            // distance to the axis less the radius.
            if distance_xy_to_origin(la, lb) > radius_m + r + DECIDED_M {
                return Verdict::Miss;
            }
            // The part of the segment within the cylinder's heights: a point of it closer to
            // the axis than radius + r - band is within r - band of the cylinder.
            let dz = lb.z - la.z;
            let (t0, t1) = if dz == 0.0 {
                if la.z.abs() > hh {
                    return Verdict::Unsure;
                }
                (0.0, 1.0)
            } else {
                let (p, q) = ((-hh - la.z) / dz, (hh - la.z) / dz);
                (p.min(q).max(0.0), p.max(q).min(1.0))
            };
            if t0 <= t1 {
                let d = lb - la;
                if distance_xy_to_origin(la + d * t0, la + d * t1) < radius_m + r - DECIDED_M {
                    return Verdict::Hit;
                }
            }
            Verdict::Unsure
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use parry3d_f64::math::Pose;
    use parry3d_f64::query;
    use parry3d_f64::shape::{Cuboid, Segment};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn segment_box_distance_is_parrys_distance_beside_faces_edges_and_corners() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut near_edges = 0;
        for _ in 0..20_000 {
            let h = DVec3::new(
                rng.random_range(0.05..2.0),
                rng.random_range(0.05..2.0),
                rng.random_range(0.05..2.0),
            );
            let mut point = || {
                DVec3::new(
                    rng.random_range(-4.0..4.0),
                    rng.random_range(-4.0..4.0),
                    rng.random_range(-4.0..4.0),
                )
            };
            let (a, b) = (point(), point());
            let exact = segment_box_distance(a, b, h);
            let parry = query::distance(
                &Pose::IDENTITY,
                &Segment::new(a, b),
                &Pose::IDENTITY,
                &Cuboid::new(h),
            )
            .expect("supported")
            .distance;
            assert!(
                (exact - parry).abs() < 1e-9,
                "{a} {b} {h}: {exact} vs {parry}"
            );
            // How often the nearest point lies beside an edge or a corner (two or three
            // coordinates outside the box), where the old per-axis test could not decide.
            let outside = |t: f64| {
                let p = a.lerp(b, t);
                (0..3).filter(|&i| p[i].abs() > h[i]).count()
            };
            near_edges +=
                usize::from(exact > 0.0 && (0..=20).all(|k| outside(k as f64 / 20.0) >= 2));
        }
        assert!(near_edges > 1000, "{near_edges}");
        // Inside, along a face, and a point segment.
        let h = DVec3::splat(1.0);
        assert_eq!(segment_box_distance(DVec3::ZERO, DVec3::X, h), 0.0);
        let along = segment_box_distance(DVec3::new(-3.0, 1.5, 0.0), DVec3::new(3.0, 1.5, 0.0), h);
        assert!((along - 0.5).abs() < 1e-15, "{along}");
        let corner = segment_box_distance(DVec3::splat(2.0), DVec3::splat(2.0), h);
        assert!((corner - 3f64.sqrt()).abs() < 1e-15, "{corner}");
    }
}
