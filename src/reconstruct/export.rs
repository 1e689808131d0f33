//! The reconstructed cloud as files: PLY and PCD (ASCII), one point per
//! display voxel with its local thickness and a colour for it, written
//! atomically.

use std::fmt::Write as _;
use std::path::Path;

use super::CloudPoint;
use crate::io::write_atomic;
use crate::{Error, Result};

/// Thickness (m) at the red end of the colour scale; the blue end is 0.
pub const THICKNESS_SCALE_M: f64 = 0.025;

/// A colour for a local thickness: blue (thin) through green and yellow to
/// red (`THICKNESS_SCALE_M` or more); grey where there is no local plane.
pub fn thickness_colour(thickness_m: f32) -> [u8; 3] {
    if !thickness_m.is_finite() {
        return [150, 150, 150];
    }
    let s = (f64::from(thickness_m) / THICKNESS_SCALE_M).clamp(0.0, 1.0);
    // Piecewise: blue → cyan → green → yellow → red.
    let stops = [
        [40.0, 80.0, 230.0],
        [0.0, 200.0, 220.0],
        [40.0, 200.0, 60.0],
        [240.0, 220.0, 0.0],
        [230.0, 30.0, 30.0],
    ];
    let x = s * (stops.len() - 1) as f64;
    let k = (x.floor() as usize).min(stops.len() - 2);
    let f = x - k as f64;
    let c = |i: usize| (stops[k][i] + f * (stops[k + 1][i] - stops[k][i])).round() as u8;
    [c(0), c(1), c(2)]
}

/// The cloud's file format, by extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CloudFormat {
    Ply,
    Pcd,
}

impl CloudFormat {
    /// `.ply` or `.pcd` (any case); anything else is refused in words.
    pub fn from_path(path: &Path) -> Result<CloudFormat> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("ply") => Ok(CloudFormat::Ply),
            Some("pcd") => Ok(CloudFormat::Pcd),
            _ => Err(Error::InvalidInput(format!(
                "{}: a cloud is written as .ply or .pcd",
                path.display()
            ))),
        }
    }
}

fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.5}")
    } else {
        "nan".into()
    }
}

/// ASCII PLY: x y z (m, world), thickness (m, nan without a local plane), red green blue.
pub fn ply(points: &[CloudPoint], comment: &str) -> String {
    let mut s = String::new();
    let _ = write!(
        s,
        "ply\nformat ascii 1.0\ncomment {}\nelement vertex {}\nproperty float x\nproperty float y\n\
         property float z\nproperty float thickness\nproperty uchar red\nproperty uchar green\n\
         property uchar blue\nend_header\n",
        comment.replace('\n', " "),
        points.len()
    );
    for p in points {
        let [r, g, b] = thickness_colour(p.thickness_m);
        let [x, y, z] = p.position_m;
        let _ = writeln!(
            s,
            "{} {} {} {} {r} {g} {b}",
            num(x),
            num(y),
            num(z),
            num(f64::from(p.thickness_m))
        );
    }
    s
}

/// ASCII PCD 0.7: x y z thickness rgb (packed as PCL does).
pub fn pcd(points: &[CloudPoint], comment: &str) -> String {
    let mut s = String::new();
    let _ = write!(
        s,
        "# .PCD v0.7 - {}\nVERSION 0.7\nFIELDS x y z thickness rgb\nSIZE 4 4 4 4 4\nTYPE F F F F U\n\
         COUNT 1 1 1 1 1\nWIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA ascii\n",
        comment.replace('\n', " "),
        n = points.len()
    );
    for p in points {
        let [r, g, b] = thickness_colour(p.thickness_m);
        let rgb = (u32::from(r) << 16) | (u32::from(g) << 8) | u32::from(b);
        let [x, y, z] = p.position_m;
        let _ = writeln!(
            s,
            "{} {} {} {} {rgb}",
            num(x),
            num(y),
            num(z),
            num(f64::from(p.thickness_m))
        );
    }
    s
}

/// Writes the cloud as PLY or PCD (by `path`'s extension), atomically.
pub fn write_cloud(path: &Path, points: &[CloudPoint], comment: &str) -> Result<()> {
    let text = match CloudFormat::from_path(path)? {
        CloudFormat::Ply => ply(points, comment),
        CloudFormat::Pcd => pcd(points, comment),
    };
    write_atomic(path, text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points() -> Vec<CloudPoint> {
        vec![
            CloudPoint {
                position_m: [1.0, 2.0, 0.5],
                thickness_m: 0.004,
                n: 12,
            },
            CloudPoint {
                position_m: [-1.0, 0.25, 2.0],
                thickness_m: f32::NAN,
                n: 3,
            },
        ]
    }

    #[test]
    fn ply_and_pcd_carry_every_point_and_its_thickness() {
        let ply = ply(&points(), "drive");
        assert!(ply.contains("element vertex 2\n"));
        let body: Vec<&str> = ply.split("end_header\n").nth(1).unwrap().lines().collect();
        assert_eq!(body.len(), 2);
        let f: Vec<f64> = body[0].split(' ').map(|v| v.parse().unwrap()).collect();
        assert_eq!(&f[..4], &[1.0, 2.0, 0.5, 0.004]);
        assert!(body[1].contains("nan 150 150 150"));
        let pcd = pcd(&points(), "drive");
        assert!(pcd.contains("POINTS 2\n") && pcd.contains("FIELDS x y z thickness rgb"));
        assert_eq!(pcd.split("DATA ascii\n").nth(1).unwrap().lines().count(), 2);
    }

    #[test]
    fn colours_run_blue_to_red_and_other_extensions_are_refused() {
        assert_eq!(thickness_colour(0.0), [40, 80, 230]);
        assert_eq!(thickness_colour(1.0), [230, 30, 30]);
        assert!(CloudFormat::from_path(Path::new("a.PLY")).is_ok());
        let e = CloudFormat::from_path(Path::new("a.xyz")).unwrap_err();
        assert!(e.to_string().contains(".ply or .pcd"), "{e}");
    }
}
