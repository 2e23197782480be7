//! `--set key=value` overrides, applied to the parsed TOML document.
//!
//! A key is a dotted path (`planner.delta_m`, `comms.link.0.latency_s`); a numeric segment
//! indexes an array of tables (`uav.1.home`; the index equal to the length appends a new
//! table). Missing intermediate tables are created. The value is read as a TOML literal
//! (`3`, `true`, `[1, 2, 3]`, `"rrt"`) and, if that fails, taken as a bare string
//! (`planner.kind=rrt-connect`). After each override the document is deserialized again, so
//! an unknown key or a wrong type is reported against the override that caused it.

use super::ScenarioError;
use super::raw::RawScenario;

/// Applies every override in order and returns the raw scenario of the final document.
pub(super) fn apply_all(
    doc: &mut toml::Table,
    overrides: &[(&str, &str)],
) -> Result<RawScenario, ScenarioError> {
    let mut raw = None;
    for (key, value) in overrides {
        set(doc, key, parse_literal(value))?;
        let parsed: RawScenario =
            toml::Value::Table(doc.clone())
                .try_into()
                .map_err(|e: toml::de::Error| {
                    ScenarioError::field(
                        *key,
                        format!("override `{key}={value}` rejected: {}", e.message().trim()),
                    )
                })?;
        raw = Some(parsed);
    }
    match raw {
        Some(raw) => Ok(raw),
        None => toml::Value::Table(doc.clone())
            .try_into()
            .map_err(|e: toml::de::Error| {
                ScenarioError::field("(document)", e.message().trim().to_owned())
            }),
    }
}

/// A TOML literal, or the text itself as a string.
pub(super) fn parse_literal(value: &str) -> toml::Value {
    let document = format!("v = {value}");
    match document.parse::<toml::Table>() {
        Ok(mut table) => table
            .remove("v")
            .unwrap_or_else(|| toml::Value::String(value.to_owned())),
        Err(_) => toml::Value::String(value.to_owned()),
    }
}

/// Sets `key` (dotted) in `doc` to `value`.
pub(super) fn set(
    doc: &mut toml::Table,
    key: &str,
    value: toml::Value,
) -> Result<(), ScenarioError> {
    let segments: Vec<&str> = key.split('.').collect();
    if segments.iter().any(|s| s.trim().is_empty()) {
        return Err(ScenarioError::field(
            key,
            "an override key is a dotted path like planner.delta_m",
        ));
    }
    let Some((last, parents)) = segments.split_last() else {
        return Err(ScenarioError::field(key, "empty override key"));
    };
    let mut table = doc;
    let mut walked = String::new();
    let mut iter = parents.iter().peekable();
    while let Some(segment) = iter.next() {
        if !walked.is_empty() {
            walked.push('.');
        }
        walked.push_str(segment);
        // A missing array of tables is created when the next segment is an index
        // (`faults.0.kind` on a file without faults), any other missing section as a table.
        let next_is_index = iter.peek().is_some_and(|s| s.parse::<usize>().is_ok());
        let entry = table.entry((*segment).to_owned()).or_insert_with(|| {
            if next_is_index {
                toml::Value::Array(Vec::new())
            } else {
                toml::Value::Table(toml::Table::new())
            }
        });
        table = match entry {
            toml::Value::Table(t) => t,
            toml::Value::Array(items) => {
                // The next segment must be an index into this array of tables.
                let Some(index_text) = iter.next() else {
                    return Err(ScenarioError::field(
                        key,
                        format!(
                            "`{walked}` is an array: give an element index, as in `{walked}.0.<key>`"
                        ),
                    ));
                };
                let index: usize = index_text.parse().map_err(|_| {
                    ScenarioError::field(
                        key,
                        format!("`{walked}` is an array: `{index_text}` is not an index"),
                    )
                })?;
                let array_path = walked.clone();
                walked.push('.');
                walked.push_str(index_text);
                if index == items.len() {
                    items.push(toml::Value::Table(toml::Table::new()));
                }
                let len = items.len();
                match items.get_mut(index) {
                    Some(toml::Value::Table(t)) => t,
                    Some(_) => {
                        return Err(ScenarioError::field(
                            key,
                            format!("`{walked}` is not a table"),
                        ));
                    }
                    None => {
                        return Err(ScenarioError::field(
                            key,
                            format!(
                                "index {index} is out of range: `{array_path}` has {len} elements"
                            ),
                        ));
                    }
                }
            }
            _ => {
                return Err(ScenarioError::field(
                    key,
                    format!("`{walked}` is a value, not a table"),
                ));
            }
        };
    }
    table.insert((*last).to_owned(), value);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn literals_fall_back_to_strings() {
        assert_eq!(parse_literal("3"), toml::Value::Integer(3));
        assert_eq!(parse_literal("2.5"), toml::Value::Float(2.5));
        assert_eq!(parse_literal("true"), toml::Value::Boolean(true));
        assert_eq!(
            parse_literal("rrt-connect"),
            toml::Value::String("rrt-connect".into())
        );
        assert_eq!(parse_literal("\"x y\""), toml::Value::String("x y".into()));
        assert!(matches!(parse_literal("[1, 2, 3]"), toml::Value::Array(a) if a.len() == 3));
    }

    #[test]
    fn set_creates_tables_and_indexes_arrays() {
        let mut doc: toml::Table = "[[uav]]\nhome = [0, 0, 0.5]\n[[uav]]\nhome = [0, 20, 0.5]\n"
            .parse()
            .expect("toml");
        set(&mut doc, "planner.delta_m", parse_literal("3")).expect("set");
        set(&mut doc, "uav.1.home", parse_literal("[1, 2, 3]")).expect("set");
        set(&mut doc, "uav.2.home", parse_literal("[4, 5, 6]")).expect("append");
        assert_eq!(doc["planner"]["delta_m"], toml::Value::Integer(3));
        assert_eq!(doc["uav"][1]["home"], parse_literal("[1, 2, 3]"));
        assert_eq!(doc["uav"].as_array().map(Vec::len), Some(3));
        assert!(set(&mut doc, "uav.7.home", parse_literal("1")).is_err());
        assert!(set(&mut doc, "uav.x.home", parse_literal("1")).is_err());
        assert!(set(&mut doc, "planner.delta_m.deeper", parse_literal("1")).is_err());
        assert!(set(&mut doc, "planner..x", parse_literal("1")).is_err());
        // An array that is not there yet is created by its first element.
        set(&mut doc, "comms.outage.0.uav", parse_literal("uav1")).expect("new array");
        assert_eq!(doc["comms"]["outage"][0]["uav"], parse_literal("\"uav1\""));
        assert!(set(&mut doc, "comms.link.1.uav", parse_literal("uav1")).is_err());
    }
}
