//! `[[faults]]` → [`Fault`]s: each kind's keys, defaults and checks.
//!
//! Common keys: `kind`, `at_s` (default 0), `duration_s` (default: to the end of the
//! mission), `uav` (a UAV's name; omitted: every UAV, for the kinds that allow it).

use super::ScenarioError;
use super::raw::RawFault;
use crate::DVec3;
use crate::fault::{Agent, Fault, FaultKind, LossModel, SensorSpec, WindSpec, Window};
use crate::frames::enu_to_ned;

type Result<T> = std::result::Result<T, ScenarioError>;

/// Every kind with the keys it takes beyond `kind`, `at_s`, `duration_s` and `uav`, and
/// whether it needs a `uav`.
const KINDS: &[(&str, bool, &[&str])] = &[
    ("blackout", false, &[]),
    (
        "latency",
        false,
        &["direction", "latency_s", "end_latency_s", "jitter_s"],
    ),
    (
        "loss",
        false,
        &[
            "direction",
            "model",
            "probability",
            "p_good_to_bad",
            "p_bad_to_good",
            "loss_good",
            "loss_bad",
        ],
    ),
    (
        "duplicate",
        false,
        &["direction", "probability", "extra_delay_s"],
    ),
    (
        "reorder",
        false,
        &["direction", "probability", "extra_delay_s"],
    ),
    (
        "wind",
        false,
        &[
            "velocity",
            "gust",
            "gust_period_s",
            "turbulence_m_s",
            "turbulence_length_m",
            "drag_kg_m",
        ],
    ),
    ("thrust-loss", true, &["fraction"]),
    (
        "sensor",
        false,
        &[
            "position_m",
            "velocity_m_s",
            "attitude_rad",
            "position_bias",
            "velocity_bias",
            "attitude_bias_rad",
        ],
    ),
    ("gripper", true, &["fails"]),
    ("silent", true, &[]),
    ("crash", false, &["actor", "restart", "reboot_s"]),
    ("hang", false, &["actor"]),
];

/// The keys of `f` that are set, beyond the common ones.
fn given(f: &RawFault) -> Vec<&'static str> {
    let mut keys = Vec::new();
    let mut add = |set: bool, key: &'static str| {
        if set {
            keys.push(key);
        }
    };
    add(f.direction.is_some(), "direction");
    add(f.latency_s.is_some(), "latency_s");
    add(f.end_latency_s.is_some(), "end_latency_s");
    add(f.jitter_s.is_some(), "jitter_s");
    add(f.probability.is_some(), "probability");
    add(f.model.is_some(), "model");
    add(f.p_good_to_bad.is_some(), "p_good_to_bad");
    add(f.p_bad_to_good.is_some(), "p_bad_to_good");
    add(f.loss_good.is_some(), "loss_good");
    add(f.loss_bad.is_some(), "loss_bad");
    add(f.extra_delay_s.is_some(), "extra_delay_s");
    add(f.velocity.is_some(), "velocity");
    add(f.gust.is_some(), "gust");
    add(f.gust_period_s.is_some(), "gust_period_s");
    add(f.turbulence_m_s.is_some(), "turbulence_m_s");
    add(f.turbulence_length_m.is_some(), "turbulence_length_m");
    add(f.drag_kg_m.is_some(), "drag_kg_m");
    add(f.fraction.is_some(), "fraction");
    add(f.position_m.is_some(), "position_m");
    add(f.velocity_m_s.is_some(), "velocity_m_s");
    add(f.attitude_rad.is_some(), "attitude_rad");
    add(f.position_bias.is_some(), "position_bias");
    add(f.velocity_bias.is_some(), "velocity_bias");
    add(f.attitude_bias_rad.is_some(), "attitude_bias_rad");
    add(f.fails.is_some(), "fails");
    add(f.actor.is_some(), "actor");
    add(f.restart.is_some(), "restart");
    add(f.reboot_s.is_some(), "reboot_s");
    keys
}

/// A checker for one fault's values, naming `faults[i].key` in its errors.
struct Check<'a> {
    path: String,
    names: &'a [String],
}

impl Check<'_> {
    fn err<T>(&self, key: &str, problem: impl Into<String>) -> Result<T> {
        Err(ScenarioError::field(
            format!("{}.{key}", self.path),
            problem,
        ))
    }

    fn non_negative(&self, key: &str, v: Option<f64>, default: f64) -> Result<f64> {
        let v = v.unwrap_or(default);
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            self.err(key, format!("must be >= 0, got {v}"))
        }
    }

    fn positive(&self, key: &str, v: Option<f64>, default: f64) -> Result<f64> {
        let v = v.unwrap_or(default);
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            self.err(key, format!("must be > 0, got {v}"))
        }
    }

    fn probability(&self, key: &str, v: Option<f64>, default: Option<f64>) -> Result<f64> {
        let Some(v) = v.or(default) else {
            return self.err(key, "is required (a probability in [0, 1])");
        };
        if (0.0..=1.0).contains(&v) {
            Ok(v)
        } else {
            self.err(
                key,
                format!("is a probability and must be in [0, 1], got {v}"),
            )
        }
    }

    fn vector(&self, key: &str, v: Option<[f64; 3]>) -> Result<DVec3> {
        let v = DVec3::from_array(v.unwrap_or([0.0; 3]));
        if v.is_finite() {
            Ok(v)
        } else {
            self.err(key, format!("must be finite, got {v}"))
        }
    }

    fn uav(&self, name: &Option<String>) -> Result<Option<usize>> {
        let Some(name) = name else { return Ok(None) };
        match self.names.iter().position(|n| n == name) {
            Some(i) => Ok(Some(i)),
            None => self.err(
                "uav",
                format!("no UAV is named {name:?} (UAVs: {})", self.names.join(", ")),
            ),
        }
    }
}

/// Most faults a scenario may list.
const MAX_FAULTS: usize = 1000;

/// A UAV's mission software back after a crash, by default, this long after it [s].
pub const DEFAULT_REBOOT_S: f64 = 1.0;

/// Upper bounds of the values, so that a typo cannot ask for the impossible (a start a day
/// away, a 1 km/s wind): key, largest value.
const RANGES: &[(&str, f64)] = &[
    ("at_s", 36_000.0),
    ("duration_s", 36_000.0),
    ("latency_s", 60.0),
    ("end_latency_s", 60.0),
    ("jitter_s", 60.0),
    ("extra_delay_s", 60.0),
    ("gust_period_s", 3600.0),
    ("turbulence_m_s", 50.0),
    ("turbulence_length_m", 10_000.0),
    ("drag_kg_m", 10.0),
    ("position_m", 100.0),
    ("velocity_m_s", 100.0),
    ("attitude_rad", 3.2),
    ("reboot_s", 600.0),
];

/// Largest wind, gust and bias vector [m/s, m/s, m, m/s, rad].
const VECTOR_RANGES: &[(&str, f64)] = &[
    ("velocity", 100.0),
    ("gust", 100.0),
    ("position_bias", 100.0),
    ("velocity_bias", 100.0),
    ("attitude_bias_rad", 3.2),
];

/// Checks the ranges of `f`'s values (after the kind's own checks).
fn ranges(f: &RawFault, path: &str) -> Result<()> {
    let scalars = [
        ("at_s", f.at_s),
        ("duration_s", f.duration_s),
        ("latency_s", f.latency_s),
        ("end_latency_s", f.end_latency_s),
        ("jitter_s", f.jitter_s),
        ("extra_delay_s", f.extra_delay_s),
        ("gust_period_s", f.gust_period_s),
        ("turbulence_m_s", f.turbulence_m_s),
        ("turbulence_length_m", f.turbulence_length_m),
        ("drag_kg_m", f.drag_kg_m),
        ("position_m", f.position_m),
        ("velocity_m_s", f.velocity_m_s),
        ("attitude_rad", f.attitude_rad),
        ("reboot_s", f.reboot_s),
    ];
    for (key, v) in scalars {
        let max = RANGES
            .iter()
            .find(|(k, _)| *k == key)
            .map_or(f64::MAX, |r| r.1);
        if let Some(v) = v
            && v > max
        {
            return Err(ScenarioError::field(
                format!("{path}.{key}"),
                format!("{v} is out of range (at most {max})"),
            ));
        }
    }
    let vectors = [
        ("velocity", f.velocity),
        ("gust", f.gust),
        ("position_bias", f.position_bias),
        ("velocity_bias", f.velocity_bias),
        ("attitude_bias_rad", f.attitude_bias_rad),
    ];
    for (key, v) in vectors {
        let max = VECTOR_RANGES
            .iter()
            .find(|(k, _)| *k == key)
            .map_or(f64::MAX, |r| r.1);
        if let Some(v) = v
            && DVec3::from_array(v).length() > max
        {
            return Err(ScenarioError::field(
                format!("{path}.{key}"),
                format!("{v:?} is out of range (length at most {max})"),
            ));
        }
    }
    Ok(())
}

/// Validates `[[faults]]` against the UAVs `names` (relay order).
pub(super) fn validate(raw: &[RawFault], names: &[String]) -> Result<Vec<Fault>> {
    if raw.len() > MAX_FAULTS {
        return Err(ScenarioError::field(
            "faults",
            format!("{} faults listed, at most {MAX_FAULTS}", raw.len()),
        ));
    }
    raw.iter()
        .enumerate()
        .map(|(i, f)| one(f, &format!("faults[{i}]"), names))
        .collect()
}

fn one(f: &RawFault, path: &str, names: &[String]) -> Result<Fault> {
    let c = Check {
        path: path.to_owned(),
        names,
    };
    let Some(&(kind, needs_uav, keys)) = KINDS.iter().find(|(k, ..)| *k == f.kind) else {
        let all: Vec<&str> = KINDS.iter().map(|(k, ..)| *k).collect();
        return c.err(
            "kind",
            format!(
                "unknown fault kind {:?} (kinds: {})",
                f.kind,
                all.join(", ")
            ),
        );
    };
    for key in given(f) {
        if !keys.contains(&key) {
            let takes = if keys.is_empty() {
                "no other keys".to_owned()
            } else {
                keys.join(", ")
            };
            return c.err(
                key,
                format!("a `{kind}` fault takes no `{key}` (it takes: {takes})"),
            );
        }
    }
    let start_s = c.non_negative("at_s", f.at_s, 0.0)?;
    let end_s = match f.duration_s {
        None => f64::INFINITY,
        Some(d) => start_s + c.positive("duration_s", Some(d), 0.0)?,
    };
    let window = Window { start_s, end_s };
    let uav = c.uav(&f.uav)?;
    if needs_uav && uav.is_none() {
        return c.err("uav", format!("a `{kind}` fault needs the UAV it hits"));
    }
    let direction = f.direction.unwrap_or_default();
    let kind = match kind {
        "blackout" => FaultKind::Blackout { link: uav },
        "latency" => {
            let latency_s = c.non_negative("latency_s", f.latency_s, f64::NAN)?;
            FaultKind::Latency {
                link: uav,
                direction,
                latency_s,
                end_latency_s: c.non_negative("end_latency_s", f.end_latency_s, latency_s)?,
                jitter_s: c.non_negative("jitter_s", f.jitter_s, 0.0)?,
            }
        }
        "loss" => {
            let loss = match f.model.as_deref().unwrap_or("independent") {
                "independent" => {
                    for key in ["p_good_to_bad", "p_bad_to_good", "loss_good", "loss_bad"] {
                        if given(f).contains(&key) {
                            return c.err(key, "belongs to model = \"gilbert-elliott\"");
                        }
                    }
                    LossModel::Independent {
                        probability: c.probability("probability", f.probability, None)?,
                    }
                }
                "gilbert-elliott" => {
                    if f.probability.is_some() {
                        return c.err(
                            "probability",
                            "belongs to model = \"independent\" (Gilbert–Elliott takes \
                             p_good_to_bad, p_bad_to_good, loss_good, loss_bad)",
                        );
                    }
                    LossModel::GilbertElliott {
                        p_good_to_bad: c.probability("p_good_to_bad", f.p_good_to_bad, None)?,
                        p_bad_to_good: c.probability("p_bad_to_good", f.p_bad_to_good, None)?,
                        loss_good: c.probability("loss_good", f.loss_good, Some(0.0))?,
                        loss_bad: c.probability("loss_bad", f.loss_bad, Some(1.0))?,
                    }
                }
                other => {
                    return c.err(
                        "model",
                        format!(
                            "unknown loss model {other:?} (models: independent, gilbert-elliott)"
                        ),
                    );
                }
            };
            FaultKind::Loss {
                link: uav,
                direction,
                loss,
            }
        }
        "duplicate" | "reorder" => {
            let probability = c.probability("probability", f.probability, None)?;
            let extra_delay_s = c.non_negative("extra_delay_s", f.extra_delay_s, 0.0)?;
            if kind == "duplicate" {
                FaultKind::Duplicate {
                    link: uav,
                    direction,
                    probability,
                    extra_delay_s,
                }
            } else {
                if extra_delay_s <= 0.0 {
                    return c.err(
                        "extra_delay_s",
                        "must be > 0: a reorder fault holds messages back by up to this much",
                    );
                }
                FaultKind::Reorder {
                    link: uav,
                    direction,
                    probability,
                    extra_delay_s,
                }
            }
        }
        "wind" => {
            let gust = c.vector("gust", f.gust)?;
            let gust_period_s = c.non_negative("gust_period_s", f.gust_period_s, 4.0)?;
            if gust != DVec3::ZERO && gust_period_s <= 0.0 {
                return c.err("gust_period_s", "must be > 0 with a gust");
            }
            FaultKind::Wind {
                uav,
                wind: WindSpec {
                    steady_ned_m_s: enu_to_ned(c.vector("velocity", f.velocity)?),
                    gust_ned_m_s: enu_to_ned(gust),
                    gust_period_s,
                    turbulence_m_s: c.non_negative("turbulence_m_s", f.turbulence_m_s, 0.0)?,
                    turbulence_length_m: c.positive(
                        "turbulence_length_m",
                        f.turbulence_length_m,
                        30.0,
                    )?,
                    drag_kg_m: c.non_negative("drag_kg_m", f.drag_kg_m, 0.005)?,
                },
            }
        }
        "thrust-loss" => {
            let fraction = c.positive("fraction", f.fraction, f64::NAN)?;
            if fraction > 1.0 {
                return c.err("fraction", format!("must be in (0, 1], got {fraction}"));
            }
            FaultKind::ThrustLoss {
                uav: uav.unwrap_or_default(),
                fraction,
            }
        }
        "sensor" => FaultKind::Sensor {
            uav,
            sensor: SensorSpec {
                position_m: c.non_negative("position_m", f.position_m, 0.0)?,
                velocity_m_s: c.non_negative("velocity_m_s", f.velocity_m_s, 0.0)?,
                attitude_rad: c.non_negative("attitude_rad", f.attitude_rad, 0.0)?,
                position_bias_ned_m: enu_to_ned(c.vector("position_bias", f.position_bias)?),
                velocity_bias_ned_m_s: enu_to_ned(c.vector("velocity_bias", f.velocity_bias)?),
                attitude_bias_rad: c.vector("attitude_bias_rad", f.attitude_bias_rad)?,
            },
        },
        "gripper" => FaultKind::Gripper {
            uav: uav.unwrap_or_default(),
            fails: match f.fails {
                Some(fails) => fails,
                None => return c.err("fails", "is required: \"close\" or \"open\""),
            },
        },
        "silent" => FaultKind::Silent {
            uav: uav.unwrap_or_default(),
        },
        "crash" => {
            if f.duration_s.is_some() {
                return c.err(
                    "duration_s",
                    "a crash happens at at_s; `restart` says whether the agent comes back",
                );
            }
            let agent = software_agent(&c, f.actor.as_deref(), uav, "crash")?;
            let restart = f.restart.unwrap_or(true);
            let reboot_s = match (agent, f.reboot_s) {
                (Agent::Uav(_), Some(_)) if !restart => {
                    return c.err(
                        "reboot_s",
                        "a UAV's mission software that is not restarted does not reboot",
                    );
                }
                (Agent::Uav(_), r) => c.positive("reboot_s", r, DEFAULT_REBOOT_S)?,
                (_, Some(_)) => {
                    return c.err(
                        "reboot_s",
                        "only a UAV's mission software (actor = \"uav\") takes time to reboot; the others restart at once",
                    );
                }
                (_, None) => 0.0,
            };
            FaultKind::Crash {
                agent,
                restart,
                reboot_s,
            }
        }
        "hang" => {
            let agent = software_agent(&c, f.actor.as_deref(), uav, "hang")?;
            if let Agent::Uav(_) = agent {
                return c.err(
                    "actor",
                    "a UAV's mission software cannot hang here (its actor hosts the autopilot and the plant, which must keep flying): crash it with a `reboot_s` instead",
                );
            }
            FaultKind::Hang { agent }
        }
        _ => unreachable!("every kind of KINDS is matched"),
    };
    ranges(f, path)?;
    Ok(Fault { window, kind })
}

/// The agent a crash or a hang strikes: `actor` and, for an estimator, `uav`.
fn software_agent(
    c: &Check<'_>,
    actor: Option<&str>,
    uav: Option<usize>,
    verb: &str,
) -> Result<Agent> {
    match (actor, uav) {
        (Some("estimator"), Some(i)) => Ok(Agent::Estimator(i)),
        (Some("estimator"), None) => c.err(
            "uav",
            format!("an estimator {verb} needs the UAV whose estimator it is"),
        ),
        (Some("coordinator"), None) => Ok(Agent::Coordinator),
        (Some("coordinator"), Some(_)) => {
            c.err("uav", "the coordinator is on the ground: no `uav`")
        }
        (Some("uav"), Some(i)) => Ok(Agent::Uav(i)),
        (Some("uav"), None) => c.err(
            "uav",
            format!("a UAV's mission software {verb} needs the UAV"),
        ),
        (Some("planner"), None) => Ok(Agent::Planner),
        (Some("planner"), Some(_)) => c.err("uav", "the planner is on the ground: no `uav`"),
        (Some(other), _) => c.err(
            "actor",
            format!("{other:?} cannot {verb} (agents: estimator, uav, coordinator, planner)"),
        ),
        (None, _) => c.err(
            "actor",
            "is required: \"estimator\", \"uav\", \"coordinator\" or \"planner\"",
        ),
    }
}

#[cfg(test)]
mod tests;
