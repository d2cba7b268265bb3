//! tamp-core's validator conformance suite run by the three checkers (exact, clearance
//! bounds, batched bounds) on a six-joint chain among boxes, a ball and a hull.

mod common;

use geom_gjk::{ArmChecker, BatchChecker, CheckerOptions, ClearanceChecker, CollisionWorld};
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_pcg::Pcg64;
use tamp_core::testing::check_validator;
use tamp_core::{MotionValidator, Pose, Shape};

fn world() -> (CollisionWorld, geom_gjk::RobotId) {
    let mut w = CollisionWorld::new();
    for (i, (x, y, z)) in [(0.3, 0.0, 0.3), (-0.2, 0.25, 0.4), (0.0, -0.3, 0.6)]
        .into_iter()
        .enumerate()
    {
        w.add_static(
            &format!("box{i}"),
            &Shape::Box {
                half_extents: Vector3::new(0.06, 0.08, 0.05),
            },
            Pose::translation(x, y, z),
        )
        .expect("box");
    }
    w.add_movable(
        "ball",
        &Shape::Sphere { radius: 0.07 },
        Pose::translation(0.1, 0.3, 0.7),
    )
    .expect("ball");
    let id = w
        .add_robot("chain", common::chain6_robot(), Pose::identity(), &[0.0; 6])
        .expect("robot");
    (w, id)
}

/// Random states and, between consecutive ones, segments short enough that some are
/// free and some blocked.
fn states(seed: u64, n: usize) -> Vec<Vec<f64>> {
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut q = common::random_q(&mut rng, 6);
    (0..n)
        .map(|_| {
            let step = common::random_q(&mut rng, 6);
            for (a, d) in q.iter_mut().zip(&step) {
                *a = (*a + 0.3 * d).clamp(-3.0, 3.0);
            }
            q.clone()
        })
        .collect()
}

fn conforms(v: &dyn MotionValidator, exact: &ArmChecker, what: &str) {
    let r = check_validator(v, Some(exact), &states(7, 300), 400)
        .unwrap_or_else(|e| panic!("{what}: {e}"));
    assert!(r.valid > 10 && r.valid < r.states, "{what}: {r:?}");
    assert!(
        r.valid_segments > 5 && r.valid_segments < r.segments,
        "{what}: {r:?}"
    );
}

#[test]
fn every_checker_conforms_to_the_validator_suite() {
    let (w, id) = world();
    let exact = ArmChecker::new(&w, id, CheckerOptions::default()).expect("exact");
    // segments certified at the resolution: padded by half of it
    let res = CheckerOptions::default().resolution;
    let padded =
        ArmChecker::new(&w, id, CheckerOptions::default().with_padding(res / 2.0)).expect("padded");
    conforms(&padded, &exact, "ArmChecker (padded)");
    conforms(
        &ClearanceChecker::from_checker(&exact),
        &exact,
        "ClearanceChecker",
    );
    conforms(
        &BatchChecker::from_checker(&exact).expect("tree"),
        &exact,
        "BatchChecker",
    );
}
