//! Criterion benchmarks of the OWAS hot paths.
fn main() {}
