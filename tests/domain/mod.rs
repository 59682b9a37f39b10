//! The domain's integration tests (a part of `tests/integration.rs`): the library as a caller
//! uses it, from training to plans, and the `grasp-synth` command run as a user runs it.

mod clouds;
mod eval;
mod generalization;
mod scara;
mod three_finger;
mod urdf;
