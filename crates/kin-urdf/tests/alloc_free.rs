//! The hot paths do not touch the heap: a counting global allocator (this test binary
//! only) sees no allocation on this thread after a warm-up call.
#![allow(unsafe_code)] // implementing GlobalAlloc is unsafe by definition

mod common;

use nalgebra::{DMatrix, DVector, Matrix6xX};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use tamp_core::{Dynamics, Kinematics, Pose};

struct Counting;

thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_in(f: impl FnOnce()) -> usize {
    let before = ALLOCS.with(Cell::get);
    f();
    ALLOCS.with(Cell::get) - before
}

#[test]
fn kinematics_and_dynamics_do_not_allocate() {
    let m = common::asset_model("panda");
    let n = m.dof();
    let tool = m.num_links() - 1;
    let q: Vec<f64> = m
        .joint_limits()
        .iter()
        .map(|l| 0.5 * (l.lower + l.upper))
        .collect();
    let qd = vec![0.3; n];
    let mut poses = vec![Pose::identity(); m.num_links()];
    let mut jac = Matrix6xX::zeros(n);
    let mut mm = DMatrix::zeros(n, n);
    let mut v = DVector::zeros(n);
    let mut run = || {
        m.link_poses(&q, &mut poses).expect("fk");
        m.jacobian(&q, tool, &mut jac).expect("jacobian");
        let _ = m.link_pose(&q, tool).expect("pose");
        m.mass_matrix(&q, &mut mm).expect("crba");
        m.inverse_dynamics(&q, &qd, &qd, &mut v).expect("rnea");
        m.gravity(&q, &mut v).expect("gravity");
        m.coriolis(&q, &qd, &mut v).expect("coriolis");
        m.bias_forces(&q, &qd, &mut v).expect("bias");
        m.forward_dynamics(&q, &qd, &qd, &mut v).expect("fd");
    };
    run(); // warm-up: the thread-local scratch grows here
    assert_eq!(allocations_in(run), 0);
    // The counter does see allocations (so the zero above means something).
    assert!(allocations_in(|| drop(std::hint::black_box(vec![1u8; 16]))) > 0);
}
