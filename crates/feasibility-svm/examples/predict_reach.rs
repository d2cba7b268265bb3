//! feasibility-svm on its own: load a committed reachability model
//! (`assets/models/<robot>-reach.json`), print what it records, and predict a few tool
//! poses in the arm's base frame: the wiper pad pointing down over the test bed's
//! strips, the same pad pointing up, and a pose out of reach. Also times the fast
//! path and compares it with the f64 reference path.
//!
//! `cargo run --release -p feasibility-svm --example predict_reach -- [MODEL.json]`
//! (default: the Indy7's model; a debug build answers too, only slower).

use feasibility_svm::ReachPredictor;
use nalgebra::{Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use std::hint::black_box;
use std::time::Instant;
use tamp_core::{FeasibilityPredictor, Pose};

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let default = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/models/indy7-reach.json"
    );
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| default.to_owned());
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{path}: {e}"))?;
    let predictor = ReachPredictor::from_json(&text)?;
    let m = predictor.model();
    println!(
        "{path}\n  robot {}, encoding {}, {} support vectors, threshold {}",
        m.robot,
        predictor.encoding().name(),
        predictor.n_sv(),
        predictor.threshold()
    );
    if let Some(test) = &m.training.test {
        println!(
            "  held-out accuracy {:.1} % (feasible {:.1} %, infeasible {:.1} %, n = {})",
            100.0 * test.all_acc,
            100.0 * test.feasible_acc,
            100.0 * test.infeasible_acc,
            test.n
        );
    }

    // Poses in the base frame. The Indy7 stands 0.5 m behind the region's centre
    // (testbed.toml), the surface 1 cm above its base: strips at x = 0.5 m.
    let down = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
        Matrix3::from_columns(&[Vector3::x(), -Vector3::y(), -Vector3::z()]),
    ));
    let pose = |x: f64, y: f64, z: f64, r: UnitQuaternion<f64>| {
        Pose::from_parts(Translation3::new(x, y, z), r)
    };
    let queries = [
        ("pad down, strip 1 centre", pose(0.50, 0.0, 0.012, down)),
        ("pad down, strip 0 start", pose(0.40, -0.25, 0.012, down)),
        ("pad down, strip 2 end", pose(0.60, 0.25, 0.012, down)),
        // the labels know self-collision only, not the table: a pad pointing up is
        // reachable for the model
        (
            "pad up, strip 1 centre",
            pose(0.50, 0.0, 0.012, UnitQuaternion::identity()),
        ),
        // IK finds no solution here (the pad would be inside the arm's own base), yet
        // the model answers "feasible": a prediction prunes the search, it proves nothing
        ("pad down, 5 cm over the base", pose(0.0, 0.0, 0.05, down)),
        ("pad down, 1.5 m away", pose(1.5, 0.0, 0.012, down)),
    ];
    for (what, p) in &queries {
        let pred = predictor.predict(p);
        println!(
            "  {what:28} feasible {:5}  margin {:+.3}  (f64 reference {:+.3})",
            pred.feasible,
            pred.margin,
            predictor.decision_reference(p) - predictor.threshold()
        );
    }

    // A stricter threshold trades false "feasible" answers for false "infeasible" ones.
    let strict = predictor.clone().with_threshold(1.0)?;
    println!(
        "  with threshold 1.0: strip 1 centre feasible {}",
        strict.predict(&queries[0].1).feasible
    );

    // Speed: tool pose to answer, fast path vs reference.
    let n = 20_000;
    let poses: Vec<Pose> = (0..n)
        .map(|i| {
            let t = i as f64 / n as f64;
            pose(0.3 + 0.4 * t, -0.3 + 0.6 * (7.0 * t).fract(), 0.012, down)
        })
        .collect();
    let t0 = Instant::now();
    let feasible = poses
        .iter()
        .filter(|p| black_box(predictor.predict(p)).feasible)
        .count();
    let fast = t0.elapsed().as_secs_f64() / n as f64;
    let t0 = Instant::now();
    let sum: f64 = poses
        .iter()
        .map(|p| black_box(predictor.decision_reference(p)))
        .sum();
    let reference = t0.elapsed().as_secs_f64() / n as f64;
    println!(
        "  {n} poses over the region: {:.1} % feasible; {:.2} us per prediction (fast f32), {:.2} us (f64 reference) [{}]",
        100.0 * feasible as f64 / n as f64,
        fast * 1e6,
        reference * 1e6,
        if sum.is_finite() { "ok" } else { "non-finite" }
    );
    Ok(())
}
