//! Where a key is written: every error names `file:line:col` and the file's own key path.
//!
//! Validation reports a [`ScenarioError::Field`] with the key path only (`uav[1].home`);
//! [`place`] then finds that key in the text (through the spans of
//! [`toml::de::DeTable::parse`]) and fills in its line and column, or says where the value
//! came from when the file does not hold it: a `--set` override, the global section a
//! `[[uav]]` inherits, or the default. Parse errors ([`parse_error`]) carry the parser's span.

use super::ScenarioError;

/// One step of a key path: a table key or an array index.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Step {
    Key(String),
    Index(usize),
}

/// The steps of a key path as errors write it (`uav[1].home`, `world.moving[0].points[2]`)
/// or as `--set` does (`uav.1.home`).
fn steps(path: &str) -> Vec<Step> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let (key, indices) = part
            .split_once('[')
            .map_or((part, ""), |(k, rest)| (k, rest));
        if !key.is_empty() {
            match key.parse::<usize>() {
                Ok(i) => out.push(Step::Index(i)),
                Err(_) => out.push(Step::Key(key.to_owned())),
            }
        }
        for index in indices.split('[') {
            if let Ok(i) = index.trim_end_matches(']').parse::<usize>() {
                out.push(Step::Index(i));
            }
        }
    }
    out
}

/// Byte offset of the deepest part of `path` written in `text`, and how many of its steps
/// that part covers (all of them: the key itself is written). A value is placed at its first
/// character, a table at its header (`[payload]`, an element of `[[uav]]` at its `[[uav]]`).
fn find(text: &str, path: &[Step]) -> Option<(usize, usize)> {
    let root = toml::de::DeValue::Table(toml::de::DeTable::parse(text).ok()?.into_inner());
    let mut here = &root;
    let mut found = None;
    for (depth, step) in path.iter().enumerate() {
        let value = match (step, here) {
            (Step::Key(k), toml::de::DeValue::Table(t)) => {
                t.iter().find(|(key, _)| key.get_ref() == k).map(|(_, v)| v)
            }
            (Step::Index(i), toml::de::DeValue::Array(a)) => a.get(*i),
            _ => None,
        };
        let Some(value) = value else {
            return found;
        };
        found = Some((value.span().start, depth + 1));
        here = value.get_ref();
    }
    found
}

/// `file:line:column`, or `file` alone when the key is not written in it (`line` 0).
pub(super) fn at(file: &str, line: usize, column: usize) -> String {
    if line == 0 {
        file.to_owned()
    } else {
        format!("{file}:{line}:{column}")
    }
}

/// The per-UAV sections that inherit from the global ones key by key.
const UAV_SECTIONS: &[&str] = &["vehicle", "control", "estimator"];

/// Fills in where a [`ScenarioError::Field`] comes from; other errors pass unchanged.
pub(super) fn place(
    e: ScenarioError,
    text: &str,
    file: &str,
    overrides: &[(&str, &str)],
) -> ScenarioError {
    let ScenarioError::Field {
        path,
        problem,
        line: 0,
        ..
    } = e
    else {
        return e;
    };
    let at = |line, column, problem| ScenarioError::Field {
        file: file.to_owned(),
        line,
        column,
        path: path.clone(),
        problem,
    };
    let wanted = steps(&path);
    // The latest override that set this key, or a table or element holding it.
    let set = overrides
        .iter()
        .rev()
        .find(|(k, _)| wanted.starts_with(&steps(k)));
    if let Some((k, v)) = set {
        return at(0, 0, format!("{problem} (from --set {k}={v})"));
    }
    // An override of another key in the same table may be the cause (`--set
    // uav.0.vehicle.mass_kg=5` for `uav[0].vehicle.max_thrust_n`): say it beside the place.
    let problem = match wanted.split_last() {
        Some((_, table)) if !table.is_empty() => overrides
            .iter()
            .rev()
            .find(|(k, _)| steps(k).starts_with(table))
            .map(|(k, v)| format!("{problem} (with --set {k}={v})"))
            .unwrap_or(problem),
        _ => problem,
    };
    let (offset, depth) = find(text, &wanted).unwrap_or((0, 0));
    if depth == wanted.len() && depth > 0 {
        let (line, column) = line_column(text, offset);
        return at(line, column, problem);
    }
    // A `[[uav]]` section key not in the UAV's table: its value is the global section's.
    if let [Step::Key(u), Step::Index(i), Step::Key(section), rest @ ..] = wanted.as_slice()
        && u == "uav"
        && UAV_SECTIONS.contains(&section.as_str())
        && !rest.is_empty()
    {
        let global: Vec<Step> = wanted[2..].to_vec();
        let global_path = path.split_once('.').map_or("", |(_, g)| g);
        if let Some((o, d)) = find(text, &global)
            && d == global.len()
        {
            let (line, column) = line_column(text, o);
            return at(
                line,
                column,
                format!("{problem} (uav[{i}] takes {global_path} from [{section}])"),
            );
        }
    }
    let note = format!("{problem} ({path} is not in the file: its default value)");
    if depth == 0 {
        return at(0, 0, note);
    }
    let (line, column) = line_column(text, offset);
    at(line, column, note)
}

/// Converts a toml error to [`ScenarioError::Parse`] with 1-based line and column.
pub(super) fn parse_error(text: &str, file: &str, e: &toml::de::Error) -> ScenarioError {
    let (line, column) = match e.span() {
        Some(span) => line_column(text, span.start),
        None => (0, 0),
    };
    let message = e.message().trim();
    // A type error ("invalid type: string, expected u32") does not say whose value it is.
    let message = match e.span().and_then(|span| key_at(text, span.start)) {
        Some(key) if !message.contains(&key) => format!("{key}: {message}"),
        _ => message.to_owned(),
    };
    ScenarioError::Parse {
        file: file.to_owned(),
        line,
        column,
        message,
    }
}

/// The dotted key whose value starts on the line of byte `offset` (`key = value` under the
/// latest `[section]` header), if that line is a plain assignment.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let before = text.get(..offset.min(text.len()))?;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let line = text.get(line_start..)?.lines().next()?;
    let (key, _) = line.split_once('=')?;
    let key = key.trim();
    let bare = |k: &str| {
        !k.is_empty()
            && k.chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.')
    };
    if !bare(key) {
        return None;
    }
    let section = before
        .get(..line_start)?
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_owned());
    Some(match section {
        Some(sec) if bare(&sec) => format!("{sec}.{key}"),
        _ => key.to_owned(),
    })
}

/// 1-based line and column (in characters) of byte `offset` in `text`.
pub(super) fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before.get(line_start..).map_or(0, |s| s.chars().count()) + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn placed(text: &str, path: &str, overrides: &[(&str, &str)]) -> String {
        place(ScenarioError::field(path, "bad"), text, "f.toml", overrides).to_string()
    }

    #[test]
    fn line_and_column_are_one_based() {
        let text = "a = 1\nbb = ?\n";
        assert_eq!(line_column(text, 0), (1, 1));
        assert_eq!(line_column(text, 6), (2, 1));
        assert_eq!(line_column(text, 11), (2, 6));
    }

    #[test]
    fn paths_split_into_keys_and_indices_in_either_spelling() {
        let want = vec![
            Step::Key("world".into()),
            Step::Key("moving".into()),
            Step::Index(1),
            Step::Key("points".into()),
            Step::Index(2),
        ];
        assert_eq!(steps("world.moving[1].points[2]"), want);
        assert_eq!(steps("world.moving.1.points.2"), want);
    }

    #[test]
    fn a_key_is_placed_at_its_value_and_an_element_at_its_own_position() {
        let text = "seed = 1\n[payload]\npickup = [17, 10, 14.5, 9]\n[[uav]]\nhome = [0, 0, 1]\n\
                    [[uav]]\nname = \"b\"\nhome = [0, 20, 1]\n[handover]\npoints = [[1, 2, 3], [4, 5, 6]]\n";
        assert_eq!(
            placed(text, "payload.pickup", &[]),
            "f.toml:3:10: payload.pickup: bad"
        );
        assert_eq!(
            placed(text, "uav[1].home", &[]),
            "f.toml:8:8: uav[1].home: bad"
        );
        assert_eq!(
            placed(text, "uav[1].name", &[]),
            "f.toml:7:8: uav[1].name: bad"
        );
        assert_eq!(
            placed(text, "handover.points[1]", &[]),
            "f.toml:10:22: handover.points[1]: bad"
        );
        // A table element without the key: its `[[uav]]` header, and the note.
        assert_eq!(
            placed(text, "uav[0].name", &[]),
            "f.toml:4:1: uav[0].name: bad (uav[0].name is not in the file: its default value)"
        );
    }

    #[test]
    fn a_key_that_came_from_set_or_a_global_section_says_so() {
        let text =
            "[vehicle]\nmass_kg = 2\n[[uav]]\nhome = [0, 0, 1]\n[uav.vehicle]\nmax_thrust_n = 5\n";
        assert_eq!(
            placed(text, "uav[0].vehicle.mass_kg", &[]),
            "f.toml:2:11: uav[0].vehicle.mass_kg: bad (uav[0] takes vehicle.mass_kg from [vehicle])"
        );
        assert_eq!(
            placed(text, "uav[0].vehicle.max_thrust_n", &[]),
            "f.toml:6:16: uav[0].vehicle.max_thrust_n: bad"
        );
        assert_eq!(
            placed(text, "uav[0].home", &[("uav.0.home", "[1, 2]")]),
            "f.toml: uav[0].home: bad (from --set uav.0.home=[1, 2])"
        );
        assert_eq!(
            placed(
                text,
                "uav[0].vehicle.max_thrust_n",
                &[("uav.0.vehicle.mass_kg", "5")]
            ),
            "f.toml:6:16: uav[0].vehicle.max_thrust_n: bad (with --set uav.0.vehicle.mass_kg=5)"
        );
        // An override elsewhere is not the cause of a whole-table error.
        assert_eq!(
            placed(text, "uav", &[("uav.0.home", "[1, 2, 3]")]),
            "f.toml:3:1: uav: bad"
        );
        assert_eq!(
            placed("", "sim.time_limit_s", &[]),
            "f.toml: sim.time_limit_s: bad (sim.time_limit_s is not in the file: its default value)"
        );
    }
}
