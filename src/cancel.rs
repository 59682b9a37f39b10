//! Cancellation of blocking work whose request is gone.
//!
//! A request handler that hands CPU work to a blocking thread keeps a [`CancelOnDrop`]; when
//! the request's future is dropped (the timeout layer answered 503, or the client left), the
//! guard's `Drop` raises the flag, and the work, which checks [`Cancel::is_cancelled`] between
//! its steps, stops instead of burning the CPU for an answer nobody reads.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// A flag shared by a request and the blocking work it started.
#[derive(Debug, Clone, Default)]
pub struct Cancel(Arc<AtomicBool>);

impl Cancel {
    /// A flag nobody raises (for work with no request behind it: the eval, the demo).
    pub fn never() -> Self {
        Self::default()
    }

    /// Whether the work should stop.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    /// Raises the flag.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    /// A guard that raises this flag when dropped, unless [`CancelOnDrop::disarm`]ed.
    pub fn on_drop(&self) -> CancelOnDrop {
        CancelOnDrop(Some(self.clone()))
    }
}

/// Raises its [`Cancel`] when dropped: keep it in the async part of a request.
#[derive(Debug)]
pub struct CancelOnDrop(Option<Cancel>);

impl CancelOnDrop {
    /// The work finished and was answered: dropping the guard no longer cancels anything.
    pub fn disarm(mut self) {
        self.0 = None;
    }
}

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        if let Some(c) = &self.0 {
            c.cancel();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Cancel;

    #[test]
    fn a_dropped_guard_cancels_a_disarmed_one_does_not() {
        let c = Cancel::default();
        c.on_drop().disarm();
        assert!(!c.is_cancelled());
        drop(c.on_drop());
        assert!(c.is_cancelled());
    }
}
