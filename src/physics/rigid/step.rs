//! Stepping the rigid-load set: the coupled derivative (tensions with the loads' angular
//! motion), RK4 over the whole set, and the location of each cable switch inside the step.

// Small dense systems: the indices are the algebra's.
#![allow(clippy::needless_range_loop)]

use glam::DQuat;

use super::set::{RigidSet, Scratch, State};
use crate::DVec3;
use crate::dynamics::rpy::Trig;
use crate::dynamics::{self, Kinematic, RotorProfile};
use crate::physics::solve::{MAX_CABLES, Small};
use crate::physics::{CableMode, Motion};

/// A slack cable's guard `|d| − l − ε` crosses zero this far past the length [m].
const SNAP_MARGIN_M: f64 = 1e-12;
/// A switch instant is located to within this [s].
pub(crate) const SWITCH_TIME_TOLERANCE_S: f64 = 1e-10;
/// Most switches located in one step; past it the remainder is integrated without more.
const MAX_SWITCHES_PER_STEP: usize = 16;
/// Most guard evaluations in one root-find.
const MAX_ROOT_ITERATIONS: usize = 80;

/// A cable's geometry at a state.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Geometry {
    /// Unit vector from the vehicle to the attach point, world NED.
    pub(crate) q: DVec3,
    /// `n = r × Rᵀ q`, load body axes [m]: the cable's moment arm.
    pub(crate) n: DVec3,
    /// Distance vehicle – attach point [m].
    pub(crate) d: f64,
    /// Attach point's velocity less the vehicle's, world NED [m/s].
    pub(crate) rel_v: DVec3,
}

impl RigidSet {
    /// Cable `c`'s geometry at `x`.
    pub(crate) fn geometry(&self, x: &State, c: usize) -> Geometry {
        let cable = &self.cables[c];
        let load = &x.loads[cable.load];
        let vehicle = &x.vehicles[cable.vehicle];
        // RK4 stages carry a quaternion a rounding off unit length.
        let world_from_body = load.q.normalize();
        let r = cable.attach_body_m;
        let rel = load.p + world_from_body * r - vehicle.p;
        let rel_v = load.v + world_from_body * load.w.cross(r) - vehicle.v;
        let d = rel.length();
        let q = rel / d;
        Geometry {
            q,
            n: r.cross(world_from_body.inverse() * q),
            d,
            rel_v,
        }
    }

    /// `b_c = q·(ä_c° − ẍ_Q°) + (|ḋ|² − (q·ḋ)²)/d` for cable `c` at `x`, from `free`, the
    /// set's derivative without cables (module docs).
    pub(crate) fn constraint_rhs(&self, x: &State, free: &State, c: usize, g: &Geometry) -> f64 {
        let cable = &self.cables[c];
        let load = &x.loads[cable.load];
        let r = cable.attach_body_m;
        let w = load.w;
        let attach_accel = free.loads[cable.load].v
            + load.q.normalize() * (free.loads[cable.load].w.cross(r) + w.cross(w.cross(r)));
        let along = g.q.dot(g.rel_v);
        let centripetal = (g.rel_v.length_squared() - along * along) / g.d;
        g.q.dot(attach_accel - free.vehicles[cable.vehicle].v) + centripetal
    }

    /// The coupling matrix `A_rs = q_r·q_s (δ_load/m + δ_vehicle/m_Q) + δ_load n_r·I⁻¹ n_s`
    /// of the cables in `list` with geometries `geo`.
    pub(crate) fn coupling(&self, list: &[usize], geo: &[Geometry], sys: &mut Small) {
        for (r, &cr) in list.iter().enumerate() {
            let a = &self.cables[cr];
            for (s, &cs) in list.iter().enumerate().skip(r) {
                let b = &self.cables[cs];
                let mut value = 0.0;
                if a.vehicle == b.vehicle {
                    value += geo[r].q.dot(geo[s].q) * self.vehicle_inverse_mass[a.vehicle];
                }
                if a.load == b.load {
                    value += geo[r].q.dot(geo[s].q) * self.load_inverse_mass[a.load]
                        + geo[r].n.dot(self.load_inverse_inertia[a.load] * geo[s].n);
                }
                sys.a[r][s] = value;
                sys.a[s][r] = value;
            }
        }
    }

    /// Applies `lambda` along the cables in `list` (geometries `geo`): impulses [N·s] on the
    /// velocities, or position corrections [kg·m] on the positions and attitudes. The load
    /// takes `−λ q` at its attach point, the vehicle `+λ q`.
    pub(crate) fn apply(
        &self,
        x: &mut State,
        list: &[usize],
        geo: &[Geometry],
        lambda: &[f64],
        positions: bool,
    ) {
        for (r, &c) in list.iter().enumerate() {
            let cable = &self.cables[c];
            let l = lambda[r];
            let dp = geo[r].q * (l * self.load_inverse_mass[cable.load]);
            let dw = self.load_inverse_inertia[cable.load] * geo[r].n * l;
            let dv = geo[r].q * (l * self.vehicle_inverse_mass[cable.vehicle]);
            let load = &mut x.loads[cable.load];
            let vehicle = &mut x.vehicles[cable.vehicle];
            if positions {
                load.p -= dp;
                load.q = (load.q * DQuat::from_scaled_axis(-dw)).normalize();
                vehicle.p += dv;
            } else {
                load.v -= dp;
                load.w -= dw;
                vehicle.v += dv;
            }
        }
    }

    /// Advances the set by `dt_s` [s]: each vehicle's command held (rotor limits and motor
    /// lag as in [`crate::dynamics::step`]), each load's forcing held, RK4 over the whole set
    /// with the taut cables' tensions solved at every stage; a cable switch inside the step is
    /// located, the cables are resolved there and the rest of the step is integrated from that
    /// instant ([`RigidSet::events`]).
    pub fn step(&mut self, dt_s: f64) {
        debug_assert!(dt_s > 0.0 && dt_s.is_finite());
        let mut sc = std::mem::take(&mut self.scratch);
        self.events.clear();
        for (i, v) in self.vehicles.iter().enumerate() {
            sc.rotors[i] = RotorProfile::new(&v.params, &v.state, &self.commands[i]);
        }
        self.store_into(&mut sc.x0);
        let mut t = 0.0;
        let mut switches = 0;
        let mut final_guards = None;
        loop {
            let h = dt_s - t;
            if h <= 0.0 {
                break;
            }
            self.rk4(&mut sc, t, h);
            let end = self.guards(&mut sc, t + h);
            let crossed = (0..self.cables.len()).any(|c| end[c] > 0.0);
            if !crossed || switches == MAX_SWITCHES_PER_STEP {
                if crossed {
                    self.capped_steps += 1;
                }
                std::mem::swap(&mut sc.x0, &mut sc.x1);
                final_guards = Some(end);
                break;
            }
            sc.x1.clone_from(&sc.x0);
            let start = self.guards(&mut sc, t);
            let mut first = h;
            for c in 0..self.cables.len() {
                if end[c] > 0.0 {
                    let s = if start[c] > 0.0 {
                        0.0
                    } else {
                        self.locate(&mut sc, c, t, h, start[c], end[c])
                    };
                    first = first.min(s);
                }
            }
            if first > 0.0 {
                self.rk4(&mut sc, t, first);
                std::mem::swap(&mut sc.x0, &mut sc.x1);
            }
            t += first;
            let mut x = std::mem::take(&mut sc.x0);
            self.resolve(&mut x, t, &mut sc);
            sc.x0 = x;
            switches += 1;
        }
        let mut x = std::mem::take(&mut sc.x0);
        self.project(&mut x);
        self.load_from(&x);
        for (v, rotor) in self.vehicles.iter_mut().zip(&sc.rotors) {
            let (thrust_n, torque_body_nm) = rotor.at(dt_s);
            v.state.thrust_n = thrust_n;
            v.state.torque_body_nm = torque_body_nm;
        }
        match final_guards {
            Some(guard) => self.set_tensions(&guard),
            None => self.update_tensions(&x, &mut sc, dt_s),
        }
        sc.x0 = x;
        self.scratch = sc;
    }

    fn set_tensions(&mut self, guard: &[f64; MAX_CABLES]) {
        for (c, status) in self.status.iter_mut().enumerate() {
            status.tension_n = match status.mode {
                CableMode::Taut => -guard[c],
                CableMode::Slack => 0.0,
            };
        }
    }

    /// Tensions of the taut cables at `x`, `t_s` into the step.
    pub(crate) fn update_tensions(&mut self, x: &State, sc: &mut Scratch, t_s: f64) {
        sc.x1.clone_from(x);
        let guard = self.guards(sc, t_s);
        self.set_tensions(&guard);
    }

    /// The guards of every cable at `sc.x1`, `t_s` into the step: `|d| − l − ε` for a slack
    /// cable, `−tension` for a taut one; above zero, a switch is due.
    fn guards(&self, sc: &mut Scratch, t_s: f64) -> [f64; MAX_CABLES] {
        let mut guard = [0.0; MAX_CABLES];
        for c in 0..self.cables.len() {
            if self.status[c].mode == CableMode::Slack {
                guard[c] = self.geometry(&sc.x1, c).d - self.cables[c].length_m - SNAP_MARGIN_M;
            }
        }
        if !self.taut.is_empty() {
            let mut tension = [0.0; MAX_CABLES];
            self.derivative(
                &sc.x1,
                &sc.rotors,
                t_s,
                &self.taut,
                &mut sc.stage,
                &mut tension,
            );
            for (r, &c) in self.taut.iter().enumerate() {
                guard[c] = -tension[r];
            }
        }
        guard
    }

    /// The instant `s ∈ (0, h]` after `t` at which cable `c`'s guard crosses zero (Illinois
    /// regula falsi alternated with bisection; each evaluation an RK4 sub-step from `sc.x0`).
    /// Returns the bracket's upper end, at which the guard has crossed.
    fn locate(&self, sc: &mut Scratch, c: usize, t: f64, h: f64, g0: f64, gh: f64) -> f64 {
        let (mut a, mut fa, mut b, mut fb) = (0.0, g0, h, gh);
        let mut last_side = 0;
        for iteration in 0..MAX_ROOT_ITERATIONS {
            if b - a <= SWITCH_TIME_TOLERANCE_S {
                break;
            }
            let secant = (a * fb - b * fa) / (fb - fa);
            let s = if iteration % 2 == 0 && secant > a && secant < b {
                secant
            } else {
                0.5 * (a + b)
            };
            self.rk4(sc, t, s);
            let fs = self.guards(sc, t + s)[c];
            if fs > 0.0 {
                (b, fb) = (s, fs);
                if last_side == 1 {
                    fa *= 0.5;
                }
                last_side = 1;
            } else {
                (a, fa) = (s, fs);
                if last_side == -1 {
                    fb *= 0.5;
                }
                last_side = -1;
            }
        }
        b
    }

    /// One classical RK4 step of the whole set from `sc.x0` (at `t` into the step) over `h`,
    /// into `sc.x1` (the loads' quaternions normalised).
    fn rk4(&self, sc: &mut Scratch, t: f64, h: f64) {
        let Scratch {
            x0,
            x1,
            stage,
            k,
            rotors,
        } = sc;
        let mut unused = [0.0; MAX_CABLES];
        self.derivative(x0, rotors, t, &self.taut, &mut k[0], &mut unused);
        for (s, dh) in [(0, 0.5 * h), (1, 0.5 * h), (2, h)] {
            let (done, rest) = k.split_at_mut(s + 1);
            let from = &done[s];
            for (i, xs) in stage.vehicles.iter_mut().enumerate() {
                *xs = x0.vehicles[i].plus(&from.vehicles[i], dh);
            }
            for (j, xs) in stage.loads.iter_mut().enumerate() {
                let (x, d) = (&x0.loads[j], &from.loads[j]);
                xs.p = x.p + d.p * dh;
                xs.v = x.v + d.v * dh;
                xs.q = x.q + d.q * dh;
                xs.w = x.w + d.w * dh;
            }
            self.derivative(stage, rotors, t + dh, &self.taut, &mut rest[0], &mut unused);
        }
        let [k1, k2, k3, k4] = &*k;
        let w = h / 6.0;
        for (i, out) in x1.vehicles.iter_mut().enumerate() {
            let x = &x0.vehicles[i];
            let (a, b, c, d) = (
                &k1.vehicles[i],
                &k2.vehicles[i],
                &k3.vehicles[i],
                &k4.vehicles[i],
            );
            *out = Kinematic {
                p: x.p + (a.p + (b.p + c.p) * 2.0 + d.p) * w,
                v: x.v + (a.v + (b.v + c.v) * 2.0 + d.v) * w,
                eta: x.eta + (a.eta + (b.eta + c.eta) * 2.0 + d.eta) * w,
                eta_dot: x.eta_dot + (a.eta_dot + (b.eta_dot + c.eta_dot) * 2.0 + d.eta_dot) * w,
            };
        }
        for (j, out) in x1.loads.iter_mut().enumerate() {
            let x = &x0.loads[j];
            let (a, b, c, d) = (&k1.loads[j], &k2.loads[j], &k3.loads[j], &k4.loads[j]);
            out.p = x.p + (a.p + (b.p + c.p) * 2.0 + d.p) * w;
            out.v = x.v + (a.v + (b.v + c.v) * 2.0 + d.v) * w;
            out.q = (x.q + (a.q + (b.q + c.q) * 2.0 + d.q) * w).normalize();
            out.w = x.w + (a.w + (b.w + c.w) * 2.0 + d.w) * w;
        }
    }

    /// The set's derivative at `x` (`t_s` into the step) with the cables in `taut` held at
    /// their lengths; their tensions [N] go to `tension` in `taut`'s order.
    pub(crate) fn derivative(
        &self,
        x: &State,
        rotors: &[RotorProfile],
        t_s: f64,
        taut: &[usize],
        out: &mut State,
        tension: &mut [f64; MAX_CABLES],
    ) {
        for (i, vehicle) in self.vehicles.iter().enumerate() {
            let xi = &x.vehicles[i];
            out.vehicles[i] = match vehicle.motion {
                Motion::Pinned => Kinematic {
                    p: xi.v,
                    v: DVec3::ZERO,
                    eta: DVec3::ZERO,
                    eta_dot: DVec3::ZERO,
                },
                motion => {
                    let (thrust_n, torque_nm) = rotors[i].at(t_s);
                    let d = dynamics::derivative(
                        &self.constants[i],
                        xi,
                        &Trig::new(xi.eta),
                        thrust_n,
                        torque_nm,
                        &self.disturbances[i],
                    );
                    if motion == Motion::AttitudeLocked {
                        Kinematic {
                            eta: DVec3::ZERO,
                            eta_dot: DVec3::ZERO,
                            ..d
                        }
                    } else {
                        d
                    }
                }
            };
        }
        let gravity = DVec3::new(0.0, 0.0, self.gravity_m_s2);
        for (j, xl) in x.loads.iter().enumerate() {
            let forcing = &self.forcing[j];
            let inertia = self.loads[j].inertia_body_kg_m2;
            let w = xl.w;
            let o = &mut out.loads[j];
            o.p = xl.v;
            o.v = gravity + forcing.force_ned_n * self.load_inverse_mass[j];
            // Euler's equations in body axes: I ω̇ = τ − ω × I ω.
            o.w = self.load_inverse_inertia[j] * (forcing.torque_body_nm - w.cross(inertia * w));
            o.q = xl.q.normalize() * DQuat::from_xyzw(w.x, w.y, w.z, 0.0) * 0.5;
        }
        if taut.is_empty() {
            return;
        }
        // d̈ = b − A t = 0 for every taut cable (module docs).
        let mut geo = [Geometry::default(); MAX_CABLES];
        let mut sys = Small::new(taut.len());
        for (r, &c) in taut.iter().enumerate() {
            geo[r] = self.geometry(x, c);
            sys.b[r] = self.constraint_rhs(x, out, c, &geo[r]);
        }
        self.coupling(taut, &geo, &mut sys);
        sys.solve(tension);
        for (r, &c) in taut.iter().enumerate() {
            let cable = &self.cables[c];
            let t = tension[r];
            let load = &mut out.loads[cable.load];
            load.v -= geo[r].q * (t * self.load_inverse_mass[cable.load]);
            load.w -= self.load_inverse_inertia[cable.load] * geo[r].n * t;
            out.vehicles[cable.vehicle].v +=
                geo[r].q * (t * self.vehicle_inverse_mass[cable.vehicle]);
        }
    }
}
