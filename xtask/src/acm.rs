//! `cargo xtask acm <URDF>`: the allowed-collision list of a robot by sampling, in the
//! sidecar format kin-urdf reads (`allowed_collisions.toml`: `robot = "..."`, then
//! `[[pair]]` tables with `a`, `b`, `reason`).
//!
//! Every pair of distinct links that carry collision primitives is classified, in this
//! order (after MoveIt's setup assistant):
//! - `adjacent`: joined by one joint (links without primitives skipped, so `link7` and
//!   `hand` are adjacent through the frame-only `link8`);
//! - `default`: in collision at the home configuration (`extras.toml`'s `[home]`, zero
//!   where not given);
//! - `always`: in collision in every sampled configuration;
//! - `never`: in collision in no sampled configuration.
//!
//! The rest are checked. Configurations are drawn uniformly within the joint limits
//! from a PCG64 stream seeded with `--seed`, so the output is a function of the URDF,
//! `--samples` and `--seed` only. The geometry is geom-gjk's exact model (parry).

use anyhow::{Context, Result, bail};
use geom_gjk::RobotCollider;
use indicatif::{ProgressBar, ProgressStyle};
use kin_urdf::RobotModel;
use rand::SeedableRng;
use rand_pcg::Pcg64;
use rayon::prelude::*;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::Arc;
use tamp_core::planning::BoxSampler;
use tamp_core::{Kinematics, StateSampler};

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

/// Why a pair is allowed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Reason {
    /// Joined by a joint.
    Adjacent,
    /// In collision at home.
    Default,
    /// In collision in every sample.
    Always,
    /// In collision in no sample.
    Never,
}

impl Reason {
    fn as_str(self) -> &'static str {
        match self {
            Reason::Adjacent => "adjacent",
            Reason::Default => "default",
            Reason::Always => "always",
            Reason::Never => "never",
        }
    }
}

/// The result of the sampling.
#[derive(Debug, Clone)]
pub struct AcmReport {
    /// The URDF's robot name.
    pub robot: String,
    /// Allowed pairs (link names, smaller first) with their reason.
    pub pairs: BTreeMap<(String, String), Reason>,
    /// Pairs left to check.
    pub checked: usize,
    /// Samples drawn.
    pub samples: usize,
    /// Seed.
    pub seed: u64,
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    let report = compute(&args)?;
    let text = render(&report, &args);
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
        None => print!("{text}"),
    }
    Ok(())
}

/// Samples the URDF's configurations and classifies every link pair.
pub fn compute(args: &Args) -> Result<AcmReport> {
    if args.samples == 0 {
        bail!("--samples must be at least 1");
    }
    let model = RobotModel::from_urdf_file(&args.urdf)
        .with_context(|| format!("loading `{}`", args.urdf.display()))?;
    let robot_name = model.name().to_owned();
    let dir = args.urdf.parent().map(PathBuf::from).unwrap_or_default();
    let extras_path = dir.join("extras.toml");
    let home = if extras_path.is_file() {
        kin_urdf::sidecar::read_extras(&extras_path)
            .with_context(|| format!("reading `{}`", extras_path.display()))?
            .home_for(&model)
    } else {
        model.joint_limits().iter().map(|l| l.clamp(0.0)).collect()
    };
    let geometry = model.geometry();
    let names: Vec<String> = model.link_names().to_vec();
    let has_shape: Vec<bool> = (0..names.len())
        .map(|l| geometry.shapes.iter().any(|s| s.link == l))
        .collect();
    // adjacency through links without primitives
    let mut adjacent = BTreeSet::new();
    for m in 0..names.len() {
        if !has_shape[m] {
            continue;
        }
        let mut p = model.parent_link(m);
        while let Some(k) = p {
            if has_shape[k] {
                adjacent.insert((m.min(k), m.max(k)));
                break;
            }
            p = model.parent_link(k);
        }
    }
    let limits = model.joint_limits().to_vec();
    let collider = Arc::new(RobotCollider::from_kinematics(model, &geometry)?);
    let mut hits = Vec::new();
    collider.colliding_link_pairs(&home, &mut hits)?;
    let at_home: BTreeSet<(usize, usize)> = hits.iter().copied().collect();

    // draw every configuration first (sequential, seeded), then count in parallel
    let sampler = BoxSampler::new(limits);
    let mut rng = Pcg64::seed_from_u64(args.seed);
    let dof = sampler.dof();
    let mut qs = vec![0.0; args.samples * dof];
    for q in qs.chunks_mut(dof) {
        sampler.sample(&mut rng, q);
    }
    let bar = ProgressBar::new(args.samples as u64);
    bar.set_style(
        ProgressStyle::with_template("acm {bar:40} {pos}/{len} samples ({eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let nl = names.len();
    let counts: Vec<u32> = qs
        .par_chunks(dof * 256)
        .map(|chunk| -> Result<Vec<u32>> {
            let mut c = vec![0u32; nl * nl];
            let mut pairs = Vec::new();
            for q in chunk.chunks(dof) {
                collider.colliding_link_pairs(q, &mut pairs)?;
                for &(a, b) in &pairs {
                    c[a * nl + b] += 1;
                }
            }
            bar.inc((chunk.len() / dof) as u64);
            Ok(c)
        })
        .try_reduce(
            || vec![0u32; nl * nl],
            |mut a, b| {
                for (x, y) in a.iter_mut().zip(b) {
                    *x += y;
                }
                Ok(a)
            },
        )?;
    bar.finish_and_clear();

    let mut pairs = BTreeMap::new();
    let mut checked = 0;
    for a in 0..nl {
        for b in (a + 1)..nl {
            if !has_shape[a] || !has_shape[b] {
                continue;
            }
            let n = counts[a * nl + b] as usize;
            let reason = if adjacent.contains(&(a, b)) {
                Some(Reason::Adjacent)
            } else if at_home.contains(&(a, b)) {
                Some(Reason::Default)
            } else if n == args.samples {
                Some(Reason::Always)
            } else if n == 0 {
                Some(Reason::Never)
            } else {
                None
            };
            match reason {
                Some(r) => {
                    let (x, y) = if names[a] <= names[b] {
                        (names[a].clone(), names[b].clone())
                    } else {
                        (names[b].clone(), names[a].clone())
                    };
                    pairs.insert((x, y), r);
                }
                None => checked += 1,
            }
        }
    }
    Ok(AcmReport {
        robot: robot_name,
        pairs,
        checked,
        samples: args.samples,
        seed: args.seed,
    })
}

/// The sidecar file's text.
pub fn render(r: &AcmReport, args: &Args) -> String {
    let file = args
        .urdf
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Pairs of links never to check for collision. Written by `cargo xtask acm {file} \
         --samples {} --seed {}`",
        r.samples, r.seed
    );
    let _ = writeln!(
        s,
        "# (geom-gjk exact geometry; {} seeded configurations uniform in the joint limits).",
        r.samples
    );
    let _ = writeln!(
        s,
        "# reason: adjacent (one joint apart, links without primitives skipped) | default (in"
    );
    let _ = writeln!(
        s,
        "# collision at home) | always (in every sample) | never (in no sample). {} pairs are checked.",
        r.checked
    );
    let _ = writeln!(s, "robot = \"{}\"", r.robot);
    for ((a, b), reason) in &r.pairs {
        let _ = write!(
            s,
            "\n[[pair]]\na = \"{a}\"\nb = \"{b}\"\nreason = \"{}\"\n",
            reason.as_str()
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(samples: usize, seed: u64) -> Args {
        Args {
            urdf: crate::repo_root().join("assets/robots/panda/panda.urdf"),
            samples,
            seed,
            out: None,
        }
    }

    #[test]
    fn acm_is_deterministic_and_classifies_the_panda() {
        let a = args(400, 7);
        let r1 = compute(&a).expect("acm");
        let r2 = compute(&a).expect("acm");
        assert_eq!(render(&r1, &a), render(&r2, &a));
        assert_eq!(r1.robot, "panda");
        let reason = |x: &str, y: &str| r1.pairs.get(&(x.to_owned(), y.to_owned())).copied();
        assert_eq!(reason("panda_link0", "panda_link1"), Some(Reason::Adjacent));
        // adjacent through the frame-only panda_link8
        assert_eq!(reason("panda_hand", "panda_link7"), Some(Reason::Adjacent));
        // the hand can reach the upper arm: some pair is left to check
        assert!(r1.checked > 0);
        let text = render(&r1, &a);
        assert!(text.contains("robot = \"panda\"") && text.contains("[[pair]]"));
        assert!(compute(&args(0, 0)).is_err());
    }
}
