//! The reachability models a test bed loads: each must be its arm's.

use testbed::Testbed;

#[test]
fn models_swapped_between_the_arms_are_refused_naming_both_robots() {
    let root = testbed::repo_root();
    let dir = std::env::temp_dir().join(format!("testbed-swapped-models-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let models = root.join("assets/models");
    for (from, to) in [("indy7", "panda"), ("panda", "indy7")] {
        std::fs::copy(
            models.join(format!("{from}-reach.json")),
            dir.join(format!("{to}-reach.json")),
        )
        .expect("copy");
    }
    let err = Testbed::load(&root.join("assets/scenes/testbed.toml"), &dir)
        .map(|_| ())
        .expect_err("a Panda model on the Indy7 is refused");
    let _ = std::fs::remove_dir_all(&dir);
    let m = format!("{err:#}");
    assert!(
        m.contains("the model is for robot `panda`, not for the scene's `indy7`"),
        "{m}"
    );
}

#[test]
fn an_arm_without_a_model_plans_without_prediction() {
    let root = testbed::repo_root();
    let dir = std::env::temp_dir().join(format!("testbed-no-models-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let bed = Testbed::load(&root.join("assets/scenes/testbed.toml"), &dir).expect("loads");
    let _ = std::fs::remove_dir_all(&dir);
    assert!(bed.arms.iter().all(|a| a.predictor.is_none()));
}

#[test]
fn a_model_that_calls_every_reachable_pose_infeasible_is_refused_at_load() {
    let root = testbed::repo_root();
    let dir = std::env::temp_dir().join(format!("testbed-blind-model-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let models = root.join("assets/models");
    std::fs::copy(
        models.join("panda-reach.json"),
        dir.join("panda-reach.json"),
    )
    .expect("copy");
    let text = std::fs::read_to_string(models.join("indy7-reach.json")).expect("model");
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    // the decision value pushed far below zero everywhere
    v["bias"] = serde_json::json!(-1e12);
    std::fs::write(dir.join("indy7-reach.json"), v.to_string()).expect("write");
    let err = Testbed::load(&root.join("assets/scenes/testbed.toml"), &dir)
        .map(|_| ())
        .expect_err("a blind model is refused");
    let _ = std::fs::remove_dir_all(&dir);
    let m = format!("{err:#}");
    assert!(
        m.contains("indy7-reach.json") && m.contains("infeasible") && m.contains("train-svm"),
        "{m}"
    );
}
