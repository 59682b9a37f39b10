//! grasp-synth: learning-based grasp synthesis after Fernández et al., "A Decision Tree Based
//! Approach to Grasp Synthesis".
//!
//! The four steps — C4.5 point filter, reachable contact sets, C4.5 + nearest-neighbour set
//! selection, weighted-NN hand configuration — live in [`planning`]; [`training`] turns
//! operator examples into a [`training::ModelBundle`]. Data flows one way:
//! planning → (learning, hands, geometry).

// The README's example is compiled as a doc test, so that it stays true.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;

pub mod geometry;
pub mod hands;
pub mod learning;
pub mod planning;
pub mod rng;
pub mod sim;
pub mod training;
