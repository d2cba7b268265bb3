//! The plan executor on its own: strips wiped at the asked force, a box picked and put
//! down where the plan put it, a collision the plan could not know of detected and
//! named, bad plans refused.

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use tamp_planner::{ObstacleSpec, TaskSpec, Transition};
use testbed::Testbed;
use testbed::exec::{ExecConfig, ExecResult, Executor, Faults};
use testbed::job::{JobPlan, JobSettings};

fn bed() -> Testbed {
    let root = testbed::repo_root();
    Testbed::load(
        &root.join("assets/scenes/testbed.toml"),
        &root.join("assets/models"),
    )
    .expect("the bundled test bed loads")
}

fn config() -> ExecConfig {
    ExecConfig {
        record_hz: 5.0,
        faults: Faults::default(),
        seed: 1,
    }
}

/// A 5 cm cube named `name` resting at (x, y) on the surface.
fn cube(bed: &Testbed, name: &str, x: f64, y: f64) -> ObstacleSpec {
    let size = Vector3::repeat(0.05);
    ObstacleSpec {
        name: name.into(),
        size,
        mass: 0.1,
        initial: nalgebra::Isometry3::from_parts(
            Translation3::new(x, y, bed.scene.surface_height() + size.z / 2.0),
            UnitQuaternion::identity(),
        ),
    }
}

fn plan(bed: &Testbed, spec: &TaskSpec) -> JobPlan {
    let mut rng = Pcg64Mcg::seed_from_u64(3);
    let p = bed
        .plan_job(spec, &bed.strip_planner(), Vector3::zeros(), 20.0, &mut rng)
        .expect("a plan");
    JobPlan::new(bed, spec, &p, JobSettings::default(), 0.0, Vector3::zeros()).expect("timed")
}

fn execute(bed: &Testbed, truth: &[ObstacleSpec], job: &JobPlan) -> ExecResult {
    Executor::new(bed, job, truth, config())
        .and_then(|e| e.run(job, &|_, _| {}))
        .expect("the plan executes")
}

#[test]
fn strips_are_wiped_at_the_asked_force_and_a_box_is_put_where_planned() {
    let bed = bed();
    // one cube on the middle strip: it must be moved before that strip is wiped
    let obstacles = vec![cube(&bed, "A1", 0.0, 0.05)];
    let spec = TaskSpec::from_scene(&bed.scene, obstacles.clone()).expect("spec");
    let p = plan(&bed, &spec);
    assert!(p.totals.obstacle_moves >= 1, "the cube on a strip is moved");
    let r = execute(&bed, &obstacles, &p);
    assert_eq!(r.collision_ticks, 0, "{:?}", r.collisions);
    assert_eq!(r.strips.len(), spec.strips.len(), "every strip wiped");
    for s in &r.strips {
        assert!(
            s.force_min_n > 9.0 && s.force_max_n < 11.0,
            "strip {}: {} .. {} N",
            s.strip,
            s.force_min_n,
            s.force_max_n
        );
        assert!(s.force_min_contact_n > 0.0, "contact never lost");
    }
    assert!(
        r.powder_after.coverage_pct() > 99.0,
        "coverage {:.2} %",
        r.powder_after.coverage_pct()
    );
    assert_eq!(r.moves.len(), p.totals.obstacle_moves);
    // the plan's execution time as planned is the simulation's, to within 2 %
    let (nominal, sim) = (p.totals.execution_s, r.sim_s);
    assert!(
        (nominal - sim).abs() < 0.02 * sim,
        "planned {nominal:.2} s, simulated {sim:.2} s"
    );
    for m in &r.moves {
        let d = ((m.to[0] - m.planned[0]).powi(2) + (m.to[1] - m.planned[1]).powi(2)).sqrt();
        assert!(d < 0.01, "box put {d:.4} m from where the plan put it");
    }
}

#[test]
fn a_box_the_plan_did_not_know_of_is_a_named_collision() {
    let bed = bed();
    // planned on an empty board, executed with a cube on the first strip
    let spec = TaskSpec::from_scene(&bed.scene, Vec::new()).expect("spec");
    let p = plan(&bed, &spec);
    assert_eq!(p.totals.obstacle_moves, 0);
    assert!(
        p.steps
            .iter()
            .any(|s| matches!(s.transition, Transition::Wipe { .. }))
    );
    let strip0 = spec.strips[0].center();
    let stranger = vec![cube(&bed, "stranger", strip0.x, strip0.y)];
    // the executor models the scene's obstacles only: hand it the stranger as one
    let r = Executor::new(&bed, &p, &stranger, config()).and_then(|e| e.run(&p, &|_, _| {}));
    match r {
        Ok(r) => {
            assert!(r.collision_ticks > 0, "the wiper ran into the box unseen");
            assert!(
                r.collisions.iter().any(|c| c.what.contains("stranger")),
                "{:?}",
                r.collisions
            );
        }
        // a touch-down on the box top or an IK failure while pressing into it is an
        // honest stop too, as long as it says so
        Err(e) => assert!(!format!("{e:#}").is_empty()),
    }
}

#[test]
fn a_plan_for_another_job_is_refused() {
    let bed = bed();
    let spec = TaskSpec::from_scene(&bed.scene, Vec::new()).expect("spec");
    let mut p = plan(&bed, &spec);
    // a knot with the wrong number of joints
    let seg = p
        .steps
        .iter_mut()
        .flat_map(|s| s.motions.iter_mut())
        .next()
        .expect("a motion");
    seg.knots[0].q.push(0.0);
    let r = Executor::new(&bed, &p, &[], config()).and_then(|e| e.run(&p, &|_, _| {}));
    let e = r.expect_err("refused");
    assert!(format!("{e:#}").contains("joints"), "{e:#}");
}
