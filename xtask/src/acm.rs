//! `cargo xtask acm <URDF>`: the allowed-collision list of a robot by sampling, in the
//! sidecar format kin-urdf reads (`testbed::acm` computes it).

use crate::progress::Bar;
use anyhow::{Context, Result};
use std::collections::BTreeMap;
use std::path::PathBuf;
use testbed::acm;

/// Arguments of `cargo xtask acm`.
#[derive(clap::Args)]
pub struct Args {
    /// The URDF file.
    pub urdf: PathBuf,
    /// Number of sampled configurations.
    #[arg(long, default_value_t = 50_000)]
    pub samples: usize,
    /// Seed of the sampler.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Where to write the list (stdout when not given).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    let report = acm::compute(
        &args.urdf,
        args.samples,
        args.seed,
        &Bar::new("{prefix} {bar:40} {pos}/{len} ({eta})"),
    )?;
    if !report.load.is_empty() {
        eprintln!("{}: the URDF loader's notes:", report.robot);
        eprint!("{}", report.load);
    }
    let text = acm::render(&report, &args.urdf);
    match &args.out {
        Some(p) => {
            std::fs::write(p, &text).with_context(|| format!("writing `{}`", p.display()))?;
            let mut counts = BTreeMap::new();
            for r in report.pairs.values() {
                *counts.entry(r.as_str()).or_insert(0usize) += 1;
            }
            eprintln!(
                "{}: {} allowed pairs {:?}, {} checked; written to {}",
                report.robot,
                report.pairs.len(),
                counts,
                report.checked,
                p.display()
            );
        }
        None => out!("{text}"),
    }
    Ok(())
}
