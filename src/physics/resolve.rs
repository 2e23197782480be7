//! Resolving the cables at a switch: snap impulses, which cables pull, and the projection
//! back onto the lengths, each a small system in the coupling matrix `A` ([`super::solve`]).

use super::set::{AT_LENGTH_M, BodySet, SPEED_TOLERANCE_M_S, Scratch};
use super::solve::{MAX_CABLES, Small};
use super::step::Rates;
use super::{CableEvent, CableMode};
use crate::DVec3;
use crate::dynamics::rpy::Trig;

impl BodySet {
    /// The coupling matrix `A_rs = q_r·q_s (δ_load / m_L + δ_vehicle / m_Q)` of the cables in
    /// `list`, with unit directions `q` (vehicle to load).
    pub(crate) fn coupling(&self, list: &[usize], q: &[DVec3], sys: &mut Small) {
        for (r, &cr) in list.iter().enumerate() {
            let a = &self.cables[cr];
            for (s, &cs) in list.iter().enumerate().skip(r) {
                let b = &self.cables[cs];
                let mut inverse_mass = 0.0;
                if a.load == b.load {
                    inverse_mass += self.load_inverse_mass[a.load];
                }
                if a.vehicle == b.vehicle {
                    inverse_mass += self.vehicle_inverse_mass[a.vehicle];
                }
                let value = q[r].dot(q[s]) * inverse_mass;
                sys.a[r][s] = value;
                sys.a[s][r] = value;
            }
        }
    }

    /// Applies impulses (or position corrections) `lambda` along the cables in `list`: the
    /// load moves by `−λ q / m_L`, the vehicle by `+λ q / m_Q` (the centre of mass stays).
    fn apply_along(&mut self, list: &[usize], q: &[DVec3], lambda: &[f64], positions: bool) {
        for (r, &c) in list.iter().enumerate() {
            let cable = self.cables[c];
            let dl = q[r] * (lambda[r] * self.load_inverse_mass[cable.load]);
            let dv = q[r] * (lambda[r] * self.vehicle_inverse_mass[cable.vehicle]);
            let load = &mut self.loads[cable.load];
            let vehicle = &mut self.vehicles[cable.vehicle].state;
            if positions {
                load.position_ned -= dl;
                vehicle.position_ned += dv;
            } else {
                load.velocity_ned -= dl;
                vehicle.velocity_ned += dv;
            }
        }
    }

    /// Resolves the cables at a switch, `t_s` into the step: the cables at their length snap
    /// (an inelastic impulse problem), then pull or go slack (the tensions' complementarity
    /// problem), then the taut ones are projected onto their lengths. Records an event for
    /// every cable that changed mode or took an impulse.
    /// `sc.rotors` must hold the step's rotor profiles; `sc.stage`, `sc.trig_stage` and
    /// `sc.k[0]` are overwritten.
    pub(crate) fn resolve(&mut self, t_s: f64, sc: &mut Scratch) {
        let mut list = [0usize; MAX_CABLES];
        let mut q = [DVec3::ZERO; MAX_CABLES];
        let mut n = 0;
        for (c, cable) in self.cables.iter().enumerate() {
            let (r, _) = self.relative(c);
            let d = r.length();
            if d >= cable.length_m - AT_LENGTH_M {
                list[n] = c;
                q[n] = r / d;
                n += 1;
            }
        }
        let old_modes: Vec<CableMode> = self.status.iter().map(|s| s.mode).collect();
        let mut impulse = [0.0; MAX_CABLES];
        // Impulses: post-snap speeds along the cables `ḋ − A Λ ≤ 0`, `Λ ≥ 0`, complementary.
        let mut sys = Small::new(n);
        self.coupling(&list[..n], &q, &mut sys);
        for r in 0..n {
            sys.b[r] = q[r].dot(self.relative(list[r]).1);
        }
        if (0..n).any(|r| sys.b[r] > SPEED_TOLERANCE_M_S) {
            sys.complementarity(&mut impulse);
            self.apply_along(&list[..n], &q, &impulse[..n], false);
        }
        // Tensions of the cables at length and not closing: `d̈ = b − A t ≤ 0`, `t ≥ 0`.
        let mut pull = [0usize; MAX_CABLES];
        let mut qp = [DVec3::ZERO; MAX_CABLES];
        let mut m = 0;
        for r in 0..n {
            if q[r].dot(self.relative(list[r]).1) >= -SPEED_TOLERANCE_M_S {
                pull[m] = list[r];
                qp[m] = q[r];
                m += 1;
            }
        }
        let mut tension = [0.0; MAX_CABLES];
        let mut taut = [false; MAX_CABLES];
        if m > 0 {
            let mut sys = Small::new(m);
            self.coupling(&pull[..m], &qp, &mut sys);
            self.constraint_rhs(t_s, sc, &pull[..m], &qp, &mut sys.b);
            let active = sys.complementarity(&mut tension);
            for r in 0..m {
                taut[r] = active[r] && tension[r] > 0.0;
            }
        }
        for s in self.status.iter_mut() {
            s.mode = CableMode::Slack;
        }
        self.taut.clear();
        for r in 0..m {
            if taut[r] {
                self.status[pull[r]].mode = CableMode::Taut;
            }
        }
        self.taut
            .extend((0..self.cables.len()).filter(|&c| self.status[c].mode == CableMode::Taut));
        self.project();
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

    /// `b_r = q_r·(a_L − a_Q) + (|ṙ|² − (q_r·ṙ)²) / |r|` for the cables in `list` from the
    /// bodies' present states, with the accelerations the bodies would have without cables.
    fn constraint_rhs(
        &self,
        t_s: f64,
        sc: &mut Scratch,
        list: &[usize],
        q: &[DVec3],
        b: &mut [f64],
    ) {
        self.store_into(&mut sc.stage);
        for (i, v) in self.vehicles.iter().enumerate() {
            sc.trig_stage[i] = Trig::new(v.state.attitude_rpy);
        }
        let mut unused = [0.0; MAX_CABLES];
        self.derivative(
            &sc.stage,
            &sc.trig_stage,
            &sc.rotors,
            t_s,
            &[],
            Rates::Translational,
            &mut sc.k[0],
            &mut unused,
        );
        for (r, &c) in list.iter().enumerate() {
            let cable = &self.cables[c];
            let (rel, rel_v) = self.relative(c);
            let along = q[r].dot(rel_v);
            let w = (rel_v.length_squared() - along * along) / rel.length();
            let accel = sc.k[0].loads[cable.load].v - sc.k[0].vehicles[cable.vehicle].v;
            b[r] = q[r].dot(accel) + w;
        }
    }

    /// Projects the taut cables, and any cable longer than its length, back onto the length
    /// (positions), and the taut ones to zero speed along the cable (velocities), by
    /// mass-weighted corrections along the cables (momentum and centre of mass kept).
    pub(crate) fn project(&mut self) {
        let mut list = [0usize; MAX_CABLES];
        let mut q = [DVec3::ZERO; MAX_CABLES];
        let mut n = 0;
        for (c, cable) in self.cables.iter().enumerate() {
            let (r, _) = self.relative(c);
            if self.status[c].mode == CableMode::Taut || r.length() > cable.length_m {
                list[n] = c;
                q[n] = r / r.length();
                n += 1;
            }
        }
        if n == 0 {
            return;
        }
        if n == 1 {
            self.project_one(list[0]);
            return;
        }
        let mut sys = Small::new(n);
        self.coupling(&list[..n], &q, &mut sys);
        for (r, &c) in list[..n].iter().enumerate() {
            let (rel, _) = self.relative(c);
            sys.b[r] = rel.length() - self.cables[c].length_m;
        }
        let mut lambda = [0.0; MAX_CABLES];
        sys.solve(&mut lambda);
        self.apply_along(&list[..n], &q, &lambda[..n], true);
        // Velocities: only the taut cables (a slack one may be closing).
        let mut m = 0;
        for r in 0..n {
            if self.status[list[r]].mode == CableMode::Taut {
                list[m] = list[r];
                let (rel, _) = self.relative(list[r]);
                q[m] = rel / rel.length();
                m += 1;
            }
        }
        if m == 0 {
            return;
        }
        let mut sys = Small::new(m);
        self.coupling(&list[..m], &q, &mut sys);
        for r in 0..m {
            sys.b[r] = q[r].dot(self.relative(list[r]).1);
        }
        sys.solve(&mut lambda);
        self.apply_along(&list[..m], &q, &lambda[..m], false);
    }

    /// [`BodySet::project`] for a single cable `c`: the same corrections, without the
    /// general system.
    fn project_one(&mut self, c: usize) {
        let cable = self.cables[c];
        let inverse_load = self.load_inverse_mass[cable.load];
        let inverse_vehicle = self.vehicle_inverse_mass[cable.vehicle];
        let share = 1.0 / (inverse_load + inverse_vehicle);
        let (rel, _) = self.relative(c);
        let d = rel.length();
        let q = rel / d;
        let lambda = (d - cable.length_m) * share;
        self.apply_along(&[c], &[q], &[lambda], true);
        if self.status[c].mode == CableMode::Taut {
            let (rel, rel_v) = self.relative(c);
            let q = rel / rel.length();
            let lambda = q.dot(rel_v) * share;
            self.apply_along(&[c], &[q], &[lambda], false);
        }
    }
}
