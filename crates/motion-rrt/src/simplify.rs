//! Path post-processing: greedy vertex reduction, random shortcutting and corner-cutting
//! smoothing, each step accepted only when the validator accepts the new segment, all of
//! it bounded in time, and the result re-validated segment by segment at the validator's
//! resolution before it is returned.
//!
//! Determinism: the output depends only on the input path, the validator and the RNG
//! stream, as long as [`SimplifyConfig::max_time`] does not fire (it is a safety bound;
//! the attempt counts end the work first on ordinary paths).

use crate::tree::dist2;
use crate::{Error, Result};
use rand::Rng;
use std::time::{Duration, Instant};
use tamp_core::MotionValidator;
use tamp_core::planning::uniform01;

/// Parameters of [`simplify`].
#[derive(Debug, Clone, PartialEq)]
pub struct SimplifyConfig {
    /// Wall-time bound of the whole post-processing.
    pub max_time: Duration,
    /// Remove vertices greedily (connect each kept vertex to the farthest visible one).
    pub greedy: bool,
    /// Random shortcut attempts between two points anywhere on the path.
    pub shortcut_attempts: usize,
    /// Stop shortcutting after this many consecutive failed attempts.
    pub max_failures: usize,
    /// Corner-cutting passes (each may double the vertex count).
    pub smoothing_passes: usize,
    /// Fraction of each adjacent segment a corner cut removes (0, 0.5].
    pub smoothing_cut: f64,
}

impl Default for SimplifyConfig {
    fn default() -> Self {
        Self {
            max_time: Duration::from_millis(10),
            greedy: true,
            shortcut_attempts: 64,
            max_failures: 16,
            smoothing_passes: 0,
            smoothing_cut: 0.25,
        }
    }
}

impl SimplifyConfig {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<()> {
        if !(self.smoothing_cut > 0.0 && self.smoothing_cut <= 0.5) {
            return Err(Error::BadConfig(format!(
                "smoothing_cut must lie in (0, 0.5], got {}",
                self.smoothing_cut
            )));
        }
        Ok(())
    }
}

/// What [`simplify`] did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SimplifyStats {
    /// Joint-space length of the input path.
    pub original_length: f64,
    /// Joint-space length of the output path.
    pub length: f64,
    /// Validator calls (motion checks), the final re-validation included.
    pub checks: u64,
    /// Wall time.
    pub time: Duration,
    /// Whether the time bound cut the work short.
    pub timed_out: bool,
}

/// Joint-space length of a polyline (sum of Euclidean segment lengths).
pub fn path_length(path: &[Vec<f64>]) -> f64 {
    path.windows(2).map(|w| dist2(&w[0], &w[1]).sqrt()).sum()
}

/// Whether every segment of `path` passes `validator.check_motion` (and a single-state
/// path is a valid state). Returns the number of checks made as well.
pub fn validate_path(path: &[Vec<f64>], validator: &dyn MotionValidator) -> (bool, u64) {
    if path.len() == 1 {
        return (validator.is_valid(&path[0]), 1);
    }
    let mut n = 0;
    for w in path.windows(2) {
        n += 1;
        if !validator.check_motion(&w[0], &w[1]).is_valid() {
            return (false, n);
        }
    }
    (!path.is_empty(), n)
}

fn lerp_into(a: &[f64], b: &[f64], t: f64, out: &mut [f64]) {
    for ((o, x), y) in out.iter_mut().zip(a).zip(b) {
        *o = x + t * (y - x);
    }
}

/// Shortens and smooths `path` (which must start and end where it should; its segments
/// should be valid) and returns the new path, re-validated, with statistics.
///
/// The end points never move. When the input itself fails re-validation the error says
/// so; when the processed path would fail (which a consistent validator never causes),
/// the input is returned unchanged.
pub fn simplify(
    path: &[Vec<f64>],
    validator: &dyn MotionValidator,
    config: &SimplifyConfig,
    rng: &mut dyn Rng,
) -> Result<(Vec<Vec<f64>>, SimplifyStats)> {
    config.validate()?;
    let t0 = Instant::now();
    let deadline = t0 + config.max_time;
    let dof = validator.dof();
    if path.is_empty()
        || path
            .iter()
            .any(|q| q.len() != dof || q.iter().any(|x| !x.is_finite()))
    {
        return Err(Error::BadInput(format!(
            "path must be non-empty with {dof} finite entries per state"
        )));
    }
    let mut stats = SimplifyStats {
        original_length: path_length(path),
        ..Default::default()
    };
    let mut p: Vec<Vec<f64>> = Vec::with_capacity(path.len());
    for q in path {
        if p.last().is_none_or(|l| l != q) {
            p.push(q.clone());
        }
    }
    let out_of_time = |stats: &mut SimplifyStats| {
        let late = Instant::now() >= deadline;
        stats.timed_out |= late;
        late
    };

    // 1. Greedy vertex reduction: from each kept vertex jump to the farthest one visible.
    if config.greedy && p.len() > 2 {
        let mut kept = vec![p[0].clone()];
        let mut i = 0;
        'outer: while i + 1 < p.len() {
            let mut j = p.len() - 1;
            while j > i + 1 {
                if out_of_time(&mut stats) {
                    kept.extend(p[i + 1..].iter().cloned());
                    break 'outer;
                }
                stats.checks += 1;
                if validator.check_motion(&p[i], &p[j]).is_valid() {
                    break;
                }
                j -= 1;
            }
            kept.push(p[j].clone());
            i = j;
        }
        p = kept;
    }

    // 2. Random shortcuts between points anywhere on the path (OMPL's partial shortcut).
    let mut a = vec![0.0; dof];
    let mut b = vec![0.0; dof];
    let mut failures = 0;
    for _ in 0..config.shortcut_attempts {
        if p.len() < 3 || failures >= config.max_failures || out_of_time(&mut stats) {
            break;
        }
        let nseg = p.len() - 1;
        let (mut s1, mut s2) = (
            (uniform01(rng) * nseg as f64) as usize,
            (uniform01(rng) * nseg as f64) as usize,
        );
        let (mut f1, mut f2) = (uniform01(rng), uniform01(rng));
        if s1 > s2 {
            std::mem::swap(&mut s1, &mut s2);
            std::mem::swap(&mut f1, &mut f2);
        }
        s1 = s1.min(nseg - 1);
        s2 = s2.min(nseg - 1);
        if s2 < s1 + 1 {
            failures += 1;
            continue;
        }
        lerp_into(&p[s1], &p[s1 + 1], f1, &mut a);
        lerp_into(&p[s2], &p[s2 + 1], f2, &mut b);
        let old =
            dist2(&a, &p[s1 + 1]).sqrt() + path_length(&p[s1 + 1..=s2]) + dist2(&p[s2], &b).sqrt();
        let new = dist2(&a, &b).sqrt();
        if new >= old * (1.0 - 1e-9) {
            failures += 1;
            continue;
        }
        stats.checks += 1;
        if !validator.check_motion(&a, &b).is_valid() {
            failures += 1;
            continue;
        }
        failures = 0;
        // p[..=s1], a, b, p[s2+1..]; drop a or b where it coincides with a vertex.
        let mut next = Vec::with_capacity(p.len());
        next.extend(p[..=s1].iter().cloned());
        if dist2(&a, &p[s1]) > 1e-24 {
            next.push(a.clone());
        }
        if dist2(&b, &p[s2 + 1]) > 1e-24 {
            next.push(b.clone());
        }
        next.extend(p[s2 + 1..].iter().cloned());
        p = next;
    }

    // 3. Corner cutting: replace vertex i by two points on its adjacent segments when the
    //    segment between them is valid (the rest of both segments was valid already).
    for _ in 0..config.smoothing_passes {
        if p.len() < 3 || out_of_time(&mut stats) {
            break;
        }
        let mut next = vec![p[0].clone()];
        for i in 1..p.len() - 1 {
            lerp_into(&p[i], &p[i - 1], config.smoothing_cut, &mut a);
            lerp_into(&p[i], &p[i + 1], config.smoothing_cut, &mut b);
            stats.checks += 1;
            if !out_of_time(&mut stats) && validator.check_motion(&a, &b).is_valid() {
                next.push(a.clone());
                next.push(b.clone());
            } else {
                next.push(p[i].clone());
            }
        }
        next.push(p[p.len() - 1].clone());
        p = next;
    }

    // 4. Re-validation of everything that is returned.
    let (ok, n) = validate_path(&p, validator);
    stats.checks += n;
    if !ok {
        let (input_ok, n) = validate_path(path, validator);
        stats.checks += n;
        if !input_ok {
            return Err(Error::BadInput("the input path fails validation".into()));
        }
        p = path.to_vec();
    }
    stats.length = path_length(&p);
    stats.time = t0.elapsed();
    Ok((p, stats))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use tamp_core::testing::DiscWorld;

    fn zigzag() -> Vec<Vec<f64>> {
        // A valid detour over the wall of DiscWorld::wall() with needless zigzags.
        vec![
            vec![-0.5, 0.0],
            vec![-0.4, 0.5],
            vec![-0.3, 0.2],
            vec![-0.2, 0.92],
            vec![0.0, 0.95],
            vec![0.2, 0.92],
            vec![0.3, 0.2],
            vec![0.5, 0.0],
        ]
    }

    #[test]
    fn simplification_shortens_keeps_ends_and_stays_valid() {
        let w = DiscWorld::wall();
        let path = zigzag();
        assert!(validate_path(&path, &w).0);
        let cfg = SimplifyConfig {
            smoothing_passes: 2,
            ..Default::default()
        };
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        let (p, s) = simplify(&path, &w, &cfg, &mut rng).expect("valid input");
        assert_eq!(p.first(), path.first());
        assert_eq!(p.last(), path.last());
        assert!(validate_path(&p, &w).0);
        assert!(s.length < 0.9 * s.original_length, "{s:?}");
        assert!((s.length - path_length(&p)).abs() < 1e-12);
    }

    #[test]
    fn simplification_is_deterministic_for_a_seed() {
        let w = DiscWorld::wall();
        let cfg = SimplifyConfig {
            greedy: false,
            smoothing_passes: 1,
            ..Default::default()
        };
        let run = |seed| {
            let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
            simplify(&zigzag(), &w, &cfg, &mut rng).expect("valid").0
        };
        let bits =
            |p: &Vec<Vec<f64>>| -> Vec<u64> { p.iter().flatten().map(|x| x.to_bits()).collect() };
        assert_eq!(bits(&run(9)), bits(&run(9)));
    }

    #[test]
    fn an_invalid_input_path_is_an_error_and_bad_config_is_rejected() {
        let w = DiscWorld::wall();
        let mut rng = rand::rngs::StdRng::seed_from_u64(1);
        let through = vec![vec![-0.5, 0.0], vec![0.5, 0.0]];
        // Two points: nothing to simplify, but the re-validation must fail.
        assert!(simplify(&through, &w, &SimplifyConfig::default(), &mut rng).is_err());
        assert!(simplify(&[], &w, &SimplifyConfig::default(), &mut rng).is_err());
        let bad = SimplifyConfig {
            smoothing_cut: 0.9,
            ..Default::default()
        };
        assert!(simplify(&zigzag(), &w, &bad, &mut rng).is_err());
    }

    #[test]
    fn the_time_bound_is_honoured() {
        let w = DiscWorld::wall();
        let cfg = SimplifyConfig {
            max_time: Duration::ZERO,
            ..Default::default()
        };
        let mut rng = rand::rngs::StdRng::seed_from_u64(1);
        let (p, s) = simplify(&zigzag(), &w, &cfg, &mut rng).expect("valid");
        assert!(s.timed_out);
        assert!(validate_path(&p, &w).0);
    }
}
