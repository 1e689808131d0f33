//! Where a rough pose is found when none is named: `rough.json` beside a
//! capture, or in the directory that holds the captures. One rule for the
//! CLI and the GUI.

use std::fmt;
use std::path::{Path, PathBuf};

/// The file name looked for.
pub const ROUGH_FILE_NAME: &str = "rough.json";

/// Where, relative to a capture directory, a rough pose was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RoughPlace {
    /// `DIR/rough.json`.
    CaptureDir,
    /// `DIR/../rough.json`.
    ParentDir,
}

impl RoughPlace {
    /// Words for the place: "beside the capture", "in the captures' parent directory".
    pub fn describe(self) -> &'static str {
        match self {
            RoughPlace::CaptureDir => "beside the capture",
            RoughPlace::ParentDir => "in the captures' parent directory",
        }
    }
}

impl fmt::Display for RoughPlace {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.describe())
    }
}

/// A rough pose file found by [`find_rough_pose`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RoughFound {
    pub path: PathBuf,
    pub place: RoughPlace,
}

/// The parent of a capture directory; `.` for a bare relative name, the
/// canonical parent for `.` or `..`.
fn parent_of(dir: &Path) -> Option<PathBuf> {
    match dir.parent() {
        Some(p) if p.as_os_str().is_empty() => Some(PathBuf::from(".")),
        Some(p) => Some(p.to_path_buf()),
        None => dir.canonicalize().ok()?.parent().map(Path::to_path_buf),
    }
}

/// The candidate files in the order they are tried: for each capture
/// directory in turn, `rough.json` in the directory itself, then in its
/// parent. Duplicates (captures sharing a parent) appear once.
pub fn rough_candidates(capture_dirs: &[&Path]) -> Vec<(PathBuf, RoughPlace)> {
    let mut out: Vec<(PathBuf, RoughPlace)> = Vec::new();
    for dir in capture_dirs {
        let beside = (dir.join(ROUGH_FILE_NAME), RoughPlace::CaptureDir);
        let above = parent_of(dir).map(|p| (p.join(ROUGH_FILE_NAME), RoughPlace::ParentDir));
        for candidate in std::iter::once(beside).chain(above) {
            if !out.iter().any(|(p, _)| *p == candidate.0) {
                out.push(candidate);
            }
        }
    }
    out
}

/// The rough pose file for these captures when none was named: for each
/// capture directory in order, `rough.json` in it, then in its parent; the
/// first that exists wins. `None` when there is none.
pub fn find_rough_pose(capture_dirs: &[&Path]) -> Option<RoughFound> {
    rough_candidates(capture_dirs)
        .into_iter()
        .find(|(path, _)| path.is_file())
        .map(|(path, place)| RoughFound { path, place })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn touch(path: &Path) {
        std::fs::write(path, br#"{"xyz": [0, 0, 0], "rpy": [0, 0, 0]}"#).unwrap();
    }

    /// root/{a,b} as capture directories.
    fn layout() -> (tempfile::TempDir, PathBuf, PathBuf) {
        let root = tempfile::tempdir().unwrap();
        let a = root.path().join("a");
        let b = root.path().join("b");
        std::fs::create_dir(&a).unwrap();
        std::fs::create_dir(&b).unwrap();
        (root, a, b)
    }

    #[test]
    fn none_when_nowhere() {
        let (_root, a, b) = layout();
        assert_eq!(find_rough_pose(&[&a, &b]), None);
        assert_eq!(find_rough_pose(&[]), None);
    }

    #[test]
    fn parent_directory_is_found() {
        let (root, a, b) = layout();
        touch(&root.path().join(ROUGH_FILE_NAME));
        let found = find_rough_pose(&[&a, &b]).unwrap();
        assert_eq!(found.path, root.path().join(ROUGH_FILE_NAME));
        assert_eq!(found.place, RoughPlace::ParentDir);
        assert_eq!(found.place.to_string(), "in the captures' parent directory");
    }

    #[test]
    fn beside_the_capture_wins_over_the_parent() {
        let (root, a, b) = layout();
        touch(&root.path().join(ROUGH_FILE_NAME));
        touch(&a.join(ROUGH_FILE_NAME));
        let found = find_rough_pose(&[&a, &b]).unwrap();
        assert_eq!(found.path, a.join(ROUGH_FILE_NAME));
        assert_eq!(found.place, RoughPlace::CaptureDir);
        assert_eq!(found.place.to_string(), "beside the capture");
    }

    #[test]
    fn earlier_capture_wins_even_through_its_parent() {
        // a's parent is tried before b itself.
        let (root, a, b) = layout();
        touch(&root.path().join(ROUGH_FILE_NAME));
        touch(&b.join(ROUGH_FILE_NAME));
        let found = find_rough_pose(&[&a, &b]).unwrap();
        assert_eq!(found.path, root.path().join(ROUGH_FILE_NAME));
        // A later capture's own file is found when the first has none anywhere.
        let elsewhere = tempfile::tempdir().unwrap();
        let found = find_rough_pose(&[elsewhere.path(), &b]).unwrap();
        assert_eq!(found.path, b.join(ROUGH_FILE_NAME));
        assert_eq!(found.place, RoughPlace::CaptureDir);
    }

    #[test]
    fn a_directory_named_rough_json_is_not_a_rough_pose() {
        let (_root, a, _b) = layout();
        std::fs::create_dir(a.join(ROUGH_FILE_NAME)).unwrap();
        assert_eq!(find_rough_pose(&[&a]), None);
    }

    #[test]
    fn candidates_are_listed_once_in_order() {
        let (root, a, b) = layout();
        let candidates = rough_candidates(&[&a, &b]);
        let paths: Vec<PathBuf> = candidates.into_iter().map(|(p, _)| p).collect();
        assert_eq!(
            paths,
            vec![
                a.join(ROUGH_FILE_NAME),
                root.path().join(ROUGH_FILE_NAME),
                b.join(ROUGH_FILE_NAME),
            ]
        );
        assert_eq!(
            parent_of(Path::new("placement_1")),
            Some(PathBuf::from("."))
        );
    }
}
