//! Joint layouts and conversions.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use hrc_perception::Layout;

fn mid(a: [f32; 2], b: [f32; 2]) -> [f32; 2] {
    [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0]
}

#[test]
fn mediapipe_to_coco_and_body25() {
    let mp: Vec<Option<[f32; 2]>> = (0..33).map(|i| Some([i as f32, 0.0])).collect();
    let coco = Layout::MediaPipe33
        .convert(Layout::Coco17, &mp, mid)
        .unwrap();
    let xs: Vec<f32> = coco.iter().map(|p| p.unwrap()[0]).collect();
    assert_eq!(
        xs,
        [
            0.0, 2.0, 5.0, 7.0, 8.0, 11.0, 12.0, 13.0, 14.0, 15.0, 16.0, 23.0, 24.0, 25.0, 26.0,
            27.0, 28.0
        ]
    );
    for (i, name) in Layout::Coco17.names().iter().enumerate() {
        assert_eq!(Layout::MediaPipe33.names()[xs[i] as usize], *name);
    }
    let b25 = Layout::MediaPipe33
        .convert(Layout::Body25, &mp, mid)
        .unwrap();
    let neck = Layout::Body25.index("Neck").unwrap();
    assert_eq!(b25[neck], Some([11.5, 0.0]));
    assert_eq!(
        b25[Layout::Body25.index("MidHip").unwrap()],
        Some([23.5, 0.0])
    );
    assert_eq!(
        b25[Layout::Body25.index("LHeel").unwrap()],
        Some([29.0, 0.0])
    );
    assert_eq!(b25[Layout::Body25.index("LSmallToe").unwrap()], None);
    // COCO has no feet; a missing shoulder removes the neck.
    let mut c: Vec<Option<[f32; 2]>> = (0..17).map(|i| Some([i as f32, 1.0])).collect();
    c[5] = None;
    let b = Layout::Coco17.convert(Layout::Body25, &c, mid).unwrap();
    assert_eq!(b[neck], None);
    assert_eq!(
        b[Layout::Body25.index("RShoulder").unwrap()],
        Some([6.0, 1.0])
    );
    assert_eq!(b[Layout::Body25.index("LBigToe").unwrap()], None);
    // Round trip COCO -> BODY_25 -> COCO keeps every COCO joint.
    let c: Vec<Option<[f32; 2]>> = (0..17).map(|i| Some([i as f32, 1.0])).collect();
    let back = Layout::Body25
        .convert(
            Layout::Coco17,
            &Layout::Coco17.convert(Layout::Body25, &c, mid).unwrap(),
            mid,
        )
        .unwrap();
    assert_eq!(back, c);
    let mp_back = Layout::Coco17
        .convert(Layout::MediaPipe33, &c, mid)
        .unwrap();
    assert_eq!(mp_back[11], Some([5.0, 1.0]));
    assert_eq!(mp_back[1], None);
    assert!(
        Layout::Coco17
            .convert(Layout::Body25, &c[..16], mid)
            .is_err()
    );
}

#[test]
fn bones_join_the_joints_the_models_draw() {
    for layout in [Layout::Coco17, Layout::MediaPipe33, Layout::Body25] {
        let bones = layout.bones();
        let mut seen = std::collections::HashSet::new();
        for &(a, b) in bones {
            assert!(
                a < layout.joint_count() && b < layout.joint_count() && a != b,
                "{layout:?} {a}-{b}"
            );
            assert!(
                seen.insert((a.min(b), a.max(b))),
                "{layout:?} repeats {a}-{b}"
            );
        }
    }
    let has = |layout: Layout, a: &str, b: &str| {
        let (ia, ib) = (layout.index(a).unwrap(), layout.index(b).unwrap());
        layout
            .bones()
            .iter()
            .any(|&(x, y)| (x, y) == (ia, ib) || (y, x) == (ia, ib))
    };
    assert_eq!(Layout::Coco17.bones().len(), 19);
    assert_eq!(Layout::MediaPipe33.bones().len(), 35);
    assert_eq!(Layout::Body25.bones().len(), 24);
    assert!(has(Layout::Coco17, "left_shoulder", "left_elbow"));
    assert!(has(Layout::Coco17, "right_hip", "right_knee"));
    assert!(!has(Layout::Coco17, "left_wrist", "right_wrist"));
    assert!(has(Layout::MediaPipe33, "left_ankle", "left_heel"));
    assert!(has(Layout::MediaPipe33, "mouth_left", "mouth_right"));
    assert!(has(Layout::Body25, "Neck", "MidHip"));
    assert!(has(Layout::Body25, "LAnkle", "LHeel"));
    assert_eq!(hrc_perception::layout::HAND_BONES.len(), 21);
}
