//! Reusable checks and test doubles.
//!
//! Any implementation of the tamp-core traits can run these checks in its own tests
//! (conformance suites, after OMPL), and any crate can test against the doubles without
//! depending on a sibling implementation.

mod conformance;
mod doubles;
mod model_checks;
mod planner;

pub use conformance::{
    ValidatorReport, check_constraint_jacobian, check_controller, check_validator,
};
pub use doubles::{DiscWorld, TwoLinkArm};
pub use model_checks::{
    DynamicsReport, JacobianReport, check_dynamics_identities, check_jacobian_fd,
};
pub use planner::{PlaneConstraint, PlannerCase, PlannerReport, PlannerSuite, SerialArm};
