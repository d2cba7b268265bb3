//! The SMO solver of libsvm (Chang & Lin, "LIBSVM: a library for support vector
//! machines", 2011, section 4), for the C-SVC dual
//!
//! `min_a 1/2 a^T Q a - e^T a  s.t.  y^T a = 0,  0 <= a_i <= C_i`,
//! `Q_ij = y_i y_j K(x_i, x_j)`.
//!
//! - Working-set selection by second-order information (Fan, Chen & Lin, JMLR 2005,
//!   "WSS 3"): `i` maximises the violation `-y_i G_i` over `I_up`, `j` minimises the
//!   second-order decrease `-(b_ij)^2 / a_ij` over `I_low`.
//! - Shrinking every `min(l, 1000)` iterations of the variables bounded with a
//!   gradient beyond the current violation, with the full gradient rebuilt from
//!   `G_bar` (the contribution of upper-bounded variables) before the final
//!   optimality check ("unshrink" once the violation falls below `10 eps`).
//! - Rows of `Q` come from an f32 LRU [`Cache`] under a memory budget; indices are
//!   swapped so that the active set is always a prefix and rows are only computed
//!   over it.

use crate::cache::Cache;
use feasibility_svm::{LANES, exp2_neg_lanes};

const TAU: f64 = 1e-12;

/// The matrix `Q` of C-SVC with an RBF kernel over a permutable copy of the data.
#[derive(Debug)]
pub(crate) struct SvcQ {
    dim: usize,
    /// Column-major data: `cols[k][i]` is feature k of (permuted) sample i.
    cols: Vec<Vec<f64>>,
    y: Vec<f64>,
    /// `gamma log2(e)`: the kernel is `2^(-scale |xi - xj|^2)`.
    scale: f64,
    cache: Cache,
    xi: Vec<f64>,
}

impl SvcQ {
    /// `Q` for row-major `x` (`dim` columns), labels `y` (+1 / -1), width `gamma`
    /// and a cache budget in bytes.
    pub(crate) fn new(x: &[f64], dim: usize, y: &[f64], gamma: f64, cache_bytes: usize) -> Self {
        let l = y.len();
        let mut cols = vec![vec![0.0; l]; dim];
        for (i, row) in x.chunks_exact(dim).enumerate() {
            for (k, v) in row.iter().enumerate() {
                cols[k][i] = *v;
            }
        }
        Self {
            dim,
            cols,
            y: y.to_vec(),
            scale: gamma * std::f64::consts::LOG2_E,
            cache: Cache::new(l, cache_bytes / std::mem::size_of::<f32>()),
            xi: vec![0.0; dim],
        }
    }

    /// Makes row `i` available over `0..len`.
    fn fetch(&mut self, i: usize, len: usize) {
        let start = self.cache.request(i, len);
        if start >= len {
            return;
        }
        let Self {
            dim,
            cols,
            y,
            scale,
            cache,
            xi,
        } = self;
        for k in 0..*dim {
            xi[k] = cols[k][i];
        }
        let yi = y[i];
        let row = &mut cache.row_mut(i)[start..len];
        for (c, chunk) in row.chunks_mut(LANES).enumerate() {
            let j0 = start + c * LANES;
            let n = chunk.len();
            let mut d2 = [0.0f64; LANES];
            for (col, &xk) in cols.iter().zip(xi.iter()) {
                for (d, v) in d2.iter_mut().zip(&col[j0..j0 + n]) {
                    let diff = v - xk;
                    *d += diff * diff;
                }
            }
            let t: [f32; LANES] = std::array::from_fn(|l| (d2[l] * *scale) as f32);
            let e = exp2_neg_lanes(&t);
            for ((out, yj), ek) in chunk.iter_mut().zip(&y[j0..j0 + n]).zip(e) {
                *out = (yi * yj) as f32 * ek;
            }
        }
    }

    fn row(&self, i: usize) -> &[f32] {
        self.cache.row(i)
    }

    fn swap_index(&mut self, i: usize, j: usize) {
        self.cache.swap_index(i, j);
        for col in &mut self.cols {
            col.swap(i, j);
        }
        self.y.swap(i, j);
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Status {
    Lower,
    Upper,
    Free,
}

/// What the solver returns.
#[derive(Debug, Clone)]
pub(crate) struct SolverOutput {
    /// Dual variables in the original sample order.
    pub alpha: Vec<f64>,
    /// The offset: decision = sum alpha_i y_i K(x_i, x) - rho.
    pub rho: f64,
    /// Dual objective `1/2 a^T Q a - e^T a`.
    pub obj: f64,
    /// Iterations.
    pub iterations: u64,
    /// Whether the iteration cap stopped it before the tolerance was met.
    pub hit_max_iter: bool,
}

struct Solver {
    l: usize,
    active_size: usize,
    y: Vec<f64>,
    g: Vec<f64>,
    g_bar: Vec<f64>,
    status: Vec<Status>,
    alpha: Vec<f64>,
    p: Vec<f64>,
    active_set: Vec<usize>,
    qd: Vec<f64>,
    cp: f64,
    cn: f64,
    eps: f64,
    unshrink: bool,
    q: SvcQ,
}

/// Solves the C-SVC dual for labels `y` (+1 / -1) with bounds `cp` (positives) and
/// `cn` (negatives).
pub(crate) fn solve(
    q: SvcQ,
    y: &[f64],
    cp: f64,
    cn: f64,
    eps: f64,
    shrinking: bool,
    max_iter: u64,
) -> SolverOutput {
    let l = y.len();
    let mut s = Solver {
        l,
        active_size: l,
        y: y.to_vec(),
        g: vec![-1.0; l],
        g_bar: vec![0.0; l],
        status: vec![Status::Lower; l],
        alpha: vec![0.0; l],
        p: vec![-1.0; l],
        active_set: (0..l).collect(),
        qd: vec![1.0; l], // K(x, x) = 1 for the RBF kernel
        cp,
        cn,
        eps,
        unshrink: false,
        q,
    };
    let (iterations, hit_max_iter) = s.run(shrinking, max_iter);
    let rho = s.calculate_rho();
    let obj = (0..l).map(|i| s.alpha[i] * (s.g[i] + s.p[i])).sum::<f64>() / 2.0;
    let mut alpha = vec![0.0; l];
    for i in 0..l {
        alpha[s.active_set[i]] = s.alpha[i];
    }
    SolverOutput {
        alpha,
        rho,
        obj,
        iterations,
        hit_max_iter,
    }
}

impl Solver {
    fn c_of(&self, i: usize) -> f64 {
        if self.y[i] > 0.0 { self.cp } else { self.cn }
    }
    fn is_upper(&self, i: usize) -> bool {
        self.status[i] == Status::Upper
    }
    fn is_lower(&self, i: usize) -> bool {
        self.status[i] == Status::Lower
    }
    fn update_status(&mut self, i: usize) {
        let c = self.c_of(i);
        self.status[i] = if self.alpha[i] >= c {
            Status::Upper
        } else if self.alpha[i] <= 0.0 {
            Status::Lower
        } else {
            Status::Free
        };
    }

    fn swap_index(&mut self, i: usize, j: usize) {
        self.q.swap_index(i, j);
        self.y.swap(i, j);
        self.g.swap(i, j);
        self.status.swap(i, j);
        self.alpha.swap(i, j);
        self.p.swap(i, j);
        self.active_set.swap(i, j);
        self.g_bar.swap(i, j);
        self.qd.swap(i, j);
    }

    fn run(&mut self, shrinking: bool, max_iter: u64) -> (u64, bool) {
        let l = self.l;
        let mut iter = 0u64;
        let mut counter = l.min(1000) + 1;
        while iter < max_iter {
            counter -= 1;
            if counter == 0 {
                counter = l.min(1000);
                if shrinking {
                    self.do_shrinking();
                }
            }
            let (i, j) = match self.select_working_set() {
                Some(ij) => ij,
                None => {
                    self.reconstruct_gradient();
                    self.active_size = l;
                    match self.select_working_set() {
                        Some(ij) => {
                            counter = 1;
                            ij
                        }
                        None => return (iter, false),
                    }
                }
            };
            iter += 1;
            self.take_step(i, j);
        }
        if self.active_size < l {
            self.reconstruct_gradient();
            self.active_size = l;
        }
        (iter, true)
    }

    fn take_step(&mut self, i: usize, j: usize) {
        let active = self.active_size;
        self.q.fetch(i, active);
        self.q.fetch(j, active);
        let (ci, cj) = (self.c_of(i), self.c_of(j));
        let (old_ai, old_aj) = (self.alpha[i], self.alpha[j]);
        {
            let qij = f64::from(self.q.row(i)[j]);
            let alpha = &mut self.alpha;
            let g = &self.g;
            if self.y[i] != self.y[j] {
                let mut quad = self.qd[i] + self.qd[j] + 2.0 * qij;
                if quad <= 0.0 {
                    quad = TAU;
                }
                let delta = (-g[i] - g[j]) / quad;
                let diff = alpha[i] - alpha[j];
                alpha[i] += delta;
                alpha[j] += delta;
                if diff > 0.0 {
                    if alpha[j] < 0.0 {
                        alpha[j] = 0.0;
                        alpha[i] = diff;
                    }
                } else if alpha[i] < 0.0 {
                    alpha[i] = 0.0;
                    alpha[j] = -diff;
                }
                if diff > ci - cj {
                    if alpha[i] > ci {
                        alpha[i] = ci;
                        alpha[j] = ci - diff;
                    }
                } else if alpha[j] > cj {
                    alpha[j] = cj;
                    alpha[i] = cj + diff;
                }
            } else {
                let mut quad = self.qd[i] + self.qd[j] - 2.0 * qij;
                if quad <= 0.0 {
                    quad = TAU;
                }
                let delta = (g[i] - g[j]) / quad;
                let sum = alpha[i] + alpha[j];
                alpha[i] -= delta;
                alpha[j] += delta;
                if sum > ci {
                    if alpha[i] > ci {
                        alpha[i] = ci;
                        alpha[j] = sum - ci;
                    }
                } else if alpha[j] < 0.0 {
                    alpha[j] = 0.0;
                    alpha[i] = sum;
                }
                if sum > cj {
                    if alpha[j] > cj {
                        alpha[j] = cj;
                        alpha[i] = sum - cj;
                    }
                } else if alpha[i] < 0.0 {
                    alpha[i] = 0.0;
                    alpha[j] = sum;
                }
            }
        }
        let dai = self.alpha[i] - old_ai;
        let daj = self.alpha[j] - old_aj;
        {
            let qi = &self.q.row(i)[..active];
            let qj = &self.q.row(j)[..active];
            for ((g, a), b) in self.g[..active].iter_mut().zip(qi).zip(qj) {
                *g += f64::from(*a) * dai + f64::from(*b) * daj;
            }
        }
        let (ui, uj) = (self.is_upper(i), self.is_upper(j));
        self.update_status(i);
        self.update_status(j);
        let l = self.l;
        for (k, was_upper, ck) in [(i, ui, ci), (j, uj, cj)] {
            if was_upper != self.is_upper(k) {
                self.q.fetch(k, l);
                let qk = self.q.row(k);
                let sign = if was_upper { -ck } else { ck };
                for (gb, v) in self.g_bar.iter_mut().zip(qk) {
                    *gb += sign * f64::from(*v);
                }
            }
        }
    }

    /// WSS 3; `None` when the maximal violation is below `eps`.
    fn select_working_set(&mut self) -> Option<(usize, usize)> {
        let active = self.active_size;
        let mut gmax = f64::NEG_INFINITY;
        let mut gmax2 = f64::NEG_INFINITY;
        let mut gmax_idx = usize::MAX;
        let mut gmin_idx = usize::MAX;
        let mut obj_diff_min = f64::INFINITY;
        for t in 0..active {
            if self.y[t] > 0.0 {
                if !self.is_upper(t) && -self.g[t] >= gmax {
                    gmax = -self.g[t];
                    gmax_idx = t;
                }
            } else if !self.is_lower(t) && self.g[t] >= gmax {
                gmax = self.g[t];
                gmax_idx = t;
            }
        }
        let i = gmax_idx;
        if i != usize::MAX {
            self.q.fetch(i, active);
            let qi = self.q.row(i);
            let yi = self.y[i];
            let qdi = self.qd[i];
            for (j, &qij) in qi[..active].iter().enumerate() {
                let gj = self.g[j];
                if self.y[j] > 0.0 {
                    if self.status[j] != Status::Lower {
                        let grad_diff = gmax + gj;
                        if gj >= gmax2 {
                            gmax2 = gj;
                        }
                        if grad_diff > 0.0 {
                            let quad = qdi + self.qd[j] - 2.0 * yi * f64::from(qij);
                            let obj_diff = if quad > 0.0 {
                                -(grad_diff * grad_diff) / quad
                            } else {
                                -(grad_diff * grad_diff) / TAU
                            };
                            if obj_diff <= obj_diff_min {
                                gmin_idx = j;
                                obj_diff_min = obj_diff;
                            }
                        }
                    }
                } else if self.status[j] != Status::Upper {
                    let grad_diff = gmax - gj;
                    if -gj >= gmax2 {
                        gmax2 = -gj;
                    }
                    if grad_diff > 0.0 {
                        let quad = qdi + self.qd[j] + 2.0 * yi * f64::from(qij);
                        let obj_diff = if quad > 0.0 {
                            -(grad_diff * grad_diff) / quad
                        } else {
                            -(grad_diff * grad_diff) / TAU
                        };
                        if obj_diff <= obj_diff_min {
                            gmin_idx = j;
                            obj_diff_min = obj_diff;
                        }
                    }
                }
            }
        }
        if gmax + gmax2 < self.eps || gmin_idx == usize::MAX {
            return None;
        }
        Some((gmax_idx, gmin_idx))
    }

    fn be_shrunk(&self, i: usize, gmax1: f64, gmax2: f64) -> bool {
        if self.is_upper(i) {
            if self.y[i] > 0.0 {
                -self.g[i] > gmax1
            } else {
                -self.g[i] > gmax2
            }
        } else if self.is_lower(i) {
            if self.y[i] > 0.0 {
                self.g[i] > gmax2
            } else {
                self.g[i] > gmax1
            }
        } else {
            false
        }
    }

    fn do_shrinking(&mut self) {
        let mut gmax1 = f64::NEG_INFINITY; // max { -y_i G_i | i in I_up }
        let mut gmax2 = f64::NEG_INFINITY; // max { y_i G_i | i in I_low }
        for i in 0..self.active_size {
            if self.y[i] > 0.0 {
                if !self.is_upper(i) {
                    gmax1 = gmax1.max(-self.g[i]);
                }
                if !self.is_lower(i) {
                    gmax2 = gmax2.max(self.g[i]);
                }
            } else {
                if !self.is_upper(i) {
                    gmax2 = gmax2.max(-self.g[i]);
                }
                if !self.is_lower(i) {
                    gmax1 = gmax1.max(self.g[i]);
                }
            }
        }
        if !self.unshrink && gmax1 + gmax2 <= self.eps * 10.0 {
            self.unshrink = true;
            self.reconstruct_gradient();
            self.active_size = self.l;
        }
        let mut i = 0;
        while i < self.active_size {
            if self.be_shrunk(i, gmax1, gmax2) {
                self.active_size -= 1;
                while self.active_size > i {
                    if !self.be_shrunk(self.active_size, gmax1, gmax2) {
                        self.swap_index(i, self.active_size);
                        break;
                    }
                    self.active_size -= 1;
                }
            }
            i += 1;
        }
    }

    fn reconstruct_gradient(&mut self) {
        let (active, l) = (self.active_size, self.l);
        if active == l {
            return;
        }
        for j in active..l {
            self.g[j] = self.g_bar[j] + self.p[j];
        }
        let nr_free = (0..active)
            .filter(|&j| self.status[j] == Status::Free)
            .count();
        if nr_free * l > 2 * active * (l - active) {
            for i in active..l {
                self.q.fetch(i, active);
                let qi = self.q.row(i);
                let mut add = 0.0;
                for (j, &v) in qi[..active].iter().enumerate() {
                    if self.status[j] == Status::Free {
                        add += self.alpha[j] * f64::from(v);
                    }
                }
                self.g[i] += add;
            }
        } else {
            for i in 0..active {
                if self.status[i] == Status::Free {
                    self.q.fetch(i, l);
                    let qi = self.q.row(i);
                    let ai = self.alpha[i];
                    for (g, v) in self.g[active..l].iter_mut().zip(&qi[active..l]) {
                        *g += ai * f64::from(*v);
                    }
                }
            }
        }
    }

    fn calculate_rho(&self) -> f64 {
        let mut nr_free = 0usize;
        let (mut ub, mut lb, mut sum_free) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
        for i in 0..self.active_size {
            let yg = self.y[i] * self.g[i];
            if self.is_upper(i) {
                if self.y[i] < 0.0 {
                    ub = ub.min(yg);
                } else {
                    lb = lb.max(yg);
                }
            } else if self.is_lower(i) {
                if self.y[i] > 0.0 {
                    ub = ub.min(yg);
                } else {
                    lb = lb.max(yg);
                }
            } else {
                nr_free += 1;
                sum_free += yg;
            }
        }
        if nr_free > 0 {
            sum_free / nr_free as f64
        } else {
            (ub + lb) / 2.0
        }
    }
}
