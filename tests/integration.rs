//! Every integration test in one binary: one link instead of two, and one harness whose
//! threads overlap the long tests of both parts (schemathesis waits on a Python client for up
//! to 90 s, the URDF hands' numeric IK computes for 40) instead of running the parts one
//! after the other. `cargo test --test integration api::` runs the HTTP part,
//! `domain::` the rest.

/// The service over real HTTP: a server on port 0 with its own temporary database file.
mod api;
/// The library as a caller uses it, from training to plans, and the `grasp-synth` command
/// run as a user runs it.
mod domain;
