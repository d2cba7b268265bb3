//! What the planner does not know: the perceived obstacles stay within the perception
//! error's bounds, the true ones follow the true surface.

use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use tamp_planner::random_obstacles;
use testbed::exec::{self, Faults};

#[test]
fn perception_error_stays_within_its_bounds_and_the_truth_follows_the_surface() {
    let root = testbed::repo_root();
    let scene =
        tamp_planner::scene::Scene::from_file(root.join("assets/scenes/testbed.toml")).unwrap();
    let mut rng = Pcg64Mcg::seed_from_u64(5);
    let sampled = random_obstacles(&scene, &[("A", 2), ("B", 1)], &mut rng).unwrap();
    let faults = Faults {
        pose_xy: 0.005,
        pose_yaw: 3f64.to_radians(),
        table_dz: 0.01,
        ..Faults::default()
    };
    let truth = exec::on_true_surface(&sampled, &faults);
    let seen = exec::perceived(&sampled, &faults, &mut rng);
    let mut moved = 0.0;
    for ((s, t), p) in sampled.iter().zip(&truth).zip(&seen) {
        assert!((t.initial.translation.z - s.initial.translation.z - 0.01).abs() < 1e-12);
        let d = p.initial.translation.vector - s.initial.translation.vector;
        assert!(
            d.x.abs() <= 0.005 && d.y.abs() <= 0.005 && d.z == 0.0,
            "{d}"
        );
        let a = (p.initial.rotation * s.initial.rotation.inverse()).angle();
        assert!(a <= 3f64.to_radians() + 1e-12, "{a}");
        moved += d.norm();
    }
    assert!(moved > 0.0);
}
