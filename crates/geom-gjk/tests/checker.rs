//! The fast configuration check against the exact (naive, every pair through parry)
//! model on seeded random configurations, the motion validator's resolution bound and
//! last valid point, padding, thread safety.

mod common;

use common::{Chain6, chain6_robot, random_q};
use geom_gjk::{
    ArmChecker, BatchChecker, CheckerOptions, Clearance, ClearanceChecker, CollisionWorld, RobotId,
};
use nalgebra::Vector3;
use rand_pcg::Pcg64;
use tamp_core::rand::SeedableRng;
use tamp_core::{Kinematics, MotionCheck, MotionValidator, Pose, Shape, StateValidator};

/// Two chains facing each other over a table, boxes and a ball around.
fn cluttered_world() -> (CollisionWorld, RobotId, RobotId) {
    let mut w = CollisionWorld::new();
    w.add_static(
        "table",
        &Shape::Box {
            half_extents: Vector3::new(1.0, 0.6, 0.025),
        },
        Pose::translation(0.0, 0.0, -0.025),
    )
    .expect("table");
    w.add_static(
        "board",
        &Shape::Box {
            half_extents: Vector3::new(0.3, 0.45, 0.005),
        },
        Pose::translation(0.0, 0.0, 0.005),
    )
    .expect("board");
    for (i, (x, y)) in [(0.05, 0.1), (-0.1, -0.15), (0.12, -0.05)]
        .iter()
        .enumerate()
    {
        w.add_movable(
            &format!("box{i}"),
            &Shape::Box {
                half_extents: Vector3::new(0.025, 0.05, 0.025),
            },
            Pose::translation(*x, *y, 0.035),
        )
        .expect("box");
    }
    w.add_movable(
        "ball",
        &Shape::Sphere { radius: 0.05 },
        Pose::translation(0.0, 0.3, 0.4),
    )
    .expect("ball");
    w.add_static(
        "hull",
        &Shape::Convex {
            points: [
                (0.0, 0.0, 0.0),
                (0.1, 0.0, 0.0),
                (0.0, 0.1, 0.0),
                (0.0, 0.0, 0.1),
                (0.1, 0.1, 0.1),
            ]
            .map(|(x, y, z)| nalgebra::Point3::new(x, y, z))
            .to_vec(),
        },
        Pose::translation(-0.2, 0.35, 0.3),
    )
    .expect("hull");
    let a = w
        .add_robot(
            "a",
            chain6_robot(),
            Pose::translation(-0.45, 0.0, 0.0),
            &[0.0; 6],
        )
        .expect("a");
    let b = w
        .add_robot(
            "b",
            chain6_robot(),
            Pose::translation(0.45, 0.0, 0.0) * Pose::rotation(Vector3::z() * 3.0),
            &[0.0, 0.5, 0.5, 0.0, 0.3, 0.0],
        )
        .expect("b");
    (w, a, b)
}

#[test]
fn fast_check_never_reports_free_where_the_exact_model_collides() {
    let (w, a, b) = cluttered_world();
    for (robot, seed) in [(a, 1u64), (b, 2)] {
        for padding in [0.0, 0.02] {
            let c = ArmChecker::new(&w, robot, CheckerOptions::default().with_padding(padding))
                .expect("checker");
            assert!(c.is_blocked().is_none());
            let mut rng = Pcg64::seed_from_u64(seed);
            let (mut free, mut hit) = (0, 0);
            for _ in 0..10_000 {
                let q = random_q(&mut rng, 6);
                let fast = c.collides(&q).expect("fast");
                let exact = c.collides_exact(&q).expect("exact");
                assert!(
                    fast || !exact,
                    "fast path reported free at {q:?} where parry collides"
                );
                assert_eq!(fast, exact, "a reported collision is parry's: {q:?}");
                if fast { hit += 1 } else { free += 1 }
            }
            // both outcomes are well represented
            assert!(free > 1000 && hit > 1000, "free {free}, colliding {hit}");
        }
    }
}

#[test]
fn padding_demands_clearance() {
    let mut w = CollisionWorld::new();
    let id = w
        .add_robot("a", chain6_robot(), Pose::identity(), &[0.0; 6])
        .expect("a");
    // the upright arm's capsules have radius 0.04 around the z axis; a ball 0.015 away
    // (nearer than any self pair: l4 and l6 are 0.02 apart)
    w.add_static(
        "ball",
        &Shape::Sphere { radius: 0.05 },
        Pose::translation(0.105, 0.0, 0.5),
    )
    .expect("ball");
    let q = [0.0; 6];
    let c0 = w.checker(id).expect("checker");
    assert!(c0.is_valid(&q));
    let d = c0.min_distance(&q).expect("distance");
    assert!((d - 0.015).abs() < 1e-6, "distance {d}");
    assert!((c0.clearance(&q).expect("clearance") - d).abs() < 1e-12);
    let c1 =
        ArmChecker::new(&w, id, CheckerOptions::default().with_padding(0.018)).expect("checker");
    assert!(!c1.is_valid(&q));
    let c2 =
        ArmChecker::new(&w, id, CheckerOptions::default().with_padding(0.012)).expect("checker");
    assert!(c2.is_valid(&q));
}

/// Points on the primitives (covering sphere centres and their extreme points along
/// the axes), world frame, at `q`.
fn sample_points(arm: &Chain6, q: &[f64]) -> Vec<Vector3<f64>> {
    let robot = chain6_robot();
    let mut poses = vec![Pose::identity(); 8];
    arm.link_poses(q, &mut poses).expect("fk");
    let mut out = Vec::new();
    for p in robot.parts() {
        let wp = poses[p.link] * p.origin;
        let r = p.collider.bounding_radius();
        for d in [
            Vector3::zeros(),
            Vector3::x() * r,
            -Vector3::x() * r,
            Vector3::y() * r,
            -Vector3::y() * r,
            Vector3::z() * r,
            -Vector3::z() * r,
        ] {
            out.push((wp * nalgebra::Point3::from(d)).coords);
        }
    }
    out
}

#[test]
fn segment_states_are_at_most_resolution_apart_for_every_robot_point() {
    let (w, a, _) = cluttered_world();
    let arm = Chain6::default();
    for res in [0.005, 0.02] {
        let c = ArmChecker::new(&w, a, CheckerOptions::default().with_resolution(res))
            .expect("checker");
        let mut rng = Pcg64::seed_from_u64(7);
        let mut worst: f64 = 0.0;
        for _ in 0..30 {
            let qa = random_q(&mut rng, 6);
            let qb = random_q(&mut rng, 6);
            let n = c.motion_steps(&qa, &qb);
            let at =
                |t: f64| -> Vec<f64> { qa.iter().zip(&qb).map(|(x, y)| x + t * (y - x)).collect() };
            for i in 0..n {
                // sub-sample between two checked states: no point strays more than res
                let p0 = sample_points(&arm, &at(i as f64 / n as f64));
                for s in 1..=4 {
                    let t = (i as f64 + s as f64 / 4.0) / n as f64;
                    let p1 = sample_points(&arm, &at(t));
                    for (x, y) in p0.iter().zip(&p1) {
                        worst = worst.max((x - y).norm() / res);
                    }
                }
            }
        }
        assert!(
            worst <= 1.0 + 1e-9,
            "a point moved {worst} x resolution between two checks"
        );
        assert!(
            worst > 0.2,
            "the bound should not be absurdly loose: {worst}"
        );
    }
}

#[test]
fn check_motion_returns_the_last_valid_state() {
    let (w, a, _) = cluttered_world();
    let c = w.checker(a).expect("checker");
    let mut rng = Pcg64::seed_from_u64(11);
    let (mut valid, mut invalid) = (0, 0);
    while valid < 20 || invalid < 20 {
        let qa = random_q(&mut rng, 6);
        let qb: Vec<f64> = qa
            .iter()
            .map(|x| (x + common::uniform(&mut rng, -1.0, 1.0)).clamp(-3.0, 3.0))
            .collect();
        if !c.is_valid(&qa) {
            assert_eq!(
                c.check_motion(&qa, &qb),
                MotionCheck::Invalid { last_valid: 0.0 }
            );
            continue;
        }
        let n = c.motion_steps(&qa, &qb);
        let at =
            |t: f64| -> Vec<f64> { qa.iter().zip(&qb).map(|(x, y)| x + t * (y - x)).collect() };
        match c.check_motion(&qa, &qb) {
            MotionCheck::Valid => {
                valid += 1;
                for i in 0..=n {
                    assert!(c.is_valid(&at(i as f64 / n as f64)));
                }
            }
            MotionCheck::Invalid { last_valid } => {
                invalid += 1;
                assert!((0.0..1.0).contains(&last_valid));
                assert!(c.is_valid(&at(last_valid)));
                let k = (last_valid * n as f64).round() as usize;
                assert!(
                    !c.is_valid(&at((k + 1) as f64 / n as f64)),
                    "the next state must be invalid"
                );
            }
        }
    }
    // joint limits count
    let mut q = vec![0.0; 6];
    q[2] = 3.5;
    assert!(!c.is_valid(&q));
    assert!(!c.is_valid(&[0.0; 5]));
    assert!(!c.check_motion(&[0.0; 6], &[0.0; 5]).is_valid());
}

#[test]
fn validators_are_shared_across_threads() {
    fn send_sync<T: Send + Sync>(_: &T) {}
    let (w, a, _) = cluttered_world();
    let c = w.checker(a).expect("checker");
    send_sync(&c);
    let mut rng = Pcg64::seed_from_u64(3);
    let qs: Vec<Vec<f64>> = (0..2000).map(|_| random_q(&mut rng, 6)).collect();
    let serial: Vec<bool> = qs.iter().map(|q| c.is_valid(q)).collect();
    let parallel: Vec<Vec<bool>> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..4)
            .map(|_| s.spawn(|| qs.iter().map(|q| c.is_valid(q)).collect::<Vec<bool>>()))
            .collect();
        hs.into_iter().map(|h| h.join().expect("thread")).collect()
    });
    for p in parallel {
        assert_eq!(p, serial);
    }
    let dyn_validator: &dyn MotionValidator = &c;
    assert_eq!(dyn_validator.dof(), 6);
}

#[test]
fn the_other_arm_is_an_obstacle() {
    let mut w = CollisionWorld::new();
    let a = w
        .add_robot(
            "a",
            chain6_robot(),
            Pose::translation(-0.3, 0.0, 0.0),
            &[0.0; 6],
        )
        .expect("a");
    let b = w
        .add_robot(
            "b",
            chain6_robot(),
            Pose::translation(0.3, 0.0, 0.0),
            &[0.0; 6],
        )
        .expect("b");
    // arm a leans toward b (joint 2 about y): its upper links reach x ~ +0.3
    let lean = [0.0, 0.8, 0.0, 0.0, 0.0, 0.0];
    assert!(w.checker(a).expect("c").is_valid(&[0.0; 6]));
    assert!(!w.checker(a).expect("c").is_valid(&lean));
    // b folded away: a may lean
    w.set_robot_configuration(b, &[0.0, 1.2, 0.0, 0.0, 0.0, 0.0])
        .expect("b");
    assert!(w.checker(a).expect("c").is_valid(&lean));
}

#[test]
fn self_collision_honours_the_allowed_pairs() {
    let w = {
        let mut w = CollisionWorld::new();
        w.add_robot("a", chain6_robot(), Pose::identity(), &[0.0; 6])
            .expect("a");
        w
    };
    let c = w
        .checker(RobotId::clone(&w.robot_id("a").expect("id")))
        .expect("checker");
    let robot = chain6_robot();
    let names: Vec<String> = robot.kinematics().link_names().to_vec();
    let mut rng = Pcg64::seed_from_u64(5);
    let mut found = 0;
    let mut pairs = Vec::new();
    for _ in 0..5000 {
        let q = random_q(&mut rng, 6);
        if let Some(geom_gjk::CollisionPair::SelfCollision(
            geom_gjk::PartSource::Link(i),
            geom_gjk::PartSource::Link(k),
        )) = c.first_collision(&q).expect("check")
        {
            found += 1;
            let (li, lk) = (robot.parts()[i].link, robot.parts()[k].link);
            assert_ne!(li, lk);
            assert!(
                !robot.geometry().allowed.is_allowed(&names[li], &names[lk]),
                "allowed pair reported"
            );
            // the sampled pair list (allowed list ignored) agrees that they touch
            robot.colliding_link_pairs(&q, &mut pairs).expect("pairs");
            assert!(pairs.contains(&(li.min(lk), li.max(lk))));
        }
    }
    assert!(found > 50, "self collisions found: {found}");
    // adjacent links touch at every joint: allowed, so the straight arm is free
    assert!(c.first_collision(&[0.0; 6]).expect("check").is_none());
    assert!(c.num_self_pairs() > 0);
}

/// The cluttered world with a box carried in arm `a`'s hand.
fn cluttered_world_carrying() -> (CollisionWorld, RobotId) {
    let (mut w, a, _) = cluttered_world();
    let held = w
        .add_movable(
            "held",
            &Shape::Box {
                half_extents: Vector3::new(0.03, 0.02, 0.04),
            },
            Pose::identity(),
        )
        .expect("held");
    w.attach(held, a, "hand", Pose::translation(0.0, 0.0, 0.06), &[])
        .expect("attach");
    (w, a)
}

/// The bounded checkers: the `ClearanceChecker` and the `BatchChecker`.
trait Bounded: StateValidator + MotionValidator {
    fn from_exact(c: &ArmChecker) -> Self;
    fn bounds(&self, q: &[f64]) -> geom_gjk::Result<Clearance>;
    fn counts(&self) -> (u64, u64);
}

impl Bounded for ClearanceChecker {
    fn from_exact(c: &ArmChecker) -> Self {
        ClearanceChecker::from_checker(c)
    }
    fn bounds(&self, q: &[f64]) -> geom_gjk::Result<Clearance> {
        self.clearance_bounds(q)
    }
    fn counts(&self) -> (u64, u64) {
        self.states_checked()
    }
}

impl Bounded for BatchChecker {
    fn from_exact(c: &ArmChecker) -> Self {
        BatchChecker::from_checker(c).expect("the chain has a kinematic tree")
    }
    fn bounds(&self, q: &[f64]) -> geom_gjk::Result<Clearance> {
        self.clearance_bounds(q)
    }
    fn counts(&self) -> (u64, u64) {
        self.states_checked()
    }
}

/// The bounds are at most the exact distance on 2000 seeded states (a carried box
/// included), and close to it.
fn bounds_are_lower_bounds<C: Bounded>(seed: u64) {
    let (w, a) = cluttered_world_carrying();
    let exact = ArmChecker::new(&w, a, CheckerOptions::default()).expect("checker");
    let c = C::from_exact(&exact);
    let mut rng = Pcg64::seed_from_u64(seed);
    let (mut gaps, mut free) = (Vec::new(), 0);
    for _ in 0..2000 {
        let q = random_q(&mut rng, 6);
        let b = c.bounds(&q).expect("bounds");
        let bound = b.env.min(b.own);
        let d = exact.min_distance(&q).expect("distance");
        assert!(
            bound <= d + 1e-9,
            "bound {bound} above the exact distance {d} at {q:?}"
        );
        if d > 0.0 {
            free += 1;
            gaps.push(d - bound);
        }
    }
    assert!(free > 200, "free states {free}");
    // the covers are tight: the bound is close to the exact distance
    gaps.sort_by(f64::total_cmp);
    let median = gaps[gaps.len() / 2];
    assert!(median < 0.01, "median looseness {median} m");
}

/// The same verdict as the exact checker on 3000 seeded states per world and padding;
/// returns the (bounded, exact) state counts of the last checker.
fn accepts_the_states_of_the_exact_checker<C: Bounded>(seed: u64) -> (u64, u64) {
    // the carried box, the other arm, a hull and a cylinder base: every kind of item
    let (wc, ac) = cluttered_world_carrying();
    let (w, _, b) = cluttered_world();
    let mut counts = (0, 0);
    for (world, robot) in [(&wc, ac), (&w, b)] {
        for padding in [0.0, 0.01] {
            let exact = ArmChecker::new(
                world,
                robot,
                CheckerOptions::default().with_padding(padding),
            )
            .expect("checker");
            let c = C::from_exact(&exact);
            let mut rng = Pcg64::seed_from_u64(seed);
            let mut valid = 0;
            for _ in 0..3000 {
                let q = random_q(&mut rng, 6);
                let v = c.is_valid(&q);
                assert_eq!(v, exact.is_valid(&q), "the checkers disagree at {q:?}");
                valid += usize::from(v);
            }
            assert!(valid > 300, "valid states {valid}");
            counts = c.counts();
        }
    }
    counts
}

/// Segments the checker certifies (every length, up to the whole joint range) are free
/// at 20x the step density; it decides like the step checker on nearly every segment.
fn certified_segments_are_free<C: Bounded>(padding: f64, seed: u64) {
    let (w, a) = cluttered_world_carrying();
    let exact = ArmChecker::new(&w, a, CheckerOptions::default()).expect("checker");
    let steps = ArmChecker::new(
        &w,
        a,
        CheckerOptions::default()
            .with_padding(padding)
            .with_resolution(0.005),
    )
    .expect("checker");
    let c = C::from_exact(&steps);
    let mut rng = Pcg64::seed_from_u64(seed);
    let (mut certified, mut agree, mut tried) = (0, 0, 0);
    while tried < 300 {
        let qa = random_q(&mut rng, 6);
        if !c.is_valid(&qa) {
            continue;
        }
        let scale = [0.05, 0.3, 1.0][tried % 3];
        let qb: Vec<f64> = qa
            .iter()
            .zip(random_q(&mut rng, 6))
            .map(|(x, y)| (x + scale * (y - x)).clamp(-3.0, 3.0))
            .collect();
        tried += 1;
        let ok = c.check_motion(&qa, &qb).is_valid();
        assert_eq!(
            ok,
            c.check_motion(&qa, &qb).is_valid(),
            "deterministic verdict"
        );
        agree += usize::from(ok == steps.check_motion(&qa, &qb).is_valid());
        if !ok {
            continue;
        }
        certified += 1;
        let n = 20 * steps.motion_steps(&qa, &qb);
        for i in 0..=n {
            let t = i as f64 / n as f64;
            let q: Vec<f64> = qa.iter().zip(&qb).map(|(x, y)| x + t * (y - x)).collect();
            assert!(
                !exact.collides(&q).expect("check"),
                "certified segment {qa:?} -> {qb:?} collides at t = {t} (padding {padding})"
            );
        }
    }
    assert!(certified > 80, "certified {certified} of {tried}");
    assert!(
        agree as f64 > 0.9 * tried as f64,
        "agree with the step checker on {agree} of {tried}"
    );
}

fn rejects_bad_input<C: Bounded>() {
    let (w, a) = cluttered_world_carrying();
    let exact = ArmChecker::new(&w, a, CheckerOptions::default()).expect("checker");
    let c = C::from_exact(&exact);
    assert!(c.bounds(&[0.0; 5]).is_err());
    assert!(c.bounds(&[f64::NAN; 6]).is_err());
    assert!(!c.is_valid(&[f64::NAN; 6]));
    assert!(!c.is_valid(&[0.0; 7]));
    assert!(
        !c.is_valid(&[3.5, 0.0, 0.0, 0.0, 0.0, 0.0]),
        "beyond the limits"
    );
    let mut rng = Pcg64::seed_from_u64(25);
    let q = std::iter::repeat_with(|| random_q(&mut rng, 6))
        .find(|q| c.is_valid(q))
        .expect("a valid state");
    assert!(c.check_motion(&q, &q).is_valid());
    assert!(!c.check_motion(&q, &[0.0; 5]).is_valid());
    assert!(!c.check_motion(&q, &[f64::INFINITY; 6]).is_valid());
    assert!(!c.check_motion(&q, &[f64::NAN; 6]).is_valid());
}

/// The same arm with and without a carried box: other sizes of the thread's scratch.
fn checkers_of_different_worlds_share_a_thread<C: Bounded>(seed: u64) {
    let (w, a, _) = cluttered_world();
    let (wc, ac) = cluttered_world_carrying();
    let exact_plain = ArmChecker::new(&w, a, CheckerOptions::default()).expect("checker");
    let exact_carrying = ArmChecker::new(&wc, ac, CheckerOptions::default()).expect("checker");
    let (plain, carrying) = (C::from_exact(&exact_plain), C::from_exact(&exact_carrying));
    let mut rng = Pcg64::seed_from_u64(seed);
    for _ in 0..500 {
        let q = random_q(&mut rng, 6);
        assert_eq!(plain.is_valid(&q), exact_plain.is_valid(&q));
        assert_eq!(carrying.is_valid(&q), exact_carrying.is_valid(&q));
    }
}

#[test]
fn clearance_bounds_are_lower_bounds_of_the_exact_distance() {
    bounds_are_lower_bounds::<ClearanceChecker>(11);
}

#[test]
fn clearance_checker_accepts_the_states_of_the_exact_checker() {
    accepts_the_states_of_the_exact_checker::<ClearanceChecker>(12);
}

#[test]
fn clearance_certified_segments_are_free_at_fine_resolution() {
    certified_segments_are_free::<ClearanceChecker>(0.0025, 13);
}

#[test]
fn clearance_checker_rejects_bad_input() {
    rejects_bad_input::<ClearanceChecker>();
}

#[test]
fn clearance_checkers_of_different_worlds_share_a_thread() {
    checkers_of_different_worlds_share_a_thread::<ClearanceChecker>(14);
}

#[test]
fn batch_bounds_are_lower_bounds_of_the_exact_distance() {
    bounds_are_lower_bounds::<BatchChecker>(21);
}

#[test]
fn batch_checker_accepts_the_states_of_the_exact_checker() {
    let (bounded, exact) = accepts_the_states_of_the_exact_checker::<BatchChecker>(22);
    assert_eq!(bounded, 3000);
    // most states are decided by the bounds alone
    assert!(exact < 1500, "{exact} exact checks");
}

#[test]
fn batch_certified_segments_are_free_at_fine_resolution() {
    for padding in [0.0025, 0.0] {
        certified_segments_are_free::<BatchChecker>(padding, 23);
    }
}

#[test]
fn batch_checker_rejects_bad_input() {
    rejects_bad_input::<BatchChecker>();
    // kinematics without a tree cannot be compiled
    let arm = tamp_core::testing::TwoLinkArm::default();
    let geometry = tamp_core::RobotGeometry {
        link_names: arm.link_names().to_vec(),
        shapes: vec![tamp_core::LinkShape {
            link: 1,
            origin: Pose::identity(),
            shape: Shape::Sphere { radius: 0.05 },
        }],
        allowed: Default::default(),
    };
    let robot = std::sync::Arc::new(
        geom_gjk::RobotCollider::from_kinematics(arm, &geometry).expect("robot"),
    );
    let mut w2 = CollisionWorld::new();
    let id = w2
        .add_robot("two", robot, Pose::identity(), &[0.0, 0.0])
        .expect("robot");
    assert!(matches!(
        BatchChecker::new(&w2, id, CheckerOptions::default()),
        Err(geom_gjk::Error::NoKinematicTree(_))
    ));
}

#[test]
fn batch_checkers_of_different_worlds_share_a_thread() {
    checkers_of_different_worlds_share_a_thread::<BatchChecker>(24);
}

#[test]
fn every_simd_path_gives_the_same_bounds_and_answers() {
    use geom_gjk::SimdPath;
    let (w, a) = cluttered_world_carrying();
    let exact = ArmChecker::new(&w, a, CheckerOptions::default()).expect("checker");
    let paths = [SimdPath::Native, SimdPath::Avx2, SimdPath::Portable].map(|p| {
        BatchChecker::from_checker(&exact)
            .expect("a kinematic tree")
            .with_simd_path(p)
    });
    let mut rng = Pcg64::seed_from_u64(31);
    for _ in 0..300 {
        let (q, r) = (random_q(&mut rng, 6), random_q(&mut rng, 6));
        let b: Vec<_> = paths
            .iter()
            .map(|c| c.clearance_bounds(&q).expect("bounds"))
            .collect();
        for other in &b[1..] {
            // f32 lanes: the same operations, FMA or not, within rounding
            assert!(
                (other.env - b[0].env).abs() < 1e-5,
                "{other:?} vs {:?}",
                b[0]
            );
            assert!(
                (other.own - b[0].own).abs() < 1e-5,
                "{other:?} vs {:?}",
                b[0]
            );
        }
        let valid: Vec<bool> = paths.iter().map(|c| c.is_valid(&q)).collect();
        assert!(valid.iter().all(|v| *v == exact.is_valid(&q)), "{q:?}");
        let motion: Vec<bool> = paths
            .iter()
            .map(|c| c.check_motion(&q, &r).is_valid())
            .collect();
        assert!(
            motion.iter().all(|m| *m == motion[0]),
            "{q:?} -> {r:?}: {motion:?}"
        );
    }
}
