//! Scratch: truth distribution of a scenario.
#![allow(clippy::print_stdout, clippy::unwrap_used)]
use hrc_pipeline::frame::{Clock, FrameSource};
use hrc_pipeline::scenario::Scenario;
use hrc_pipeline::sim::Workcell;
fn main() {
    let name = std::env::args().nth(1).unwrap_or("paper".into());
    let sc = Scenario::load(&name).unwrap();
    let mut w = Workcell::new(sc, 7, hrc_pipeline::owas::Layout::Coco17).unwrap();
    let clock = Clock::start();
    let mut cats = [0u32; 4];
    let mut codes = std::collections::BTreeMap::new();
    let mut actions = std::collections::BTreeMap::new();
    let t0 = std::time::Instant::now();
    let mut n = 0;
    while let Some(f) = w.next_frame(&clock).unwrap() {
        let t = f.truth.unwrap();
        cats[t.category as usize - 1] += 1;
        *codes.entry(t.code.to_string()).or_insert(0) += 1;
        *actions.entry(format!("{:?}", t.action)).or_insert(0) += 1;
        n += 1;
    }
    println!(
        "{n} frames in {:?}, timeline {:.1} s, renders {}",
        t0.elapsed(),
        w.timeline_s(),
        w.renders()
    );
    println!("categories {:?}", cats.map(|c| c as f64 / n as f64));
    println!("codes {codes:?}");
    println!("actions {actions:?}");
    println!("trials {}", w.trials().len());
}
