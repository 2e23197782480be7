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
    (ax + t * dx).hypot(ay + t * dy)
}

/// Closed-form verdict for the capsule of radius `r` around `a`–`b` (NED) against `o`.
pub(crate) fn decide(o: &Obstacle, a: DVec3, b: DVec3, r: f64) -> Verdict {
    if r <= DECIDED_M {
        return Verdict::Unsure;
    }
    // The obstacle's own frame: centred, yaw undone (boxes and cylinders turn about z only).
    let (s, c) = (-o.yaw_rad).sin_cos();
    let local = |p: DVec3| {
        let q = p - o.center_ned;
        DVec3::new(c * q.x - s * q.y, s * q.x + c * q.y, q.z)
    };
    let (la, lb) = (local(a), local(b));
    match o.shape {
        Shape::Cuboid { half_extents: h } => {
            // The segment against the box `[-h - grow, h + grow]` (a per-axis margin).
            let slab = SegmentSlab::new(la, lb, 0.0);
            let meets = |grow: DVec3| slab.hits(-h - grow, h + grow);
            if !meets(DVec3::splat(r + DECIDED_M)) {
                return Verdict::Miss;
            }
            // A point of the box grown along one axis only by r - band is within that of
            // the box: the sphere there overlaps it.
            let g = r - DECIDED_M;
            if [DVec3::X, DVec3::Y, DVec3::Z]
                .into_iter()
                .any(|e| meets(e * g))
            {
                return Verdict::Hit;
            }
            Verdict::Unsure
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
