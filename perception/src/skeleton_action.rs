//! A light skeleton-based action recogniser for the paper's three actions (lifting, carrying,
//! repositioning), from 3D joints in a world frame with z up (metres).
//!
//! It needs no model and no training: a few kinematic primitives are measured per frame and
//! a small state machine follows the order in which parcel handling happens.
//!
//! Primitives (each threshold a named, documented constant):
//! - **low**: the trunk tilts [`BENT_TRUNK_RAD`] or more from the vertical, or both knees
//!   flex [`BENT_KNEE_RAD`] or more (bending or squatting to the floor);
//! - **moving**: the pelvis moves horizontally at [`MOVING_PELVIS_SPEED_MPS`] or more,
//!   measured over [`SPEED_WINDOW_S`];
//! - **hands forward**: the wrists' midpoint is at least [`HANDS_FORWARD_M`] ahead of the
//!   pelvis horizontally and between hip and head height (a held parcel in front of the
//!   body; walking arms swing back and forth around the pelvis).
//!
//! States and transitions (a primitive must hold for [`DEBOUNCE_FRAMES`] frames):
//! - no action --low--> **lifting** (bending to a parcel, grasping, rising);
//! - lifting --moving with hands forward--> **carrying**; lifting --moving, hands not
//!   forward--> no action (a reach that did not pick anything up);
//! - carrying --not moving--> **repositioning** (stopped with the parcel: putting it down,
//!   up on a shelf, with or without a twist);
//! - repositioning --moving with hands forward--> carrying (only a pause);
//!   repositioning --upright, hands not forward, not moving--> no action.
//!
//! Frames whose joints are missing keep the current state.
//!
//! ```
//! use hrc_perception::skeleton_action::{SkeletonActionRecognizer, SkeletonAction};
//! use hrc_perception::Layout;
//!
//! let mut rec = SkeletonActionRecognizer::new(Layout::Coco17)?;
//! // A figure standing still: no action.
//! let mut joints = vec![None; 17];
//! for (i, p) in [(5, [-0.18, 0.0, 1.45]), (6, [0.18, 0.0, 1.45]), (11, [-0.12, 0.0, 0.94]),
//!     (12, [0.12, 0.0, 0.94]), (13, [-0.12, 0.0, 0.51]), (14, [0.12, 0.0, 0.51]),
//!     (15, [-0.12, 0.0, 0.08]), (16, [0.12, 0.0, 0.08]), (9, [-0.18, 0.02, 0.87]),
//!     (10, [0.18, 0.02, 0.87])] {
//!     joints[i] = Some(p);
//! }
//! for k in 0..30 {
//!     assert_eq!(rec.push(k as f64 / 30.0, &joints)?, None);
//! }
//! assert_eq!(SkeletonAction::Carrying.label(), "carrying");
//! # Ok::<(), hrc_perception::Error>(())
//! ```

use std::collections::VecDeque;

use crate::error::{Error, Result};
use crate::layout::Layout;

/// Trunk tilt from the vertical (mid-hip to mid-shoulder) at or beyond which the operator is
/// bending down: 25 degrees (above OWAS's 20-degree "bent", so upright noise stays out).
pub const BENT_TRUNK_RAD: f64 = 25.0 * DEG;
/// Knee flexion (0 = straight) of both knees at or beyond which the operator squats:
/// 40 degrees (walking flexes one knee at a time, up to about 30).
pub const BENT_KNEE_RAD: f64 = 40.0 * DEG;
/// Horizontal pelvis speed at or beyond which the operator walks: 0.3 m/s (a slow walk is
/// 0.8-1.0 m/s; shifting weight on the spot stays below 0.1).
pub const MOVING_PELVIS_SPEED_MPS: f64 = 0.3;
/// The window over which the pelvis speed is measured: 0.3 s (joint noise of about 1 cm
/// reads as less than 0.1 m/s over it).
pub const SPEED_WINDOW_S: f64 = 0.3;
/// Horizontal distance of the wrists' midpoint ahead of the pelvis that reads as holding
/// something in front: 0.2 m (hands on a carried parcel sit 0.3-0.4 m ahead; swinging arms
/// average out near 0).
pub const HANDS_FORWARD_M: f64 = 0.2;
/// Consecutive frames a primitive must hold before a transition: 3 (0.1 s at 30 Hz).
pub const DEBOUNCE_FRAMES: u32 = 3;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// The paper's three actions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SkeletonAction {
    /// Bending to a parcel, grasping it, rising with it.
    Lifting,
    /// Walking with a parcel.
    Carrying,
    /// Putting a held parcel in a new place.
    Repositioning,
}

impl SkeletonAction {
    /// The three, in [`crate::slowonly::PAPER_LABELS`] order.
    pub const ALL: [Self; 3] = [Self::Lifting, Self::Carrying, Self::Repositioning];

    /// The label, as in [`crate::slowonly::PAPER_LABELS`].
    #[must_use]
    pub const fn label(self) -> &'static str {
        match self {
            Self::Lifting => "lifting",
            Self::Carrying => "carrying",
            Self::Repositioning => "repositioning",
        }
    }

    /// Index into [`crate::slowonly::PAPER_LABELS`].
    #[must_use]
    pub const fn index(self) -> usize {
        match self {
            Self::Lifting => 0,
            Self::Carrying => 1,
            Self::Repositioning => 2,
        }
    }
}

/// The primitives of one frame (for inspection and tests).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Primitives {
    /// Trunk tilt from the vertical, radians.
    pub trunk_tilt_rad: f64,
    /// The smaller of the two knee flexions, radians.
    pub knee_flexion_rad: f64,
    /// Horizontal pelvis speed over the window, m/s (`None` until the window has two frames).
    pub pelvis_speed_mps: Option<f64>,
    /// Wrists' midpoint ahead of the pelvis, metres (along the direction the shoulders face).
    pub hands_forward_m: f64,
    /// The wrists' midpoint is between hip and head height.
    pub hands_at_body_height: bool,
}

#[derive(Clone, Copy, Debug)]
struct Joints {
    l_shoulder: usize,
    r_shoulder: usize,
    l_hip: usize,
    r_hip: usize,
    l_knee: usize,
    r_knee: usize,
    l_ankle: usize,
    r_ankle: usize,
    l_wrist: usize,
    r_wrist: usize,
}

/// The recogniser; one per tracked operator.
#[derive(Clone, Debug)]
pub struct SkeletonActionRecognizer {
    layout: Layout,
    joints: Joints,
    pelvis: VecDeque<(f64, [f64; 2])>,
    state: Option<SkeletonAction>,
    /// Candidate transition and how many frames it has held.
    pending: Option<(Option<SkeletonAction>, u32)>,
    last_s: Option<f64>,
}

type V3 = [f64; 3];

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn mid(a: V3, b: V3) -> V3 {
    [
        (a[0] + b[0]) * 0.5,
        (a[1] + b[1]) * 0.5,
        (a[2] + b[2]) * 0.5,
    ]
}
fn norm(a: V3) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}
fn angle(a: V3, b: V3) -> f64 {
    let d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let n = norm(a) * norm(b);
    if n <= 0.0 {
        0.0
    } else {
        (d / n).clamp(-1.0, 1.0).acos()
    }
}

impl SkeletonActionRecognizer {
    /// A recogniser for joints in `layout`.
    ///
    /// # Errors
    /// The layout lacks one of the shoulders, hips, knees, ankles or wrists (never for the
    /// three built-in layouts).
    pub fn new(layout: Layout) -> Result<Self> {
        let at = |name: &str| {
            layout.index(name).ok_or_else(|| Error::Parameter {
                name: "layout",
                value: format!("{layout:?}"),
                why: "lacks a shoulder, hip, knee, ankle or wrist",
            })
        };
        Ok(Self {
            layout,
            joints: Joints {
                l_shoulder: at("left_shoulder")?,
                r_shoulder: at("right_shoulder")?,
                l_hip: at("left_hip")?,
                r_hip: at("right_hip")?,
                l_knee: at("left_knee")?,
                r_knee: at("right_knee")?,
                l_ankle: at("left_ankle")?,
                r_ankle: at("right_ankle")?,
                l_wrist: at("left_wrist")?,
                r_wrist: at("right_wrist")?,
            },
            pelvis: VecDeque::new(),
            state: None,
            pending: None,
            last_s: None,
        })
    }

    /// The layout.
    #[must_use]
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// The current action (`None`: none of the three).
    #[must_use]
    pub fn state(&self) -> Option<SkeletonAction> {
        self.state
    }

    /// Measures the primitives of one frame; `None` when a needed joint is missing.
    #[must_use]
    pub fn primitives(&self, joints: &[Option<V3>]) -> Option<Primitives> {
        let j = &self.joints;
        let get = |i: usize| joints.get(i).copied().flatten();
        let (ls, rs) = (get(j.l_shoulder)?, get(j.r_shoulder)?);
        let (lh, rh) = (get(j.l_hip)?, get(j.r_hip)?);
        let (lk, rk) = (get(j.l_knee)?, get(j.r_knee)?);
        let (la, ra) = (get(j.l_ankle)?, get(j.r_ankle)?);
        let (lw, rw) = (get(j.l_wrist)?, get(j.r_wrist)?);
        let pelvis = mid(lh, rh);
        let shoulders = mid(ls, rs);
        let trunk = sub(shoulders, pelvis);
        let knee = |hip: V3, knee: V3, ankle: V3| angle(sub(knee, hip), sub(ankle, knee));
        // Facing: the horizontal normal of the shoulder line.
        let line = sub(rs, ls);
        let mut facing = [-line[1], line[0]];
        let hands = mid(lw, rw);
        let to_hands = [hands[0] - pelvis[0], hands[1] - pelvis[1]];
        let fn_ = (facing[0] * facing[0] + facing[1] * facing[1]).sqrt();
        let forward = if fn_ > 1e-9 {
            facing = [facing[0] / fn_, facing[1] / fn_];
            // The left-to-right shoulder line turned a quarter counter-clockwise (seen from
            // above, z up) points forward.
            to_hands[0] * facing[0] + to_hands[1] * facing[1]
        } else {
            0.0
        };
        let head_z = shoulders[2] + 0.3;
        Some(Primitives {
            trunk_tilt_rad: angle(trunk, [0.0, 0.0, 1.0]),
            knee_flexion_rad: knee(lh, lk, la).min(knee(rh, rk, ra)),
            pelvis_speed_mps: None,
            hands_forward_m: forward,
            hands_at_body_height: hands[2] >= pelvis[2] - 0.1 && hands[2] <= head_z,
        })
    }

    /// Takes the next frame's joints (in the layout's order, `None` where missing) at
    /// `timestamp_s` and returns the action after it.
    ///
    /// # Errors
    /// The timestamp is not finite or not after the previous one.
    pub fn push(
        &mut self,
        timestamp_s: f64,
        joints: &[Option<V3>],
    ) -> Result<Option<SkeletonAction>> {
        if !timestamp_s.is_finite() || self.last_s.is_some_and(|p| timestamp_s <= p) {
            return Err(Error::Parameter {
                name: "timestamp_s",
                value: format!("{timestamp_s} (previous {:?})", self.last_s),
                why: "must be finite and after the previous frame's",
            });
        }
        self.last_s = Some(timestamp_s);
        let Some(mut p) = self.primitives(joints) else {
            return Ok(self.state);
        };
        let j = &self.joints;
        let pelvis = match (
            joints.get(j.l_hip).copied().flatten(),
            joints.get(j.r_hip).copied().flatten(),
        ) {
            (Some(a), Some(b)) => mid(a, b),
            _ => return Ok(self.state),
        };
        while self
            .pelvis
            .front()
            .is_some_and(|(t, _)| timestamp_s - t > SPEED_WINDOW_S)
        {
            self.pelvis.pop_front();
        }
        self.pelvis.push_back((timestamp_s, [pelvis[0], pelvis[1]]));
        if let (Some((t0, a)), Some((t1, b))) = (self.pelvis.front(), self.pelvis.back())
            && t1 > t0
        {
            let d = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
            p.pelvis_speed_mps = Some(d / (t1 - t0));
        }
        let low = p.trunk_tilt_rad >= BENT_TRUNK_RAD || p.knee_flexion_rad >= BENT_KNEE_RAD;
        let moving = p
            .pelvis_speed_mps
            .is_some_and(|v| v >= MOVING_PELVIS_SPEED_MPS);
        let forward = p.hands_forward_m >= HANDS_FORWARD_M && p.hands_at_body_height;
        use SkeletonAction::{Carrying, Lifting, Repositioning};
        let next = match self.state {
            None if low => Some(Lifting),
            Some(Lifting) if moving && forward => Some(Carrying),
            Some(Lifting) if moving => None,
            Some(Carrying) if !moving => Some(Repositioning),
            Some(Repositioning) if moving && forward => Some(Carrying),
            Some(Repositioning) if !low && !forward && !moving => None,
            s => s,
        };
        if next == self.state {
            self.pending = None;
        } else {
            let count = match self.pending {
                Some((cand, n)) if cand == next => n + 1,
                _ => 1,
            };
            if count >= DEBOUNCE_FRAMES {
                self.state = next;
                self.pending = None;
            } else {
                self.pending = Some((next, count));
            }
        }
        Ok(self.state)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::indexing_slicing)]
    use super::*;

    /// COCO-17 joints of a figure facing +y with its pelvis at `(x, y)`: trunk tilted forward
    /// by `tilt`, wrists `forward` m ahead of the pelvis at height `hands_z`.
    fn figure(x: f64, y: f64, tilt: f64, forward: f64, hands_z: f64) -> Vec<Option<[f64; 3]>> {
        let mut j = vec![None; 17];
        let (pz, trunk) = (0.94, 0.52);
        let sh = [x, y + trunk * tilt.sin(), pz + trunk * tilt.cos()];
        j[5] = Some([sh[0] - 0.18, sh[1], sh[2]]);
        j[6] = Some([sh[0] + 0.18, sh[1], sh[2]]);
        j[11] = Some([x - 0.12, y, pz]);
        j[12] = Some([x + 0.12, y, pz]);
        j[13] = Some([x - 0.12, y, 0.51]);
        j[14] = Some([x + 0.12, y, 0.51]);
        j[15] = Some([x - 0.12, y, 0.08]);
        j[16] = Some([x + 0.12, y, 0.08]);
        j[9] = Some([x - 0.18, y + forward, hands_z]);
        j[10] = Some([x + 0.18, y + forward, hands_z]);
        j
    }

    #[test]
    fn a_pick_carry_place_cycle_is_recognised_in_order() {
        let mut rec = SkeletonActionRecognizer::new(Layout::Coco17).unwrap();
        let mut t = 0.0;
        let mut run = |rec: &mut SkeletonActionRecognizer,
                       frames: usize,
                       f: &dyn Fn(usize) -> Vec<Option<V3>>| {
            let mut last = None;
            for k in 0..frames {
                t += 1.0 / 30.0;
                last = rec.push(t, &f(k)).unwrap();
            }
            last
        };
        assert_eq!(
            run(&mut rec, 30, &|_| figure(0.0, 0.0, 0.0, 0.02, 0.87)),
            None
        );
        // Bending 60 degrees to the parcel, then rising with it in front.
        assert_eq!(
            run(&mut rec, 30, &|_| figure(0.0, 0.0, 1.05, 0.5, 0.4)),
            Some(SkeletonAction::Lifting)
        );
        assert_eq!(
            run(&mut rec, 15, &|_| figure(0.0, 0.0, 0.05, 0.33, 1.05)),
            Some(SkeletonAction::Lifting)
        );
        // Walking at 1.2 m/s with the hands in front.
        assert_eq!(
            run(&mut rec, 45, &|k| figure(
                0.0,
                0.04 * k as f64,
                0.05,
                0.33,
                1.05
            )),
            Some(SkeletonAction::Carrying)
        );
        // Stopping to put it down.
        let y = 0.04 * 44.0;
        assert_eq!(
            run(&mut rec, 30, &|_| figure(0.0, y, 0.8, 0.45, 0.5)),
            Some(SkeletonAction::Repositioning)
        );
        // Upright, arms down: done.
        assert_eq!(
            run(&mut rec, 30, &|_| figure(0.0, y, 0.0, 0.02, 0.87)),
            None
        );
        // Walking empty-handed is no action.
        assert_eq!(
            run(&mut rec, 45, &|k| figure(
                0.0,
                y + 0.04 * k as f64,
                0.0,
                0.05,
                0.87
            )),
            None
        );
    }

    #[test]
    fn missing_joints_keep_the_state_and_time_must_advance() {
        let mut rec = SkeletonActionRecognizer::new(Layout::MediaPipe33).unwrap();
        assert_eq!(rec.push(0.0, &vec![None; 33]).unwrap(), None);
        assert!(rec.push(0.0, &vec![None; 33]).is_err());
        assert!(rec.push(f64::NAN, &vec![None; 33]).is_err());
        // A reach that rises without walking off with anything ends as no action.
        let mut rec = SkeletonActionRecognizer::new(Layout::Coco17).unwrap();
        let mut t = 0.0;
        for _ in 0..10 {
            t += 1.0 / 30.0;
            rec.push(t, &figure(0.0, 0.0, 1.0, 0.5, 0.5)).unwrap();
        }
        assert_eq!(rec.state(), Some(SkeletonAction::Lifting));
        for _ in 0..10 {
            t += 1.0 / 30.0;
            assert_eq!(
                rec.push(t, &vec![None; 17]).unwrap(),
                Some(SkeletonAction::Lifting)
            );
        }
        for k in 0..30 {
            t += 1.0 / 30.0;
            rec.push(t, &figure(0.0, -0.04 * k as f64, 0.0, 0.0, 0.87))
                .unwrap();
        }
        assert_eq!(rec.state(), None);
    }
}
