//! SlowOnly clip preprocessing and scores (mmaction2's test pipeline).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use hrc_perception::ImageView;
use hrc_perception::slowonly::{self, CLIP_LEN, CROP, ClipSampler};

#[test]
fn resize_crop_and_normalise_like_mmaction2() {
    assert_eq!(slowonly::rescaled_size(1280, 720, 256), [455, 256]);
    assert_eq!(slowonly::rescaled_size(640, 480, 256), [341, 256]);
    assert_eq!(slowonly::rescaled_size(480, 640, 256), [256, 341]);
    // A uniform frame stays uniform through the resize: every value is (v - mean) / std.
    let (w, h) = (640, 480);
    let data: Vec<u8> = (0..w * h).flat_map(|_| [200u8, 100, 50]).collect();
    let f = slowonly::preprocess_frame(&ImageView::rgb(&data, w, h).unwrap()).unwrap();
    assert_eq!(f.0.len(), 3 * CROP * CROP);
    assert_eq!(f.0[0], (200.0 - 123.675) / 58.395);
    assert_eq!(f.0[CROP * CROP + 5], (100.0 - 116.28) / 57.12);
    assert_eq!(f.0[2 * CROP * CROP + 17], (50.0 - 103.53) / 57.375);
    // The crop is centred: a vertical ramp in x shows which columns were kept.
    let data: Vec<u8> = (0..256 * 300)
        .flat_map(|i| {
            let x = (i % 300) as u8;
            [x, x, x]
        })
        .collect();
    let f = slowonly::preprocess_frame(&ImageView::rgb(&data, 300, 256).unwrap()).unwrap();
    assert_eq!(f.0[0], (38.0 - 123.675) / 58.395, "(300 - 224) / 2 = 38");
    assert!(
        slowonly::preprocess_frame(&ImageView::rgb(&[0; 3 * 100 * 100], 100, 100).unwrap()).is_ok()
    );
}

#[test]
fn clips_of_eight_frames_every_fourth() {
    assert_eq!(
        slowonly::test_mode_indices(100, 1),
        [[34, 38, 42, 46, 50, 54, 58, 62]]
    );
    assert_eq!(
        slowonly::test_mode_indices(20, 1),
        [[0, 4, 8, 12, 16, 0, 4, 8]]
    );
    let two = slowonly::test_mode_indices(100, 2);
    assert_eq!(two[0][0], 17);
    assert_eq!(two[1][0], 51);
    let mut s = ClipSampler::new();
    let wanted: Vec<u64> = (0..40).filter(|i| s.wants(*i)).collect();
    assert_eq!(wanted, [0, 4, 8, 12, 16, 20, 24, 28, 32, 36]);
    for k in 0..CLIP_LEN {
        let frame = slowonly::Frame(vec![k as f32; 3 * CROP * CROP]);
        assert_eq!(s.push(frame), k + 1 == CLIP_LEN);
    }
    let clip = s.clip().unwrap();
    assert_eq!(clip.len(), 3 * CLIP_LEN * CROP * CROP);
    // [3, T, H, W]: channel 0, frame 3 starts at 3 * H * W.
    assert_eq!(clip[3 * CROP * CROP], 3.0);
    assert_eq!(
        clip[(CLIP_LEN + 5) * CROP * CROP],
        5.0,
        "channel 1, frame 5"
    );
    s.push(slowonly::Frame(vec![9.0; 3 * CROP * CROP]));
    assert_eq!(s.clip().unwrap()[0], 1.0, "the oldest frame is dropped");
}

#[test]
fn softmax_then_mean_over_views() {
    let logits = [0.0f32, 0.0, 0.0, 2.0f32.ln(), 0.0, 0.0];
    let s = slowonly::scores(&logits, 2, 3).unwrap();
    assert_eq!(s.len(), 1);
    let want = [
        (1.0 / 3.0 + 0.5) / 2.0,
        (1.0 / 3.0 + 0.25) / 2.0,
        (1.0 / 3.0 + 0.25) / 2.0,
    ];
    for (g, w) in s[0].iter().zip(want) {
        assert!((g - w).abs() < 1e-6, "{g} {w}");
    }
    assert!(slowonly::scores(&logits, 4, 3).is_err());
    assert_eq!(
        slowonly::PAPER_LABELS,
        ["lifting", "carrying", "repositioning"]
    );
}

#[test]
fn file_errors_name_the_file_and_keep_the_cause_as_source() {
    use std::error::Error as _;
    let e = slowonly::read_labels("/nonexistent/labels.txt").unwrap_err();
    assert_eq!(e.to_string(), "cannot read /nonexistent/labels.txt");
    let cause = e.source().unwrap().to_string();
    assert!(!e.to_string().contains(&cause), "{e}: {cause}");
    let e = hrc_perception::view::load_rgb("/nonexistent/frame.png").unwrap_err();
    assert_eq!(e.to_string(), "cannot read image /nonexistent/frame.png");
    assert!(e.source().is_some());
    let empty = std::env::temp_dir().join(format!("hrc-empty-labels-{}.txt", std::process::id()));
    std::fs::write(&empty, "\n \n").unwrap();
    let e = slowonly::read_labels(&empty).unwrap_err();
    assert!(matches!(e, hrc_perception::Error::NoLabels { .. }), "{e}");
    std::fs::remove_file(empty).unwrap();
}
