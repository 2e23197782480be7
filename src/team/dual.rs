//! The cone allocation's optimum through its dual, by semismooth Newton in three unknowns.
//!
//! ```text
//! minimise ½ Σ |μ_i − μ_i°|²  such that  Σ μ_i = F,  μ_i ∈ C_i = B_i ∩ K_i
//! B_i = { |μ − m_i g e3| ≤ T_i,max }      K_i = { |μ| cos α ≤ n_i · μ }
//! ```
//!
//! With `λ` the multiplier of the sum, each member's minimiser is `μ_i(λ) = P_i(μ_i° + λ)`,
//! `P_i` the projection onto `C_i`, and the optimum is the `λ` at which they sum to `F`: the
//! maximiser of the concave dual `θ(λ) = Σ ½ dist²(μ_i° + λ, C_i) − λ·(Σ μ_i° − F) − ½ N |λ|²`,
//! whose gradient is `F − Σ μ_i(λ)` and whose generalised Hessian is `−Σ ∂P_i`. `μ_i = P_i(·)`
//! with a common `λ` is the cone program's KKT condition itself, so when the sum closes the
//! split is the optimum: of the program with `F` moved by the residual, which is stopped at
//! `10⁻¹⁰ max(|F|, 1 N)`, a hundred times inside what `admits` accepts.
//!
//! Each `P_i` is closed form when at most one of its two constraints is active: the
//! projection onto the cone alone if that lands in the ball, onto the ball alone if that
//! lands in the cone (a projection onto a superset that lands in `C_i` is the projection onto
//! `C_i`). When neither does, both are active and this path gives up; so it does when the
//! Newton steps stall (a force beyond the team has no `λ`). The caller then runs clarabel.

use glam::{DMat3, DVec3};

/// Newton steps before giving up: these converge in 2–8 (2–10 members on the bench).
const MAX_STEPS: u32 = 40;

/// The residual `|F − Σ μ_i|` at which the split is taken, relative to `max(|F|, 1 N)`.
const TOLERANCE: f64 = 1e-10;

/// Added to `Σ ∂P_i` so that a step exists when members sit at their cone's apex (their
/// `∂P_i` is zero) [dimensionless: each `∂P_i` has eigenvalues in 0..1].
const REGULARISATION: f64 = 1e-12;

/// One member's feasible set `C_i`.
#[derive(Debug, Clone, Copy)]
pub(super) struct MemberSet {
    /// The thrust ball's centre `m_i g e3` [N].
    pub centre: DVec3,
    /// The thrust ball's radius `T_i,max` [N].
    pub radius: f64,
    /// The direction cone's axis `n_i` (unit, NED).
    pub axis: DVec3,
    /// `cos α`, `sin α` of the cone's half-angle.
    pub cos: f64,
    pub sin: f64,
}

/// A projection and its (generalised) Jacobian.
pub(super) struct Projected {
    pub point: DVec3,
    pub jacobian: DMat3,
}

impl MemberSet {
    pub(super) fn in_cone(&self, x: DVec3) -> bool {
        x.length() * self.cos <= self.axis.dot(x)
    }

    pub(super) fn in_ball(&self, x: DVec3) -> bool {
        (x - self.centre).length() <= self.radius
    }

    /// The projection onto the cone `K_i`.
    fn onto_cone(&self, y: DVec3) -> Projected {
        let t = self.axis.dot(y);
        let v = y - self.axis * t;
        let s = v.length();
        if s * self.cos <= t * self.sin {
            return Projected {
                point: y,
                jacobian: DMat3::IDENTITY,
            };
        }
        // In the polar cone (half-angle π/2 − α about −n_i): the apex.
        if s * self.sin <= -t * self.cos || s == 0.0 {
            return Projected {
                point: DVec3::ZERO,
                jacobian: DMat3::ZERO,
            };
        }
        let radial = v / s;
        let u = self.axis * self.cos + radial * self.sin;
        let along = t * self.cos + s * self.sin;
        // ∂P = u uᵀ + (y·u) sin α / s · w wᵀ, w ⊥ n_i and the radial direction.
        let w = self.axis.cross(radial);
        Projected {
            point: u * along,
            jacobian: outer(u, u) + outer(w, w) * (along * self.sin / s),
        }
    }

    /// The projection onto the ball `B_i`.
    fn onto_ball(&self, y: DVec3) -> Projected {
        let offset = y - self.centre;
        let d = offset.length();
        if d <= self.radius {
            return Projected {
                point: y,
                jacobian: DMat3::IDENTITY,
            };
        }
        let e = offset / d;
        Projected {
            point: self.centre + e * self.radius,
            jacobian: (DMat3::IDENTITY - outer(e, e)) * (self.radius / d),
        }
    }

    /// The projection onto `C_i`, or `None` when both constraints are active there.
    pub(super) fn project(&self, y: DVec3) -> Option<Projected> {
        let cone = self.onto_cone(y);
        if self.in_ball(cone.point) {
            return Some(cone);
        }
        let ball = self.onto_ball(y);
        self.in_cone(ball.point).then_some(ball)
    }
}

fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

/// The members' splits at `λ`, their sum's Jacobian, and the dual `θ(λ)`.
struct DualPoint {
    forces: Vec<DVec3>,
    jacobian: DMat3,
    /// `F − Σ μ_i` [N].
    residual: DVec3,
    /// `θ(λ)` [N²].
    value: f64,
}

fn evaluate(
    sets: &[MemberSet],
    force: DVec3,
    preferred: &[DVec3],
    lambda: DVec3,
) -> Option<DualPoint> {
    let mut forces = Vec::with_capacity(sets.len());
    let mut jacobian = DMat3::ZERO;
    let mut value = 0.0;
    let mut total = DVec3::ZERO;
    let mut preferred_total = DVec3::ZERO;
    for (set, mu) in sets.iter().zip(preferred) {
        let y = *mu + lambda;
        let p = set.project(y)?;
        value += 0.5 * (y - p.point).length_squared();
        jacobian += p.jacobian;
        total += p.point;
        preferred_total += *mu;
        forces.push(p.point);
    }
    value -=
        lambda.dot(preferred_total - force) + 0.5 * sets.len() as f64 * lambda.length_squared();
    Some(DualPoint {
        forces,
        jacobian,
        residual: force - total,
        value,
    })
}

/// The optimum split of `force` [N] nearest `preferred` within `sets`, and the Newton steps
/// taken; `None` when this path cannot certify it (module docs).
pub(super) fn solve(
    sets: &[MemberSet],
    force: DVec3,
    preferred: &[DVec3],
) -> Option<(Vec<DVec3>, u32)> {
    let tolerance = TOLERANCE * force.length().max(1.0);
    let mut lambda = DVec3::ZERO;
    let mut here = evaluate(sets, force, preferred, lambda)?;
    for step in 0..=MAX_STEPS {
        if here.residual.length() <= tolerance {
            return Some((here.forces, step));
        }
        if step == MAX_STEPS {
            break;
        }
        let hessian = here.jacobian + DMat3::IDENTITY * REGULARISATION;
        let direction = hessian.inverse() * here.residual;
        if !direction.is_finite() {
            return None;
        }
        // Armijo on θ, but a step that halves the residual is taken as it is: near the
        // optimum θ's rise is below its rounding.
        let slope = here.residual.dot(direction);
        let mut length = 1.0;
        loop {
            let next = evaluate(sets, force, preferred, lambda + direction * length)?;
            if next.residual.length() <= 0.5 * here.residual.length()
                || next.value >= here.value + 1e-4 * length * slope
            {
                lambda += direction * length;
                here = next;
                break;
            }
            length *= 0.5;
            if length < 1e-6 {
                return None;
            }
        }
    }
    None
}
