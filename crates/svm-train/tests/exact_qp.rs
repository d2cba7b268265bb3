//! The SMO solution against the exact dual QP solved by an interior-point method
//! (clarabel): objective, every alpha and the bias, on small problems; and the KKT
//! conditions on a larger one, checked with an f64 gradient computed from scratch.
#![allow(clippy::unwrap_used, clippy::needless_range_loop)]

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SupportedConeT};
use feasibility_svm::{Encoding, Scaler};
use svm_train::{SvcModel, SvcParams, synthetic, train};

fn scaled(n: usize, seed: u64) -> (Vec<f64>, Vec<bool>) {
    let d = synthetic::reach_shell(n, seed);
    let mut x = d.encode(Encoding::SinCos);
    let s = Scaler::fit(&x, 7).unwrap();
    x.chunks_mut(7).for_each(|r| s.apply(r));
    (x, d.labels)
}

fn kernel(x: &[f64], dim: usize, gamma: f64, i: usize, j: usize) -> f64 {
    let d2: f64 = (0..dim)
        .map(|k| (x[i * dim + k] - x[j * dim + k]).powi(2))
        .sum();
    (-gamma * d2).exp()
}

/// Solves min 1/2 a'Qa - e'a, y'a = 0, 0 <= a <= C_i with clarabel.
fn exact_dual(x: &[f64], dim: usize, y: &[f64], gamma: f64, c: &[f64]) -> (Vec<f64>, f64) {
    let n = y.len();
    // P: upper triangle of Q, column by column.
    let (mut colptr, mut rowval, mut nzval) = (vec![0usize], Vec::new(), Vec::new());
    for j in 0..n {
        for i in 0..=j {
            rowval.push(i);
            nzval.push(y[i] * y[j] * kernel(x, dim, gamma, i, j));
        }
        colptr.push(rowval.len());
    }
    let p = CscMatrix::new(n, n, colptr, rowval, nzval);
    let q = vec![-1.0; n];
    // A: [y'; -I; I], b: [0; 0; C].
    let (mut colptr, mut rowval, mut nzval) = (vec![0usize], Vec::new(), Vec::new());
    for j in 0..n {
        rowval.extend([0, 1 + j, 1 + n + j]);
        nzval.extend([y[j], -1.0, 1.0]);
        colptr.push(rowval.len());
    }
    let a = CscMatrix::new(1 + 2 * n, n, colptr, rowval, nzval);
    let mut b = vec![0.0; 1 + 2 * n];
    b[1 + n..].copy_from_slice(c);
    let cones = [
        SupportedConeT::ZeroConeT(1),
        SupportedConeT::NonnegativeConeT(2 * n),
    ];
    let settings = DefaultSettings {
        verbose: false,
        tol_gap_abs: 1e-12,
        tol_gap_rel: 1e-12,
        tol_feas: 1e-12,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).unwrap();
    solver.solve();
    (solver.solution.x.clone(), solver.solution.obj_val)
}

fn dual_objective(x: &[f64], dim: usize, y: &[f64], gamma: f64, a: &[f64]) -> f64 {
    let n = y.len();
    let mut obj = -a.iter().sum::<f64>();
    for i in 0..n {
        for j in 0..n {
            obj += 0.5 * a[i] * a[j] * y[i] * y[j] * kernel(x, dim, gamma, i, j);
        }
    }
    obj
}

/// f64 gradient G = Q a - e.
fn gradient(x: &[f64], dim: usize, y: &[f64], gamma: f64, a: &[f64]) -> Vec<f64> {
    let n = y.len();
    (0..n)
        .map(|i| {
            (0..n)
                .filter(|&j| a[j] > 0.0)
                .map(|j| a[j] * y[i] * y[j] * kernel(x, dim, gamma, i, j))
                .sum::<f64>()
                - 1.0
        })
        .collect()
}

/// Maximal KKT violation m(a) - M(a) (libsvm's stopping quantity) and the rho it
/// implies for free variables.
fn kkt_violation(y: &[f64], g: &[f64], a: &[f64], c: &[f64]) -> f64 {
    let (mut m_up, mut m_low) = (f64::NEG_INFINITY, f64::INFINITY);
    for i in 0..y.len() {
        let v = -y[i] * g[i];
        let in_up = (y[i] > 0.0 && a[i] < c[i]) || (y[i] < 0.0 && a[i] > 0.0);
        let in_low = (y[i] > 0.0 && a[i] > 0.0) || (y[i] < 0.0 && a[i] < c[i]);
        if in_up {
            m_up = m_up.max(v);
        }
        if in_low {
            m_low = m_low.min(v);
        }
    }
    m_up - m_low
}

fn check_against_exact(n: usize, seed: u64, c: f64, gamma: f64, weights: [f64; 2]) {
    let (x, labels) = scaled(n, seed);
    let y: Vec<f64> = labels.iter().map(|&b| if b { 1.0 } else { -1.0 }).collect();
    let cs: Vec<f64> = y
        .iter()
        .map(|&v| c * if v > 0.0 { weights[1] } else { weights[0] })
        .collect();
    let params = SvcParams::new(c, gamma)
        .eps(1e-7)
        .class_weights(weights)
        .check()
        .unwrap();
    let m: SvcModel = train(&x, 7, &labels, &params).unwrap();
    let (a_exact, obj_exact) = exact_dual(&x, 7, &y, gamma, &cs);
    let obj_smo = dual_objective(&x, 7, &y, gamma, m.alpha());
    assert!(
        (obj_smo - obj_exact).abs() <= 1e-6 * (1.0 + obj_exact.abs()),
        "objective: smo {obj_smo} (solver says {}), exact {obj_exact}",
        m.objective()
    );
    assert!((m.objective() - obj_exact).abs() <= 1e-4 * (1.0 + obj_exact.abs()));
    let cmax = cs.iter().cloned().fold(0.0, f64::max);
    for (i, (a, b)) in m.alpha().iter().zip(&a_exact).enumerate() {
        assert!(
            (a - b).abs() <= 1e-3 * cmax,
            "alpha[{i}]: smo {a}, exact {b}"
        );
    }
    // Bias of the exact solution: mean of y_i G_i over its free variables.
    let g = gradient(&x, 7, &y, gamma, &a_exact);
    let free: Vec<usize> = (0..n)
        .filter(|&i| a_exact[i] > 1e-6 * cmax && a_exact[i] < cs[i] * (1.0 - 1e-6))
        .collect();
    assert!(!free.is_empty());
    let rho_exact = free.iter().map(|&i| y[i] * g[i]).sum::<f64>() / free.len() as f64;
    assert!(
        (m.rho() - rho_exact).abs() < 1e-3,
        "rho: smo {}, exact {rho_exact}",
        m.rho()
    );
}

#[test]
fn small_problems_match_the_exact_dual() {
    check_against_exact(60, 1, 1.0, 0.5, [1.0, 1.0]);
    check_against_exact(80, 2, 10.0, 1.0, [1.0, 1.0]);
    check_against_exact(100, 3, 100.0, 0.25, [1.0, 1.0]);
}

#[test]
fn class_weights_match_the_exact_dual() {
    check_against_exact(80, 4, 5.0, 0.5, [1.0, 3.0]);
}

#[test]
fn kkt_conditions_hold_on_a_large_problem() {
    let n = 3000;
    let (x, labels) = scaled(n, 9);
    let y: Vec<f64> = labels.iter().map(|&b| if b { 1.0 } else { -1.0 }).collect();
    let (c, gamma, eps) = (50.0, 0.5, 1e-3);
    // A small cache (2 MB) forces evictions and row swaps under shrinking.
    let params = SvcParams::new(c, gamma)
        .eps(eps)
        .cache_mb(2.0)
        .check()
        .unwrap();
    let m = train(&x, 7, &labels, &params).unwrap();
    assert!(!m.hit_max_iter());
    let a = m.alpha();
    assert!(a.iter().all(|&v| (0.0..=c).contains(&v)));
    let ya: f64 = a.iter().zip(&y).map(|(a, y)| a * y).sum();
    assert!(ya.abs() < 1e-8 * c * n as f64, "y'a = {ya}");
    let g = gradient(&x, 7, &y, gamma, a);
    let cs = vec![c; n];
    let v = kkt_violation(&y, &g, a, &cs);
    // The solver stops at eps on its own (f32-kernel) gradient; the f64 one agrees
    // to a few 1e-4.
    assert!(v < eps + 2e-3, "KKT violation {v}");
    // Decision values from the model equal -y_i... consistency: for free SVs
    // y_i f(x_i) = 1 within the tolerance.
    for &i in m.sv_indices() {
        if a[i] < c * (1.0 - 1e-9) {
            let f = m.decision(&x[i * 7..(i + 1) * 7]);
            assert!(
                (y[i] * f - 1.0).abs() < 5e-3,
                "free SV {i}: y f = {}",
                y[i] * f
            );
        }
    }
}

#[test]
fn training_is_deterministic_and_shrinking_does_not_change_the_answer() {
    let (x, labels) = scaled(1500, 5);
    let p = SvcParams::new(20.0, 0.5).cache_mb(1.0).check().unwrap();
    let a = train(&x, 7, &labels, &p).unwrap();
    let b = train(&x, 7, &labels, &p).unwrap();
    assert_eq!(a, b);
    let q = SvcParams::new(20.0, 0.5)
        .shrinking(false)
        .eps(1e-3)
        .check()
        .unwrap();
    let c = train(&x, 7, &labels, &q).unwrap();
    assert!((a.objective() - c.objective()).abs() < 1e-3 * a.objective().abs());
}
