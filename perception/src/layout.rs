//! Joint layouts: COCO-17 (YOLO11-pose), MediaPipe-33 (MediaPipe pose) and
//! BODY_25 (OpenPose), and conversions between them, so whichever model
//! perception runs, the OWAS crate gets the layout it reads.

use crate::error::{Error, Result};

/// A keypoint layout.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Layout {
    /// COCO's 17 keypoints, as YOLO11-pose outputs them.
    Coco17,
    /// MediaPipe pose's 33 landmarks.
    MediaPipe33,
    /// OpenPose's BODY_25.
    Body25,
}

const COCO17: [&str; 17] = [
    "nose",
    "left_eye",
    "right_eye",
    "left_ear",
    "right_ear",
    "left_shoulder",
    "right_shoulder",
    "left_elbow",
    "right_elbow",
    "left_wrist",
    "right_wrist",
    "left_hip",
    "right_hip",
    "left_knee",
    "right_knee",
    "left_ankle",
    "right_ankle",
];

const MEDIAPIPE33: [&str; 33] = [
    "nose",
    "left_eye_inner",
    "left_eye",
    "left_eye_outer",
    "right_eye_inner",
    "right_eye",
    "right_eye_outer",
    "left_ear",
    "right_ear",
    "mouth_left",
    "mouth_right",
    "left_shoulder",
    "right_shoulder",
    "left_elbow",
    "right_elbow",
    "left_wrist",
    "right_wrist",
    "left_pinky",
    "right_pinky",
    "left_index",
    "right_index",
    "left_thumb",
    "right_thumb",
    "left_hip",
    "right_hip",
    "left_knee",
    "right_knee",
    "left_ankle",
    "right_ankle",
    "left_heel",
    "right_heel",
    "left_foot_index",
    "right_foot_index",
];

const BODY25: [&str; 25] = [
    "Nose",
    "Neck",
    "RShoulder",
    "RElbow",
    "RWrist",
    "LShoulder",
    "LElbow",
    "LWrist",
    "MidHip",
    "RHip",
    "RKnee",
    "RAnkle",
    "LHip",
    "LKnee",
    "LAnkle",
    "REye",
    "LEye",
    "REar",
    "LEar",
    "LBigToe",
    "LSmallToe",
    "LHeel",
    "RBigToe",
    "RSmallToe",
    "RHeel",
];

/// COCO-17 bones (ultralytics' pose skeleton, 0-based).
const COCO17_BONES: [(usize, usize); 19] = [
    (15, 13),
    (13, 11),
    (16, 14),
    (14, 12),
    (11, 12),
    (5, 11),
    (6, 12),
    (5, 6),
    (5, 7),
    (6, 8),
    (7, 9),
    (8, 10),
    (1, 2),
    (0, 1),
    (0, 2),
    (1, 3),
    (2, 4),
    (3, 5),
    (4, 6),
];

/// MediaPipe's `POSE_CONNECTIONS`.
const MEDIAPIPE33_BONES: [(usize, usize); 35] = [
    (0, 1),
    (1, 2),
    (2, 3),
    (3, 7),
    (0, 4),
    (4, 5),
    (5, 6),
    (6, 8),
    (9, 10),
    (11, 12),
    (11, 13),
    (13, 15),
    (15, 17),
    (15, 19),
    (15, 21),
    (17, 19),
    (12, 14),
    (14, 16),
    (16, 18),
    (16, 20),
    (16, 22),
    (18, 20),
    (11, 23),
    (12, 24),
    (23, 24),
    (23, 25),
    (24, 26),
    (25, 27),
    (26, 28),
    (27, 29),
    (28, 30),
    (29, 31),
    (30, 32),
    (27, 31),
    (28, 32),
];

/// OpenPose's BODY_25 render pairs.
const BODY25_BONES: [(usize, usize); 24] = [
    (1, 8),
    (1, 2),
    (1, 5),
    (2, 3),
    (3, 4),
    (5, 6),
    (6, 7),
    (8, 9),
    (9, 10),
    (10, 11),
    (8, 12),
    (12, 13),
    (13, 14),
    (1, 0),
    (0, 15),
    (15, 17),
    (0, 16),
    (16, 18),
    (14, 19),
    (19, 20),
    (14, 21),
    (11, 22),
    (22, 23),
    (11, 24),
];

/// MediaPipe's `HAND_CONNECTIONS` between the 21 hand landmarks (wrist 0,
/// thumb 1-4, index 5-8, middle 9-12, ring 13-16, pinky 17-20).
pub const HAND_BONES: [(usize, usize); 21] = [
    (0, 1),
    (1, 2),
    (2, 3),
    (3, 4),
    (0, 5),
    (5, 6),
    (6, 7),
    (7, 8),
    (5, 9),
    (9, 10),
    (10, 11),
    (11, 12),
    (9, 13),
    (13, 14),
    (14, 15),
    (15, 16),
    (13, 17),
    (0, 17),
    (17, 18),
    (18, 19),
    (19, 20),
];

/// Where a target joint comes from in a source layout.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Source {
    One(usize),
    Mid(usize, usize),
    None,
}

impl Layout {
    /// The joint names, in model order.
    #[must_use]
    pub fn names(self) -> &'static [&'static str] {
        match self {
            Layout::Coco17 => &COCO17,
            Layout::MediaPipe33 => &MEDIAPIPE33,
            Layout::Body25 => &BODY25,
        }
    }

    /// The bones to draw, as pairs of joint indices (the skeletons the
    /// models' own tools draw: ultralytics for COCO-17, MediaPipe's
    /// `POSE_CONNECTIONS`, OpenPose's render pairs for BODY_25).
    #[must_use]
    pub fn bones(self) -> &'static [(usize, usize)] {
        match self {
            Layout::Coco17 => &COCO17_BONES,
            Layout::MediaPipe33 => &MEDIAPIPE33_BONES,
            Layout::Body25 => &BODY25_BONES,
        }
    }

    /// The number of joints (17, 33 or 25).
    #[must_use]
    pub fn joint_count(self) -> usize {
        self.names().len()
    }

    /// The index of a joint by name.
    #[must_use]
    pub fn index(self, name: &str) -> Option<usize> {
        self.names().iter().position(|n| *n == name)
    }

    /// Where joint `j` of `to` comes from in `self`.
    fn source(self, to: Layout, j: usize) -> Source {
        use Source::{Mid, None as No, One};
        // The MediaPipe index of each COCO-17 joint.
        const MP_OF_COCO: [usize; 17] = [
            0, 2, 5, 7, 8, 11, 12, 13, 14, 15, 16, 23, 24, 25, 26, 27, 28,
        ];
        // BODY_25 from COCO-17 (COCO has no feet).
        const B25_FROM_COCO: [Source; 25] = [
            One(0),
            Mid(5, 6),
            One(6),
            One(8),
            One(10),
            One(5),
            One(7),
            One(9),
            Mid(11, 12),
            One(12),
            One(14),
            One(16),
            One(11),
            One(13),
            One(15),
            One(2),
            One(1),
            One(4),
            One(3),
            No,
            No,
            No,
            No,
            No,
            No,
        ];
        // BODY_25 from MediaPipe-33 (big toe = foot index; MediaPipe has no small toe).
        const B25_FROM_MP: [Source; 25] = [
            One(0),
            Mid(11, 12),
            One(12),
            One(14),
            One(16),
            One(11),
            One(13),
            One(15),
            Mid(23, 24),
            One(24),
            One(26),
            One(28),
            One(23),
            One(25),
            One(27),
            One(5),
            One(2),
            One(8),
            One(7),
            One(31),
            No,
            One(29),
            One(32),
            No,
            One(30),
        ];
        // The inverse of a table: the target joint `j` is copied from the
        // wide layout's joint `k` whose entry is `One(j)`.
        let inverse = |table: &[Source]| table.iter().position(|s| *s == One(j)).map_or(No, One);
        match (self, to) {
            (a, b) if a == b => One(j),
            (Layout::MediaPipe33, Layout::Coco17) => MP_OF_COCO.get(j).map_or(No, |&i| One(i)),
            (Layout::Coco17, Layout::MediaPipe33) => {
                MP_OF_COCO.iter().position(|&i| i == j).map_or(No, One)
            }
            (Layout::Coco17, Layout::Body25) => B25_FROM_COCO.get(j).copied().unwrap_or(No),
            (Layout::Body25, Layout::Coco17) => inverse(&B25_FROM_COCO),
            (Layout::MediaPipe33, Layout::Body25) => B25_FROM_MP.get(j).copied().unwrap_or(No),
            (Layout::Body25, Layout::MediaPipe33) => inverse(&B25_FROM_MP),
            _ => No,
        }
    }

    /// Converts joints from this layout to `to`. A joint `to` has but this
    /// layout lacks is `None`; BODY_25's Neck and MidHip are the midpoints of
    /// the shoulders and hips (via `mid`), missing when either side is.
    ///
    /// # Errors
    /// `joints` does not have this layout's length.
    pub fn convert<T: Copy>(
        self,
        to: Layout,
        joints: &[Option<T>],
        mid: impl Fn(T, T) -> T,
    ) -> Result<Vec<Option<T>>> {
        if joints.len() != self.joint_count() {
            return Err(Error::Parameter {
                name: "joints",
                value: joints.len().to_string(),
                why: "must have as many joints as the source layout",
            });
        }
        let at = |i: usize| joints.get(i).copied().flatten();
        Ok((0..to.joint_count())
            .map(|j| match self.source(to, j) {
                Source::One(i) => at(i),
                Source::Mid(a, b) => at(a).zip(at(b)).map(|(p, q)| mid(p, q)),
                Source::None => None,
            })
            .collect())
    }
}
