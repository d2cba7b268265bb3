//! Conformance checks of the validator, constraint and controller traits: what every
//! implementation must do, whatever it computes inside. Each returns a report or an
//! error naming the first broken property, so an implementation's tests call one
//! function per trait.

use crate::planning::{Constraint, MotionCheck, MotionValidator, StateValidator};
use crate::{Controller, Measurement, Reference};
use nalgebra::{DMatrix, Vector3};

/// What [`check_validator`] saw.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ValidatorReport {
    /// States checked.
    pub states: usize,
    /// Of which valid.
    pub valid: usize,
    /// Segments checked.
    pub segments: usize,
    /// Of which valid.
    pub valid_segments: usize,
}

/// Checks a [`MotionValidator`] on the states `states` (each of its `dof`) and the
/// segments between consecutive ones:
/// - `is_valid` answers the same twice (no hidden state);
/// - a segment from a state to itself is valid exactly when the state is;
/// - a valid segment has valid end points, and every state at `fine` steps along it
///   (`fine` >= 2 interpolation points) is valid in `exact` (the model its segments
///   are certified against: for a padded checker the unpadded one; `None`: `v`
///   itself): the validator may be stricter between its checked states, never looser;
/// - an invalid segment's `last_valid` lies in `[0, 1)`, is 0 when the start is
///   invalid, and the state there is valid when it is above 0;
/// - the answer does not depend on how many times it is asked;
/// - a state or segment of the wrong length is invalid, not a panic.
pub fn check_validator(
    v: &dyn MotionValidator,
    exact: Option<&dyn StateValidator>,
    states: &[Vec<f64>],
    fine: usize,
) -> Result<ValidatorReport, String> {
    let n = v.dof();
    let exact: &dyn StateValidator = match exact {
        Some(e) => e,
        None => v,
    };
    let mut r = ValidatorReport::default();
    let lerp = |a: &[f64], b: &[f64], t: f64| -> Vec<f64> {
        a.iter().zip(b).map(|(x, y)| x + t * (y - x)).collect()
    };
    for (i, q) in states.iter().enumerate() {
        if q.len() != n {
            return Err(format!(
                "state {i} has {} values, the validator {n}",
                q.len()
            ));
        }
        let ok = v.is_valid(q);
        if v.is_valid(q) != ok {
            return Err(format!(
                "state {i}: is_valid answers differently when asked again"
            ));
        }
        r.states += 1;
        r.valid += usize::from(ok);
        if v.check_motion(q, q).is_valid() != ok {
            return Err(format!(
                "state {i}: the segment to itself is {} but the state is {}",
                if ok { "invalid" } else { "valid" },
                if ok { "valid" } else { "invalid" }
            ));
        }
    }
    for (i, w) in states.windows(2).enumerate() {
        let (a, b) = (&w[0], &w[1]);
        let check = v.check_motion(a, b);
        if v.check_motion(a, b) != check {
            return Err(format!(
                "segment {i}: check_motion answers differently when asked again"
            ));
        }
        r.segments += 1;
        match check {
            MotionCheck::Valid => {
                r.valid_segments += 1;
                if !v.is_valid(a) || !v.is_valid(b) {
                    return Err(format!("segment {i}: valid with an invalid end point"));
                }
                let m = fine.max(2);
                for k in 0..=m {
                    let t = k as f64 / m as f64;
                    if !exact.is_valid(&lerp(a, b, t)) {
                        return Err(format!(
                            "segment {i}: valid, but the state at t = {t:.4} is not"
                        ));
                    }
                }
            }
            MotionCheck::Invalid { last_valid } => {
                if !(0.0..1.0).contains(&last_valid) {
                    return Err(format!(
                        "segment {i}: last_valid {last_valid} not in [0, 1)"
                    ));
                }
                if !v.is_valid(a) && last_valid != 0.0 {
                    return Err(format!(
                        "segment {i}: starts invalid but claims {last_valid} of it valid"
                    ));
                }
                if last_valid > 0.0 && !v.is_valid(&lerp(a, b, last_valid)) {
                    return Err(format!(
                        "segment {i}: the state at last_valid = {last_valid} is invalid"
                    ));
                }
            }
        }
    }
    if let Some(q) = states.first() {
        let mut long = q.clone();
        long.push(0.0);
        if v.is_valid(&long) || v.is_valid(&q[..n.saturating_sub(1)]) {
            return Err("a state of the wrong length is called valid".into());
        }
        if v.check_motion(q, &long).is_valid() {
            return Err("a segment to a state of the wrong length is called valid".into());
        }
    }
    Ok(r)
}

/// The largest difference between a [`Constraint`]'s Jacobian at `q` and central finite
/// differences of its residual with step `h`; an error if the sizes are wrong or a
/// value is not finite.
pub fn check_constraint_jacobian(c: &dyn Constraint, q: &[f64], h: f64) -> Result<f64, String> {
    let (n, k) = (c.ambient_dim(), c.co_dim());
    if q.len() != n {
        return Err(format!(
            "q has {} values, the constraint's space {n}",
            q.len()
        ));
    }
    let mut jac = DMatrix::zeros(k, n);
    c.jacobian(q, &mut jac);
    if jac.nrows() != k || jac.ncols() != n {
        return Err(format!(
            "the Jacobian is {} x {}, the constraint's {k} x {n}",
            jac.nrows(),
            jac.ncols()
        ));
    }
    let (mut fp, mut fm) = (vec![0.0; k], vec![0.0; k]);
    let mut x = q.to_vec();
    let mut worst: f64 = 0.0;
    for col in 0..n {
        x[col] = q[col] + h;
        c.residual(&x, &mut fp);
        x[col] = q[col] - h;
        c.residual(&x, &mut fm);
        x[col] = q[col];
        for row in 0..k {
            let fd = (fp[row] - fm[row]) / (2.0 * h);
            let e = (fd - jac[(row, col)]).abs();
            if !e.is_finite() {
                return Err(format!("entry ({row}, {col}) is not finite"));
            }
            worst = worst.max(e);
        }
    }
    Ok(worst)
}

/// Checks a [`Controller`] of `q.len()` joints at rest at `q`, told to hold it: a
/// step writes finite torques, the same measurement gives the same torque after a
/// `reset` (no hidden state survives it), and a measurement of the wrong length is an
/// error, not a panic.
pub fn check_controller<C: Controller>(c: &mut C, q: &[f64], dt: f64) -> Result<(), String> {
    let dof = q.len();
    let zeros = vec![0.0; dof];
    let m = Measurement {
        t: 0.0,
        q,
        qd: &zeros,
        force: Vector3::zeros(),
    };
    let r = Reference {
        q,
        qd: &zeros,
        qdd: &zeros,
        force: None,
    };
    let mut tau = vec![f64::NAN; dof];
    c.reset(q, &zeros).map_err(|e| format!("reset: {e}"))?;
    c.step(dt, &m, &r, &mut tau)
        .map_err(|e| format!("step: {e}"))?;
    if let Some(i) = tau.iter().position(|t| !t.is_finite()) {
        return Err(format!("torque {i} is not finite: {}", tau[i]));
    }
    let first = tau.clone();
    c.reset(q, &zeros).map_err(|e| format!("reset: {e}"))?;
    c.step(dt, &m, &r, &mut tau)
        .map_err(|e| format!("step: {e}"))?;
    if tau != first {
        return Err(format!(
            "after a reset the same measurement gives {tau:?}, first {first:?}"
        ));
    }
    let short = Measurement {
        q: &q[..dof.saturating_sub(1)],
        qd: &zeros[..dof.saturating_sub(1)],
        ..m
    };
    if c.step(dt, &short, &r, &mut tau).is_ok() {
        return Err("a measurement of the wrong length is accepted".into());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{DiscWorld, PlaneConstraint};

    #[test]
    fn the_disc_world_conforms() {
        let w = DiscWorld::wall();
        let states: Vec<Vec<f64>> = (0..40)
            .map(|i| {
                let t = f64::from(i) / 39.0;
                vec![-1.0 + 2.0 * t, (7.0 * t).sin() * 0.9]
            })
            .collect();
        let r = check_validator(&w, None, &states, 200).expect("conforms");
        assert_eq!(r.states, 40);
        assert!(r.valid > 0 && r.valid < r.states, "{r:?}");
        assert!(
            r.valid_segments > 0 && r.valid_segments < r.segments,
            "{r:?}"
        );
    }

    /// A validator that calls every segment valid, whatever lies between its ends.
    struct Careless(DiscWorld);
    impl StateValidator for Careless {
        fn dof(&self) -> usize {
            self.0.dof()
        }
        fn is_valid(&self, q: &[f64]) -> bool {
            self.0.is_valid(q)
        }
    }
    impl MotionValidator for Careless {
        fn check_motion(&self, a: &[f64], b: &[f64]) -> MotionCheck {
            if self.is_valid(a) && self.is_valid(b) {
                MotionCheck::Valid
            } else {
                MotionCheck::Invalid { last_valid: 0.0 }
            }
        }
    }

    #[test]
    fn a_validator_that_skips_the_middle_of_a_segment_is_caught() {
        let w = Careless(DiscWorld::wall());
        // the two ends on either side of the wall
        let states = vec![vec![-0.9, 0.0], vec![0.9, 0.0]];
        let e = check_validator(&w, None, &states, 100).expect_err("careless");
        assert!(e.contains("segment 0"), "{e}");
    }

    #[test]
    fn the_plane_constraint_has_its_jacobian() {
        let c = PlaneConstraint {
            normal: vec![0.6, 0.8, 0.0],
            offset: 0.1,
            tolerance: 1e-6,
        };
        let e = check_constraint_jacobian(&c, &[0.2, -0.4, 0.7], 1e-6).expect("sizes");
        assert!(e < 1e-8, "{e}");
    }
}
