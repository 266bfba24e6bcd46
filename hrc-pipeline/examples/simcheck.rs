//! Scratch: stages run in sequence on the simulated workcell, with per-trial grasp details.
#![allow(clippy::print_stdout, clippy::unwrap_used, missing_docs)]
use hrc_pipeline::config::Config;
use hrc_pipeline::frame::{Clock, FrameSource};
use hrc_pipeline::scenario::Scenario;
use hrc_pipeline::sim::Workcell;
use hrc_pipeline::stages::*;
fn main() {
    let name = std::env::args().nth(1).unwrap_or("paper".into());
    let sc = Scenario::load(&name).unwrap();
    let c = Config::default();
    let mut w = Workcell::new(sc, 1, hrc_pipeline::owas::Layout::Coco17).unwrap();
    let clock = Clock::start();
    let mut trk = TrackingStage::new(&c.tracking).unwrap();
    let mut vol = VolumetricStage::new(&c.volumetric).unwrap();
    let mut grasp = GraspStage::new(&c.grasp);
    let mut cur: Option<usize> = None;
    let mut mind = f64::INFINITY;
    let mut first_int: Option<f64> = None;
    let mut grasp_t: Option<f64> = None;
    while let Some(f) = w.next_frame(&clock).unwrap() {
        let obs = f.simulated.as_deref().unwrap();
        let t = f.truth.as_deref().unwrap();
        let bodies = trk.step(f.timestamp_s, obs).unwrap();
        let v = vol
            .step(
                f.timestamp_s,
                obs,
                f.depth.as_deref(),
                &f.intrinsics,
                &f.world_from_camera,
            )
            .unwrap();
        for m in &v.measured {
            println!(
                "  measured {:.2} kg at {:?}",
                m.estimate.weight_kg, m.position_m
            );
        }
        let g = grasp.step(f.timestamp_s, &bodies, &v.known);
        if t.trial != cur {
            if let Some(id) = cur {
                println!("trial {id}: min d {mind:.3} intention {first_int:?} grasp {grasp_t:?}");
            }
            cur = t.trial;
            mind = f64::INFINITY;
            first_int = None;
            grasp_t = None;
        }
        if let Some(d) = g.distance_m {
            mind = mind.min(d);
        }
        if g.intention_started && first_int.is_none() {
            first_int = Some(f.timestamp_s);
        }
        if t.holding.is_some() && grasp_t.is_none() {
            grasp_t = Some(f.timestamp_s);
        }
        if t.trial == Some(1) && f.index % 3 == 0 && f.timestamp_s > 11.0 && f.timestamp_s < 14.0 {
            println!(
                "{:.2} d {:?} app {:?} bodies {} {} {} target {}",
                f.timestamp_s,
                g.distance_m.map(|d| (d * 1000.0).round() / 1000.0),
                g.approach_mps.map(|d| (d * 100.0).round() / 100.0),
                bodies[0].is_some(),
                bodies[1].is_some(),
                bodies[2].is_some(),
                g.target.is_some()
            );
        }
    }
}
