//! Swing damping for a load on a cable (issue 30, "Flying it"): cable-angle feedback that
//! moves the UAV with the load's swing, beside the report's PD.
//!
//! **The law.** With `d` the load's horizontal offset from the UAV (world NED, `d = L sin θ`
//! for a swing angle `θ` on a cable of length `L`) and `ḋ` its rate, the position loop's
//! reference acceleration gets, per horizontal axis,
//!
//! ```text
//! δp̈ = k_s ḋ + k_d d        (k_s [1/s], k_d [1/s²])
//! ```
//!
//! which the report's PD passes straight into its commanded acceleration
//! (`μ = −K_p [e_p; ė_p] + p̈_d`).
//!
//! **Why it damps, and why the gains are tuned.** For a small swing the load obeys
//! `m_L ÿ = −m_L g d / L` (the tension is about `m_L g`), so `d̈ = −(g/L) d − ẍ`. A pivot
//! that could accelerate as `ẍ = k_s ḋ` would turn the pendulum into
//! `d̈ + k_s ḋ + (g/L) d = 0`. A UAV is not such a pivot: its PD pulls back against the move
//! and the cable pulls it, so per axis the closed loop is the four-state linear model
//!
//! ```text
//! ẍ = (m̂ μ + m_L g d / L) / m_Q,   μ = −k_p x − k_d,PD ẋ + k_s ḋ + k_d d,   d̈ = −(g/L) d − ẍ
//! ```
//!
//! ([`SwingPlant::axis_model`]), and a rate gain alone moves damping from the swing to the
//! UAV's own mode (with the report's soft PD, `k_s = 2` leaves that mode at 0.09 /s against
//! the plain 0.8 /s). [`SwingDamper::tuned`] picks `(k_s, k_d)` that make the model's slowest
//! mode decay fastest, for the vehicle, its PD, its load and its cable.
//! `physics::tests_slung` checks the simulated swing against the model's exact solution on a
//! test stand (attitude locked, the horizontal force exactly `m̂ μ`: within 1 % of the initial
//! offset over 20 s, a 20 % wrong gain is 3 % off) and against the plain controller with the
//! report's attitude loop in the way.
//!
//! **What it does and does not do (measured, 0.3 kg UAV, 0.1 kg load, 1 m cable).** A load
//! set swinging 10° at hover: 0.33° left over 6–12 s later against 0.62° with the plain PD
//! (0.54×; the model promises 0.19×, the report's attitude loop shifts the modes the gains
//! balance). An 8 m rest-to-rest leg in 4 s: *worse*, 18.2° at the stop against 12.4° and
//! 1.7° against 1.3° 4–8 s later: the tuning maximises the free decay, not the forced
//! response, and the damper feeds the leg's own swing back into the UAV. So this is a
//! building block for hovering and holding (a handover's hold, a slung pickup), not yet a
//! swing-free transport; shaping the leg (input shaping) or a controller that models the load
//! (Sreenath et al.'s geometric one) is what a leg needs.
//!
//! **In the missions** (`mission/vehicle/swing_damping.rs`) the swing fed back is the one about
//! the lean the reference's own acceleration explains (`d − d*`, `d* = −L a_ref/g`), so the
//! damper does not fight a leg's motion; on the bundled cable relay it still leaves the figures
//! about where the plain controller does (README, "Swing damping in the missions").
//!
//! **What it needs.** A measurement of the load relative to the UAV (a cable-angle sensor, or
//! the load tracked): [`SwingMeasurement`]. It acts through the reference's acceleration, so it
//! is for the PD position loop; the MPC plans over a preview and does not model the load.

use glam::DVec3;
use nalgebra::Matrix4;
use serde::{Deserialize, Serialize};

use crate::dynamics::{ConfigError, require_non_negative, require_positive};
use crate::trajectory::ReferenceSample;

use super::ControlGains;

/// Swing damping's tuning (`[control.swing_damping]`, for a load on a cable: in a mission the
/// UAV holding it flies it, `mission/vehicle/swing_damping.rs`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SwingDampingConfig {
    /// Off by default: the plain controller.
    pub enabled: bool,
    /// When it acts while the load hangs in the air.
    pub when: SwingDampingWhen,
    /// `[k_s, k_d]` per horizontal axis (north, east): the added acceleration per unit of the
    /// load's swing rate [1/s] and of its swing offset [1/s²]. `None` (the default): tuned
    /// from the linear model for the vehicle, its load and its cable
    /// ([`SwingDamper::tuned`]).
    pub gains: Option<[[f64; 2]; 2]>,
}

impl Default for SwingDampingConfig {
    /// Off; tuned from the model when switched on.
    fn default() -> Self {
        Self {
            enabled: false,
            when: SwingDampingWhen::Carrying,
            gains: None,
        }
    }
}

impl SwingDampingConfig {
    /// Checks the fixed gains (finite); the error names the bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (axis, pair) in self.gains.iter().flatten().enumerate() {
            for (i, g) in pair.iter().enumerate() {
                if !g.is_finite() {
                    return Err(ConfigError::new(
                        format!("swing_damping.gains[{axis}][{i}]"),
                        format!("must be finite, got {g}"),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// What swing damping did on board one UAV (deterministic counters).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct SwingDampingFigures {
    /// When it acts.
    pub when: SwingDampingWhen,
    /// Control steps at which it shaped the reference (the load in the air).
    pub acted_steps: u64,
    /// Times its gains were tuned for a new payload estimate (0 with fixed gains).
    pub tunings: u64,
}

/// When swing damping acts on a load that hangs in the air.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SwingDampingWhen {
    /// At every control step (the default).
    Carrying,
    /// Only while the UAV's reference stands still level (slower than
    /// [`HOLDING_MAX_SPEED_M_S`]): at a hold, after a leg's stop, never during a leg's travel
    /// (where the damper feeds the leg's own swing back: module docs).
    Holding,
}

/// The level speed of the reference below which it stands still for
/// [`SwingDampingWhen::Holding`] [m/s] (the swing settling time's start uses the same, 1 cm/s).
pub const HOLDING_MAX_SPEED_M_S: f64 = 0.01;
/// What the tuning needs to know of the vehicle it flies: its PD (the loop the damping sits
/// beside), its own mass, the controller's mass estimate and the cable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwingPlant {
    /// The position loop's gains (its x and y axes are used).
    pub gains: ControlGains,
    /// The bare vehicle's mass `m_Q` [kg].
    pub vehicle_kg: f64,
    /// The load's mass `m_L` [kg] (the true one: the model's pendulum).
    pub load_kg: f64,
    /// The controller's mass estimate `m̂` [kg] (vehicle and load).
    pub mass_estimate_kg: f64,
    /// The cable's length `L` [m].
    pub cable_m: f64,
    /// Gravity [m/s²].
    pub gravity_m_s2: f64,
}

impl SwingPlant {
    /// The four-state linear model of one horizontal axis (`axis` 0: north, 1: east), state
    /// `[x, ẋ, d, ḋ]`, with the damping gains `[k_s, k_d]` in the loop (module docs).
    pub fn axis_model(&self, axis: usize, damping: [f64; 2]) -> Matrix4<f64> {
        let (kp, kd) = (self.gains.position[axis].kp, self.gains.position[axis].kd);
        let (m_q, m_l, m_hat) = (self.vehicle_kg, self.load_kg, self.mass_estimate_kg);
        let g_l = self.gravity_m_s2 / self.cable_m;
        let [k_s, k_d] = damping;
        // ẍ = (m̂ μ + m_L g d / L) / m_Q with μ = −k_p x − k_d ẋ + k_d,s d + k_s ḋ.
        let a = [
            -m_hat * kp / m_q,
            -m_hat * kd / m_q,
            (m_l * g_l + m_hat * k_d) / m_q,
            m_hat * k_s / m_q,
        ];
        #[rustfmt::skip]
        let model = Matrix4::new(
            0.0, 1.0, 0.0, 0.0,
            a[0], a[1], a[2], a[3],
            0.0, 0.0, 0.0, 1.0,
            -a[0], -a[1], -g_l - a[2], -a[3],
        );
        model
    }

    /// The slowest decay rate of the axis model's modes [1/s]: `−max Re λ` (negative:
    /// unstable).
    pub fn slowest_decay_per_s(&self, axis: usize, damping: [f64; 2]) -> f64 {
        self.axis_model(axis, damping)
            .complex_eigenvalues()
            .iter()
            .map(|l| -l.re)
            .fold(f64::INFINITY, f64::min)
    }

    fn validate(&self) -> Result<(), ConfigError> {
        require_positive("vehicle_kg", self.vehicle_kg)?;
        require_non_negative("load_kg", self.load_kg)?;
        require_positive("mass_estimate_kg", self.mass_estimate_kg)?;
        require_positive("cable_m", self.cable_m)?;
        require_positive("gravity_m_s2", self.gravity_m_s2)
    }
}

/// Where the load is and how it moves, relative to the UAV it hangs from, world NED.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SwingMeasurement {
    /// The load's position minus the UAV's [m].
    pub offset_ned: DVec3,
    /// The load's velocity minus the UAV's [m/s].
    pub rate_ned: DVec3,
}

impl SwingMeasurement {
    /// The measurement from both bodies' positions and velocities (world NED).
    pub fn between(
        uav_position_ned: DVec3,
        uav_velocity_ned: DVec3,
        load_position_ned: DVec3,
        load_velocity_ned: DVec3,
    ) -> Self {
        Self {
            offset_ned: load_position_ned - uav_position_ned,
            rate_ned: load_velocity_ned - uav_velocity_ned,
        }
    }

    /// The swing angle from the vertical [rad] (0: hanging straight down; NED's +z is down).
    pub fn angle_rad(&self) -> f64 {
        if self.offset_ned.length_squared() == 0.0 {
            0.0
        } else {
            self.offset_ned.angle_between(DVec3::Z)
        }
    }
}

/// The swing damping law of the module's documentation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwingDamper {
    /// `[k_s, k_d]` per horizontal axis.
    gains: [[f64; 2]; 2],
}

/// The search box of [`SwingDamper::tuned`]: `k_s` in `[−4, 4]` 1/s, `k_d` in `[−8, 8]` 1/s²
/// (a negative rate gain is the best on long cables, where the swing is slower than the PD).
const RATE_GAIN_RANGE: (f64, f64) = (-4.0, 4.0);
const OFFSET_GAIN_RANGE: (f64, f64) = (-8.0, 8.0);

impl SwingDamper {
    /// The damper `config` describes for `plant`, or `None` when it is off.
    pub fn new(
        config: &SwingDampingConfig,
        plant: &SwingPlant,
    ) -> Result<Option<Self>, ConfigError> {
        if !config.enabled {
            return Ok(None);
        }
        config.validate()?;
        match config.gains {
            Some(gains) => Ok(Some(Self { gains })),
            None => Self::tuned(plant).map(Some),
        }
    }

    /// The damper with fixed gains `[k_s, k_d]` per horizontal axis.
    pub fn with_gains(gains: [[f64; 2]; 2]) -> Self {
        Self { gains }
    }

    /// The gains that make the slowest mode of each axis' linear model decay fastest (the
    /// spectral abscissa minimised): a grid over the search box, refined four times around
    /// the best point. Deterministic; about 4000 eigenvalue problems of 4 × 4.
    pub fn tuned(plant: &SwingPlant) -> Result<Self, ConfigError> {
        plant.validate()?;
        let mut gains = [[0.0; 2]; 2];
        for (axis, best) in gains.iter_mut().enumerate() {
            let (mut rate, mut offset) = (RATE_GAIN_RANGE, OFFSET_GAIN_RANGE);
            let mut best_decay = plant.slowest_decay_per_s(axis, [0.0, 0.0]);
            *best = [0.0, 0.0];
            for _ in 0..5 {
                const N: usize = 28;
                for i in 0..=N {
                    for j in 0..=N {
                        let k_s = rate.0 + (rate.1 - rate.0) * i as f64 / N as f64;
                        let k_d = offset.0 + (offset.1 - offset.0) * j as f64 / N as f64;
                        let decay = plant.slowest_decay_per_s(axis, [k_s, k_d]);
                        if decay > best_decay {
                            best_decay = decay;
                            *best = [k_s, k_d];
                        }
                    }
                }
                let (hr, ho) = ((rate.1 - rate.0) / 8.0, (offset.1 - offset.0) / 8.0);
                rate = (best[0] - hr, best[0] + hr);
                offset = (best[1] - ho, best[1] + ho);
            }
        }
        Ok(Self { gains })
    }

    /// `[k_s, k_d]` per horizontal axis (north, east).
    pub fn gains(&self) -> [[f64; 2]; 2] {
        self.gains
    }

    /// The added acceleration `k_s ḋ + k_d d`, per horizontal axis [m/s², NED; no vertical
    /// part].
    pub fn acceleration_ned(&self, swing: &SwingMeasurement) -> DVec3 {
        let (d, rate) = (swing.offset_ned, swing.rate_ned);
        let [n, e] = self.gains;
        DVec3::new(n[0] * rate.x + n[1] * d.x, e[0] * rate.y + e[1] * d.y, 0.0)
    }

    /// `reference` with the damping acceleration added.
    pub fn shape(&self, reference: &ReferenceSample, swing: &SwingMeasurement) -> ReferenceSample {
        ReferenceSample {
            acceleration_ned: reference.acceleration_ned + self.acceleration_ned(swing),
            ..*reference
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plant(cable_m: f64) -> SwingPlant {
        SwingPlant {
            gains: ControlGains::default(),
            vehicle_kg: 0.3,
            load_kg: 0.1,
            mass_estimate_kg: 0.4,
            cable_m,
            gravity_m_s2: 9.81,
        }
    }

    #[test]
    fn the_added_acceleration_is_the_gains_times_the_swing_per_axis_and_nothing_vertical() {
        let damper = SwingDamper::with_gains([[1.5, -2.0], [0.5, 3.0]]);
        let swing = SwingMeasurement::between(
            DVec3::new(1.0, 2.0, -5.0),
            DVec3::new(0.5, -0.2, 0.1),
            DVec3::new(1.1, 2.0, -4.0),
            DVec3::new(0.9, -0.5, 0.3),
        );
        // d = (0.1, 0, 1), ḋ = (0.4, −0.3, 0.2): north 1.5·0.4 − 2·0.1, east 0.5·(−0.3).
        let a = damper.acceleration_ned(&swing);
        assert!((a - DVec3::new(0.4, -0.15, 0.0)).length() < 1e-15, "{a}");
        let reference = ReferenceSample {
            acceleration_ned: DVec3::new(0.1, 0.2, 0.3),
            velocity_ned: DVec3::new(1.0, 0.0, 0.0),
            ..ReferenceSample::hold(DVec3::new(3.0, 4.0, -5.0))
        };
        let shaped = damper.shape(&reference, &swing);
        assert_eq!(shaped.position_ned, reference.position_ned);
        assert_eq!(shaped.velocity_ned, reference.velocity_ned);
        assert!((shaped.acceleration_ned - DVec3::new(0.5, 0.05, 0.3)).length() < 1e-15);
    }

    #[test]
    fn the_model_without_damping_has_the_free_pendulum_and_the_pd_as_its_limits() {
        // No load: the PD's own mode, λ = −k_d/2 ± i √(k_p − k_d²/4) (x: 5, 2 → −1 ± 2i), and a
        // massless pendulum that swings undamped at √(g/L) (the UAV does not feel it).
        let bare = SwingPlant {
            load_kg: 0.0,
            mass_estimate_kg: 0.3,
            ..plant(1.0)
        };
        let mut modes: Vec<(f64, f64)> = bare
            .axis_model(0, [0.0, 0.0])
            .complex_eigenvalues()
            .iter()
            .filter(|l| l.im > 0.0)
            .map(|l| (l.re, l.im))
            .collect();
        modes.sort_by(|a, b| a.0.total_cmp(&b.0));
        assert!((modes[0].0 + 1.0).abs() < 1e-9 && (modes[0].1 - 2.0).abs() < 1e-9);
        assert!(modes[1].0.abs() < 1e-9 && (modes[1].1 - 9.81f64.sqrt()).abs() < 1e-9);
        // A rate gain alone, as large as 2 /s, starves the UAV's own mode (module docs).
        let p = plant(1.0);
        assert!(p.slowest_decay_per_s(0, [2.0, 0.0]) < 0.1);
        assert!((p.slowest_decay_per_s(0, [0.0, 0.0]) - 0.5347).abs() < 1e-3);
    }

    #[test]
    fn tuned_gains_make_every_mode_decay_faster_than_the_plain_controller() {
        for cable_m in [0.5, 1.0, 2.0] {
            let p = plant(cable_m);
            let damper = SwingDamper::tuned(&p).expect("valid plant");
            for axis in 0..2 {
                let plain = p.slowest_decay_per_s(axis, [0.0, 0.0]);
                let damped = p.slowest_decay_per_s(axis, damper.gains()[axis]);
                assert!(
                    damped > 1.2 * plain,
                    "L = {cable_m} m, axis {axis}: {damped} /s against {plain} /s"
                );
                // No grid point of the search box does better (the refinement found the top).
                let mut grid_best: f64 = plain;
                for i in 0..=40 {
                    for j in 0..=40 {
                        let k_s = -4.0 + 8.0 * i as f64 / 40.0;
                        let k_d = -8.0 + 16.0 * j as f64 / 40.0;
                        grid_best = grid_best.max(p.slowest_decay_per_s(axis, [k_s, k_d]));
                    }
                }
                assert!(damped >= grid_best - 1e-9, "{damped} against {grid_best}");
            }
        }
    }

    #[test]
    fn off_gives_no_damper_and_bad_input_names_the_field() {
        let p = plant(1.0);
        assert_eq!(
            SwingDamper::new(&SwingDampingConfig::default(), &p).expect("valid"),
            None
        );
        let nan = SwingDampingConfig {
            enabled: true,
            gains: Some([[f64::NAN, 0.0], [0.0, 0.0]]),
            ..SwingDampingConfig::default()
        };
        let e = nan.validate().expect_err("NaN");
        assert!(e.to_string().contains("swing_damping.gains[0][0]"), "{e}");
        let e = SwingDamper::new(&nan, &p).expect_err("NaN");
        assert!(e.to_string().contains("gains[0][0]"), "{e}");
        let e = SwingDamper::tuned(&SwingPlant { cable_m: 0.0, ..p }).expect_err("no cable");
        assert!(e.to_string().contains("cable_m"), "{e}");
    }

    #[test]
    fn the_swing_angle_is_measured_from_straight_down() {
        let hanging = SwingMeasurement {
            offset_ned: DVec3::new(0.0, 0.0, 1.0),
            ..SwingMeasurement::default()
        };
        assert_eq!(hanging.angle_rad(), 0.0);
        let tilted = SwingMeasurement {
            offset_ned: DVec3::new(20f64.to_radians().sin(), 0.0, 20f64.to_radians().cos()),
            ..SwingMeasurement::default()
        };
        assert!((tilted.angle_rad() - 20f64.to_radians()).abs() < 1e-12);
    }
}
