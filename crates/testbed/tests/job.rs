//! Plan files: a job at known poses planned, timed, written and read back losslessly,
//! valid against docs/plan.schema.json and accepted by the checker; hand-edited and
//! broken files refused with the step and the reason.

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use tamp_core::Kinematics;
use tamp_planner::known::{Detections, PlacedObstacle};
use tamp_planner::{ObstacleSpec, SegmentKind, TaskSpec, Transition};
use testbed::Testbed;
use testbed::job::{Interpolation, JobPlan, JobSettings, PlanFileError};

fn bed() -> Testbed {
    let root = testbed::repo_root();
    Testbed::load(
        &root.join("assets/scenes/testbed.toml"),
        &root.join("assets/models"),
    )
    .expect("the bundled test bed loads")
}

fn at(name: &str, kind: &str, xy: [f64; 2], yaw: f64) -> PlacedObstacle {
    PlacedObstacle {
        name: name.into(),
        kind: Some(kind.into()),
        size: None,
        mass: None,
        xy,
        yaw: Some(yaw),
        rpy: None,
        z: None,
        covariance: None,
    }
}

/// The bundled test bed with three obstacles at known poses, two of them on strips.
fn known_bed() -> Testbed {
    let mut bed = bed();
    let d = Detections {
        obstacles: vec![
            at("cube", "A", [-0.1, 0.1], 0.3),
            at("brick", "B", [0.02, -0.12], 1.2),
            at("spare", "A", [0.22, 0.35], 0.0),
        ],
    };
    bed.scene = bed.scene.with_detections(d).expect("valid detections");
    bed
}

fn job(bed: &Testbed, obstacles: Vec<ObstacleSpec>) -> JobPlan {
    let spec = TaskSpec::from_scene(&bed.scene, obstacles).expect("spec");
    let mut rng = Pcg64Mcg::seed_from_u64(7);
    let plan = bed
        .plan_job(
            &spec,
            &bed.strip_planner(),
            Vector3::zeros(),
            20.0,
            &mut rng,
        )
        .expect("a plan");
    JobPlan::new(
        bed,
        &spec,
        &plan,
        JobSettings::default(),
        0.1,
        Vector3::zeros(),
    )
    .expect("timed")
}

fn step_error(e: PlanFileError) -> (usize, String) {
    match e {
        PlanFileError::Step {
            step,
            reason,
            motion,
            ..
        } => (step, format!("{motion:?} {reason}")),
        other => panic!("expected a step's error, got {other}"),
    }
}

#[test]
fn a_known_job_round_trips_through_its_file_and_matches_the_schema() {
    let bed = known_bed();
    let truth = bed.scene.placed_obstacles().expect("placed");
    let job = job(&bed, truth.clone());
    assert!(job.totals.obstacle_moves >= 1, "the blockers are moved");
    assert_eq!(job.obstacles[0].name, "cube");
    let text = job.to_json().expect("serialises");
    let back = JobPlan::from_json(&text).expect("reads back");
    assert_eq!(back, job, "plan -> JSON -> plan is lossless");
    assert_eq!(back.to_json().expect("again"), text);
    back.check(&bed, &truth)
        .expect("a fresh plan passes the checks");
    // the schema in docs/ takes it
    let schema: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(testbed::repo_root().join("docs/plan.schema.json"))
            .expect("docs/plan.schema.json"),
    )
    .expect("the schema is JSON");
    let validator = jsonschema::validator_for(&schema).expect("a valid schema");
    let doc: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    let errors: Vec<String> = validator.iter_errors(&doc).map(|e| e.to_string()).collect();
    assert!(errors.is_empty(), "{errors:#?}");
    // and refuses what the reader refuses
    let mut bad = doc.clone();
    bad["steps"][0]["motions"][0]["interpolation"] = "cubic".into();
    assert!(!validator.is_valid(&bad));
    assert!(JobPlan::from_json(&bad.to_string()).is_err());
    // the totals add up
    let t = &job.totals;
    assert_eq!(t.steps, job.steps.len());
    let moving: f64 = job.motions().map(|m| m.duration()).sum();
    assert!((t.motion_s - moving).abs() < 1e-9 && t.motion_s > 10.0);
    assert!(t.path_length_rad.iter().all(|l| *l > 0.1));
    // every wipe asks for the force, every free motion is timed rest to rest
    for m in job.motions() {
        match m.segment {
            SegmentKind::Wipe { .. } => assert_eq!(m.force_n, Some(10.0)),
            SegmentKind::Approach { .. } | SegmentKind::Retreat { .. } => {
                assert_eq!(m.interpolation, Interpolation::ForceControlled)
            }
            _ => {
                assert_eq!(m.interpolation, Interpolation::ConstantAcceleration);
                let last = m.knots.last().expect("knots");
                assert!(m.knots[0].qd.iter().chain(&last.qd).all(|v| *v == 0.0));
            }
        }
    }
}

#[test]
fn bad_plan_files_are_refused_with_the_step_and_the_reason() {
    let bed = known_bed();
    let truth = bed.scene.placed_obstacles().expect("placed");
    let good = job(&bed, truth.clone());
    let text = good.to_json().expect("serialises");
    // a truncated file: where it stops
    match JobPlan::from_json(&text[..text.len() / 2]) {
        Err(PlanFileError::Parse { line, column, .. }) => assert!(line >= 1 && column > 1),
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        JobPlan::from_json(&text.replace("clear-and-wipe-plan/1", "clear-and-wipe-plan/9")),
        Err(PlanFileError::Plan(m)) if m.contains("format")
    ));
    // the first free motion of the gripper, and a knot in its middle
    let (si, mi) = good
        .steps
        .iter()
        .enumerate()
        .find_map(|(i, s)| {
            s.motions
                .iter()
                .position(|m| m.segment == SegmentKind::Transit && m.knots.len() > 10)
                .map(|j| (i, j))
        })
        .expect("a transit");
    let k = good.steps[si].motions[mi].knots.len() / 2;
    let edited = |f: &dyn Fn(&mut JobPlan)| {
        let mut j = good.clone();
        f(&mut j);
        // through the file, as a user's edit would come
        JobPlan::from_json(&j.to_json().expect("serialises")).expect("still a plan file")
    };
    // a joint past its limit
    let upper = bed.arm(tamp_planner::ArmId::Gripper).model.joint_limits()[3].upper;
    let j = edited(&|j| j.steps[si].motions[mi].knots[k].q[3] = upper + 0.2);
    let (step, why) = step_error(j.check(&bed, &truth).unwrap_err());
    assert_eq!(step, si);
    assert!(
        why.contains("past its limits") && why.contains("panda_joint4"),
        "{why}"
    );
    // a jump between knots
    let j = edited(&|j| j.steps[si].motions[mi].knots[k].q[1] += 0.05);
    let (step, why) = step_error(j.check(&bed, &truth).unwrap_err());
    assert_eq!(step, si);
    assert!(
        why.contains("a jump") && why.contains(&format!("knot {k}")),
        "{why}"
    );
    // a motion that does not start where the arm is
    let j = edited(&|j| {
        for p in &mut j.steps[si].motions[mi].knots {
            p.q[0] += 0.01;
        }
    });
    let (_, why) = step_error(j.check(&bed, &truth).unwrap_err());
    assert!(why.contains("away from where the arm is"), "{why}");
    // a wipe that asks for no force
    let j = edited(&|j| {
        for m in j.steps.iter_mut().flat_map(|s| s.motions.iter_mut()) {
            if matches!(m.segment, SegmentKind::Wipe { .. }) {
                m.force_n = None;
            }
        }
    });
    let (_, why) = step_error(j.check(&bed, &truth).unwrap_err());
    assert!(why.contains("needs a force"), "{why}");
    // made for other obstacles
    let mut elsewhere = truth.clone();
    elsewhere[1].initial.translation.x += 0.1;
    assert!(matches!(
        good.check(&bed, &elsewhere),
        Err(PlanFileError::Plan(m)) if m.contains("brick")
    ));
}

#[test]
fn a_path_through_an_obstacle_is_refused_naming_the_step() {
    // planned on an empty table; the file then says a cube stands on strip 1, and the
    // scene has it there: the plan's wipe of strip 1 runs through it
    let mut bed = bed();
    bed.scene = bed
        .scene
        .with_detections(Detections { obstacles: vec![] })
        .expect("no obstacles");
    let empty = job(&bed, Vec::new());
    let strip1 = bed.scene.strips()[1].center();
    let cube = at("cube", "A", [strip1.x, strip1.y], 0.0);
    bed.scene = bed
        .scene
        .with_detections(Detections {
            obstacles: vec![cube],
        })
        .expect("one cube");
    let truth = bed.scene.placed_obstacles().expect("placed");
    let mut j = empty.clone();
    j.obstacles = vec![testbed::job::PlanObstacle {
        name: "cube".into(),
        size: truth[0].size.into(),
        mass: truth[0].mass,
        pose: truth[0].initial,
    }];
    for s in &mut j.steps {
        s.after.obstacles = vec![tamp_planner::ObstacleState::Resting {
            pose: truth[0].initial,
        }];
    }
    let j = JobPlan::from_json(&j.to_json().expect("serialises")).expect("a plan file");
    let e = j.check(&bed, &truth).unwrap_err();
    let msg = e.to_string();
    let (step, why) = step_error(e);
    assert!(
        matches!(j.steps[step].transition, Transition::Wipe { strip: 1, .. }),
        "{msg}"
    );
    assert!(why.contains("collides"), "{msg}");
}

#[test]
fn an_obstacle_that_blocks_no_strip_is_left_where_it_is() {
    use std::time::Duration;
    use tamp_planner::{TaskPlanner, TaskPlannerConfig};
    use testbed::bed::motion_planners;
    // "spare" lies beside the region
    let bed = known_bed();
    let spec = TaskSpec::from_scene(&bed.scene, bed.scene.placed_obstacles().expect("placed"))
        .expect("spec");
    let spare = spec
        .obstacles
        .iter()
        .position(|o| o.name == "spare")
        .expect("spare");
    let geometry = bed.geometry(&spec).expect("geometry");
    let strip = bed.strip_planner();
    let config = TaskPlannerConfig {
        timeout: Duration::from_secs(20),
        ..Default::default()
    };
    let planner = TaskPlanner::new(&spec, bed.arm_models(true), &geometry, &strip, config);
    let [mut w, mut g] = motion_planners(&bed).expect("planners");
    for seed in 0..20 {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let p = planner
            .plan(&mut [&mut w, &mut g], &mut rng)
            .expect("a plan");
        assert_eq!(planner.validate_plan(&p), Ok(()), "seed {seed}");
        assert!(
            !p.steps.iter().any(|s| matches!(s.transition,
                Transition::Grasp { obstacle, .. } | Transition::Push { obstacle, .. } if obstacle == spare)),
            "seed {seed}: the spare obstacle moved"
        );
        // the two on strips are moved
        assert!(p.obstacle_moves() + p.pushes() >= 2, "seed {seed}");
    }
}
