//! Integration tests over real HTTP: a server on port 0 with its own temporary database file.

mod examples;
mod hands;
mod helpers;
mod planning;
