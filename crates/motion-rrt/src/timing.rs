//! Time parameterisation: a joint path becomes a [`Trajectory`] that respects each
//! joint's velocity and acceleration limits.
//!
//! The method is TOPP-RA (Pham and Pham 2018): the geometric path `q(s)` is cut into a
//! grid in `s`; a backward pass computes at each grid point the largest squared path
//! speed `x = sd^2` from which the end can still be reached at rest under the limits
//! (`|q'_j sd| <= v_j`, `|q''_j sd^2 + q'_j sdd| <= a_j`, the path acceleration `sdd`
//! constant per grid interval), and a greedy forward pass then takes the largest
//! admissible acceleration that stays inside those sets. The result is time-optimal
//! along the path up to the grid (constraints are enforced at the grid points; on a
//! [`Curve::Polyline`] they hold exactly everywhere, since `q''` is zero on its
//! segments). Each of the 2-D feasibility problems is solved exactly by bisection on `x`.
//!
//! Two paths are offered: a [`Curve::Polyline`] (exactly the validated segments; the
//! trajectory stops at every corner, since a corner cannot be taken at speed) and a
//! [`Curve::Spline`] (a natural cubic spline through the waypoints, which never stops
//! on the way but must be re-validated: [`free_trajectory`] does that and falls back to
//! the polyline). For the wipe, [`wipe_trajectory`] parameterises the spline by the
//! tool's arc length and caps the path speed at the tool speed, so the tool moves at
//! constant speed (default 0.1 m/s) wherever the joint limits allow it, with
//! limit-respecting ramps at both ends.

use crate::simplify::validate_path;
use crate::tree::dist2;
use crate::{Error, Result};
use tamp_core::{Constraint, JointLimits, MotionValidator};

/// A geometric path `q(s)`, `s` in `[0, length]`.
#[derive(Debug, Clone, PartialEq)]
pub enum Curve {
    /// Straight segments between waypoints; `s` is the joint-space arc length.
    Polyline {
        /// Waypoints.
        points: Vec<Vec<f64>>,
        /// Arc length at each waypoint.
        s: Vec<f64>,
    },
    /// A natural cubic spline through waypoints at the given parameters.
    Spline {
        /// Waypoints.
        points: Vec<Vec<f64>>,
        /// Parameter at each waypoint (strictly increasing).
        s: Vec<f64>,
        /// Second derivatives at the waypoints (per waypoint, per joint).
        m: Vec<Vec<f64>>,
    },
}

fn cumulative(points: &[Vec<f64>]) -> Vec<f64> {
    let mut s = vec![0.0];
    for w in points.windows(2) {
        let last = s[s.len() - 1];
        s.push(last + dist2(&w[0], &w[1]).sqrt());
    }
    s
}

fn check_points(points: &[Vec<f64>]) -> Result<usize> {
    let dof = points.first().map_or(0, Vec::len);
    if points.is_empty() || dof == 0 {
        return Err(Error::BadInput("a path needs at least one state".into()));
    }
    if points
        .iter()
        .any(|p| p.len() != dof || p.iter().any(|x| !x.is_finite()))
    {
        return Err(Error::BadInput(format!(
            "every state needs {dof} finite entries"
        )));
    }
    Ok(dof)
}

/// Removes consecutive duplicates (they carry no geometry and break spline knots).
fn dedup(points: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let mut out: Vec<Vec<f64>> = Vec::with_capacity(points.len());
    for p in points {
        if out.last().is_none_or(|l| dist2(l, p) > 1e-24) {
            out.push(p.clone());
        }
    }
    out
}

impl Curve {
    /// The polyline through `points` (joint-space arc length).
    pub fn polyline(points: &[Vec<f64>]) -> Result<Self> {
        check_points(points)?;
        let points = dedup(points);
        Ok(Curve::Polyline {
            s: cumulative(&points),
            points,
        })
    }

    /// The natural cubic spline through `points` at chord-length parameters.
    pub fn spline(points: &[Vec<f64>]) -> Result<Self> {
        check_points(points)?;
        let points = dedup(points);
        let s = cumulative(&points);
        Self::spline_at(points, s)
    }

    /// The natural cubic spline through `points` at parameters `s` (strictly increasing).
    pub fn spline_at(points: Vec<Vec<f64>>, s: Vec<f64>) -> Result<Self> {
        let dof = check_points(&points)?;
        if s.len() != points.len()
            || s.windows(2)
                .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
        {
            return Err(Error::BadInput(
                "spline parameters must increase strictly".into(),
            ));
        }
        let n = points.len();
        let mut m = vec![vec![0.0; dof]; n];
        if n > 2 {
            // Tridiagonal system for the second derivatives, natural end conditions.
            let k = n - 2;
            let h: Vec<f64> = s.windows(2).map(|w| w[1] - w[0]).collect();
            for j in 0..dof {
                let mut diag = vec![0.0; k];
                let mut rhs = vec![0.0; k];
                let mut upper = vec![0.0; k];
                for i in 0..k {
                    diag[i] = 2.0 * (h[i] + h[i + 1]);
                    upper[i] = h[i + 1];
                    rhs[i] = 6.0
                        * ((points[i + 2][j] - points[i + 1][j]) / h[i + 1]
                            - (points[i + 1][j] - points[i][j]) / h[i]);
                }
                // Thomas algorithm (sub-diagonal entry of row i is h[i]).
                for i in 1..k {
                    let w = h[i] / diag[i - 1];
                    diag[i] -= w * upper[i - 1];
                    rhs[i] -= w * rhs[i - 1];
                }
                let mut x = vec![0.0; k];
                for i in (0..k).rev() {
                    let next = if i + 1 < k { upper[i] * x[i + 1] } else { 0.0 };
                    x[i] = (rhs[i] - next) / diag[i];
                }
                for i in 0..k {
                    m[i + 1][j] = x[i];
                }
            }
        }
        Ok(Curve::Spline { points, s, m })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        match self {
            Curve::Polyline { points, .. } | Curve::Spline { points, .. } => points[0].len(),
        }
    }

    /// Length of the parameter range.
    pub fn length(&self) -> f64 {
        match self {
            Curve::Polyline { s, .. } | Curve::Spline { s, .. } => s[s.len() - 1],
        }
    }

    /// The waypoints.
    pub fn points(&self) -> &[Vec<f64>] {
        match self {
            Curve::Polyline { points, .. } | Curve::Spline { points, .. } => points,
        }
    }

    /// Parameters where the path speed must be zero (interior corners of a polyline).
    pub fn stops(&self) -> Vec<f64> {
        match self {
            Curve::Polyline { points, s } => (1..points.len().saturating_sub(1))
                .filter(|&i| {
                    let (a, b, c) = (&points[i - 1], &points[i], &points[i + 1]);
                    let (la, lb) = (s[i] - s[i - 1], s[i + 1] - s[i]);
                    let cos: f64 = a
                        .iter()
                        .zip(b)
                        .zip(c)
                        .map(|((a, b), c)| (b - a) * (c - b))
                        .sum::<f64>()
                        / (la * lb);
                    cos < 1.0 - 1e-9
                })
                .map(|i| s[i])
                .collect(),
            Curve::Spline { .. } => Vec::new(),
        }
    }

    fn segment(s: &[f64], x: f64) -> usize {
        let n = s.len();
        if n < 2 {
            return 0;
        }
        match s.binary_search_by(|v| v.total_cmp(&x)) {
            Ok(i) => i.min(n - 2),
            Err(i) => i.saturating_sub(1).min(n - 2),
        }
    }

    /// Writes `q(s)`, `q'(s)` and `q''(s)` (right derivatives at polyline corners);
    /// `s` is clamped into the range.
    pub fn eval(&self, x: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64]) {
        match self {
            Curve::Polyline { points, s } => {
                if points.len() == 1 {
                    q.copy_from_slice(&points[0]);
                    dq.fill(0.0);
                    ddq.fill(0.0);
                    return;
                }
                let x = x.clamp(0.0, s[s.len() - 1]);
                let i = Self::segment(s, x);
                let h = s[i + 1] - s[i];
                let t = (x - s[i]) / h;
                for j in 0..q.len() {
                    let (a, b) = (points[i][j], points[i + 1][j]);
                    q[j] = a + t * (b - a);
                    dq[j] = (b - a) / h;
                    ddq[j] = 0.0;
                }
            }
            Curve::Spline { points, s, m } => {
                if points.len() == 1 {
                    q.copy_from_slice(&points[0]);
                    dq.fill(0.0);
                    ddq.fill(0.0);
                    return;
                }
                let x = x.clamp(0.0, s[s.len() - 1]);
                let i = Self::segment(s, x);
                let h = s[i + 1] - s[i];
                let a = (s[i + 1] - x) / h;
                let b = (x - s[i]) / h;
                for j in 0..q.len() {
                    let (y0, y1, m0, m1) = (points[i][j], points[i + 1][j], m[i][j], m[i + 1][j]);
                    q[j] = a * y0
                        + b * y1
                        + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
                    dq[j] = (y1 - y0) / h - (3.0 * a * a - 1.0) / 6.0 * h * m0
                        + (3.0 * b * b - 1.0) / 6.0 * h * m1;
                    ddq[j] = a * m0 + b * m1;
                }
            }
        }
    }
}

/// Parameters of [`parameterize`].
#[derive(Debug, Clone, PartialEq)]
pub struct TimingConfig {
    /// Largest grid spacing in the path parameter.
    pub max_ds: f64,
    /// At least this many grid intervals.
    pub min_intervals: usize,
    /// Upper bound on the path speed `sd` (for the wipe: the tool speed, m/s).
    pub max_path_speed: Option<f64>,
}

impl Default for TimingConfig {
    fn default() -> Self {
        Self {
            max_ds: 0.005,
            min_intervals: 100,
            max_path_speed: None,
        }
    }
}

/// Position, velocity and acceleration of every joint at one instant.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryPoint {
    /// Time from the start (s).
    pub t: f64,
    /// Positions.
    pub q: Vec<f64>,
    /// Velocities.
    pub qd: Vec<f64>,
    /// Accelerations.
    pub qdd: Vec<f64>,
}

/// A time-parameterised path: `q(s(t))` with `s(t)` piecewise quadratic (constant path
/// acceleration between grid points).
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    curve: Curve,
    t: Vec<f64>,
    s: Vec<f64>,
    sd: Vec<f64>,
    u: Vec<f64>,
}

impl Trajectory {
    /// Total duration (s).
    pub fn duration(&self) -> f64 {
        self.t[self.t.len() - 1]
    }

    /// The geometric path.
    pub fn curve(&self) -> &Curve {
        &self.curve
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.curve.dof()
    }

    /// Path parameter, path speed and path acceleration at time `t` (clamped).
    pub fn path_state(&self, t: f64) -> (f64, f64, f64) {
        let t = t.clamp(0.0, self.duration());
        let n = self.t.len();
        if n < 2 {
            return (self.s[0], 0.0, 0.0);
        }
        let i = Curve::segment(&self.t, t);
        let tau = t - self.t[i];
        let (s, sd, u) = (self.s[i], self.sd[i], self.u[i]);
        let s_t = (s + sd * tau + 0.5 * u * tau * tau).clamp(self.s[i], self.s[i + 1]);
        (s_t, (sd + u * tau).max(0.0), u)
    }

    /// Writes positions, velocities and accelerations at time `t` (clamped into
    /// `[0, duration]`). Allocation-free.
    pub fn sample_into(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let (s, sd, sdd) = self.path_state(t);
        self.curve.eval(s, q, qd, qdd);
        for j in 0..q.len() {
            let dq = qd[j];
            qdd[j] = qdd[j] * sd * sd + dq * sdd;
            qd[j] = dq * sd;
        }
    }

    /// Positions, velocities and accelerations at time `t`.
    pub fn sample(&self, t: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let n = self.dof();
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        self.sample_into(t, &mut q, &mut qd, &mut qdd);
        (q, qd, qdd)
    }

    /// The trajectory at its grid points: between two consecutive knots the joints move
    /// at the first one's constant acceleration, so [`sample_knots`] gives the trajectory
    /// back (exactly for a [`Curve::Polyline`], whose grid holds every corner; for a
    /// [`Curve::Spline`] the knots are exact and the motion between them approximate).
    /// The last knot is at rest.
    pub fn knots(&self) -> Vec<TrajectoryPoint> {
        let dof = self.dof();
        let n = self.t.len();
        let (mut q, mut dq, mut ddq) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
        let (mut dq0, mut ddq0) = (vec![0.0; dof], vec![0.0; dof]);
        (0..n)
            .map(|i| {
                // the derivatives of the interval that starts here (right-sided)
                let at = if i + 1 < n {
                    self.s[i] + 1e-9 * (self.s[i + 1] - self.s[i])
                } else {
                    self.s[i]
                };
                self.curve.eval(at, &mut q, &mut dq, &mut ddq);
                let (sd, u) = if i + 1 < n {
                    (self.sd[i], self.u[i])
                } else {
                    (0.0, 0.0)
                };
                self.curve.eval(self.s[i], &mut q, &mut dq0, &mut ddq0);
                TrajectoryPoint {
                    t: self.t[i],
                    q: q.clone(),
                    qd: dq.iter().map(|d| d * sd).collect(),
                    qdd: dq
                        .iter()
                        .zip(&ddq)
                        .map(|(d, dd)| dd * sd * sd + d * u)
                        .collect(),
                }
            })
            .collect()
    }

    /// Samples at `rate` Hz from 0 to the end (the last sample at the duration).
    pub fn sample_at_rate(&self, rate: f64) -> Result<Vec<TrajectoryPoint>> {
        if !(rate.is_finite() && rate > 0.0) {
            return Err(Error::BadInput(format!(
                "rate must be positive, got {rate}"
            )));
        }
        let d = self.duration();
        let n = (d * rate).ceil() as usize;
        let mut out = Vec::with_capacity(n + 1);
        for k in 0..=n {
            let t = (k as f64 / rate).min(d);
            let (q, qd, qdd) = self.sample(t);
            out.push(TrajectoryPoint { t, q, qd, qdd });
            if t >= d {
                break;
            }
        }
        Ok(out)
    }
}

/// Velocity and acceleration limits as two vectors; errors unless all are finite and
/// positive.
fn limit_vectors(limits: &[JointLimits], dof: usize) -> Result<(Vec<f64>, Vec<f64>)> {
    if limits.len() != dof {
        return Err(Error::BadInput(format!(
            "{} limits for {dof} joints",
            limits.len()
        )));
    }
    let ok = |x: f64| x.is_finite() && x > 0.0;
    if let Some(i) = limits
        .iter()
        .position(|l| !ok(l.velocity) || !ok(l.acceleration))
    {
        return Err(Error::BadInput(format!(
            "joint {i} needs finite positive velocity and acceleration limits"
        )));
    }
    Ok((
        limits.iter().map(|l| l.velocity).collect(),
        limits.iter().map(|l| l.acceleration).collect(),
    ))
}

/// Bounds `[lo, hi]` on the path acceleration `u` from the joint acceleration limits
/// at squared speed `x`, given `q'` and `q''` at the grid point.
fn accel_bounds(x: f64, dq: &[f64], ddq: &[f64], amax: &[f64]) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for j in 0..dq.len() {
        let c = ddq[j] * x;
        if dq[j].abs() > 1e-12 {
            let a = (-amax[j] - c) / dq[j];
            let b = (amax[j] - c) / dq[j];
            let (a, b) = if dq[j] > 0.0 { (a, b) } else { (b, a) };
            lo = lo.max(a);
            hi = hi.min(b);
        } else if c.abs() > amax[j] {
            return (1.0, -1.0);
        }
    }
    (lo, hi)
}

/// Time-optimal parameterisation of `curve` under `limits` (TOPP-RA, see the module
/// docs), from rest to rest.
pub fn parameterize(
    curve: Curve,
    limits: &[JointLimits],
    config: &TimingConfig,
) -> Result<Trajectory> {
    let dof = curve.dof();
    let (vmax, amax) = limit_vectors(limits, dof)?;
    if !(config.max_ds.is_finite() && config.max_ds > 0.0) {
        return Err(Error::BadConfig("max_ds must be positive".into()));
    }
    if let Some(v) = config.max_path_speed
        && !(v.is_finite() && v > 0.0)
    {
        return Err(Error::BadConfig("max_path_speed must be positive".into()));
    }
    let length = curve.length();
    if length <= 0.0 {
        return Ok(Trajectory {
            curve,
            t: vec![0.0],
            s: vec![0.0],
            sd: vec![0.0],
            u: vec![0.0],
        });
    }
    // Grid: uniform between the stops, at least `min_intervals` in all.
    let stops = curve.stops();
    let mut breaks = vec![0.0];
    breaks.extend(stops.iter().copied());
    breaks.push(length);
    let ds = config
        .max_ds
        .min(length / config.min_intervals.max(1) as f64);
    let mut grid = vec![0.0];
    let mut is_stop = vec![true];
    for w in breaks.windows(2) {
        // two intervals at least: both ends of a piece are stops, at rest
        let k = ((w[1] - w[0]) / ds).ceil().max(2.0) as usize;
        for i in 1..=k {
            grid.push(w[0] + (w[1] - w[0]) * i as f64 / k as f64);
            is_stop.push(i == k);
        }
    }
    let n = grid.len();
    // Derivatives at each grid point (right-sided), velocity bounds on x.
    let (mut q, mut dq, mut ddq) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
    let mut d1 = vec![0.0; n * dof];
    let mut d2 = vec![0.0; n * dof];
    let mut xmax = vec![0.0; n];
    let cap = config.max_path_speed.map_or(f64::INFINITY, |v| v * v);
    for i in 0..n {
        // Right derivative: evaluate a hair inside the next interval at breaks.
        let at = if i + 1 < n {
            grid[i] + 1e-9 * (grid[i + 1] - grid[i])
        } else {
            grid[i]
        };
        curve.eval(at, &mut q, &mut dq, &mut ddq);
        d1[i * dof..(i + 1) * dof].copy_from_slice(&dq);
        d2[i * dof..(i + 1) * dof].copy_from_slice(&ddq);
        let mut x = cap;
        for j in 0..dof {
            if dq[j].abs() > 1e-12 {
                x = x.min((vmax[j] / dq[j]).powi(2));
            }
            if dq[j].abs() <= 1e-12 && ddq[j].abs() > 1e-12 {
                x = x.min(amax[j] / ddq[j].abs());
            }
        }
        // Interior stops and both ends: at rest.
        xmax[i] = if is_stop[i] || i == 0 { 0.0 } else { x };
    }
    // Backward pass: the largest x from which the end is reachable.
    let mut kmax = vec![0.0; n];
    for i in (0..n - 1).rev() {
        let h = grid[i + 1] - grid[i];
        let (a1, a2) = (&d1[i * dof..(i + 1) * dof], &d2[i * dof..(i + 1) * dof]);
        let feasible = |x: f64| {
            let (lo, hi) = accel_bounds(x, a1, a2, &amax);
            let lo = lo.max(-x / (2.0 * h));
            let hi = hi.min((kmax[i + 1] - x) / (2.0 * h));
            lo <= hi + 1e-12
        };
        let top = xmax[i];
        kmax[i] = if feasible(top) {
            top
        } else {
            let (mut lo, mut hi) = (0.0, top);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if feasible(mid) { lo = mid } else { hi = mid }
            }
            lo
        };
    }
    // Forward pass: the largest admissible acceleration staying controllable.
    let mut x = vec![0.0; n];
    let mut u = vec![0.0; n];
    for i in 0..n - 1 {
        let h = grid[i + 1] - grid[i];
        let (a1, a2) = (&d1[i * dof..(i + 1) * dof], &d2[i * dof..(i + 1) * dof]);
        let (lo, hi) = accel_bounds(x[i], a1, a2, &amax);
        let hi = hi.min((kmax[i + 1] - x[i]) / (2.0 * h));
        let lo = lo.max(-x[i] / (2.0 * h));
        let ui = if hi >= lo {
            hi
        } else {
            lo.min(hi.max(-x[i] / (2.0 * h)))
        };
        u[i] = ui;
        x[i + 1] = (x[i] + 2.0 * h * ui).clamp(0.0, kmax[i + 1]);
        // Keep u consistent with the clamped end speed.
        u[i] = (x[i + 1] - x[i]) / (2.0 * h);
    }
    let sd: Vec<f64> = x.iter().map(|v| v.sqrt()).collect();
    let mut t = vec![0.0; n];
    for i in 0..n - 1 {
        let h = grid[i + 1] - grid[i];
        let v = sd[i] + sd[i + 1];
        if v <= 0.0 {
            return Err(Error::BadInput(format!(
                "the path cannot be traversed at s = {:.4} (zero admissible speed)",
                grid[i]
            )));
        }
        t[i + 1] = t[i] + 2.0 * h / v;
    }
    Ok(Trajectory {
        curve,
        t,
        s: grid,
        sd,
        u,
    })
}

/// A trajectory for a free (collision-checked) joint path: the cubic spline through the
/// waypoints when `validator` accepts it (densely re-checked, every `check_step` in
/// joint space), otherwise the polyline, which stops at each corner.
pub fn free_trajectory(
    path: &[Vec<f64>],
    limits: &[JointLimits],
    validator: &dyn MotionValidator,
    config: &TimingConfig,
) -> Result<Trajectory> {
    check_points(path)?;
    let poly = Curve::polyline(path)?;
    if poly.points().len() > 2 {
        let spline = Curve::spline(path)?;
        let dof = spline.dof();
        let len = spline.length();
        let k = ((len / 0.02).ceil() as usize).max(8);
        let mut dense = Vec::with_capacity(k + 1);
        let (mut q, mut d1, mut d2) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
        for i in 0..=k {
            spline.eval(len * i as f64 / k as f64, &mut q, &mut d1, &mut d2);
            dense.push(q.clone());
        }
        let within = dense
            .iter()
            .all(|q| q.iter().zip(limits).all(|(x, l)| l.contains(*x)));
        if within && validate_path(&dense, validator).0 {
            return parameterize(spline, limits, config);
        }
    }
    parameterize(poly, limits, config)
}

/// A trajectory for a wiping path: the spline through `path` parameterised by the tool
/// point's arc length (`tool_position(q)` gives it), its path speed capped at `speed`
/// (m/s), so that the tool moves at that constant speed wherever the joint limits
/// allow, from rest to rest.
pub fn wipe_trajectory(
    path: &[Vec<f64>],
    tool_position: impl Fn(&[f64]) -> Result<nalgebra::Vector3<f64>>,
    limits: &[JointLimits],
    speed: f64,
    config: &TimingConfig,
) -> Result<Trajectory> {
    check_points(path)?;
    if !(speed.is_finite() && speed > 0.0) {
        return Err(Error::BadConfig(format!(
            "speed must be positive, got {speed}"
        )));
    }
    let points = dedup(path);
    let mut s = vec![0.0];
    let mut prev = tool_position(&points[0])?;
    let mut kept = vec![points[0].clone()];
    for q in &points[1..] {
        let p = tool_position(q)?;
        let d = (p - prev).norm();
        if d > 1e-12 {
            s.push(s[s.len() - 1] + d);
            kept.push(q.clone());
            prev = p;
        }
    }
    if kept.len() < 2 {
        return parameterize(Curve::polyline(&kept)?, limits, config);
    }
    let curve = Curve::spline_at(kept, s)?;
    let cfg = TimingConfig {
        max_path_speed: Some(config.max_path_speed.map_or(speed, |v| v.min(speed))),
        ..config.clone()
    };
    parameterize(curve, limits, &cfg)
}

/// The minimum-jerk blend `10 s^3 - 15 s^4 + 6 s^5` of `s` clamped into `[0, 1]`: 0 to 1
/// with zero velocity and acceleration at both ends.
///
/// ```
/// use motion_rrt::timing::min_jerk;
/// assert_eq!(min_jerk(0.0), 0.0);
/// assert!((min_jerk(0.5) - 0.5).abs() < 1e-12);
/// assert_eq!(min_jerk(3.0), 1.0);
/// ```
pub fn min_jerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

/// Distance along a path of length `len` at time `t` for cruise speed `v` with
/// cosine-blended acceleration over `ta` at both ends (rest to rest); the whole move
/// takes `len / v + ta`. `t` is clamped into that range.
///
/// ```
/// use motion_rrt::timing::cruise;
/// let (len, v, ta) = (0.5, 0.1, 0.25);
/// assert_eq!(cruise(0.0, len, v, ta), 0.0);
/// assert!((cruise(len / v + ta, len, v, ta) - len).abs() < 1e-12);
/// ```
pub fn cruise(t: f64, len: f64, v: f64, ta: f64) -> f64 {
    let total = len / v + ta;
    let t = t.clamp(0.0, total);
    let blend = |u: f64| {
        v * (u / 2.0 - ta / (2.0 * std::f64::consts::PI) * (std::f64::consts::PI * u / ta).sin())
    };
    if t < ta {
        blend(t)
    } else if t <= total - ta {
        v * ta / 2.0 + v * (t - ta)
    } else {
        len - blend(total - t)
    }
}

/// Writes positions, velocities and accelerations at time `t` of the trajectory through
/// `knots` (times increasing) that moves at each knot's acceleration until the next:
/// `q(t) = q_i + qd_i (t - t_i) + qdd_i (t - t_i)^2 / 2` for `t_i <= t < t_(i+1)`.
/// Before the first knot it is at the first knot's position; from the last knot on, at
/// rest at the last knot's position. Allocation-free; the knots must be checked
/// beforehand (same length, finite, times increasing).
///
/// ```
/// use motion_rrt::timing::{TrajectoryPoint, sample_knots};
/// let k = |t: f64, q: f64, qd: f64, qdd: f64| TrajectoryPoint { t, q: vec![q], qd: vec![qd], qdd: vec![qdd] };
/// // accelerate at 2 rad/s^2 for 1 s, then brake
/// let knots = [k(0.0, 0.0, 0.0, 2.0), k(1.0, 1.0, 2.0, -2.0), k(2.0, 2.0, 0.0, 0.0)];
/// let (mut q, mut qd, mut qdd) = ([0.0], [0.0], [0.0]);
/// sample_knots(&knots, 0.5, &mut q, &mut qd, &mut qdd);
/// assert!((q[0] - 0.25).abs() < 1e-12 && (qd[0] - 1.0).abs() < 1e-12);
/// sample_knots(&knots, 5.0, &mut q, &mut qd, &mut qdd);
/// assert_eq!((q[0], qd[0], qdd[0]), (2.0, 0.0, 0.0));
/// ```
pub fn sample_knots(
    knots: &[TrajectoryPoint],
    t: f64,
    q: &mut [f64],
    qd: &mut [f64],
    qdd: &mut [f64],
) {
    let Some(last) = knots.last() else {
        return;
    };
    if t >= last.t || knots.len() == 1 {
        q.copy_from_slice(&last.q);
        qd.fill(0.0);
        qdd.fill(0.0);
        return;
    }
    let i = knots.partition_point(|k| k.t <= t).saturating_sub(1);
    let k = &knots[i];
    let tau = (t - k.t).max(0.0);
    for j in 0..q.len() {
        q[j] = k.q[j] + k.qd[j] * tau + 0.5 * k.qdd[j] * tau * tau;
        qd[j] = k.qd[j] + k.qdd[j] * tau;
        qdd[j] = k.qdd[j];
    }
}

/// Largest ratio of |velocity| / limit and |acceleration| / limit over samples taken at
/// `rate` Hz (1.0 means at the limit).
pub fn limit_usage(traj: &Trajectory, limits: &[JointLimits], rate: f64) -> Result<(f64, f64)> {
    let mut v: f64 = 0.0;
    let mut a: f64 = 0.0;
    for p in traj.sample_at_rate(rate)? {
        for (j, l) in limits.iter().enumerate() {
            v = v.max(p.qd[j].abs() / l.velocity);
            a = a.max(p.qdd[j].abs() / l.acceleration);
        }
    }
    Ok((v, a))
}

/// Largest constraint residual `|F|_inf` over samples at `rate` Hz.
pub fn max_residual(traj: &Trajectory, c: &dyn Constraint, rate: f64) -> Result<f64> {
    let mut f = vec![0.0; c.co_dim()];
    let mut r: f64 = 0.0;
    for p in traj.sample_at_rate(rate)? {
        c.residual(&p.q, &mut f);
        r = r.max(f.iter().fold(0.0f64, |m, x| m.max(x.abs())));
    }
    Ok(r)
}
