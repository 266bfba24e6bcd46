//! Skeleton gap filling: a joint missing for a moment keeps its last position.

use hrc_owas::Keypoint;

/// Fills short gaps in the skeleton: a joint (or the whole skeleton) missing in a frame takes
/// its last detected position if that is at most `max_gap_s` old, so one missed detection
/// does not make the OWAS codes unknown. Older gaps stay missing ("unknown is a value").
#[derive(Debug, Clone)]
pub struct JointGapFiller {
    max_gap_s: f64,
    last: Vec<Option<(f64, Keypoint)>>,
    filled: u64,
}

impl JointGapFiller {
    /// A filler bridging gaps of at most `max_gap_s` (0 disables it).
    pub fn new(max_gap_s: f64) -> Self {
        Self {
            max_gap_s,
            last: Vec::new(),
            filled: 0,
        }
    }

    /// Joints filled so far.
    pub fn filled(&self) -> u64 {
        self.filled
    }

    /// Fills `skeleton` in place (joints with confidence below `min_confidence` are missing).
    pub fn fill(
        &mut self,
        timestamp_s: f64,
        skeleton: &mut Option<Vec<Keypoint>>,
        n_joints: usize,
        min_confidence: f64,
    ) {
        if self.last.len() != n_joints {
            self.last = vec![None; n_joints];
        }
        if skeleton.is_none() {
            if self.max_gap_s <= 0.0 || self.last.iter().all(Option::is_none) {
                return;
            }
            *skeleton = Some(vec![Keypoint::MISSING; n_joints]);
        }
        let Some(joints) = skeleton else {
            return;
        };
        for (k, last) in joints.iter_mut().zip(self.last.iter_mut()) {
            if k.valid_position(min_confidence).is_some() {
                *last = Some((timestamp_s, *k));
            } else if let Some((t, prev)) = *last
                && timestamp_s - t <= self.max_gap_s
            {
                *k = prev;
                self.filled += 1;
            }
        }
    }
}
