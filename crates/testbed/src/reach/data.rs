//! Sampled poses and the resumable label files.

use super::label::{Labeller, SamplingBall, sample_pose, sample_rng};
use super::options::{Spin, TrainOptions};
use crate::Progress;
use anyhow::{Context, Result};
use feasibility_svm::FeatureMap;
use nalgebra::{Quaternion, Translation3, UnitQuaternion};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use svm_train::Dataset;
use tamp_core::Pose;

/// The resumable label file
/// `<dir>/<robot>-<kind>-s<seed>[-p<passes>][-t<ik tries>][-spin].csv`: one-pass
/// labels keep the name they had before passes existed, fixed-spin labels with the
/// default 4 IK tries the name they had before `--spin` and `--ik-tries` were part
/// of it, so files of different label definitions never mix.
pub fn labels_file(dir: &Path, robot: &str, kind: &str, args: &TrainOptions) -> PathBuf {
    let passes = if args.label_passes > 1 {
        format!("-p{}", args.label_passes)
    } else {
        String::new()
    };
    let tries = if args.ik_tries() == args.spin.default_ik_tries() {
        String::new()
    } else {
        format!("-t{}", args.ik_tries())
    };
    let spin = match args.spin {
        Spin::Free => "-spin",
        Spin::Fixed => "",
    };
    dir.join(format!(
        "{robot}-{kind}-s{}{passes}{tries}{spin}.csv",
        args.seed
    ))
}

/// Training and test poses of a labelled stream: the first `samples` and everything
/// after the test poses (`--extra-samples`) train, the `test` poses after the first
/// `samples` test, so the test set stays the same when the training set grows.
pub fn split_poses(
    poses: &[LabelledPose],
    samples: usize,
    test: usize,
) -> (Vec<LabelledPose>, &[LabelledPose]) {
    let first = samples.min(poses.len());
    let test_end = samples.saturating_add(test).min(poses.len());
    let mut train = poses[..first].to_vec();
    train.extend_from_slice(&poses[test_end..]);
    (train, &poses[first..test_end])
}

/// A labelled pose as stored in the resumable file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LabelledPose {
    /// The tool pose (base frame).
    pub pose: Pose,
    /// Whether the labeller reached it.
    pub feasible: bool,
}

/// The first line of a label file.
pub const LABEL_HEADER: &str = "index,x,y,z,qw,qx,qy,qz,label";

/// The labels stored in `path` by sample index (none if the file does not exist);
/// fails on a malformed line, naming it.
pub fn read_labels(path: &Path) -> Result<BTreeMap<u64, LabelledPose>> {
    let mut out = BTreeMap::new();
    if !path.is_file() {
        return Ok(out);
    }
    let f = std::fs::File::open(path)?;
    for (k, line) in std::io::BufReader::new(f).lines().enumerate() {
        let line = line?;
        if k == 0 || line.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').collect();
        // A torn last line (interrupted write) is skipped, not an error.
        if cells.len() != 9 {
            continue;
        }
        let nums: Option<Vec<f64>> = cells[1..8].iter().map(|c| c.parse().ok()).collect();
        let (Ok(index), Some(n), Ok(label)) =
            (cells[0].parse::<u64>(), nums, cells[8].parse::<u8>())
        else {
            continue;
        };
        // Written from a unit quaternion with round-trip precision: keep it as is.
        let q = UnitQuaternion::new_unchecked(Quaternion::new(n[3], n[4], n[5], n[6]));
        out.insert(
            index,
            LabelledPose {
                pose: Pose::from_parts(Translation3::new(n[0], n[1], n[2]), q),
                feasible: label == 1,
            },
        );
    }
    Ok(out)
}

/// Labels samples `range` of stream `seed` (resuming from `path`) and returns them in
/// index order.
pub fn label_range(
    robot: &str,
    ball: &SamplingBall,
    labeller: &dyn Labeller,
    seed: u64,
    range: std::ops::Range<u64>,
    path: &Path,
    progress: &dyn Progress,
) -> Result<Vec<LabelledPose>> {
    let mut done = read_labels(path)?;
    let todo: Vec<u64> = range.clone().filter(|i| !done.contains_key(i)).collect();
    if !todo.is_empty() {
        let new_file = !path.is_file();
        let mut file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .with_context(|| format!("opening `{}`", path.display()))?;
        if new_file {
            writeln!(file, "{LABEL_HEADER}")?;
        }
        progress.start(&format!("labelling {robot}"), todo.len() as u64);
        for chunk in todo.chunks(512) {
            let labelled: Vec<(u64, LabelledPose)> = chunk
                .par_iter()
                .map(|&i| {
                    let mut rng = sample_rng(seed, i);
                    let pose = sample_pose(ball, &mut rng);
                    let feasible = labeller.label(&pose, &mut rng);
                    progress.inc(1);
                    (i, LabelledPose { pose, feasible })
                })
                .collect();
            let mut text = String::new();
            for (i, l) in &labelled {
                let t = l.pose.translation.vector;
                let q = l.pose.rotation;
                text.push_str(&format!(
                    "{i},{},{},{},{},{},{},{},{}\n",
                    t.x,
                    t.y,
                    t.z,
                    q.w,
                    q.i,
                    q.j,
                    q.k,
                    u8::from(l.feasible)
                ));
            }
            file.write_all(text.as_bytes())?;
            file.flush()?;
            done.extend(labelled);
        }
        progress.finish();
    }
    Ok(range.filter_map(|i| done.get(&i).copied()).collect())
}

/// The feature rows of `poses` under `map` with their labels.
pub fn to_dataset(map: &FeatureMap, poses: &[LabelledPose]) -> Result<Dataset> {
    Ok(Dataset::new(
        poses.iter().map(|p| map.features(&p.pose)).collect(),
        poses.iter().map(|p| p.feasible).collect(),
    )?)
}
