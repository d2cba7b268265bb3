//! `cargo xtask kin`: inspect a robot model (owned by the kin-urdf work).

use anyhow::{Result, bail};
use std::path::PathBuf;

/// Arguments of `cargo xtask kin`.
#[derive(clap::Args)]
pub struct Args {
    /// The URDF file.
    pub urdf: PathBuf,
    /// The link whose frame is reported.
    #[arg(long)]
    pub frame: String,
    /// Joint positions, comma-separated.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub q: Vec<f64>,
    /// Joint velocities, comma-separated (zero when not given).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub qd: Vec<f64>,
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    let _ = args;
    bail!("`cargo xtask kin` is not written yet")
}
