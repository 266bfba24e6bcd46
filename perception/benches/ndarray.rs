//! The `ndarray` paths against the slice paths (features `onnx` and
//! `ndarray`): a model input handed to ONNX Runtime as a slice with a shape
//! (`Model::run`) or as an `ArrayView` through `ort`'s ndarray support
//! (`Model::run_arrays`), on the tiny YOLO detection model; and the
//! letterbox of a 1280 x 720 frame read from a packed slice or from a crop
//! of a larger `Array3` (rows padded, borrowed in place).
//!
//! `cargo bench -p hrc-perception --features onnx,ndarray --bench ndarray`
#![allow(
    missing_docs,
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing
)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use hrc_perception::letterbox::letterbox_into_tensor;
use hrc_perception::ndarray::{Array3, Array4, Axis, Slice};
use hrc_perception::onnx::{Model, ModelOptions};
use hrc_perception::{ImageView, PixelFormat};

fn model_input(c: &mut Criterion) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/models/tiny_yolo_det.onnx");
    let options = ModelOptions {
        threads: 1,
        ..ModelOptions::default()
    };
    let model = Model::load(path, &options).unwrap();
    let input = Array4::<f32>::from_shape_fn((1, 3, 640, 640), |(_, c, y, x)| {
        ((c * 7 + y * 3 + x) % 255) as f32 / 255.0
    });
    let slice = input.as_slice().unwrap();
    let mut g = c.benchmark_group("tiny_yolo_det_input");
    g.bench_function("run_slice", |b| {
        b.iter(|| black_box(model.run(&[("images", &[1, 3, 640, 640], slice)]).unwrap()));
    });
    g.bench_function("run_arrays", |b| {
        b.iter(|| {
            black_box(
                model
                    .run_arrays(&[("images", input.view().into_dyn())])
                    .unwrap(),
            )
        });
    });
    g.finish();
}

fn letterbox(c: &mut Criterion) {
    let (w, h) = (1280, 720);
    // The frame inside a wider buffer (a 1344-pixel row pitch), as a crop.
    let big = Array3::<u8>::from_shape_fn((h, w + 64, 3), |(y, x, c)| {
        ((x * 7 + y * 13 + c) % 251) as u8
    });
    let crop = big.slice_axis(Axis(1), Slice::from(0..w));
    let packed = crop.as_standard_layout().into_owned();
    let from_slice = ImageView::rgb(packed.as_slice().unwrap(), w, h).unwrap();
    let from_array = ImageView::from_array(crop, PixelFormat::Rgb8).unwrap();
    let mut out = vec![0f32; 3 * 640 * 640];
    let mut g = c.benchmark_group("letterbox_1280x720_to_640");
    g.bench_function("slice", |b| {
        b.iter(|| black_box(letterbox_into_tensor(&from_slice, [640, 640], &mut out).unwrap()));
    });
    g.bench_function("array_crop", |b| {
        b.iter(|| black_box(letterbox_into_tensor(&from_array, [640, 640], &mut out).unwrap()));
    });
    g.finish();
}

criterion_group!(benches, model_input, letterbox);
criterion_main!(benches);
