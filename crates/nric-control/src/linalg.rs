//! Small dense linear algebra without allocation: re-exported from
//! [`tamp_core::linalg`], where the simulator and the planners share it.

pub use tamp_core::linalg::{cholesky_in_place, cholesky_solve};
