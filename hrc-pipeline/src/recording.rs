//! Recorded sessions (work in progress).
