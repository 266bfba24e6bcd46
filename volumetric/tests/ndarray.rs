//! `ndarray` interoperability (feature `ndarray`): depth and masks borrowed from arrays,
//! cropped ones included, measure exactly as the slices do; layouts that cannot be borrowed
//! are refused with a typed error.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use hrc_volumetric::ndarray::{Array2, ArrayView2, Axis, Slice};
use hrc_volumetric::{
    BoxSpec, Camera, Config, DepthImage, DepthNoise, Error, Estimate, Intrinsics, Mask, Region,
    Rendering, Scene, estimate,
};

fn frame() -> (Rendering, Intrinsics) {
    let intrinsics = Intrinsics::d435_colour_640x480();
    let scene = Scene {
        camera: Camera::tilted(intrinsics, [0.0, 0.0, 0.25], 1.2, 20f64.to_radians()).unwrap(),
        boxes: vec![BoxSpec::on_floor([0.40, 0.30, 0.25], 0.0, 0.0, 0.3)],
        noise: DepthNoise::d435(),
        depth_scale_m: 0.001,
        seed: 3,
    };
    (scene.render().unwrap(), intrinsics)
}

/// `data` (`w` x `h`) inside a larger array with a border of `pad` all round, and the view
/// of the original part (`s![pad..pad + h, pad..pad + w]` written without the macro, which
/// expands to `allow(unsafe_code)`).
fn padded<T: Copy + Default>(data: &[T], w: usize, h: usize, pad: usize) -> Array2<T> {
    let mut big = Array2::from_elem((h + 2 * pad, w + 2 * pad), T::default());
    for ((y, x), v) in big.indexed_iter_mut() {
        if (pad..pad + h).contains(&y) && (pad..pad + w).contains(&x) {
            *v = data[(y - pad) * w + (x - pad)];
        }
    }
    big
}

fn inner<T>(big: &Array2<T>, w: usize, h: usize, pad: usize) -> ArrayView2<'_, T> {
    big.slice_axis(Axis(0), Slice::from(pad..pad + h))
        .slice_axis_move(Axis(1), Slice::from(pad..pad + w))
}

fn by_slices(f: &Rendering, intrinsics: &Intrinsics) -> Estimate {
    let depth = DepthImage::z16(&f.depth_z16, f.width, f.height, f.depth_scale_m).unwrap();
    let mask = Mask::new(&f.masks[0], f.width, f.height).unwrap();
    estimate(&depth, Region::Mask(mask), intrinsics, &Config::default()).unwrap()
}

#[test]
fn standard_and_cropped_arrays_measure_as_the_slices() {
    let (f, intrinsics) = frame();
    let (w, h) = (f.width as usize, f.height as usize);
    let want = by_slices(&f, &intrinsics);

    let depth = ArrayView2::from_shape((h, w), f.depth_z16.as_slice()).unwrap();
    let mask = ArrayView2::from_shape((h, w), f.masks[0].as_slice()).unwrap();
    let got = estimate(
        &DepthImage::from_array_z16(depth, 0.001).unwrap(),
        Region::Mask(Mask::from_array(mask).unwrap()),
        &intrinsics,
        &Config::default(),
    )
    .unwrap();
    assert_eq!(got, want);

    let big_depth = padded(&f.depth_z16, w, h, 7);
    let big_mask = padded(&f.masks[0], w, h, 7);
    let (d, m) = (inner(&big_depth, w, h, 7), inner(&big_mask, w, h, 7));
    assert!(!d.is_standard_layout() && !m.is_standard_layout());
    let depth = DepthImage::from_array_z16(d, 0.001).unwrap();
    let mask = Mask::from_array(m).unwrap();
    assert_eq!((depth.width(), depth.height()), (f.width, f.height));
    assert_eq!(mask.to_array(), m);
    let got = estimate(&depth, Region::Mask(mask), &intrinsics, &Config::default()).unwrap();
    assert_eq!(got, want);

    // f32 metres, cropped: as the same metres in a slice.
    let metres: Vec<f32> = f.depth_z16.iter().map(|&z| f32::from(z) * 0.001).collect();
    let by_metres = estimate(
        &DepthImage::metres(&metres, f.width, f.height).unwrap(),
        Region::Mask(Mask::new(&f.masks[0], f.width, f.height).unwrap()),
        &intrinsics,
        &Config::default(),
    )
    .unwrap();
    let big_metres = padded(&metres, w, h, 3);
    let got = estimate(
        &DepthImage::from_array_metres(inner(&big_metres, w, h, 3)).unwrap(),
        Region::Mask(Mask::new(&f.masks[0], f.width, f.height).unwrap()),
        &intrinsics,
        &Config::default(),
    )
    .unwrap();
    assert_eq!(got, by_metres);
}

fn layout(e: Error) -> (Vec<usize>, Vec<isize>, String) {
    let text = e.to_string();
    match e {
        Error::ArrayLayout { shape, strides, .. } => (shape, strides, text),
        other => panic!("not a layout error: {other}"),
    }
}

#[test]
fn layouts_that_cannot_be_borrowed_are_refused() {
    let a = Array2::<u16>::from_elem((4, 6), 1000);
    let (shape, strides, text) = layout(DepthImage::from_array_z16(a.t(), 0.001).unwrap_err());
    assert_eq!((shape, strides), (vec![6, 4], vec![1, 6]));
    assert!(text.starts_with("depth: array with shape [6, 4]"), "{text}");
    let flipped = a.slice_axis(Axis(0), Slice::new(0, None, -1));
    let (_, strides, text) = layout(DepthImage::from_array_z16(flipped, 0.001).unwrap_err());
    assert_eq!(strides, vec![-6, 1]);
    assert!(text.contains("negative stride"), "{text}");
    let every_other = a.slice_axis(Axis(1), Slice::new(0, None, 2));
    assert!(matches!(
        DepthImage::from_array_z16(every_other, 0.001),
        Err(Error::ArrayLayout { .. })
    ));
    assert_eq!(
        DepthImage::from_array_z16(a.view(), -1.0).unwrap_err(),
        Error::DepthScale(-1.0)
    );
    let m = Array2::<u8>::zeros((0, 5));
    assert!(matches!(
        Mask::from_array(m.view()),
        Err(Error::ArrayLayout { what: "mask", .. })
    ));
    let f = Array2::<f32>::zeros((3, 3));
    assert!(matches!(
        DepthImage::from_array_metres(f.t()),
        Err(Error::ArrayLayout { .. })
    ));
}
