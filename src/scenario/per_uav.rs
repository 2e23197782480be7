//! The `[[uav]]` sections (`[uav.vehicle]`, `[uav.control]`, `[uav.estimator]`): merged key by
//! key over the global ones, and the checks across UAVs that name the key which set a value.

use super::checks::{Result, field};
use super::{ScenarioError, UavConfig};

/// Deep-merges `over` into `base` (tables recursively, other values replaced).
fn merge(base: &mut toml::Table, over: &toml::Table) {
    for (k, v) in over {
        match (base.get_mut(k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

/// The `section` of UAV `i`: the global section with `[uav.section]` merged over it.
pub(super) fn per_uav_section<T: serde::de::DeserializeOwned>(
    doc: &toml::Table,
    i: usize,
    section: &str,
) -> Result<T> {
    let mut merged = doc
        .get(section)
        .and_then(toml::Value::as_table)
        .cloned()
        .unwrap_or_default();
    let over = doc
        .get("uav")
        .and_then(toml::Value::as_array)
        .and_then(|a| a.get(i))
        .and_then(|u| u.get(section))
        .and_then(toml::Value::as_table);
    if let Some(over) = over {
        merge(&mut merged, over);
    }
    toml::Value::Table(merged)
        .try_into()
        .map_err(|e: toml::de::Error| {
            ScenarioError::field(format!("uav[{i}].{section}"), e.message().trim().to_owned())
        })
}

/// The key that sets UAV `i`'s `estimator.sample_time_s`: its own `[uav.estimator]`, else
/// the global `[estimator]`.
pub(super) fn sample_time_key(doc: &toml::Table, i: usize) -> String {
    let own = doc
        .get("uav")
        .and_then(toml::Value::as_array)
        .and_then(|a| a.get(i))
        .and_then(|u| u.get("estimator"))
        .and_then(|e| e.get("sample_time_s"))
        .is_some();
    if own {
        format!("uav[{i}].estimator.sample_time_s")
    } else {
        "estimator.sample_time_s".to_owned()
    }
}

/// Every UAV's estimator samples at the first one's rate (the schedule steps them on one
/// grid); the error names the key that made UAV `i` differ.
pub(super) fn same_sample_time(
    doc: &toml::Table,
    i: usize,
    estimator_i: &crate::estimate::EstimatorConfig,
    first: &UavConfig,
) -> Result<()> {
    let ts0 = first.estimator.sample_time_s;
    if estimator_i.sample_time_s == ts0 {
        return Ok(());
    }
    let (key_i, key_0) = (sample_time_key(doc, i), sample_time_key(doc, 0));
    // Name the per-UAV override that caused the difference (uav[0]'s if uav[i] has none).
    let (path, other, other_s, this_s) = if key_i.starts_with("uav[") {
        (key_i, key_0, ts0, estimator_i.sample_time_s)
    } else {
        (key_0, key_i, estimator_i.sample_time_s, ts0)
    };
    field(
        path,
        format!(
            "{this_s} s differs from {other} = {other_s} s: every UAV's estimator must sample at the same rate (the lockstep schedule steps them together)"
        ),
    )
}
