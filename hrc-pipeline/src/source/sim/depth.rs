//! The depth image of the resting parcels (hrc_volumetric's D435-like renderer) and their
//! noisy masks, re-rendered only when the set of resting parcels changes.

use std::sync::Arc;

use rand::RngExt;

use hrc_volumetric::{BoxSpec, DepthNoise, Scene};

use hrc_volumetric::Camera;
use rand_pcg::Pcg64Mcg;

use super::timeline::Timeline;
use crate::error::Result;
use crate::frame::DepthFrame;
use hrc_perception::rle::Mask;

/// A depth rendering of a set of resting parcels, with their noisy masks.
#[derive(Debug, Clone)]
pub(super) struct Rendered {
    pub(super) resting: Vec<usize>,
    pub(super) depth: Arc<DepthFrame>,
    pub(super) masks: Vec<Arc<Mask>>,
}

/// The depth image and the masks of the parcels in it.
pub(super) type DepthAndMasks = (Arc<DepthFrame>, Vec<(usize, Arc<Mask>)>);

/// The current rendering, the empty floor's (rendered once) and the number of renderings.
#[derive(Debug, Default)]
pub(super) struct DepthCache {
    rendered: Option<Rendered>,
    empty: Option<Arc<DepthFrame>>,
    pub(super) renders: u64,
}

/// What a rendering depends on besides the time.
pub(super) struct DepthScene<'a> {
    /// The parcels.
    pub(super) timeline: &'a Timeline,
    /// The camera.
    pub(super) camera: Camera,
    /// The run's seed (the renderer's noise is seeded from it and the rendering count).
    pub(super) seed: u64,
    /// Probability of flipping a mask pixel at the parcel's edge.
    pub(super) mask_edge_flip: f64,
}

impl DepthCache {
    /// Renders the resting parcels at `t_s` if their set changed.
    pub(super) fn depth_for(
        &mut self,
        t_s: f64,
        s: &DepthScene<'_>,
        rng: &mut Pcg64Mcg,
    ) -> Result<DepthAndMasks> {
        let resting: Vec<usize> = (0..s.timeline.instances.len())
            .filter(|&id| matches!(s.timeline.parcel_pose(id, t_s), Some((_, false))))
            .collect();
        if let Some(r) = &self.rendered
            && r.resting == resting
        {
            return Ok((
                Arc::clone(&r.depth),
                resting
                    .iter()
                    .copied()
                    .zip(r.masks.iter().cloned())
                    .collect(),
            ));
        }
        if resting.is_empty()
            && let Some(empty) = &self.empty
        {
            self.rendered = Some(Rendered {
                resting,
                depth: Arc::clone(empty),
                masks: Vec::new(),
            });
            return Ok((Arc::clone(empty), Vec::new()));
        }
        let boxes = resting
            .iter()
            .filter_map(|&id| s.timeline.instances.get(id))
            .map(|inst| BoxSpec {
                size_m: inst.truth.size_m,
                world_from_box: inst.rest,
            })
            .collect();
        self.renders += 1;
        let scene = Scene {
            camera: s.camera,
            boxes,
            noise: DepthNoise::d435(),
            depth_scale_m: 0.001,
            seed: s
                .seed
                .wrapping_mul(0x9E37_79B9_7F4A_7C15)
                .wrapping_add(self.renders),
        };
        let r = scene.render()?;
        let (w, h) = (r.width, r.height);
        let flip = s.mask_edge_flip;
        let mut masks = Vec::with_capacity(r.masks.len());
        for m in &r.masks {
            let mut data = m.clone();
            // Flip boundary pixels: a segmenter's edge is uncertain by about a pixel.
            let (wu, hu) = (w as usize, h as usize);
            for y in 1..hu.saturating_sub(1) {
                for x in 1..wu.saturating_sub(1) {
                    let i = y * wu + x;
                    let c = m.get(i).copied().unwrap_or(0);
                    let edge = [i - 1, i + 1, i - wu, i + wu]
                        .iter()
                        .any(|&j| m.get(j).copied().unwrap_or(0) != c);
                    if edge
                        && rng.random::<f64>() < flip
                        && let Some(d) = data.get_mut(i)
                    {
                        *d = 255 - c;
                    }
                }
            }
            masks.push(Arc::new(Mask {
                width: wu,
                height: hu,
                data: data.into_iter().map(|v| u8::from(v != 0)).collect(),
            }));
        }
        let depth = Arc::new(DepthFrame {
            width: w,
            height: h,
            depth_z16: r.depth_z16,
            depth_scale_m: r.depth_scale_m,
            version: self.renders,
        });
        let out = resting.iter().copied().zip(masks.iter().cloned()).collect();
        if resting.is_empty() {
            self.empty = Some(Arc::clone(&depth));
        }
        self.rendered = Some(Rendered {
            resting,
            depth: Arc::clone(&depth),
            masks,
        });
        Ok((depth, out))
    }
}
