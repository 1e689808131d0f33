//! `dual-lidar-calib export`: a result file in the format a robot stack
//! takes (URDF, xacro, static TF, Autoware YAML, PLY/PCD clouds, HTML
//! report), written atomically.

use std::path::PathBuf;

use anyhow::Context;
use dual_lidar_calib::export::{write_export_from_file, ExportFormat, Frames};

/// Arguments of `export`.
#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// The result file `solve` (or the GUI) wrote.
    pub result: PathBuf,
    /// Output format.
    #[arg(long, value_enum)]
    pub format: Format,
    /// Parent frame: the positioning lidar's TF frame.
    #[arg(long, default_value = "laser_positioning")]
    pub parent: String,
    /// Child frame: the acquisition lidar's TF frame.
    #[arg(long, default_value = "laser_acquisition")]
    pub child: String,
    /// File to write (written atomically; its directory must exist).
    #[arg(long)]
    pub out: PathBuf,
}

/// The formats on the command line (the core's `ExportFormat`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    Urdf,
    Xacro,
    #[value(name = "tf2-ros2")]
    Tf2Ros2,
    #[value(name = "tf-ros1")]
    TfRos1,
    #[value(name = "autoware-yaml")]
    AutowareYaml,
    Ply,
    Pcd,
    Report,
}

impl Format {
    fn core(self) -> ExportFormat {
        match self {
            Format::Urdf => ExportFormat::Urdf,
            Format::Xacro => ExportFormat::Xacro,
            Format::Tf2Ros2 => ExportFormat::Tf2Ros2,
            Format::TfRos1 => ExportFormat::TfRos1,
            Format::AutowareYaml => ExportFormat::AutowareYaml,
            Format::Ply => ExportFormat::Ply,
            Format::Pcd => ExportFormat::Pcd,
            Format::Report => ExportFormat::Report,
        }
    }
}

pub fn run(args: ExportArgs) -> anyhow::Result<()> {
    let format = args.format.core();
    let frames = Frames::new(args.parent.clone(), args.child.clone())?;
    let missing = write_export_from_file(&args.result, format, &frames, &args.out)
        .with_context(|| format!("export as {format}"))?;
    for line in &missing {
        println!("captures not found: pictures left out: {line}");
    }
    println!("wrote {} ({format})", args.out.display());
    let order = if format == ExportFormat::TfRos1 {
        "x y z YAW PITCH ROLL (ROS 1's order)"
    } else {
        "xyz (m), roll pitch yaw (rad, REP-103 fixed axes)"
    };
    println!(
        "convention: {} -> {} = positioning_from_acquisition (maps {} points into {}); {order}",
        frames.parent, frames.child, frames.child, frames.parent
    );
    Ok(())
}
