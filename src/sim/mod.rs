//! Simulation: parametric shapes and a scripted operator, for tests, benchmarks and demos.

pub mod operator;
pub mod shapes;

pub use operator::ScriptedOperator;
pub use shapes::{Shape, ShapeKind};
