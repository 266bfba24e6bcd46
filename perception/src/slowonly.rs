//! SlowOnly (mmaction2) action recognition around the model: frame
//! preprocessing, 8-frame clips sampled every 4 frames, and class scores
//! from the per-view logits.
//!
//! The preprocessing is mmaction2's test pipeline for SlowOnly:
//! `Resize(scale=(-1, 256))` (the short side to 256, aspect kept, `mmcv`'s
//! `int(x * s + 0.5)` sizes, OpenCV bilinear), `CenterCrop(224)` (offsets
//! `(w - 224) // 2`, `(h - 224) // 2`), then the data preprocessor's
//! `(x - mean) / std` on RGB 0-255 with mean `[123.675, 116.28, 103.53]` and
//! std `[58.395, 57.12, 57.375]`, laid out `[N, views, 3, T, 224, 224]`.
//! Scores are the softmax of each view's logits averaged over the views
//! (`average_clips='prob'`).

use crate::error::{Error, Result};
use crate::letterbox::resize_linear;
use crate::view::ImageView;

/// ImageNet mean on RGB 0-255, as mmaction2 configs write it.
pub const MEAN_RGB: [f32; 3] = [123.675, 116.28, 103.53];
/// ImageNet standard deviation on RGB 0-255.
pub const STD_RGB: [f32; 3] = [58.395, 57.12, 57.375];
/// Frames in a clip.
pub const CLIP_LEN: usize = 8;
/// Frames between two sampled frames.
pub const FRAME_INTERVAL: usize = 4;
/// The short side after resizing.
pub const SHORT_SIDE: usize = 256;
/// The crop size.
pub const CROP: usize = 224;

/// The paper's three actions, in the order the paper's classifier outputs them.
pub const PAPER_LABELS: [&str; 3] = ["lifting", "carrying", "repositioning"];

/// One preprocessed frame: `[3, 224, 224]` normalised floats, channel-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame(pub Vec<f32>);

/// mmcv's `rescale_size` for a short side of `short`: `(int(w * s + 0.5), int(h * s + 0.5))`.
#[must_use]
pub fn rescaled_size(w: usize, h: usize, short: usize) -> [usize; 2] {
    let s = short as f64 / w.min(h) as f64;
    [(w as f64 * s + 0.5) as usize, (h as f64 * s + 0.5) as usize]
}

/// Preprocesses one frame for SlowOnly.
///
/// # Errors
/// The frame is smaller than the crop after resizing (never for a real camera).
pub fn preprocess_frame(img: &ImageView<'_>) -> Result<Frame> {
    let [w, h] = rescaled_size(img.width(), img.height(), SHORT_SIDE);
    if w < CROP || h < CROP {
        return Err(Error::Parameter {
            name: "frame size",
            value: format!("{}x{}", img.width(), img.height()),
            why: "is smaller than the 224 x 224 crop after resizing",
        });
    }
    let rgb = img.to_rgb_vec();
    let resized = if [w, h] == [img.width(), img.height()] {
        rgb
    } else {
        resize_linear(&rgb, img.width(), img.height(), w, h)
    };
    let (left, top) = ((w - CROP) / 2, (h - CROP) / 2);
    let mut out = vec![0f32; 3 * CROP * CROP];
    for y in 0..CROP {
        for x in 0..CROP {
            let src = ((y + top) * w + (x + left)) * 3;
            for c in 0..3 {
                let v = f32::from(resized.get(src + c).copied().unwrap_or(0));
                if let (Some(o), Some(m), Some(s)) = (
                    out.get_mut((c * CROP + y) * CROP + x),
                    MEAN_RGB.get(c),
                    STD_RGB.get(c),
                ) {
                    *o = (v - m) / s;
                }
            }
        }
    }
    Ok(Frame(out))
}

/// Keeps the frames a streaming clip needs: the last [`CLIP_LEN`] frames
/// taken every [`FRAME_INTERVAL`] frames, ending at the newest one.
#[derive(Clone, Debug, Default)]
pub struct ClipSampler {
    frames: std::collections::VecDeque<Frame>,
    seen: u64,
}

impl ClipSampler {
    /// An empty sampler.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Whether frame number `index` (0-based, counting every camera frame)
    /// is one a clip uses: every fourth frame.
    #[must_use]
    pub fn wants(&self, index: u64) -> bool {
        index.is_multiple_of(FRAME_INTERVAL as u64)
    }

    /// Adds a sampled frame; returns true when a full clip is available.
    pub fn push(&mut self, frame: Frame) -> bool {
        if self.frames.len() == CLIP_LEN {
            self.frames.pop_front();
        }
        self.frames.push_back(frame);
        self.seen += 1;
        self.frames.len() == CLIP_LEN
    }

    /// The clip as the model input for one view, `[1, 1, 3, 8, 224, 224]`
    /// flattened, or `None` until 8 frames were pushed.
    #[must_use]
    pub fn clip(&self) -> Option<Vec<f32>> {
        if self.frames.len() < CLIP_LEN {
            return None;
        }
        Some(clip_tensor(
            self.frames.iter().collect::<Vec<_>>().as_slice(),
        ))
    }
}

/// Stacks `T` frames into one view `[3, T, 224, 224]`.
#[must_use]
pub fn clip_tensor(frames: &[&Frame]) -> Vec<f32> {
    let t_len = frames.len();
    let plane = CROP * CROP;
    let mut out = vec![0f32; 3 * t_len * plane];
    for (t, f) in frames.iter().enumerate() {
        for c in 0..3 {
            let dst = (c * t_len + t) * plane;
            if let (Some(d), Some(s)) = (
                out.get_mut(dst..dst + plane),
                f.0.get(c * plane..(c + 1) * plane),
            ) {
                d.copy_from_slice(s);
            }
        }
    }
    out
}

/// mmaction2's test-mode frame indices for a whole video (`SampleFrames`
/// with `test_mode=True`): `num_clips` evenly spaced clips of
/// [`CLIP_LEN`] frames every [`FRAME_INTERVAL`], wrapping past the end.
#[must_use]
pub fn test_mode_indices(total_frames: usize, num_clips: usize) -> Vec<Vec<usize>> {
    let ori = (CLIP_LEN * FRAME_INTERVAL) as f64;
    let avg = (total_frames as f64 - ori + 1.0) / num_clips as f64;
    (0..num_clips)
        .map(|k| {
            let offset = if total_frames as f64 > ori - 1.0 {
                (k as f64 * avg + avg / 2.0) as usize
            } else {
                0
            };
            (0..CLIP_LEN)
                .map(|i| (offset + i * FRAME_INTERVAL) % total_frames.max(1))
                .collect()
        })
        .collect()
}

/// Class scores from the model's logits `[N * views, C]`: softmax per view,
/// averaged over each clip's views.
///
/// # Errors
/// The logits are not `n * views * classes` long.
pub fn scores(logits: &[f32], views: usize, classes: usize) -> Result<Vec<Vec<f32>>> {
    if views == 0 || classes == 0 || !logits.len().is_multiple_of(views * classes) {
        return Err(Error::Output {
            output: "cls_score".into(),
            message: format!(
                "{} logits do not split into views of {views} x {classes} classes",
                logits.len()
            ),
        });
    }
    Ok(logits
        .chunks_exact(views * classes)
        .map(|clip| {
            let mut mean = vec![0f32; classes];
            for view in clip.chunks_exact(classes) {
                let max = view.iter().copied().fold(f32::NEG_INFINITY, f32::max);
                let exps: Vec<f32> = view.iter().map(|l| (l - max).exp()).collect();
                let sum: f32 = exps.iter().sum();
                for (m, e) in mean.iter_mut().zip(&exps) {
                    *m += e / sum / views as f32;
                }
            }
            mean
        })
        .collect())
}

/// Reads a label file: one class name a line, blank lines ignored.
///
/// # Errors
/// The file cannot be read or has no labels.
pub fn read_labels(path: impl AsRef<std::path::Path>) -> Result<Vec<String>> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_owned(),
        source,
    })?;
    let labels: Vec<String> = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .map(str::to_owned)
        .collect();
    if labels.is_empty() {
        return Err(Error::NoLabels {
            path: path.to_owned(),
        });
    }
    Ok(labels)
}
