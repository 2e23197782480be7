//! Resolving the rigid-load set's cables at a switch: snap impulses, which cables pull, and the
//! projection back onto the lengths, each a small system in the coupling matrix `A`.

// Small dense systems: the indices are the algebra's.
#![allow(clippy::needless_range_loop)]

use super::set::{RigidSet, Scratch, State};
use super::step::Geometry;
use crate::physics::set::{AT_LENGTH_M, SPEED_TOLERANCE_M_S};
use crate::physics::solve::{MAX_CABLES, Small};
use crate::physics::{CableEvent, CableMode};

/// The position projection stops when every projected cable is within this of its length [m].
const LENGTH_TOLERANCE_M: f64 = 1e-13;
/// Most linearised position corrections per projection (the rotation makes the correction
/// nonlinear; the error squares at each pass, so two suffice after an RK4 step).
const MAX_PROJECTION_PASSES: usize = 4;

impl RigidSet {
    /// Resolves the cables of `x` at a switch, `t_s` into the step: the cables at their length
    /// snap (an inelastic impulse problem), then pull or go slack (the tensions'
    /// complementarity problem), then the taut ones are projected onto their lengths. Records
    /// an event for every cable that changed mode or took an impulse. `sc.rotors` must hold
    /// the step's rotor profiles; `sc.stage` is overwritten.
    pub(crate) fn resolve(&mut self, x: &mut State, t_s: f64, sc: &mut Scratch) {
        let mut list = [0usize; MAX_CABLES];
        let mut geo = [Geometry::default(); MAX_CABLES];
        let mut n = 0;
        for c in 0..self.cables.len() {
            let g = self.geometry(x, c);
            if g.d >= self.cables[c].length_m - AT_LENGTH_M {
                list[n] = c;
                geo[n] = g;
                n += 1;
            }
        }
        let old_modes: Vec<CableMode> = self.status.iter().map(|s| s.mode).collect();
        // Impulses: post-snap speeds along the cables `ḋ − A Λ ≤ 0`, `Λ ≥ 0`, complementary.
        let mut impulse = [0.0; MAX_CABLES];
        let mut sys = Small::new(n);
        self.coupling(&list[..n], &geo[..n], &mut sys);
        for r in 0..n {
            sys.b[r] = geo[r].q.dot(geo[r].rel_v);
        }
        if (0..n).any(|r| sys.b[r] > SPEED_TOLERANCE_M_S) {
            sys.complementarity(&mut impulse);
            self.apply(x, &list[..n], &geo[..n], &impulse[..n], false);
        }
        // Tensions of the cables at length and not closing: `d̈ = b − A t ≤ 0`, `t ≥ 0`.
        let mut pull = [0usize; MAX_CABLES];
        let mut gp = [Geometry::default(); MAX_CABLES];
        let mut m = 0;
        for r in 0..n {
            let g = self.geometry(x, list[r]);
            if g.q.dot(g.rel_v) >= -SPEED_TOLERANCE_M_S {
                pull[m] = list[r];
                gp[m] = g;
                m += 1;
            }
        }
        let mut taut = [false; MAX_CABLES];
        if m > 0 {
            let mut unused = [0.0; MAX_CABLES];
            self.derivative(x, &sc.rotors, t_s, &[], &mut sc.stage, &mut unused);
            let mut sys = Small::new(m);
            self.coupling(&pull[..m], &gp[..m], &mut sys);
            for r in 0..m {
                sys.b[r] = self.constraint_rhs(x, &sc.stage, pull[r], &gp[r]);
            }
            let mut tension = [0.0; MAX_CABLES];
            let active = sys.complementarity(&mut tension);
            for r in 0..m {
                taut[r] = active[r] && tension[r] > 0.0;
            }
        }
        for s in self.status.iter_mut() {
            s.mode = CableMode::Slack;
        }
        for r in 0..m {
            if taut[r] {
                self.status[pull[r]].mode = CableMode::Taut;
            }
        }
        self.taut.clear();
        self.taut
            .extend((0..self.cables.len()).filter(|&c| self.status[c].mode == CableMode::Taut));
        self.project(x);
        for (c, old_mode) in old_modes.into_iter().enumerate() {
            let lambda = (0..n).find(|&r| list[r] == c).map_or(0.0, |r| impulse[r]);
            let mode = self.status[c].mode;
            if mode != old_mode || lambda > 0.0 {
                self.events.push(CableEvent {
                    cable: c,
                    at_s: t_s,
                    impulse_n_s: lambda,
                    mode,
                });
            }
        }
    }

    /// Projects the taut cables, and any cable longer than its length, back onto the length
    /// (positions and attitudes, by linearised mass- and inertia-weighted corrections along
    /// the cables, repeated until within [`LENGTH_TOLERANCE_M`]), and the taut ones to zero
    /// speed along the cable (velocities, by impulses: linear and angular momentum kept).
    pub(crate) fn project(&self, x: &mut State) {
        let mut list = [0usize; MAX_CABLES];
        let mut geo = [Geometry::default(); MAX_CABLES];
        let mut lambda = [0.0; MAX_CABLES];
        for _ in 0..MAX_PROJECTION_PASSES {
            let mut n = 0;
            let mut worst: f64 = 0.0;
            for c in 0..self.cables.len() {
                let g = self.geometry(x, c);
                let excess = g.d - self.cables[c].length_m;
                if self.status[c].mode == CableMode::Taut || excess > 0.0 {
                    list[n] = c;
                    geo[n] = g;
                    worst = worst.max(excess.abs());
                    n += 1;
                }
            }
            if n == 0 || worst <= LENGTH_TOLERANCE_M {
                break;
            }
            let mut sys = Small::new(n);
            self.coupling(&list[..n], &geo[..n], &mut sys);
            for r in 0..n {
                sys.b[r] = geo[r].d - self.cables[list[r]].length_m;
            }
            sys.solve(&mut lambda);
            self.apply(x, &list[..n], &geo[..n], &lambda[..n], true);
        }
        let mut m = 0;
        for c in 0..self.cables.len() {
            if self.status[c].mode == CableMode::Taut {
                list[m] = c;
                geo[m] = self.geometry(x, c);
                m += 1;
            }
        }
        if m == 0 {
            return;
        }
        let mut sys = Small::new(m);
        self.coupling(&list[..m], &geo[..m], &mut sys);
        for r in 0..m {
            sys.b[r] = geo[r].q.dot(geo[r].rel_v);
        }
        sys.solve(&mut lambda);
        self.apply(x, &list[..m], &geo[..m], &lambda[..m], false);
    }
}
