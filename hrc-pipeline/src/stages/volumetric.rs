//! The volumetric stage: each resting parcel measured once from its mask and the depth, and
//! remembered by position.

use std::sync::Arc;

use nalgebra::{Isometry3, Point3};

use hrc_volumetric::{DepthImage, Estimate, Estimator, Intrinsics, Mask, Region};

use super::perceive::Perceived;
use super::stage::{FrameIndexed, Stage, dist_xy};
use crate::config::{VolumetricConfig, VolumetricMode};
use crate::error::{Error, Result};
use crate::frame::DepthFrame;
use hrc_perception::rle::Mask as PerceivedMask;

use crate::observation::Observation;

/// A parcel measured at rest.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MeasuredParcel {
    /// Measurement number, from 0.
    pub id: u64,
    /// Sensor time of the measurement, seconds.
    pub timestamp_s: f64,
    /// Top-face centre in the world, metres.
    pub position_m: [f64; 3],
    /// Pixels in its mask when measured.
    pub mask_pixels: u64,
    /// The estimate.
    pub estimate: Estimate,
}

/// The volumetric stage: measures each parcel once where it rests, remembers it by position.
#[derive(Debug)]
pub struct VolumetricStage {
    config: VolumetricConfig,
    estimator: Estimator,
    /// The estimator's settings (paper mode without a `Dmax` takes it from the floor per
    /// measurement).
    settings: hrc_volumetric::Config,
    known: Vec<(MeasuredParcel, f64)>,
    next_id: u64,
    /// The masks of the last frame and the parcel each showed (unchanged masks are not
    /// measured again).
    seen_masks: Vec<(Arc<PerceivedMask>, Option<u64>)>,
    failures: u64,
    shared: Arc<Vec<MeasuredParcel>>,
}

/// What the volumetric stage did on a frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VolumetricOutput {
    /// Parcels measured on this frame.
    pub measured: Vec<MeasuredParcel>,
    /// Every remembered parcel.
    pub known: Arc<Vec<MeasuredParcel>>,
    /// Measurements that failed on this frame (error text).
    pub failed: Vec<String>,
}

impl VolumetricStage {
    /// A stage with `config`.
    pub fn new(config: &VolumetricConfig) -> Result<Self> {
        let est = hrc_volumetric::Config {
            mode: match config.mode {
                VolumetricMode::Metric => hrc_volumetric::Mode::Metric,
                VolumetricMode::Paper => hrc_volumetric::Mode::Paper,
            },
            factor_cm3_per_kg: config.factor_cm3_per_kg,
            dmax_m: config.dmax_m,
            ..hrc_volumetric::Config::default()
        };
        Ok(Self {
            config: *config,
            estimator: Estimator::new(est)?,
            settings: est,
            known: Vec::new(),
            next_id: 0,
            seen_masks: Vec::new(),
            failures: 0,
            shared: Arc::new(Vec::new()),
        })
    }

    /// Measurements that failed so far.
    pub fn failures(&self) -> u64 {
        self.failures
    }

    /// One frame.
    pub fn step(
        &mut self,
        timestamp_s: f64,
        obs: &Observation,
        depth: Option<&DepthFrame>,
        intrinsics: &Intrinsics,
        world_from_camera: &Isometry3<f64>,
    ) -> Result<VolumetricOutput> {
        let mut out = VolumetricOutput::default();
        let forget = self.config.forget_after_s;
        let before = self.known.len();
        self.known.retain(|(_, last)| timestamp_s - last <= forget);
        let mut changed = self.known.len() != before;
        let masks: Vec<Arc<PerceivedMask>> = obs
            .parcels
            .iter()
            .filter(|d| !d.held)
            .filter_map(|d| d.mask.clone())
            .collect();
        let mut seen = Vec::with_capacity(masks.len());
        if let Some(depth) = depth {
            for mask in &masks {
                if let Some((_, id)) = self.seen_masks.iter().find(|(m, _)| Arc::ptr_eq(m, mask)) {
                    // The same mask as before: its parcel is still there.
                    if let Some((_, last)) = self.known.iter_mut().find(|(k, _)| Some(k.id) == *id)
                    {
                        *last = timestamp_s;
                    }
                    seen.push((Arc::clone(mask), *id));
                    continue;
                }
                let Some((position, pixels, centroid)) =
                    mask_top_world(mask, depth, intrinsics, world_from_camera)
                else {
                    seen.push((Arc::clone(mask), None));
                    continue;
                };
                if let Some((k, last)) = self.known.iter_mut().find(|(k, _)| {
                    // Same place and about the same size in the image.
                    let area =
                        (pixels as f64 - k.mask_pixels as f64).abs() / k.mask_pixels.max(1) as f64;
                    dist_xy(k.position_m, position) <= self.config.same_parcel_m && area <= 0.25
                }) {
                    *last = timestamp_s;
                    seen.push((Arc::clone(mask), Some(k.id)));
                    continue;
                }
                let image = DepthImage::z16(
                    &depth.depth_z16,
                    depth.width,
                    depth.height,
                    depth.depth_scale_m,
                )?;
                let (Ok(mask_w), Ok(mask_h)) =
                    (u32::try_from(mask.width), u32::try_from(mask.height))
                else {
                    return Err(Error::Stage {
                        stage: "volumetric",
                        message: format!("a {} x {} pixel mask", mask.width, mask.height),
                    });
                };
                let m = Mask::new(&mask.data, mask_w, mask_h)?;
                let result = match (self.settings.mode, self.settings.dmax_m) {
                    // The paper's Dmax: the floor's depth behind the parcel, from the camera
                    // pose (the floor is z = 0).
                    (hrc_volumetric::Mode::Paper, None) => {
                        match floor_depth_m(intrinsics, world_from_camera, centroid) {
                            Some(d) => Estimator::new(hrc_volumetric::Config {
                                dmax_m: Some(d),
                                ..self.settings
                            })
                            .and_then(|mut e| e.estimate(&image, Region::Mask(m), intrinsics)),
                            None => Err(hrc_volumetric::Error::Scene(
                                "the floor is not in view behind the parcel (no Dmax)".into(),
                            )),
                        }
                    }
                    _ => self.estimator.estimate(&image, Region::Mask(m), intrinsics),
                };
                match result {
                    Ok(estimate) => {
                        let p = MeasuredParcel {
                            id: self.next_id,
                            timestamp_s,
                            position_m: position,
                            mask_pixels: pixels,
                            estimate,
                        };
                        self.next_id += 1;
                        seen.push((Arc::clone(mask), Some(p.id)));
                        self.known.push((p.clone(), timestamp_s));
                        out.measured.push(p);
                    }
                    Err(e) => {
                        self.failures += 1;
                        seen.push((Arc::clone(mask), None));
                        out.failed.push(e.to_string());
                    }
                }
            }
        }
        // Remember only the masks of this frame.
        self.seen_masks = seen;
        changed |= !out.measured.is_empty();
        if changed {
            self.shared = Arc::new(self.known.iter().map(|(k, _)| k.clone()).collect());
        }
        out.known = Arc::clone(&self.shared);
        Ok(out)
    }
}

/// The world position of a parcel's top-face centre from its mask, the mask's pixel count
/// and its centroid pixel.
fn mask_top_world(
    mask: &PerceivedMask,
    depth: &DepthFrame,
    intr: &Intrinsics,
    world_from_camera: &Isometry3<f64>,
) -> Option<([f64; 3], u64, [f64; 2])> {
    let (mut sx, mut sy, mut n) = (0.0f64, 0.0f64, 0u64);
    let w = mask.width;
    for (i, &v) in mask.data.iter().enumerate() {
        if v != 0 {
            sx += (i % w) as f64;
            sy += (i / w) as f64;
            n += 1;
        }
    }
    if n == 0 {
        return None;
    }
    let (cx, cy) = (sx / n as f64, sy / n as f64);
    // The parcel's top face: deproject (a subsample of) the mask's pixels with depth, keep
    // the points within TOP_BAND_M of the highest (its 98th percentile, against flying
    // pixels) and take their centre. The mask's own centroid would lean towards the camera
    // on a tall box seen at an angle (its side face is in the mask too).
    let step = (n as usize / MAX_TOP_POINTS).max(1);
    let mut points: Vec<[f64; 3]> = Vec::with_capacity(MAX_TOP_POINTS + 1);
    for (k, (i, _)) in mask
        .data
        .iter()
        .enumerate()
        .filter(|(_, v)| **v != 0)
        .enumerate()
    {
        if k % step != 0 {
            continue;
        }
        let z = depth.depth_z16.get(i).copied().unwrap_or(0);
        if z == 0 {
            continue;
        }
        let (u, v) = ((i % w) as f32, (i / w) as f32);
        let p = intr.deproject([u, v], (f64::from(z) * depth.depth_scale_m) as f32);
        let pw = world_from_camera * Point3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
        points.push(pw.coords.into());
    }
    if points.is_empty() {
        return None;
    }
    let mut zs: Vec<f64> = points.iter().map(|p| p[2]).collect();
    zs.sort_by(f64::total_cmp);
    let top = zs.get((zs.len() - 1) * 98 / 100).copied()?;
    let (mut acc, mut m) = ([0.0f64; 3], 0usize);
    for p in points.iter().filter(|p| p[2] >= top - TOP_BAND_M) {
        for (a, v) in acc.iter_mut().zip(p) {
            *a += v;
        }
        m += 1;
    }
    if m == 0 {
        return None;
    }
    Some((acc.map(|a| a / m as f64), n, [cx, cy]))
}

/// At most about this many mask points place a parcel.
const MAX_TOP_POINTS: usize = 4096;
/// Points this far below the highest belong to the top face, metres.
const TOP_BAND_M: f64 = 0.03;

/// The depth (camera z) of the floor (world z = 0) seen at `pixel`, if the ray hits it.
fn floor_depth_m(
    intr: &Intrinsics,
    world_from_camera: &Isometry3<f64>,
    pixel: [f64; 2],
) -> Option<f64> {
    let ray = intr.ray([pixel[0] as f32, pixel[1] as f32]);
    let dir = world_from_camera.transform_vector(&nalgebra::Vector3::from(ray));
    let origin = world_from_camera.translation.vector;
    // The ray's camera-frame z is 1, so the parameter is the depth.
    (dir.z < -1e-9)
        .then(|| -origin.z / dir.z)
        .filter(|d| d.is_finite() && *d > 0.0)
}

impl Stage for VolumetricStage {
    type In = Arc<Perceived>;
    type Out = Measured;

    fn handle(&mut self, p: Arc<Perceived>) -> Result<Option<Measured>> {
        let volumetric = self.step(
            p.timestamp_s,
            &p.observation,
            p.depth.as_deref(),
            &p.intrinsics,
            &p.world_from_camera,
        )?;
        Ok(Some(Measured {
            index: p.index,
            volumetric,
        }))
    }
}

/// The volumetric stage's message.
#[derive(Debug)]
pub struct Measured {
    /// Frame index.
    pub index: u64,
    /// What it measured.
    pub volumetric: VolumetricOutput,
}

impl FrameIndexed for Measured {
    fn frame_index(&self) -> u64 {
        self.index
    }
}
