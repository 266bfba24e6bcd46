//! `ndarray` interoperability (feature `ndarray`): views borrowed from
//! arrays, including cropped (strided) ones, equal the slice-based views;
//! layouts that cannot be borrowed are refused with a typed error; results
//! come back as arrays.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use hrc_perception::arrays::{boxes_array, camera_array, landmarks_array, world_array};
use hrc_perception::letterbox::letterbox_into_tensor;
use hrc_perception::lift::{Distortion, Missing};
use hrc_perception::mask::MaskWindow;
use hrc_perception::mediapipe::Landmark;
use hrc_perception::ndarray::{Array2, Array3, ArrayView, Axis, Dimension, Slice};
use hrc_perception::yolo::{Detection, YoloKeypoint};
use hrc_perception::{
    DepthView, Error, ImageView, Intrinsics, Joint3d, Keypoint2d, Lifter, Mask, PixelFormat,
    SampleConfig,
};

/// `array` sliced along each axis (`s!` expands to `allow(unsafe_code)`,
/// which the workspace's `forbid` refuses).
fn sliced<'a, A, D: Dimension>(
    mut array: ArrayView<'a, A, D>,
    slices: &[Slice],
) -> ArrayView<'a, A, D> {
    for (axis, &slice) in slices.iter().enumerate() {
        array = array.slice_axis_move(Axis(axis), slice);
    }
    array
}

fn range(start: isize, end: isize) -> Slice {
    Slice::new(start, Some(end), 1)
}

fn all() -> Slice {
    Slice::new(0, None, 1)
}

fn frame(h: usize, w: usize) -> Array3<u8> {
    Array3::from_shape_fn((h, w, 3), |(y, x, c)| {
        ((7 * x + 13 * y + 101 * c) % 251) as u8
    })
}

#[test]
fn a_standard_layout_image_is_the_slice_view() {
    let a = frame(48, 64);
    let from_array = ImageView::from_array(a.view(), PixelFormat::Bgr8).unwrap();
    let raw = a.as_slice().unwrap();
    let from_slice = ImageView::new(raw, 64, 48, 64 * 3, PixelFormat::Bgr8).unwrap();
    assert_eq!(from_array.stride(), 192);
    assert_eq!(from_array.format(), PixelFormat::Bgr8);
    for y in 0..48 {
        assert_eq!(from_array.row(y), from_slice.row(y));
    }
    assert_eq!(from_array.to_rgb_vec(), from_slice.to_rgb_vec());
    // The view borrows the array's memory.
    assert_eq!(from_array.row(0).as_ptr(), raw.as_ptr());
}

#[test]
fn a_cropped_image_is_borrowed_with_its_stride() {
    let a = frame(120, 160);
    let crop = sliced(a.view(), &[range(10, 110), range(30, 150)]);
    assert!(!crop.is_standard_layout());
    let view = ImageView::from_array(crop, PixelFormat::Rgb8).unwrap();
    assert_eq!(
        (view.width(), view.height(), view.stride()),
        (120, 100, 480)
    );
    // No copy: row 0 starts at the crop's first byte inside the frame.
    assert_eq!(view.row(0).as_ptr(), &a[[10, 30, 0]] as *const u8);
    assert_eq!(
        view.rgb_at(5, 7),
        [a[[17, 35, 0]], a[[17, 35, 1]], a[[17, 35, 2]]]
    );
    assert!(view.row(100).is_empty());
    // The letterbox reads it exactly as a packed copy.
    let packed = crop.as_standard_layout().into_owned();
    let copy = ImageView::rgb(packed.as_slice().unwrap(), 120, 100).unwrap();
    assert_eq!(view.to_rgb_vec(), copy.to_rgb_vec());
    let (mut t1, mut t2) = (vec![0f32; 3 * 64 * 64], vec![0f32; 3 * 64 * 64]);
    let g1 = letterbox_into_tensor(&view, [64, 64], &mut t1).unwrap();
    let g2 = letterbox_into_tensor(&copy, [64, 64], &mut t2).unwrap();
    assert_eq!(g1, g2);
    assert_eq!(t1, t2);
}

fn layout_error(e: Error) -> (Vec<usize>, Vec<isize>, String) {
    let text = e.to_string();
    match e {
        Error::ArrayLayout { shape, strides, .. } => (shape, strides, text),
        other => panic!("not a layout error: {other}"),
    }
}

#[test]
fn images_that_cannot_be_borrowed_are_refused() {
    // CHW turned into HWC: channel stride h * w.
    let chw = Array3::<u8>::zeros((3, 20, 30));
    let hwc = chw.view().permuted_axes([1, 2, 0]);
    let (shape, strides, text) =
        layout_error(ImageView::from_array(hwc, PixelFormat::Rgb8).unwrap_err());
    assert_eq!((shape, strides), (vec![20, 30, 3], vec![30, 1, 600]));
    assert!(
        text.contains("[20, 30, 3]") && text.contains("as_standard_layout"),
        "{text}"
    );
    // Every second column.
    let a = frame(20, 30);
    let (_, strides, _) = layout_error(
        ImageView::from_array(
            sliced(a.view(), &[all(), Slice::new(0, None, 2)]),
            PixelFormat::Rgb8,
        )
        .unwrap_err(),
    );
    assert_eq!(strides, vec![90, 6, 1]);
    // Flipped upside down.
    let (_, strides, text) = layout_error(
        ImageView::from_array(
            sliced(a.view(), &[Slice::new(0, None, -1)]),
            PixelFormat::Rgb8,
        )
        .unwrap_err(),
    );
    assert_eq!(strides, vec![-90, 3, 1]);
    assert!(text.contains("negative stride"), "{text}");
    // Four channels, and nothing at all.
    let rgba = Array3::<u8>::zeros((4, 4, 4));
    assert!(matches!(
        ImageView::from_array(rgba.view(), PixelFormat::Rgb8),
        Err(Error::Buffer { .. })
    ));
    let empty = Array3::<u8>::zeros((0, 4, 3));
    assert!(matches!(
        ImageView::from_array(empty.view(), PixelFormat::Rgb8),
        Err(Error::ArrayLayout { .. })
    ));
}

#[test]
fn depth_from_a_cropped_array_lifts_like_the_slice() {
    let (w, h) = (96, 64);
    let full = Array2::<u16>::from_shape_fn((h + 8, w + 16), |(y, x)| 1000 + (x + 3 * y) as u16);
    let crop = sliced(
        full.view(),
        &[range(4, 4 + h as isize), range(8, 8 + w as isize)],
    );
    let view = DepthView::from_array(crop, 0.001).unwrap();
    assert_eq!((view.width(), view.height()), (w, h));
    assert_eq!(view.raw(2, 3), full[[7, 10]]);
    assert_eq!(view.row(0).as_ptr(), &full[[4, 8]] as *const u16);
    let packed = crop.as_standard_layout().into_owned();
    let copy = DepthView::new(packed.as_slice().unwrap(), w, h, w, 0.001).unwrap();
    let intrinsics = Intrinsics {
        width: w as u32,
        height: h as u32,
        ppx: 48.0,
        ppy: 32.0,
        fx: 80.0,
        fy: 80.0,
        model: Distortion::BrownConrady,
        coeffs: [0.1, -0.05, 0.001, 0.002, 0.0],
    };
    let keypoints: Vec<Option<Keypoint2d>> = (0..12)
        .map(|i| {
            Some(Keypoint2d {
                x: (8 * i) as f32 + 0.3,
                y: (5 * i) as f32,
                confidence: 1.0,
            })
        })
        .collect();
    let mut lifter = Lifter::new(intrinsics, SampleConfig::default(), None).unwrap();
    let a = lifter.lift(&keypoints, &view, None, 0.5).unwrap();
    let b = lifter.lift(&keypoints, &copy, None, 0.5).unwrap();
    assert_eq!(a, b);
    let points = camera_array(&a);
    assert_eq!(points.dim(), (12, 3));
    assert_eq!(points[[3, 2]], a[3].camera_m().unwrap()[2]);
    // A transposed array has a column stride of h: refused.
    let (_, strides, _) = layout_error(DepthView::from_array(packed.t(), 0.001).unwrap_err());
    assert_eq!(strides, vec![1, w as isize]);
    assert!(matches!(
        DepthView::from_array(crop, 0.0),
        Err(Error::Parameter {
            name: "depth_scale_m",
            ..
        })
    ));
}

#[test]
fn masks_and_results_as_arrays() {
    let mut m = Mask::new(5, 3);
    m.set(1, 0, true);
    m.set(4, 2, true);
    let a = m.as_array().unwrap();
    assert_eq!(a.dim(), (3, 5));
    assert_eq!((a[[0, 1]], a[[2, 4]], a.sum()), (1, 1, 2));
    // From any layout (here transposed twice over a strided slice), copied.
    let big = Array2::<u8>::from_shape_fn((6, 10), |(y, x)| u8::from(x == 2 + 2 * (y % 2)));
    let back = Mask::from_array(sliced(
        big.view(),
        &[Slice::new(0, None, 2), Slice::new(0, None, 2)],
    ));
    assert_eq!((back.width, back.height), (5, 3));
    assert_eq!(
        back.as_array().unwrap(),
        sliced(
            big.view(),
            &[Slice::new(0, None, 2), Slice::new(0, None, 2)]
        )
    );
    let bad = Mask {
        width: 4,
        height: 4,
        data: vec![0; 3],
    };
    assert!(matches!(bad.as_array(), Err(Error::Buffer { .. })));

    let window = MaskWindow {
        x0: 2,
        y0: 1,
        image_width: 8,
        image_height: 4,
        mask: m,
    };
    let full = window.to_array();
    assert_eq!(full.dim(), (4, 8));
    assert_eq!(full.as_slice().unwrap(), window.to_full().data.as_slice());

    let d = Detection {
        class: 1,
        score: 0.5,
        xyxy: [1.0, 2.0, 3.0, 4.0],
        mask: Some(window),
        keypoints: vec![
            YoloKeypoint {
                xy: [10.0, 20.0],
                visibility: Some(0.9),
            },
            YoloKeypoint {
                xy: [11.0, 21.0],
                visibility: None,
            },
        ],
    };
    let k = d.keypoints_array();
    assert_eq!(k.dim(), (2, 3));
    assert_eq!(
        (k[[0, 0]], k[[0, 1]], k[[0, 2]], k[[1, 0]]),
        (10.0, 20.0, 0.9, 11.0)
    );
    assert!(k[[1, 2]].is_nan());
    let boxes = boxes_array(&[d.clone(), d]);
    assert_eq!(boxes.dim(), (2, 6));
    assert_eq!(boxes.row(1).to_vec(), vec![1.0, 2.0, 3.0, 4.0, 0.5, 1.0]);

    let l = Landmark {
        x_px: 1.0,
        y_px: 2.0,
        z_px: 3.0,
        x_norm: 0.1,
        y_norm: 0.2,
        z_norm: 0.3,
        visibility: 0.4,
        presence: 0.5,
    };
    assert_eq!(
        landmarks_array(&[l]).row(0).to_vec(),
        vec![0.1, 0.2, 0.3, 0.4, 0.5]
    );

    let joints = [
        Joint3d::Found {
            camera_m: [0.1, 0.2, 1.0],
            world_m: Some([1.0, 2.0, 3.0]),
            samples: 49,
        },
        Joint3d::Missing(Missing::NoDepth),
    ];
    let world = world_array(&joints);
    assert_eq!(world.row(0).to_vec(), vec![1.0, 2.0, 3.0]);
    assert!(world.row(1).iter().all(|v| v.is_nan()));
}

#[cfg(feature = "onnx")]
#[test]
fn model_inputs_and_outputs_as_arrays() {
    use hrc_perception::ndarray::{Array4, IxDyn};
    use hrc_perception::onnx::{Model, ModelOptions};
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/models/tiny_yolo_det.onnx");
    let model = Model::load(path, &ModelOptions::default()).unwrap();
    let input = Array4::<f32>::from_elem((1, 3, 640, 640), 0.5);
    let by_slice = model
        .run(&[("images", &[1, 3, 640, 640], input.as_slice().unwrap())])
        .unwrap();
    let by_array = model
        .run_arrays(&[("images", input.view().into_dyn())])
        .unwrap();
    assert_eq!(by_slice, by_array);
    // A non-standard layout (HWC permuted to CHW) is copied into standard layout first.
    let hwc = Array4::<f32>::from_elem((1, 640, 640, 3), 0.5);
    let permuted = hwc.view().permuted_axes([0, 3, 1, 2]).into_dyn();
    assert!(!permuted.is_standard_layout());
    assert_eq!(model.run_arrays(&[("images", permuted)]).unwrap(), by_slice);
    let out = by_array[0].as_array().unwrap();
    assert_eq!(out.shape(), &[1, 6, 8400]);
    assert_eq!(out.index_axis(Axis(1), 0).len(), 8400);
    assert_eq!(out.into_dimensionality::<IxDyn>().unwrap().len(), 6 * 8400);
}
