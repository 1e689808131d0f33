//! `dual-lidar-calib solve`.

use std::path::PathBuf;

/// Arguments of `solve`.
#[derive(Debug, clap::Args)]
pub struct SolveArgs {
    /// Capture directories (positioning.json + acquisition.json [+ assignment.json]).
    #[arg(required = true)]
    pub captures: Vec<PathBuf>,
    /// Rough pose file ({"xyz": [..], "rpy": [..]} or {"matrix": [[..]]}).
    #[arg(long)]
    pub rough: PathBuf,
    /// Result file to write.
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(args: SolveArgs) -> anyhow::Result<()> {
    let _ = args;
    anyhow::bail!("solve is not implemented yet")
}
