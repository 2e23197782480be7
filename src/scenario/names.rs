//! Names in a scenario (its own, the UAVs', the obstacles'): printable characters only, so
//! that what the terminal and the log show is what the file says.

use super::checks::{Result, field};

/// Whether `c` may stand in a name: not a control character (an escape sequence would
/// rewrite the terminal and the log it is printed to) and not an invisible format character
/// (zero-width spaces and joiners, bidirectional overrides, the byte-order mark), which would
/// make two names that look the same differ.
fn printable(c: char) -> bool {
    !c.is_control()
        && !matches!(
            c,
            '\u{200B}'..='\u{200F}'
                | '\u{2028}'..='\u{202E}'
                | '\u{2060}'..='\u{206F}'
                | '\u{FEFF}'
                | '\u{FFF9}'..='\u{FFFB}'
        )
}

/// A name (scenario, UAV, obstacle) holds printable characters only; the error says which
/// character and where, with the name escaped so that the message itself prints safely.
pub(super) fn printable_name(path: &str, name: &str) -> Result<()> {
    match name.chars().enumerate().find(|&(_, c)| !printable(c)) {
        None => Ok(()),
        Some((k, c)) => field(
            path,
            format!(
                "character {} of {name:?} is U+{:04X}, {}: a name may hold printable characters only",
                k + 1,
                u32::from(c),
                if c.is_control() {
                    "a control character"
                } else {
                    "an invisible format character"
                }
            ),
        ),
    }
}

/// Default name `kind[i]` for an unnamed obstacle.
pub(super) fn name_or(name: &Option<String>, kind: &str, i: usize) -> String {
    name.clone().unwrap_or_else(|| format!("{kind}{}", i + 1))
}
