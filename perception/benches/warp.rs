//! `image_to_tensor` (the MediaPipe ROI warp) on a real photograph: an
//! upright 256 x 256 pose input (the whole frame, letterboxed; and a person
//! box), a rotated 224 x 224 hand input and the 192 x 192 palm input (zero
//! border).
//!
//! Needs `reference/mediapipe/convert.sh`'s cache (`images/messi5.png`). Run
//! with `cargo bench -p hrc-perception --bench warp`.
#![cfg_attr(test, allow(dead_code))]
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use hrc_perception::ImageView;
use hrc_perception::mediapipe::{
    Border, HAND_INPUT_SIZE, PALM_INPUT_SIZE, POSE_INPUT_SIZE, Roi, image_to_tensor,
};
use hrc_perception::view::load_rgb;

#[path = "../tests/support/mod.rs"]
mod support;

fn warp(c: &mut Criterion) {
    let path = support::project_cache_dir().join("images/messi5.png");
    let img = load_rgb(&path).unwrap_or_else(|e| {
        panic!(
            "{e}: run perception/reference/mediapipe/convert.sh first (or set \
             HRC_PERCEPTION_CACHE)"
        )
    });
    let view = ImageView::from_rgb_image(&img).unwrap();
    let (w, h) = (view.width(), view.height());
    // The hand ROI `hand_messi5.json` derives from the first palm: a 60 px
    // square rotated by 1.88 rad (upsampled 3.7 x).
    let hand = Roi::from_center_size_px(
        [367.945_174_000_808_4, 164.451_310_081_958_24],
        [60.394_579_139_976_12, 60.394_579_139_976_12],
        1.879_668_302_094_278,
        w,
        h,
    )
    .unwrap();
    let person = Roi::from_person_box_px([300.0, 40.0, 420.0, 330.0], w, h).unwrap();
    let cases = [
        (
            "pose_256_full_frame",
            Roi::FULL_FRAME,
            POSE_INPUT_SIZE,
            Border::Replicate,
        ),
        (
            "pose_256_person_box",
            person,
            POSE_INPUT_SIZE,
            Border::Replicate,
        ),
        ("hand_224_rotated", hand, HAND_INPUT_SIZE, Border::Replicate),
        (
            "palm_192_full_frame",
            Roi::FULL_FRAME,
            PALM_INPUT_SIZE,
            Border::Zero,
        ),
    ];
    let mut g = c.benchmark_group("image_to_tensor");
    for (name, roi, size, border) in cases {
        let mut out = vec![0f32; size * size * 3];
        g.bench_function(name, |b| {
            b.iter(|| {
                image_to_tensor(
                    black_box(&view),
                    black_box(&roi),
                    size,
                    size,
                    border,
                    &mut out,
                )
                .unwrap();
                black_box(&out);
            });
        });
    }
    g.finish();
}

criterion_group!(benches, warp);
criterion_main!(benches);
