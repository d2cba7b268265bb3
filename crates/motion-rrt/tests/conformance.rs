//! tamp-core's planner conformance suite, run by every planner of this crate.

use motion_rrt::{RrtConnect, RrtConnectConfig, SimplifyConfig};
use tamp_core::JointLimits;
use tamp_core::planning::BoxSampler;
use tamp_core::testing::{PlannerCase, PlannerSuite};

fn limits(n: usize) -> Vec<JointLimits> {
    vec![JointLimits::new(-1.0, 1.0); n]
}

#[test]
fn rrt_connect_passes_the_conformance_suite() {
    let case = PlannerCase::disc_wall();
    let cfg = RrtConnectConfig {
        range: 0.3,
        ..Default::default()
    };
    let mut p = RrtConnect::new(BoxSampler::new(limits(2)), cfg).expect("valid config");
    let r = PlannerSuite::default()
        .run(&mut p, &case)
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(r.first.stats.iterations > 0);
}

#[test]
fn rrt_connect_with_simplification_passes_the_conformance_suite() {
    let case = PlannerCase::disc_wall();
    let cfg = RrtConnectConfig {
        range: 0.3,
        simplify: Some(SimplifyConfig {
            smoothing_passes: 2,
            ..Default::default()
        }),
        ..Default::default()
    };
    let mut p = RrtConnect::new(BoxSampler::new(limits(2)), cfg).expect("valid config");
    PlannerSuite::default()
        .run(&mut p, &case)
        .unwrap_or_else(|e| panic!("{e}"));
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
