//! The assignment file (`assignment.json`): the five face windows of one
//! capture, each a bearing window `[min, max]` (rad) in its own lidar's frame.
//!
//! ```json
//! {
//!   "H_A": [0.10, 0.60],
//!   "H_B": [-0.60, -0.10],
//!   "L_A": [0.20, 0.70],
//!   "L_B": [-0.70, -0.20],
//!   "L_C": [-0.15, 0.15]
//! }
//! ```

use std::fmt;
use std::path::Path;

use serde::de::{Deserialize, Deserializer, MapAccess, Visitor};

use crate::assign::{Assignment, BearingWindow, Role};
use crate::{Error, Result};

/// The object's entries in file order, so that a repeated key is seen.
struct Entries(Vec<(String, serde_json::Value)>);

impl<'de> Deserialize<'de> for Entries {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> std::result::Result<Self, D::Error> {
        struct EntriesVisitor;
        impl<'de> Visitor<'de> for EntriesVisitor {
            type Value = Entries;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("an object mapping H_A, H_B, L_A, L_B, L_C to [min, max] windows")
            }
            fn visit_map<A: MapAccess<'de>>(
                self,
                mut map: A,
            ) -> std::result::Result<Entries, A::Error> {
                let mut entries = Vec::new();
                while let Some(entry) = map.next_entry::<String, serde_json::Value>()? {
                    entries.push(entry);
                }
                Ok(Entries(entries))
            }
        }
        deserializer.deserialize_map(EntriesVisitor)
    }
}

/// Index of a role in `Role::ALL` (and in the file's canonical order).
fn slot(role: Role) -> usize {
    match role {
        Role::HA => 0,
        Role::HB => 1,
        Role::LA => 2,
        Role::LB => 3,
        Role::LC => 4,
    }
}

fn role_list() -> String {
    Role::ALL.map(Role::name).join(", ")
}

/// A window value as JSON, shortened for a one-line message.
fn short(value: &serde_json::Value) -> String {
    let text = value.to_string();
    match text.char_indices().nth(40) {
        Some((cut, _)) => format!("{}...", &text[..cut]),
        None => text,
    }
}

fn parse_window(
    role: Role,
    value: &serde_json::Value,
) -> std::result::Result<BearingWindow, String> {
    let numbers: Option<Vec<f64>> = value
        .as_array()
        .and_then(|items| items.iter().map(serde_json::Value::as_f64).collect());
    match numbers.as_deref() {
        Some(&[min, max]) => BearingWindow::new(min, max).map_err(|e| format!("{role}: {e}")),
        _ => Err(format!(
            "{role}: expected a bearing window [min, max] (two numbers, rad), got {}",
            short(value)
        )),
    }
}

/// Parses an assignment file's text and checks it; the error names the role.
pub fn parse_assignment(text: &str) -> std::result::Result<Assignment, String> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let Entries(entries) =
        serde_json::from_str(text).map_err(|e| format!("invalid assignment JSON: {e}"))?;
    let mut windows: [Option<BearingWindow>; 5] = [None; 5];
    for (key, value) in &entries {
        let Some(role) = Role::from_name(key) else {
            return Err(format!("unknown role \"{key}\" (expected {})", role_list()));
        };
        let slot = &mut windows[slot(role)];
        if slot.is_some() {
            return Err(format!("role {role} is given twice"));
        }
        *slot = Some(parse_window(role, value)?);
    }
    let missing: Vec<&str> = Role::ALL
        .into_iter()
        .filter(|&r| windows[slot(r)].is_none())
        .map(Role::name)
        .collect();
    let [Some(h_a), Some(h_b), Some(l_a), Some(l_b), Some(l_c)] = windows else {
        let noun = if missing.len() == 1 { "role" } else { "roles" };
        return Err(format!(
            "missing {noun} {} (an assignment needs all of {})",
            missing.join(", "),
            role_list()
        ));
    };
    let assignment = Assignment {
        h_a,
        h_b,
        l_a,
        l_b,
        l_c,
    };
    check(&assignment)?;
    Ok(assignment)
}

/// Window sanity and overlap check, with the windows in the message.
fn check(assignment: &Assignment) -> std::result::Result<(), String> {
    for role in Role::ALL {
        let w = assignment.window(role);
        BearingWindow::new(w.min_rad, w.max_rad).map_err(|e| format!("{role}: {e}"))?;
    }
    assignment
        .validate()
        .map_err(|e| format!("{e} (windows of the same lidar must not share bearings)"))
}

/// Reads and checks an assignment file; errors name the file.
pub fn read_assignment(path: &Path) -> Result<Assignment> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_assignment(&text).map_err(|message| Error::format(path, message))
}

/// The assignment as pretty JSON, one role per line.
pub fn assignment_to_json(assignment: &Assignment) -> String {
    let number = |v: f64| serde_json::to_string(&v).unwrap_or_else(|_| "null".into());
    let lines: Vec<String> = Role::ALL
        .into_iter()
        .map(|role| {
            let w = assignment.window(role);
            format!(
                "  \"{role}\": [{}, {}]",
                number(w.min_rad),
                number(w.max_rad)
            )
        })
        .collect();
    format!("{{\n{}\n}}\n", lines.join(",\n"))
}

/// Writes an assignment file atomically; refuses an assignment that would
/// not read back.
pub fn write_assignment(path: &Path, assignment: &Assignment) -> Result<()> {
    check(assignment).map_err(|e| Error::format(path, format!("refusing to write: {e}")))?;
    crate::io::write_atomic(path, assignment_to_json(assignment).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"{
        "H_A": [0.10, 0.60], "H_B": [-0.60, -0.10],
        "L_A": [0.20, 0.70], "L_B": [-0.70, -0.20], "L_C": [-0.15, 0.15]}"#;

    fn err(text: &str) -> String {
        parse_assignment(text).unwrap_err()
    }

    #[test]
    fn parses_and_round_trips() {
        let a = parse_assignment(GOOD).unwrap();
        assert_eq!(a.h_a, BearingWindow::new(0.10, 0.60).unwrap());
        assert_eq!(a.l_c.min_rad, -0.15);
        let text = assignment_to_json(&a);
        assert!(text.contains("\n  \"L_B\": [-0.7, -0.2],\n"), "{text}");
        assert_eq!(parse_assignment(&text).unwrap(), a);
        assert_eq!(parse_assignment(&format!("\u{feff}{text}")).unwrap(), a);
        // Integers are numbers too.
        let ints = GOOD.replace("[0.10, 0.60]", "[0, 1]");
        assert_eq!(parse_assignment(&ints).unwrap().h_a.max_rad, 1.0);
    }

    #[test]
    fn unknown_duplicate_and_missing_roles_are_named() {
        let text = GOOD.replace("\"L_C\"", "\"H_C\"");
        assert_eq!(
            err(&text),
            "unknown role \"H_C\" (expected H_A, H_B, L_A, L_B, L_C)"
        );
        let text = GOOD.replace("\"L_C\"", "\"H_A\"");
        assert_eq!(err(&text), "role H_A is given twice");
        assert_eq!(
            err(r#"{"H_A": [0, 1], "H_B": [-1, -0.5], "L_A": [0, 1]}"#),
            "missing roles L_B, L_C (an assignment needs all of H_A, H_B, L_A, L_B, L_C)"
        );
        assert!(err("{}").starts_with("missing roles H_A, H_B, L_A, L_B, L_C"));
    }

    #[test]
    fn bad_windows_are_named() {
        let text = GOOD.replace("[0.10, 0.60]", "[0.6, 0.1]");
        let e = err(&text);
        assert!(
            e.starts_with("H_A: bearing window [0.6, 0.1] is empty"),
            "{e}"
        );
        let text = GOOD.replace("[0.10, 0.60]", "[0.6, 0.6]");
        assert!(err(&text).starts_with("H_A: bearing window"));
        let text = GOOD.replace("[-0.15, 0.15]", "[-0.15]");
        assert_eq!(
            err(&text),
            "L_C: expected a bearing window [min, max] (two numbers, rad), got [-0.15]"
        );
        let text = GOOD.replace("[-0.15, 0.15]", "\"left\"");
        assert!(err(&text).contains("got \"left\""));
    }

    #[test]
    fn overlapping_windows_are_refused() {
        let text = GOOD.replace("[-0.60, -0.10]", "[-0.60, 0.20]");
        assert_eq!(
            err(&text),
            "windows H_A and H_B overlap (windows of the same lidar must not share bearings)"
        );
        let text = GOOD.replace("[-0.15, 0.15]", "[-0.15, 0.25]");
        assert!(err(&text).starts_with("windows L_A and L_C overlap"));
        // Windows of different lidars may share bearings (H_A and L_A do here).
        assert!(parse_assignment(GOOD).is_ok());
    }

    #[test]
    fn syntax_errors_are_reported() {
        assert!(err("{\"H_A\": [0, 1]").starts_with("invalid assignment JSON: EOF"));
        assert!(err("[1, 2]").starts_with("invalid assignment JSON: invalid type"));
    }

    #[test]
    fn files_are_named_and_writes_are_atomic() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("assignment.json");
        let e = read_assignment(&path).unwrap_err().to_string();
        assert!(e.starts_with(&path.display().to_string()), "{e}");
        let a = parse_assignment(GOOD).unwrap();
        write_assignment(&path, &a).unwrap();
        assert_eq!(read_assignment(&path).unwrap(), a);
        let mut bad = a;
        bad.h_b = bad.h_a;
        let e = write_assignment(&path, &bad).unwrap_err().to_string();
        assert!(
            e.contains("refusing to write: windows H_A and H_B overlap"),
            "{e}"
        );
        assert_eq!(read_assignment(&path).unwrap(), a, "old file kept");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        std::fs::write(&path, GOOD.replace("\"L_C\"", "\"X\"")).unwrap();
        let e = read_assignment(&path).unwrap_err().to_string();
        assert_eq!(
            e,
            format!(
                "{}: unknown role \"X\" (expected H_A, H_B, L_A, L_B, L_C)",
                path.display()
            )
        );
    }
}
