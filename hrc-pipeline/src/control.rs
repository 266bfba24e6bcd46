//! [`Control`]: what the outside of a run (the program, a Ctrl-C handler, a test) sees and
//! sets while it runs.

use std::sync::atomic::{AtomicBool, AtomicU64};

/// Controls a run from outside: the stop flag (Ctrl-C) and progress counters.
#[derive(Debug, Default)]
pub struct Control {
    /// Set to end the run (the report is still written).
    pub stop: AtomicBool,
    /// Frames captured so far.
    pub captured: AtomicU64,
    /// Frames assessed so far.
    pub assessed: AtomicU64,
}
