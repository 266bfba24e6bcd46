//! The OWAS stage: streaming OWAS classification and the fatigue level the tree reads.

use hrc_owas::{Keypoint, Layout, Load, RiskSignal, Skeleton, StreamingClassifier};

use super::grasp::Grasped;
use super::stage::{FrameIndexed, Stage};
use crate::config::{FatigueConfig, FatigueRule};
use crate::error::{Error, Result};
use crate::frame::Clock;

/// The OWAS stage's result for one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct OwasOutput {
    /// The streaming classifier's assessment.
    pub assessment: hrc_owas::FrameAssessment,
    /// The tree's `fatigue_level`, 0-1.
    pub fatigue_level: f64,
    /// Whether the level is at or above the threshold.
    pub risky: bool,
    /// The level crossed the threshold upwards on this frame.
    pub risk_rising: bool,
    /// A sustained-risk episode is open.
    pub sustained: bool,
}

/// OWAS from the 3D skeleton (`hrc_owas::StreamingClassifier`) and the fatigue rule.
#[derive(Debug, Clone)]
pub struct OwasStage {
    stream: StreamingClassifier,
    fatigue: FatigueConfig,
    layout: Layout,
    missing: Vec<Keypoint>,
    level: f64,
    risky_until_s: Option<(f64, f64)>,
    sustained: bool,
    risky: bool,
    /// Stamps `Assessed::done_ns`.
    clock: Clock,
}

impl OwasStage {
    /// A stage reading skeletons in `layout`.
    pub fn new(
        config: hrc_owas::StreamConfig,
        fatigue: FatigueConfig,
        layout: Layout,
        clock: Clock,
    ) -> Result<Self> {
        let n = layout.joint_count();
        Ok(Self {
            stream: StreamingClassifier::new(config)?,
            fatigue,
            layout,
            missing: vec![Keypoint::MISSING; n],
            level: 0.0,
            risky_until_s: None,
            sustained: false,
            risky: false,
            clock,
        })
    }

    /// The running session summary.
    pub fn summary(&self) -> hrc_owas::SessionSummary {
        self.stream.summary()
    }

    /// One frame.
    pub fn step(
        &mut self,
        timestamp_s: f64,
        skeleton: Option<&[Keypoint]>,
        load_kg: Option<f64>,
    ) -> Result<OwasOutput> {
        let joints = skeleton.unwrap_or(&self.missing);
        let sk = Skeleton::new(self.layout, joints)?;
        let load = load_kg
            .map(Load::from_kg)
            .transpose()?
            .unwrap_or(Load::UpTo10Kg);
        let a = self.stream.push(timestamp_s, &sk, Some(load))?;
        match a.risk {
            Some(RiskSignal::Started { .. }) => self.sustained = true,
            Some(RiskSignal::Ended(_)) => self.sustained = false,
            None => {}
        }
        let from_category =
            |c: Option<hrc_owas::ActionCategory>| c.map(|c| (f64::from(c.code()) - 1.0) / 3.0);
        let now = match self.fatigue.rule {
            FatigueRule::Smoothed => from_category(a.smoothed),
            FatigueRule::Raw => from_category(a.category),
            FatigueRule::Sustained => Some(if self.sustained { 1.0 } else { 0.0 }),
        };
        // Unknown keeps the last level.
        if let Some(level) = now {
            self.level = level;
        }
        let th = self.fatigue.threshold;
        if self.level >= th {
            self.risky_until_s = Some((timestamp_s + self.fatigue.hold_s, self.level));
        }
        let level = match self.risky_until_s {
            Some((until, held)) if timestamp_s <= until => self.level.max(held),
            _ => self.level,
        };
        let risky = level >= th;
        let rising = risky && !self.risky;
        self.risky = risky;
        Ok(OwasOutput {
            assessment: a,
            fatigue_level: level,
            risky,
            risk_rising: rising,
            sustained: self.sustained,
        })
    }
}

impl Stage for OwasStage {
    type In = Grasped;
    type Out = Assessed;

    fn handle(&mut self, grasped: Grasped) -> Result<Option<Assessed>> {
        let obs = &grasped.perceived.observation;
        if obs.layout != self.layout {
            return Err(Error::Stage {
                stage: "owas",
                message: format!(
                    "frame {}: a {} skeleton, the stage reads {}",
                    grasped.perceived.index,
                    obs.layout.name(),
                    self.layout.name()
                ),
            });
        }
        // The load counts while the operator holds the measured parcel.
        let load = if grasped.grasp.holding {
            grasped.grasp.target.as_ref().map(|t| t.estimate.weight_kg)
        } else {
            None
        };
        let owas = self.step(grasped.perceived.timestamp_s, obs.skeleton.as_deref(), load)?;
        let done_ns = self.clock.now_ns();
        Ok(Some(Assessed {
            grasped,
            owas,
            done_ns,
        }))
    }
}

/// The OWAS stage's message.
#[derive(Debug)]
pub struct Assessed {
    /// Everything before it.
    pub grasped: Grasped,
    /// The OWAS result.
    pub owas: OwasOutput,
    /// When the OWAS result was ready, nanoseconds on the run's clock.
    pub done_ns: u64,
}

impl FrameIndexed for Assessed {
    fn frame_index(&self) -> u64 {
        self.grasped.perceived.index
    }
}
