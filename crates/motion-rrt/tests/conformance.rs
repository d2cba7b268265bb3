//! tamp-core's planner conformance suite, run by every planner of this crate.

use motion_rrt::{RrtConnect, RrtConnectConfig, SimplifyConfig};
use tamp_core::JointLimits;
use tamp_core::planning::BoxSampler;
use tamp_core::testing::{PlannerCase, PlannerReport, PlannerSuite};

fn limits(n: usize) -> Vec<JointLimits> {
    vec![JointLimits::new(-1.0, 1.0); n]
}

/// An RRT-Connect in the disc-wall square.
fn planner(cfg: RrtConnectConfig) -> RrtConnect {
    RrtConnect::new(BoxSampler::new(limits(2)), cfg).expect("valid config")
}

/// The conformance suite on the disc wall for an RRT-Connect with `cfg`.
fn disc_wall_suite(cfg: RrtConnectConfig) -> PlannerReport {
    PlannerSuite::default()
        .run(&mut planner(cfg), &PlannerCase::disc_wall())
        .unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn rrt_connect_passes_the_conformance_suite() {
    let r = disc_wall_suite(RrtConnectConfig {
        range: 0.3,
        ..Default::default()
    });
    assert!(r.first.stats.iterations > 0);
}

#[test]
fn rrt_connect_with_simplification_passes_the_conformance_suite() {
    disc_wall_suite(RrtConnectConfig {
        range: 0.3,
        simplify: Some(SimplifyConfig {
            smoothing_passes: 2,
            ..Default::default()
        }),
        ..Default::default()
    });
}

#[test]
fn projected_rrt_connect_passes_the_constrained_conformance_suite() {
    use motion_rrt::{ProjectedRrtConfig, ProjectedRrtConnect};
    let case = PlannerCase::disc_wall_on_plane();
    let c = case.constraint.clone().expect("a constrained case");
    let cfg = ProjectedRrtConfig {
        range: 0.3,
        delta: 0.03,
        projection_iters: 10,
    };
    let mut p = ProjectedRrtConnect::new(c, limits(3), cfg).expect("valid config");
    let r = PlannerSuite::default()
        .run(&mut p, &case)
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(r.first.path.len() > 3);
}

#[test]
fn balanced_dynamic_domain_rrt_connect_passes_the_conformance_suite() {
    use motion_rrt::DynamicDomain;
    let r = disc_wall_suite(RrtConnectConfig {
        range: 0.3,
        balance: true,
        // domains smaller than the square: blocked nodes near the wall stop drawing
        // far samples
        dynamic_domain: Some(DynamicDomain {
            radius: 0.5,
            alpha: 0.05,
            min_radius: 0.2,
        }),
        ..Default::default()
    });
    assert!(r.first.stats.iterations > 0);
}

#[test]
fn dynamic_domain_skips_samples_without_checking_them() {
    use motion_rrt::DynamicDomain;
    use tamp_core::{MotionPlanner, Termination};
    let case = PlannerCase::disc_wall();
    // an unsolvable problem runs every iteration: with dynamic domains some samples
    // are dropped before any check, so there are fewer checks than without
    let run = |dd: Option<DynamicDomain>| {
        let cfg = RrtConnectConfig {
            range: 0.3,
            dynamic_domain: dd,
            ..Default::default()
        };
        let mut p = planner(cfg);
        let mut rng = <rand_pcg::Pcg64 as rand::SeedableRng>::seed_from_u64(7);
        let e = p
            .solve(
                &case.unsolvable,
                case.validator.as_ref(),
                &Termination::iterations(400),
                &mut rng,
            )
            .expect_err("unsolvable");
        match e {
            tamp_core::PlanError::Timeout { stats } => (stats.iterations, stats.checks),
            other => panic!("expected a timeout, got {other:?}"),
        }
    };
    let (it0, checks0) = run(None);
    let (it1, checks1) = run(Some(DynamicDomain {
        radius: 0.3,
        alpha: 0.01,
        min_radius: 0.1,
    }));
    assert_eq!(it0, it1);
    assert!(
        checks1 < checks0,
        "dynamic domain: {checks1} checks, without: {checks0}"
    );
}

#[test]
fn bad_dynamic_domains_are_rejected() {
    use motion_rrt::DynamicDomain;
    for dd in [
        DynamicDomain {
            radius: 1.0,
            alpha: 0.1,
            min_radius: 2.0,
        },
        DynamicDomain {
            radius: f64::NAN,
            ..Default::default()
        },
        DynamicDomain {
            alpha: 1.0,
            ..Default::default()
        },
        DynamicDomain {
            min_radius: 0.0,
            ..Default::default()
        },
    ] {
        let cfg = RrtConnectConfig {
            dynamic_domain: Some(dd),
            ..Default::default()
        };
        assert!(
            RrtConnect::new(BoxSampler::new(limits(2)), cfg).is_err(),
            "{dd:?}"
        );
    }
}

#[test]
fn balancing_grows_the_smaller_tree() {
    use tamp_core::{MotionPlanner, Termination};
    // the goal of the unsolvable problem is inside a closed ring: its tree is trapped
    // in a small space, the start tree roams the square
    let case = PlannerCase::disc_wall();
    let sizes = |balance: bool| {
        let cfg = RrtConnectConfig {
            range: 0.3,
            balance,
            ..Default::default()
        };
        let mut p = planner(cfg);
        let mut rng = <rand_pcg::Pcg64 as rand::SeedableRng>::seed_from_u64(3);
        let r = p.solve(
            &case.unsolvable,
            case.validator.as_ref(),
            &Termination::iterations(600),
            &mut rng,
        );
        assert!(r.is_err());
        let (a, b) = p.tree_sizes();
        a.max(b) as f64 / a.min(b) as f64
    };
    let (unbalanced, balanced) = (sizes(false), sizes(true));
    assert!(balanced <= 2.5, "balanced trees: size ratio {balanced}");
    assert!(unbalanced > balanced, "{unbalanced} vs {balanced}");
}
