//! `[comms]`: the radio of every UAV (the `[comms]` values, a UAV's `[[comms.link]]` over
//! them) and its `[[comms.outage]]` windows.

use serde::Deserialize;

use super::ScenarioError;
use super::checks::{
    MAX_OUTAGES, MAX_TIME_S, Result, TIME_WHY, closed, count, field, non_negative, probability,
};
use crate::mission::LinkProfile;

/// `[comms]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(crate) struct RawComms {
    pub latency_s: f64,
    pub jitter_s: f64,
    pub loss: f64,
    pub link: Vec<RawLink>,
    pub outage: Vec<RawOutage>,
}

/// `[[comms.link]]`: one UAV's radio, overriding the `[comms]` values it names.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawLink {
    pub uav: String,
    pub latency_s: Option<f64>,
    pub jitter_s: Option<f64>,
    pub loss: Option<f64>,
}

/// `[[comms.outage]]`: a UAV's radio is silent (every message lost) in `[from_s, to_s)`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawOutage {
    pub uav: String,
    pub from_s: f64,
    pub to_s: f64,
}

/// Why a delay is at most a minute.
const RADIO_WHY: &str = "a one-way radio delay of a minute has lost the link";

/// A delay key: `>= 0`, then at most a minute.
fn delay(path: &str, v: f64) -> Result<()> {
    non_negative(path, v)?;
    closed(path, v, 0.0, 60.0, " s", RADIO_WHY)
}

/// One link per UAV of `names`, in their order, with its outages.
pub(super) fn links(c: &RawComms, names: &[String]) -> Result<Vec<LinkProfile>> {
    delay("comms.latency_s", c.latency_s)?;
    delay("comms.jitter_s", c.jitter_s)?;
    probability("comms.loss", c.loss)?;
    let default_link = LinkProfile {
        latency_s: c.latency_s,
        jitter_s: c.jitter_s,
        loss: c.loss,
        outages_s: Vec::new(),
    };
    let mut links = vec![default_link.clone(); names.len()];
    let mut seen = vec![None; names.len()];
    let uav_index = |path: &str, name: &str| -> Result<usize> {
        names.iter().position(|n| n == name).ok_or_else(|| {
            ScenarioError::field(
                path,
                format!("no UAV is named {name:?} (UAVs: {})", names.join(", ")),
            )
        })
    };
    for (k, l) in c.link.iter().enumerate() {
        let path = format!("comms.link[{k}]");
        let i = uav_index(&format!("{path}.uav"), &l.uav)?;
        if let Some(first) = seen[i] {
            return field(
                format!("{path}.uav"),
                format!("{:?} already has a link in comms.link[{first}]", l.uav),
            );
        }
        seen[i] = Some(k);
        let link = LinkProfile {
            latency_s: l.latency_s.unwrap_or(default_link.latency_s),
            jitter_s: l.jitter_s.unwrap_or(default_link.jitter_s),
            loss: l.loss.unwrap_or(default_link.loss),
            outages_s: Vec::new(),
        };
        delay(&format!("{path}.latency_s"), link.latency_s)?;
        delay(&format!("{path}.jitter_s"), link.jitter_s)?;
        probability(&format!("{path}.loss"), link.loss)?;
        links[i] = link;
    }
    count("comms.outage", c.outage.len(), 0, MAX_OUTAGES, "outages")?;
    for (k, o) in c.outage.iter().enumerate() {
        let path = format!("comms.outage[{k}]");
        let uav = uav_index(&format!("{path}.uav"), &o.uav)?;
        non_negative(&format!("{path}.from_s"), o.from_s)?;
        if !(o.to_s.is_finite() && o.to_s > o.from_s) {
            return field(
                format!("{path}.to_s"),
                format!(
                    "must be finite and after from_s = {}, got {}",
                    o.from_s, o.to_s
                ),
            );
        }
        for (key, v) in [("from_s", o.from_s), ("to_s", o.to_s)] {
            closed(&format!("{path}.{key}"), v, 0.0, MAX_TIME_S, " s", TIME_WHY)?;
        }
        links[uav].outages_s.push((o.from_s, o.to_s));
    }
    Ok(links)
}
