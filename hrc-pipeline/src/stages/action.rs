//! The action stage: the skeleton-based recogniser of the three actions.

use std::sync::Arc;

use hrc_owas::Layout;
use hrc_perception::skeleton_action::{SkeletonAction, SkeletonActionRecognizer};

use super::perceive::Perceived;
use super::stage::{FrameIndexed, Stage};
use crate::error::Result;
use crate::observation::Observation;

/// Action recognition: the action model's scores when perception gives them (SlowOnly),
/// else the skeleton-based recogniser of `hrc-perception`.
#[derive(Debug, Clone)]
pub struct ActionStage {
    recognizer: SkeletonActionRecognizer,
    buffer: Vec<Option<[f64; 3]>>,
}

impl ActionStage {
    /// A stage for skeletons in `layout`.
    pub fn new(layout: Layout) -> Result<Self> {
        let l = match layout {
            Layout::Coco17 => hrc_perception::Layout::Coco17,
            Layout::Body25 => hrc_perception::Layout::Body25,
            Layout::MediaPipe33 => hrc_perception::Layout::MediaPipe33,
        };
        Ok(Self {
            recognizer: SkeletonActionRecognizer::new(l)?,
            buffer: Vec::new(),
        })
    }

    /// One frame: the action (`None`: none of the three).
    pub fn step(&mut self, timestamp_s: f64, obs: &Observation) -> Result<Option<SkeletonAction>> {
        if let Some(scores) = &obs.action {
            let best = scores
                .scores
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(b.1))
                .and_then(|(i, _)| scores.labels.get(i));
            return Ok(best.and_then(|l| SkeletonAction::ALL.into_iter().find(|a| a.label() == l)));
        }
        let Some(joints) = &obs.skeleton else {
            return Ok(self.recognizer.state());
        };
        self.buffer.clear();
        self.buffer
            .extend(joints.iter().map(|k| k.valid_position(0.3)));
        Ok(self.recognizer.push(timestamp_s, &self.buffer)?)
    }
}

impl Stage for ActionStage {
    type In = Arc<Perceived>;
    type Out = Recognised;

    fn handle(&mut self, p: Arc<Perceived>) -> Result<Option<Recognised>> {
        let action = self.step(p.timestamp_s, &p.observation)?;
        Ok(Some(Recognised {
            index: p.index,
            action,
        }))
    }
}

/// The action stage's message.
#[derive(Debug, Clone, Copy)]
pub struct Recognised {
    /// Frame index.
    pub index: u64,
    /// The recognised action.
    pub action: Option<SkeletonAction>,
}

impl FrameIndexed for Recognised {
    fn frame_index(&self) -> u64 {
        self.index
    }
}
