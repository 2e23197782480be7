//! Stepping the body set: the coupled derivative, RK4 over the whole set, and the location
//! of each cable switch inside the step.

use super::set::{BodySet, Scratch, SetState};
use super::solve::{MAX_CABLES, Small};
use super::{CableMode, Motion};
use crate::DVec3;
use crate::dynamics::rpy::Trig;
use crate::dynamics::{self, Kinematic, RotorProfile};

/// A slack cable's guard `|r| − l − ε` crosses zero this far past the length [m], so that
/// rounding at exactly the length does not count as a snap.
const SNAP_MARGIN_M: f64 = 1e-12;
/// A switch instant is located to within this [s].
pub(crate) const SWITCH_TIME_TOLERANCE_S: f64 = 1e-10;
/// Most switches located in one step; past it the remainder is integrated without more.
const MAX_SWITCHES_PER_STEP: usize = 16;
/// Most guard evaluations in one root-find (bisection alone needs 24 from 1 ms to 1e-10 s).
const MAX_ROOT_ITERATIONS: usize = 80;

/// Which rates [`BodySet::derivative`] computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Rates {
    /// Every body's full derivative.
    Full,
    /// The translational part only (the tensions and accelerations).
    Translational,
}

impl BodySet {
    /// Advances the set by `dt_s` [s]: each vehicle's command held (zero-order hold, rotor
    /// limits and motor lag as in [`crate::dynamics::step`]), each load's forcing held, RK4
    /// over the whole set with the taut cables' tensions solved at every stage. A cable switch
    /// inside the step is located by a root-find on its guard (RK4 sub-steps from the step's
    /// start), the cables are resolved there (snap impulses, which cables pull), and the rest
    /// of the step is integrated from that instant. [`BodySet::events`] lists the switches.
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
        // The guards of the final state, when it was reached by an RK4 (sub-)step.
        let mut final_guards = None;
        loop {
            let h = dt_s - t;
            if h <= 0.0 {
                break;
            }
            self.rk4(&mut sc, t, h);
            let end = self.guards(&mut sc, t + h, false);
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
            let start = self.guards(&mut sc, t, true);
            // The earliest crossing (lowest cable index on a tie).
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
            self.load_from(&sc.x0);
            self.resolve(t, &mut sc);
            self.store_into(&mut sc.x0);
            switches += 1;
        }
        self.load_from(&sc.x0);
        for (v, rotor) in self.vehicles.iter_mut().zip(&sc.rotors) {
            let (thrust_n, torque_body_nm) = rotor.at(dt_s);
            v.state.thrust_n = thrust_n;
            v.state.torque_body_nm = torque_body_nm;
        }
        self.project();
        match final_guards {
            // The tensions before the projection, which moved the bodies by rounding only.
            Some(guard) => self.set_tensions(&guard),
            None => self.update_tensions(&mut sc, dt_s),
        }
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

    /// Tensions of the taut cables at the bodies' present states, `t_s` into the step.
    pub(crate) fn update_tensions(&mut self, sc: &mut Scratch, t_s: f64) {
        self.store_into(&mut sc.x1);
        let guard = self.guards(sc, t_s, true);
        self.set_tensions(&guard);
    }

    /// The guards of every cable at `sc.x1`, `t_s` into the step: `|r| − l − ε` for a slack
    /// cable, `−tension` for a taut one. A guard above zero has crossed (a switch is due).
    /// The attitude trigonometry of `sc.x1` is computed when `fresh_trig`, else taken from
    /// `sc.trig_stage` (where [`BodySet::rk4`] leaves that of its result).
    fn guards(&self, sc: &mut Scratch, t_s: f64, fresh_trig: bool) -> [f64; MAX_CABLES] {
        let mut guard = [0.0; MAX_CABLES];
        let x = &sc.x1;
        for (c, cable) in self.cables.iter().enumerate() {
            if self.status[c].mode == CableMode::Slack {
                let r = x.loads[cable.load].p - x.vehicles[cable.vehicle].p;
                guard[c] = r.length() - cable.length_m - SNAP_MARGIN_M;
            }
        }
        if !self.taut.is_empty() {
            if fresh_trig {
                for (trig, k) in sc.trig_stage.iter_mut().zip(&sc.x1.vehicles) {
                    *trig = Trig::new(k.eta);
                }
            }
            let mut tension = [0.0; MAX_CABLES];
            self.derivative(
                &sc.x1,
                &sc.trig_stage,
                &sc.rotors,
                t_s,
                &self.taut,
                Rates::Translational,
                &mut sc.stage,
                &mut tension,
            );
            for (r, &c) in self.taut.iter().enumerate() {
                guard[c] = -tension[r];
            }
        }
        guard
    }

    /// The instant `s ∈ (0, h]` after `t` at which cable `c`'s guard crosses zero, from
    /// guard values `g0 ≤ 0` at `t` and `gh > 0` at `t + h`: the Illinois variant of regula
    /// falsi alternated with bisection (so the bracket at least halves every two
    /// evaluations), each evaluation an RK4 sub-step from the state at `t` (`sc.x0`).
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
            let fs = self.guards(sc, t + s, false)[c];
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
    /// into `sc.x1`, with the attitude trigonometry of `sc.x1` in `sc.trig_stage`.
    fn rk4(&self, sc: &mut Scratch, t: f64, h: f64) {
        let Scratch {
            x0,
            x1,
            stage,
            k,
            trig0,
            trig_stage,
            rotors,
            ..
        } = sc;
        for (trig, v) in trig0.iter_mut().zip(&x0.vehicles) {
            *trig = Trig::new(v.eta);
        }
        let mut unused = [0.0; MAX_CABLES];
        self.derivative(
            x0,
            trig0,
            rotors,
            t,
            &self.taut,
            Rates::Full,
            &mut k[0],
            &mut unused,
        );
        for (s, dh) in [(0, 0.5 * h), (1, 0.5 * h), (2, h)] {
            let (done, rest) = k.split_at_mut(s + 1);
            let from = &done[s];
            for (i, xs) in stage.vehicles.iter_mut().enumerate() {
                *xs = x0.vehicles[i].plus(&from.vehicles[i], dh);
                trig_stage[i] = trig0[i].shifted(x0.vehicles[i].eta, from.vehicles[i].eta * dh);
            }
            for (j, xs) in stage.loads.iter_mut().enumerate() {
                xs.p = x0.loads[j].p + from.loads[j].p * dh;
                xs.v = x0.loads[j].v + from.loads[j].v * dh;
            }
            self.derivative(
                stage,
                trig_stage,
                rotors,
                t + dh,
                &self.taut,
                Rates::Full,
                &mut rest[0],
                &mut unused,
            );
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
            trig_stage[i] = trig0[i].shifted(x.eta, out.eta - x.eta);
        }
        for (j, out) in x1.loads.iter_mut().enumerate() {
            let x = &x0.loads[j];
            let (a, b, c, d) = (&k1.loads[j], &k2.loads[j], &k3.loads[j], &k4.loads[j]);
            out.p = x.p + (a.p + (b.p + c.p) * 2.0 + d.p) * w;
            out.v = x.v + (a.v + (b.v + c.v) * 2.0 + d.v) * w;
        }
    }

    /// The set's derivative at `x` (`trigs` the vehicles' attitude sines and cosines,
    /// `t_s` into the step) with the cables in `taut` held at their lengths; their tensions
    /// [N] go to `tension` in `taut`'s order. With [`Rates::Translational`] the vehicles'
    /// attitude rates are left out (zero), for a guard that needs only the tensions.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn derivative(
        &self,
        x: &SetState,
        trigs: &[Trig],
        rotors: &[RotorProfile],
        t_s: f64,
        taut: &[usize],
        rates: Rates,
        out: &mut SetState,
        tension: &mut [f64; MAX_CABLES],
    ) {
        for (i, vehicle) in self.vehicles.iter().enumerate() {
            let xi = &x.vehicles[i];
            let still = DVec3::ZERO;
            out.vehicles[i] = match vehicle.motion {
                Motion::Pinned => Kinematic {
                    p: xi.v,
                    v: still,
                    eta: still,
                    eta_dot: still,
                },
                _ if rates == Rates::Translational => {
                    let (thrust_n, _) = rotors[i].at(t_s);
                    let accel = dynamics::translational_acceleration(
                        &self.constants[i],
                        &trigs[i],
                        thrust_n,
                        &self.disturbances[i],
                    );
                    Kinematic {
                        p: xi.v,
                        v: accel,
                        eta: still,
                        eta_dot: still,
                    }
                }
                motion => {
                    let (thrust_n, torque_nm) = rotors[i].at(t_s);
                    let d = dynamics::derivative(
                        &self.constants[i],
                        xi,
                        &trigs[i],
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
            let air = forcing.wind_ned_m_s - xl.v;
            let drag = air * (forcing.drag_kg_m * air.length());
            if self.supported[j] {
                // Held by its support: at rest (the support takes gravity and the rest).
                out.loads[j].p = DVec3::ZERO;
                out.loads[j].v = DVec3::ZERO;
                continue;
            }
            out.loads[j].p = xl.v;
            out.loads[j].v = gravity + (forcing.force_ned_n + drag) * self.load_inverse_mass[j];
        }
        if taut.is_empty() {
            return;
        }
        if let [c] = *taut {
            // One cable: t = b / A without the general system.
            let cable = &self.cables[c];
            let (xl, xv) = (&x.loads[cable.load], &x.vehicles[cable.vehicle]);
            let rel = xl.p - xv.p;
            let rel_v = xl.v - xv.v;
            let d = rel.length();
            let q = rel / d;
            let along = q.dot(rel_v);
            let centripetal = (rel_v.length_squared() - along * along) / d;
            let b = q.dot(out.loads[cable.load].v - out.vehicles[cable.vehicle].v) + centripetal;
            let inverse_load = self.load_inverse_mass[cable.load];
            let inverse_vehicle = self.vehicle_inverse_mass[cable.vehicle];
            let t = b / (inverse_load + inverse_vehicle);
            tension[0] = t;
            out.loads[cable.load].v -= q * (t * inverse_load);
            out.vehicles[cable.vehicle].v += q * (t * inverse_vehicle);
            return;
        }
        // d̈ = b − A t = 0 for every taut cable (module docs).
        let mut q = [DVec3::ZERO; MAX_CABLES];
        let mut sys = Small::new(taut.len());
        for (r, &c) in taut.iter().enumerate() {
            let cable = &self.cables[c];
            let (xl, xv) = (&x.loads[cable.load], &x.vehicles[cable.vehicle]);
            let rel = xl.p - xv.p;
            let rel_v = xl.v - xv.v;
            let d = rel.length();
            q[r] = rel / d;
            let along = q[r].dot(rel_v);
            let centripetal = (rel_v.length_squared() - along * along) / d;
            sys.b[r] =
                q[r].dot(out.loads[cable.load].v - out.vehicles[cable.vehicle].v) + centripetal;
        }
        self.coupling(taut, &q, &mut sys);
        sys.solve(tension);
        for (r, &c) in taut.iter().enumerate() {
            let cable = &self.cables[c];
            out.loads[cable.load].v -= q[r] * (tension[r] * self.load_inverse_mass[cable.load]);
            out.vehicles[cable.vehicle].v +=
                q[r] * (tension[r] * self.vehicle_inverse_mass[cable.vehicle]);
        }
    }
}
