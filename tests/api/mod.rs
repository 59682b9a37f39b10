//! Integration tests over real HTTP (a part of `tests/integration.rs`): a server on port 0 with
//! its own temporary database file.

mod clouds;
mod concurrency;
mod defects;
mod demo;
mod examples;
mod fuzz;
mod hands;
mod helpers;
mod openapi;
mod planning;
mod plugins;
mod readme;
mod rejections;
mod schemathesis;
