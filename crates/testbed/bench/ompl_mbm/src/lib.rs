//! C ABI over the project's MotionBenchMaker problems, for the like-for-like comparison
//! with OMPL's RRTConnect in one process (`main.cpp`, declarations in `ompl_mbm.h`).
//!
//! A scene handle holds, per problem that is valid in our model (start collision-free
//! and at least one goal collision-free, exactly as `cargo xtask bench-mbm` counts
//! them), the problem's world and three checkers built as `bench-mbm` builds them:
//! - the planning `ArmChecker` (padding 2.5 mm, resolution 5 mm): [`mbm_is_valid`] is
//!   its `is_valid` (joint limits and collision), the state check OMPL calls;
//! - the `BatchChecker` made from it, with which [`mbm_plan_ours`] runs our
//!   `RrtConnect` (range 1.0, seeded `Pcg64`, timeout) exactly as `bench-mbm` does;
//! - the fine checker (no padding, 0.5 mm) of `bench-mbm`'s independent re-check
//!   ([`mbm_fine_check`]), used on both planners' paths.
//!
//! No panic crosses the ABI: every entry point runs under `catch_unwind` and reports
//! failure by its return value; [`mbm_last_error`] gives the message.

#![allow(unsafe_code)]

use anyhow::{Context, Result, anyhow, bail};
use geom_gjk::{ArmChecker, BatchChecker, CheckerOptions};
use motion_rrt::{RrtConnect, RrtConnectConfig};
use rand::SeedableRng;
use rand_pcg::Pcg64;
use std::cell::RefCell;
use std::collections::VecDeque;
use std::ffi::{CStr, CString, c_char, c_int};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};
use tamp_core::planning::BoxSampler;
use tamp_core::{
    MotionCheck, MotionPlanner, MotionValidator, Problem, StateValidator, Termination,
};
use testbed::mbm::{ProblemFile, fine_check, panda, world_for};

/// Segment resolution of the planning validator (m), as `bench-mbm`'s default.
pub const RESOLUTION: f64 = 0.005;
/// Padding of the planning validator (m): half the resolution, as `bench-mbm`.
pub const PADDING: f64 = 0.5 * RESOLUTION;
/// RRT-Connect range (rad), as `bench-mbm`'s default.
pub const RANGE: f64 = 1.0;

/// One problem valid in our model.
struct Valid {
    index: usize,
    /// `MbmProblem::seed(0, position)`: the run's seed plus this is the problem's.
    seed_offset: u64,
    start: Vec<f64>,
    /// Every goal of the file (our planner gets them all, as in `bench-mbm`).
    goals: Vec<Vec<f64>>,
    /// The goals valid in our model (OMPL's `GoalStates`).
    valid_goals: Vec<Vec<f64>>,
    checker: ArmChecker,
    clearance: BatchChecker,
    fine: ArmChecker,
}

/// A loaded scene (opaque to C).
pub struct Scene {
    name: CString,
    dof: usize,
    lower: Vec<f64>,
    upper: Vec<f64>,
    total: usize,
    marked_invalid: usize,
    problems: Vec<Valid>,
    planner: RrtConnect<BoxSampler>,
}

/// What one run of our planner gave (filled by [`mbm_plan_ours`]).
#[repr(C)]
#[derive(Debug, Default, Clone, Copy)]
pub struct OursResult {
    /// 1 when a path was found within the timeout.
    pub solved: c_int,
    /// Planning time (the `solve` call only), microseconds.
    pub plan_us: f64,
    /// Waypoints of the raw path (0 when unsolved).
    pub waypoints: usize,
    /// States the batch checker evaluated (bounded and exact) in this run.
    pub states: u64,
    /// Segments of the raw path failing the fine check (-1: not checked).
    pub fine_failures: i64,
}

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

fn set_error(e: &anyhow::Error) {
    let msg = format!("{e:#}").replace('\0', " ");
    LAST_ERROR.with(|l| *l.borrow_mut() = CString::new(msg).unwrap_or_default());
}

/// Runs `f` with panics caught; an error or panic is recorded and gives `fail`.
fn guard<T>(fail: T, f: impl FnOnce() -> Result<T>) -> T {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(v)) => v,
        Ok(Err(e)) => {
            set_error(&e);
            fail
        }
        Err(_) => {
            set_error(&anyhow!("panic in the Rust side"));
            fail
        }
    }
}

impl Scene {
    /// Loads a problem file and builds every valid problem's checkers.
    pub fn load(path: &Path) -> Result<Self> {
        let (robot, names) = panda(&testbed::repo_root())?;
        let file = ProblemFile::load(path, &names)?;
        let limits = robot.kinematics().joint_limits().to_vec();
        let dof = limits.len();
        let mut problems = Vec::new();
        let mut marked_invalid = 0;
        for (k, p) in file.problems.iter().enumerate() {
            if !p.valid {
                marked_invalid += 1;
                continue;
            }
            if p.start.len() != dof || p.goals.iter().any(|g| g.len() != dof) {
                bail!("problem {}: configurations must have {dof} values", p.index);
            }
            let (world, id) = world_for(p, &robot)?;
            let options = CheckerOptions::default()
                .with_resolution(RESOLUTION)
                .with_padding(PADDING);
            let checker = ArmChecker::new(&world, id, options)?;
            let clearance = BatchChecker::from_checker(&checker)?;
            let fine = ArmChecker::new(
                &world,
                id,
                CheckerOptions::default().with_resolution(RESOLUTION / 10.0),
            )?;
            if !clearance.is_valid(&p.start) || !p.goals.iter().any(|g| clearance.is_valid(g)) {
                continue;
            }
            let valid_goals = p
                .goals
                .iter()
                .filter(|g| checker.is_valid(g))
                .cloned()
                .collect();
            problems.push(Valid {
                index: p.index,
                seed_offset: p.seed(0, k),
                start: p.start.clone(),
                goals: p.goals.clone(),
                valid_goals,
                checker,
                clearance,
                fine,
            });
        }
        let cfg = RrtConnectConfig {
            range: RANGE,
            ..Default::default()
        };
        let planner = RrtConnect::new(BoxSampler::new(limits.clone()), cfg)?;
        Ok(Self {
            name: CString::new(file.scene.replace('\0', " "))?,
            dof,
            lower: limits.iter().map(|l| l.lower).collect(),
            upper: limits.iter().map(|l| l.upper).collect(),
            total: file.problems.len(),
            marked_invalid,
            problems,
            planner,
        })
    }

    fn problem(&self, i: usize) -> Result<&Valid> {
        self.problems
            .get(i)
            .ok_or_else(|| anyhow!("problem {i} of {}", self.problems.len()))
    }

    /// Plans problem `i` with our RRT-Connect and `validator` (the batch checker:
    /// exactly as `bench-mbm` does); `check` runs the fine check on the raw path (not
    /// timed).
    pub fn plan_ours(
        &mut self,
        i: usize,
        seed: u64,
        timeout: Duration,
        check: bool,
        validator: Validator,
    ) -> Result<OursResult> {
        let p = self
            .problems
            .get(i)
            .ok_or_else(|| anyhow!("problem {i} of {}", self.problems.len()))?;
        let problem = Problem {
            start: p.start.clone(),
            goals: p.goals.clone(),
        };
        let seed = seed.wrapping_add(p.seed_offset);
        let discrete = OmplOrder::new(&p.checker);
        let v: &dyn MotionValidator = match validator {
            Validator::Batch => &p.clearance,
            Validator::OmplOrder => &discrete,
        };
        let before = p.clearance.states_checked();
        let mut rng = Pcg64::seed_from_u64(seed);
        self.planner.clear();
        let term = Termination::timeout(timeout);
        let t0 = Instant::now();
        let r = self.planner.solve(&problem, v, &term, &mut rng);
        let plan_us = t0.elapsed().as_secs_f64() * 1e6;
        let after = p.clearance.states_checked();
        let states = match validator {
            Validator::Batch => (after.0 + after.1).saturating_sub(before.0 + before.1),
            Validator::OmplOrder => discrete.states(),
        };
        let mut out = OursResult {
            solved: 0,
            plan_us,
            waypoints: 0,
            states,
            fine_failures: -1,
        };
        if let Ok(sol) = r {
            out.solved = 1;
            out.waypoints = sol.path.len();
            if check {
                out.fine_failures = i64::try_from(fine_check(&sol.path, &p.fine)?)?;
            }
        }
        Ok(out)
    }
}

/// The motion validator our planner runs with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Validator {
    /// `geom_gjk::BatchChecker` (bench-mbm's default): segments certified by
    /// distance lower bounds.
    Batch,
    /// [`OmplOrder`] over the planning `ArmChecker`: the states OMPL's
    /// `DiscreteMotionValidator` checks, in its order.
    OmplOrder,
}

/// OMPL's `DiscreteMotionValidator` in Rust over the planning `ArmChecker`: a segment
/// of joint-space length `d` is split into `ceil(d / step)` pieces with
/// `step = resolution / ||reach||_2` (the same step the C++ side gives OMPL); the end
/// state is checked first, then the interior states in OMPL's breadth-first bisection
/// order (its queue of index ranges). The start state is taken as valid, as OMPL does.
/// So our planner does the same kind and number of checks as OMPL's, and the
/// comparison shows the planners' own overhead.
pub struct OmplOrder<'a> {
    checker: &'a ArmChecker,
    step: f64,
    states: AtomicU64,
}

/// `OmplOrder`'s interpolated state and queue of index ranges still to bisect.
type OrderScratch = (Vec<f64>, VecDeque<(usize, usize)>);

thread_local! {
    /// Kept between calls, so that checks do not allocate.
    static ORDER_SCRATCH: RefCell<OrderScratch> =
        RefCell::new((Vec::with_capacity(16), VecDeque::with_capacity(64)));
}

impl<'a> OmplOrder<'a> {
    /// The validator over `checker`, with `step = resolution / ||reach||_2`.
    pub fn new(checker: &'a ArmChecker) -> Self {
        let norm = checker
            .joint_reach()
            .iter()
            .map(|r| r * r)
            .sum::<f64>()
            .sqrt();
        Self {
            checker,
            step: checker.options().resolution / norm,
            states: AtomicU64::new(0),
        }
    }

    /// The longest joint-space (L2) distance between two checked states (rad).
    pub fn step(&self) -> f64 {
        self.step
    }

    /// States checked so far.
    pub fn states(&self) -> u64 {
        self.states.load(Ordering::Relaxed)
    }
}

impl StateValidator for OmplOrder<'_> {
    fn dof(&self) -> usize {
        self.checker.dof()
    }
    fn is_valid(&self, q: &[f64]) -> bool {
        self.states.fetch_add(1, Ordering::Relaxed);
        self.checker.is_valid(q)
    }
}

impl MotionValidator for OmplOrder<'_> {
    fn check_motion(&self, a: &[f64], b: &[f64]) -> MotionCheck {
        let invalid = MotionCheck::Invalid { last_valid: 0.0 };
        let n = self.checker.dof();
        if a.len() != n || b.len() != n || !self.is_valid(b) {
            return invalid;
        }
        let d = a
            .iter()
            .zip(b)
            .map(|(x, y)| (y - x) * (y - x))
            .sum::<f64>()
            .sqrt();
        let nd = (d / self.step).ceil();
        if !nd.is_finite() {
            return invalid;
        }
        let nd = nd as usize;
        if nd < 2 {
            return MotionCheck::Valid;
        }
        ORDER_SCRATCH.with(|cell| {
            let Ok(mut scratch) = cell.try_borrow_mut() else {
                return invalid;
            };
            let (q, queue) = &mut *scratch;
            q.clear();
            q.resize(n, 0.0);
            queue.clear();
            queue.push_back((1, nd - 1));
            while let Some((x, y)) = queue.pop_front() {
                let mid = (x + y) / 2;
                let t = mid as f64 / nd as f64;
                for k in 0..n {
                    q[k] = a[k] + t * (b[k] - a[k]);
                }
                if !self.is_valid(q) {
                    return invalid;
                }
                if x < mid {
                    queue.push_back((x, mid - 1));
                }
                if y > mid {
                    queue.push_back((mid + 1, y));
                }
            }
            MotionCheck::Valid
        })
    }
}

/// Reads `n` values from a C array.
///
/// # Safety
/// `ptr` must be null or point to `n` readable `f64`s.
unsafe fn slice<'a>(ptr: *const f64, n: usize) -> Result<&'a [f64]> {
    if ptr.is_null() {
        bail!("null array");
    }
    // SAFETY: non-null, and the caller promises `n` readable values.
    Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
}

/// Writes `v` to a C array of `v.len()` values.
///
/// # Safety
/// `ptr` must be null or point to `v.len()` writable `f64`s.
unsafe fn write(ptr: *mut f64, v: &[f64]) -> Result<()> {
    if ptr.is_null() {
        bail!("null array");
    }
    // SAFETY: non-null, and the caller promises room for `v.len()` values.
    unsafe { std::ptr::copy_nonoverlapping(v.as_ptr(), ptr, v.len()) };
    Ok(())
}

/// # Safety
/// `s` must be null or a handle from [`mbm_open`] not yet closed.
unsafe fn scene<'a>(s: *const Scene) -> Result<&'a Scene> {
    // SAFETY: the caller passes a live handle or null.
    unsafe { s.as_ref() }.ok_or_else(|| anyhow!("null scene"))
}

/// The message of the last failed call on this thread (empty when none); valid until
/// the next failing call on this thread.
#[unsafe(no_mangle)]
pub extern "C" fn mbm_last_error() -> *const c_char {
    LAST_ERROR.with(|l| l.borrow().as_ptr())
}

/// Loads a problem file (null on failure: see [`mbm_last_error`]).
///
/// # Safety
/// `path` must be a NUL-terminated string.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mbm_open(path: *const c_char) -> *mut Scene {
    guard(std::ptr::null_mut(), || {
        if path.is_null() {
            bail!("null path");
        }
        // SAFETY: the caller passes a NUL-terminated string.
        let path = unsafe { CStr::from_ptr(path) }.to_str()?;
        let s = Scene::load(Path::new(path)).with_context(|| format!("loading {path}"))?;
        Ok(Box::into_raw(Box::new(s)))
    })
}

/// Frees a scene (null is ignored).
///
/// # Safety
/// `s` must be null or a handle from [`mbm_open`], closed once.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mbm_close(s: *mut Scene) {
    if !s.is_null() {
        // SAFETY: a handle from `mbm_open`, not yet freed.
        let b = unsafe { Box::from_raw(s) };
        let _ = catch_unwind(AssertUnwindSafe(move || drop(b)));
    }
}

/// The scene's name (owned by the scene).
///
/// # Safety
/// `s` must be a live handle from [`mbm_open`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mbm_scene_name(s: *const Scene) -> *const c_char {
    // SAFETY: forwarded contract.
    guard(std::ptr::null(), || Ok(unsafe { scene(s) }?.name.as_ptr()))
}

/// Counts: `total` problems in the file, `marked_invalid` by the file, `valid` in our
/// model (the problems `0 .. valid` of the other calls). Returns 0, or -1 on error.
///
/// # Safety
/// `s` must be a live handle; the out pointers writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mbm_counts(
    s: *const Scene,
    total: *mut usize,
    marked_invalid: *mut usize,
    valid: *mut usize,
) -> c_int {
    guard(-1, || {
        // SAFETY: forwarded contract.
        let s = unsafe { scene(s) }?;
        if total.is_null() || marked_invalid.is_null() || valid.is_null() {
            bail!("null output");
        }
        // SAFETY: non-null and writable by contract.
        unsafe {
            *total = s.total;
            *marked_invalid = s.marked_invalid;
            *valid = s.problems.len();
        }
        Ok(0)
    })
}

/// Degrees of freedom (0 on error).
///
/// # Safety
/// `s` must be a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mbm_dof(s: *const Scene) -> usize {
    // SAFETY: forwarded contract.
    guard(0, || Ok(unsafe { scene(s) }?.dof))
}

/// Joint limits into `lower` and `upper` (`dof` values each). 0, or -1 on error.
///
/// # Safety
/// `s` must be a live handle; `lower` and `upper` room for `dof` values each.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mbm_limits(s: *const Scene, lower: *mut f64, upper: *mut f64) -> c_int {
    guard(-1, || {
        // SAFETY: forwarded contract.
        let s = unsafe { scene(s) }?;
        unsafe {
            write(lower, &s.lower)?;
            write(upper, &s.upper)?;
        }
        Ok(0)
    })
}

/// The benchmark index of problem `i` (0 on error).
///
/// # Safety
/// `s` must be a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mbm_index(s: *const Scene, i: usize) -> usize {
    // SAFETY: forwarded contract.
    guard(0, || Ok(unsafe { scene(s) }?.problem(i)?.index))
}

/// The start of problem `i` into `q` (`dof` values). 0, or -1 on error.
///
/// # Safety
/// `s` must be a live handle; `q` room for `dof` values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mbm_start(s: *const Scene, i: usize, q: *mut f64) -> c_int {
    guard(-1, || {
        // SAFETY: forwarded contract.
        let p = unsafe { scene(s) }?.problem(i)?;
        unsafe { write(q, &p.start) }?;
        Ok(0)
    })
}

/// Number of goals of problem `i` valid in our model (what OMPL plans to).
///
/// # Safety
/// `s` must be a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mbm_num_valid_goals(s: *const Scene, i: usize) -> usize {
    // SAFETY: forwarded contract.
    guard(0, || Ok(unsafe { scene(s) }?.problem(i)?.valid_goals.len()))
}

/// Valid goal `g` of problem `i` into `q` (`dof` values). 0, or -1 on error.
///
/// # Safety
/// `s` must be a live handle; `q` room for `dof` values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mbm_valid_goal(s: *const Scene, i: usize, g: usize, q: *mut f64) -> c_int {
    guard(-1, || {
        // SAFETY: forwarded contract.
        let p = unsafe { scene(s) }?.problem(i)?;
        let goal = p
            .valid_goals
            .get(g)
            .ok_or_else(|| anyhow!("goal {g} of {}", p.valid_goals.len()))?;
        unsafe { write(q, goal) }?;
        Ok(0)
    })
}

/// The planning checker's per-joint reach (`ArmChecker::joint_reach`, m per rad) into
/// `r` (`dof` values): no robot point moves more than `sum_j |dq_j| r_j` along a
/// straight joint-space segment. 0, or -1 on error.
///
/// # Safety
/// `s` must be a live handle; `r` room for `dof` values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mbm_reach(s: *const Scene, i: usize, r: *mut f64) -> c_int {
    guard(-1, || {
        // SAFETY: forwarded contract.
        let p = unsafe { scene(s) }?.problem(i)?;
        unsafe { write(r, p.checker.joint_reach()) }?;
        Ok(0)
    })
}

/// The planning resolution (m); the padding (m) into `padding` unless it is null.
///
/// # Safety
/// `padding` must be null or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mbm_resolution(padding: *mut f64) -> f64 {
    if !padding.is_null() {
        // SAFETY: non-null and writable by contract.
        unsafe { *padding = PADDING };
    }
    RESOLUTION
}

/// The exact planning state check of problem `i` (`ArmChecker::is_valid`: limits and
/// collision with 2.5 mm padding): 1 valid, 0 invalid, -1 on error.
///
/// # Safety
/// `s` must be a live handle; `q` must point to `dof` values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mbm_is_valid(s: *const Scene, i: usize, q: *const f64) -> c_int {
    guard(-1, || {
        // SAFETY: forwarded contract.
        let s = unsafe { scene(s) }?;
        let p = s.problem(i)?;
        let q = unsafe { slice(q, s.dof) }?;
        Ok(c_int::from(p.checker.is_valid(q)))
    })
}

/// Plans problem `i` with our RRT-Connect (range 1.0) and the batch checker, with
/// the seed `seed + index` as `bench-mbm`, up to `timeout_s` seconds; `check != 0`
/// fine-checks the raw path (after the timing). 0, or -1 on error.
///
/// # Safety
/// `s` must be a live handle from [`mbm_open`], not used by another thread; `out`
/// writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mbm_plan_ours(
    s: *mut Scene,
    i: usize,
    seed: u64,
    timeout_s: f64,
    check: c_int,
    out: *mut OursResult,
) -> c_int {
    // SAFETY: forwarded contract.
    unsafe { plan(s, i, seed, timeout_s, check, Validator::Batch, out) }
}

/// As [`mbm_plan_ours`], with [`OmplOrder`] (OMPL's discrete motion check over the
/// same `ArmChecker`) instead of the batch checker.
///
/// # Safety
/// As [`mbm_plan_ours`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mbm_plan_ours_ompl_order(
    s: *mut Scene,
    i: usize,
    seed: u64,
    timeout_s: f64,
    check: c_int,
    out: *mut OursResult,
) -> c_int {
    // SAFETY: forwarded contract.
    unsafe { plan(s, i, seed, timeout_s, check, Validator::OmplOrder, out) }
}

/// # Safety
/// As [`mbm_plan_ours`].
unsafe fn plan(
    s: *mut Scene,
    i: usize,
    seed: u64,
    timeout_s: f64,
    check: c_int,
    validator: Validator,
    out: *mut OursResult,
) -> c_int {
    guard(-1, || {
        // SAFETY: a live handle used by this thread only.
        let s = unsafe { s.as_mut() }.ok_or_else(|| anyhow!("null scene"))?;
        if out.is_null() {
            bail!("null output");
        }
        let timeout = Duration::try_from_secs_f64(timeout_s)?;
        let r = s.plan_ours(i, seed, timeout, check != 0, validator)?;
        // SAFETY: non-null and writable by contract.
        unsafe { *out = r };
        Ok(0)
    })
}

/// The fine check of `bench-mbm` (no padding, a tenth of the resolution, every state
/// of every segment, limits included) on a path of `n` waypoints (`n * dof` values,
/// row-major) for problem `i`: the number of segments with an invalid state, or -1 on
/// error.
///
/// # Safety
/// `s` must be a live handle; `path` must point to `n * dof` values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mbm_fine_check(
    s: *const Scene,
    i: usize,
    path: *const f64,
    n: usize,
) -> i64 {
    guard(-1, || {
        // SAFETY: forwarded contract.
        let s = unsafe { scene(s) }?;
        let p = s.problem(i)?;
        let len = n
            .checked_mul(s.dof)
            .ok_or_else(|| anyhow!("path too long"))?;
        let flat = unsafe { slice(path, len) }?;
        let path: Vec<Vec<f64>> = flat.chunks(s.dof).map(<[f64]>::to_vec).collect();
        Ok(i64::try_from(fine_check(&path, &p.fine)?)?)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table_pick() -> CString {
        let p = testbed::repo_root().join("../shared/bench/mbm/panda_table_pick.json");
        assert!(
            p.exists(),
            "{} is not here: this test needs ../shared beside the checkout",
            p.display()
        );
        CString::new(p.to_str().unwrap_or_default()).unwrap_or_default()
    }

    #[test]
    fn the_abi_loads_plans_and_checks() {
        let path = table_pick();
        unsafe {
            let s = mbm_open(path.as_ptr());
            assert!(!s.is_null());
            let (mut total, mut bad, mut valid) = (0, 0, 0);
            assert_eq!(mbm_counts(s, &mut total, &mut bad, &mut valid), 0);
            assert_eq!(total, 100);
            assert!(valid > 50 && valid + bad <= total, "{valid} valid");
            assert_eq!(mbm_dof(s), 7);
            let mut q = [0.0; 7];
            assert_eq!(mbm_start(s, 0, q.as_mut_ptr()), 0);
            assert_eq!(mbm_is_valid(s, 0, q.as_ptr()), 1);
            assert!(mbm_num_valid_goals(s, 0) >= 1);
            let mut g = [0.0; 7];
            assert_eq!(mbm_valid_goal(s, 0, 0, g.as_mut_ptr()), 0);
            assert_eq!(mbm_is_valid(s, 0, g.as_ptr()), 1);
            // Out of the limits: invalid; out of range problem: an error, not a panic.
            let far = [10.0; 7];
            assert_eq!(mbm_is_valid(s, 0, far.as_ptr()), 0);
            assert_eq!(mbm_is_valid(s, valid, q.as_ptr()), -1);
            assert!(
                CStr::from_ptr(mbm_last_error())
                    .to_string_lossy()
                    .contains("problem")
            );
            assert_eq!(mbm_is_valid(s, 0, std::ptr::null()), -1);
            let mut r = [0.0; 7];
            assert_eq!(mbm_reach(s, 0, r.as_mut_ptr()), 0);
            assert!(r.iter().all(|x| *x > 0.0 && *x < 2.0), "{r:?}");
            let mut out = OursResult::default();
            assert_eq!(mbm_plan_ours(s, 0, 1, 1.0, 1, &mut out), 0);
            assert_eq!(out.solved, 1);
            assert_eq!(out.fine_failures, 0);
            assert!(out.waypoints >= 2 && out.states > 0 && out.plan_us > 0.0);
            // The same seed, the same work.
            let mut again = OursResult::default();
            assert_eq!(mbm_plan_ours(s, 0, 1, 1.0, 0, &mut again), 0);
            assert_eq!((again.waypoints, again.states), (out.waypoints, out.states));
            assert_eq!(again.fine_failures, -1);
            // The straight start-goal segment: the fine check counts it as one segment,
            // and a path through the far state fails it.
            let line = [q, g].concat();
            assert!(mbm_fine_check(s, 0, line.as_ptr(), 2) >= 0);
            let bent = [q, far, g].concat();
            assert_eq!(mbm_fine_check(s, 0, bent.as_ptr(), 3), 2);
            assert_eq!(mbm_plan_ours(s, 0, 1, -1.0, 0, &mut out), -1);
            let mut discrete = OursResult::default();
            assert_eq!(mbm_plan_ours_ompl_order(s, 0, 1, 1.0, 1, &mut discrete), 0);
            assert_eq!((discrete.solved, discrete.fine_failures), (1, 0));
            assert!(discrete.states > 0);
            // OMPL's scheme checks the end state and every interior state once.
            let sc = &*s;
            let check = OmplOrder::new(&sc.problems[0].checker);
            let mut b = q;
            b[5] += 0.05;
            assert!(check.is_valid(&b));
            let before = check.states();
            assert!(check.check_motion(&q, &b).is_valid());
            let nd = (0.05 / check.step()).ceil() as u64;
            assert!(nd >= 2, "{nd} pieces");
            assert_eq!(check.states() - before, nd);
            assert!(!check.check_motion(&q, &far).is_valid());
            mbm_close(s);
            let missing = CString::new("/nonexistent.json").unwrap_or_default();
            assert!(mbm_open(missing.as_ptr()).is_null());
            assert!(
                CStr::from_ptr(mbm_last_error())
                    .to_string_lossy()
                    .contains("nonexistent")
            );
        }
    }
}
