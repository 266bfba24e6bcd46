//! Scratch: render cost.
#![allow(clippy::print_stdout, clippy::unwrap_used)]
use hrc_volumetric::{BoxSpec, Camera, DepthNoise, Intrinsics, Scene};
fn main() {
    let i = Intrinsics::d435_colour_640x480();
    println!("{:?}", i);
    let cam = Camera::looking_at(i, [1.6, -0.9, 2.3], [0.0, 0.9, 0.2]).unwrap();
    let s = Scene {
        camera: cam,
        boxes: vec![BoxSpec::on_floor([0.4, 0.3, 0.25], 0.0, 0.9, 0.2)],
        noise: DepthNoise::d435(),
        depth_scale_m: 0.001,
        seed: 1,
    };
    let t = std::time::Instant::now();
    for _ in 0..10 {
        let _ = s.render().unwrap();
    }
    println!("render {:?}", t.elapsed() / 10);
}
