//! The allowed-collision list of a robot by sampling, in the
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
//! from a PCG64 stream seeded with the seed, so the output is a function of the URDF,
//! the sample count and the seed only. The geometry is geom-gjk's exact model (parry).

use anyhow::{Context, Result, bail};
use geom_gjk::RobotCollider;
use kin_urdf::RobotModel;
use rand::SeedableRng;
use rand_pcg::Pcg64;
use rayon::prelude::*;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use tamp_core::planning::BoxSampler;
use tamp_core::{Kinematics, StateSampler};

use crate::Progress;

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
    /// The reason's name in the sidecar file.
    pub fn as_str(self) -> &'static str {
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
    /// What the URDF loader approximated (meshes as convex hulls) or skipped: pairs
    /// of a link whose geometry was skipped were not checked.
    pub load: kin_urdf::LoadReport,
}

/// Samples the URDF's configurations and classifies every link pair.
pub fn compute(
    urdf: &Path,
    samples: usize,
    seed: u64,
    progress: &dyn Progress,
) -> Result<AcmReport> {
    if samples == 0 {
        bail!("samples must be at least 1");
    }
    let model = RobotModel::from_urdf_file(urdf)
        .with_context(|| format!("loading `{}`", urdf.display()))?;
    let robot_name = model.name().to_owned();
    let load = model.load_report().clone();
    let dir = urdf.parent().map(PathBuf::from).unwrap_or_default();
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
    let mut rng = Pcg64::seed_from_u64(seed);
    let dof = sampler.dof();
    let mut qs = vec![0.0; samples * dof];
    for q in qs.chunks_mut(dof) {
        sampler.sample(&mut rng, q);
    }
    progress.start("acm samples", samples as u64);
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
            progress.inc((chunk.len() / dof) as u64);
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
    progress.finish();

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
            } else if n == samples {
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
        samples,
        seed,
        load,
    })
}

/// The sidecar file's text.
pub fn render(r: &AcmReport, urdf: &Path) -> String {
    let file = urdf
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

    fn panda() -> PathBuf {
        crate::repo_root().join("assets/robots/panda/panda.urdf")
    }
    fn run(samples: usize, seed: u64) -> Result<AcmReport> {
        compute(&panda(), samples, seed, &crate::NoProgress)
    }

    #[test]
    fn acm_is_deterministic_and_classifies_the_panda() {
        let r1 = run(400, 7).expect("acm");
        let r2 = run(400, 7).expect("acm");
        assert_eq!(render(&r1, &panda()), render(&r2, &panda()));
        assert_eq!(r1.robot, "panda");
        let reason = |x: &str, y: &str| r1.pairs.get(&(x.to_owned(), y.to_owned())).copied();
        assert_eq!(reason("panda_link0", "panda_link1"), Some(Reason::Adjacent));
        // adjacent through the frame-only panda_link8
        assert_eq!(reason("panda_hand", "panda_link7"), Some(Reason::Adjacent));
        // the hand can reach the upper arm: some pair is left to check
        assert!(r1.checked > 0);
        let text = render(&r1, &panda());
        assert!(text.contains("robot = \"panda\"") && text.contains("[[pair]]"));
        assert!(run(0, 0).is_err());
    }
}
