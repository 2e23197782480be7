//! The shape of the file's arrays: every fixed-length array has its exact length (serde
//! would cut a longer one to size silently), checked on the document before any room reads a
//! value.

use super::checks::{Result, field};

/// Arrays whose length is fixed: `(path pattern, length)`; `*` matches any array index.
const FIXED_LENGTHS: &[(&str, usize)] = &[
    ("payload.pickup", 3),
    ("payload.drop", 3),
    ("uav.*.home", 3),
    ("uav.*.goal", 3),
    ("handover.points.*", 3),
    ("world.bounds_min", 3),
    ("world.bounds_max", 3),
    ("world.boxes.*.center", 3),
    ("world.boxes.*.half_extents", 3),
    ("world.cylinders.*.center", 3),
    ("world.walls.*.from", 2),
    ("world.walls.*.to", 2),
    ("world.moving.*.half_extents", 3),
    ("world.moving.*.start", 3),
    ("world.moving.*.velocity", 3),
    ("world.moving.*.orbit_center", 3),
    ("world.moving.*.points.*", 3),
    ("vehicle.inertia_kg_m2", 3),
    ("vehicle.max_torque_nm", 3),
    ("uav.*.vehicle.inertia_kg_m2", 3),
    ("uav.*.vehicle.max_torque_nm", 3),
    ("control.gains.position", 3),
    ("control.gains.attitude", 3),
    ("uav.*.control.gains.position", 3),
    ("uav.*.control.gains.attitude", 3),
    ("control.position_ki", 3),
    ("uav.*.control.position_ki", 3),
    ("faults.*.velocity", 3),
    ("faults.*.gust", 3),
    ("faults.*.position_bias", 3),
    ("faults.*.velocity_bias", 3),
    ("faults.*.attitude_bias_rad", 3),
];

/// Every fixed-length array of the document has its exact length (serde would cut a longer
/// one to size silently). Paths in errors are dotted with indices in brackets (`uav[1].home`).
pub(super) fn array_lengths(doc: &toml::Table) -> Result<()> {
    let root = toml::Value::Table(doc.clone());
    for (pattern, len) in FIXED_LENGTHS {
        let parts: Vec<&str> = pattern.split('.').collect();
        let mut found = Vec::new();
        collect(&root, &parts, String::new(), &mut found);
        for (path, value) in found {
            if let toml::Value::Array(a) = value
                && a.len() != *len
            {
                return field(
                    path,
                    format!("must have exactly {len} elements, got {}", a.len()),
                );
            }
        }
    }
    Ok(())
}

/// The values at `parts` under `v`, with their display paths.
fn collect<'a>(
    v: &'a toml::Value,
    parts: &[&str],
    path: String,
    out: &mut Vec<(String, &'a toml::Value)>,
) {
    let Some((head, rest)) = parts.split_first() else {
        out.push((path, v));
        return;
    };
    if *head == "*" {
        if let toml::Value::Array(a) = v {
            for (i, e) in a.iter().enumerate() {
                collect(e, rest, format!("{path}[{i}]"), out);
            }
        }
    } else if let Some(e) = v.as_table().and_then(|t| t.get(*head)) {
        let p = if path.is_empty() {
            (*head).to_owned()
        } else {
            format!("{path}.{head}")
        };
        collect(e, rest, p, out);
    }
}
