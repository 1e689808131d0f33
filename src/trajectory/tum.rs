//! The TUM trajectory format (TUM RGB-D benchmark; what evo, ORB-SLAM,
//! Cartographer exports and many SLAM tools write): one pose per line,
//! `timestamp tx ty tz qx qy qz qw`, separated by spaces (or commas), `#`
//! starting a comment. The quaternion is normalised on reading; one far
//! from unit length is refused.

use std::path::Path;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

use super::Trajectory;
use crate::{Error, Result};

/// Parses the text; an error names the line and what is wrong (not the file).
pub fn parse_tum(text: &str) -> std::result::Result<Trajectory, String> {
    let mut stamps = Vec::new();
    let mut poses = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let fields: Vec<&str> = line
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|f| !f.is_empty())
            .collect();
        if fields.len() != 8 {
            return Err(format!(
                "line {}: {} fields, expected 8 (t x y z qx qy qz qw)",
                k + 1,
                fields.len()
            ));
        }
        let mut v = [0.0f64; 8];
        for (slot, field) in v.iter_mut().zip(&fields) {
            *slot = field
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("line {}: {field:?} is not a finite number", k + 1))?;
        }
        let q = Quaternion::new(v[7], v[4], v[5], v[6]);
        let norm = q.norm();
        if !(0.9..=1.1).contains(&norm) {
            return Err(format!(
                "line {}: quaternion (qx qy qz qw) has length {norm:.3}, not 1 (is the order qw first?)",
                k + 1
            ));
        }
        stamps.push(v[0]);
        poses.push(Isometry3::from_parts(
            Translation3::new(v[1], v[2], v[3]),
            UnitQuaternion::from_quaternion(q),
        ));
    }
    Trajectory::new(stamps, poses)
        .map_err(|e| format!("{e} (TUM poses are one per line, in time order)"))
}

/// Reads a TUM file; errors name the file.
pub fn read_tum(path: &Path) -> Result<Trajectory> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_tum(&text).map_err(|message| Error::format(path, message))
}

/// The trajectory as TUM text (shortest round-tripping numbers).
pub fn to_tum_string(trajectory: &Trajectory) -> String {
    let mut out = String::from("# timestamp tx ty tz qx qy qz qw (world_from_positioning)\n");
    for (t, pose) in trajectory.stamps_s().iter().zip(trajectory.poses()) {
        let p = pose.translation.vector;
        let q = pose.rotation.quaternion();
        out += &format!(
            "{t} {} {} {} {} {} {} {}\n",
            p.x, p.y, p.z, q.i, q.j, q.k, q.w
        );
    }
    out
}

/// Writes a TUM file atomically.
pub fn write_tum(path: &Path, trajectory: &Trajectory) -> Result<()> {
    crate::io::write_atomic(path, to_tum_string(trajectory).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn tum_round_trips_and_reads_what_slam_tools_write() {
        let poses: Vec<Isometry3<f64>> = (0..5)
            .map(|k| {
                Isometry3::new(
                    Vector3::new(0.1 * k as f64, -0.2, 0.05),
                    Vector3::new(0.01, -0.02, 0.3 * k as f64),
                )
            })
            .collect();
        let t = Trajectory::new((0..5).map(|k| 1.7e9 + 0.1 * k as f64).collect(), poses).unwrap();
        let back = parse_tum(&to_tum_string(&t)).unwrap();
        assert_eq!(back.len(), 5);
        for (a, b) in t.poses().iter().zip(back.poses()) {
            assert!((a.to_homogeneous() - b.to_homogeneous()).norm() < 1e-12);
        }
        assert_eq!(back.stamps_s(), t.stamps_s());
        // Comments, blank lines, commas, a slightly unnormalised quaternion.
        let text = "# t x y z qx qy qz qw\n\n0.0, 1, 2, 3, 0, 0, 0, 1.0001\n0.5 1 2 3 0 0 0.7071068 0.7071068 # turned\n";
        let t = parse_tum(text).unwrap();
        assert_eq!(t.len(), 2);
        assert!((t.poses()[1].rotation.angle() - std::f64::consts::FRAC_PI_2).abs() < 1e-6);
    }

    #[test]
    fn bad_lines_are_named() {
        for (text, expected) in [
            ("0 1 2 3 0 0 0\n", "line 1: 7 fields"),
            ("0 1 2 3 0 0 0 1\n1 1 2 x 0 0 0 1\n", "line 2: \"x\""),
            ("0 1 2 3 0 0 0 2\n", "length 2.000"),
            ("1 0 0 0 0 0 0 1\n0 0 0 0 0 0 0 1\n", "increase"),
            ("0 1 2 nan 0 0 0 1\n", "finite"),
            ("# nothing\n", "at least one"),
        ] {
            let e = parse_tum(text).unwrap_err();
            assert!(e.contains(expected), "{text:?}: {e}");
        }
    }
}
