//! Ready-to-use models over ONNX Runtime (feature `onnx`): YOLO11
//! (detect, segment, pose) and SlowOnly. Each takes images, runs the model
//! and returns typed results in original-image pixels.
//!
//! # Input contracts
//! - **YOLO11** as exported by ultralytics (`model.export(format="onnx")`):
//!   input `images` `[N, 3, H, W]` float RGB in 0..1 (H, W from the
//!   metadata `imgsz`, else the input shape, else 640); `output0`
//!   `[N, 4 + nc + extra, anchors]` with `cx, cy, w, h`, the class scores,
//!   then 32 mask coefficients (segment) or `k x dims` keypoint values
//!   (pose); `output1` `[N, 32, H/4, W/4]` prototypes (segment). The task
//!   comes from the metadata `task`, else from the outputs; class names from
//!   `names`, else `class0`, `class1`, ...; keypoints from `kpt_shape`
//!   (default `[17, 3]`). A model exported with a fixed batch is run in
//!   chunks of that batch; a dynamic one on the whole batch at once.
//! - **SlowOnly** (mmaction2, exported with `tools/deployment/pytorch2onnx`
//!   or `mmdeploy`): input `[N, views, 3, 8, 224, 224]` (see
//!   [`crate::slowonly`] for the preprocessing), output logits
//!   `[N * views, classes]`. Labels: a file next to the model with the same
//!   stem and `.txt` (`slowonly.onnx` -> `slowonly.txt`), else `labels.txt`
//!   in the same folder, else the metadata `classes` (a JSON list).

use std::path::Path;
use std::sync::Mutex;
use std::time::Instant;

use crate::error::{Error, Result};
use crate::letterbox::{LetterboxGeometry, letterbox_into_tensor};
use crate::mask::Protos;
use crate::metadata::{parse_names, parse_usize_list};
use crate::onnx::{Model, ModelOptions, Output};
use crate::slowonly::{self, CLIP_LEN, CROP};
use crate::view::ImageView;
use crate::yolo::{Detection, PostprocessConfig, RawOutput, YoloTask, postprocess};

/// Where the time of one call went, in seconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Timings {
    /// Turning the images into the model input.
    pub preprocess_s: f64,
    /// Inside ONNX Runtime (including copying the outputs out).
    pub run_s: f64,
    /// Turning the outputs into results.
    pub postprocess_s: f64,
}

impl Timings {
    /// The time spent outside the model run, as a fraction of the run.
    #[must_use]
    pub fn overhead_fraction(&self) -> f64 {
        if self.run_s > 0.0 {
            (self.preprocess_s + self.postprocess_s) / self.run_s
        } else {
            0.0
        }
    }
}

fn output_err(model: &Model, message: String) -> Error {
    Error::Output {
        output: model.path().display().to_string(),
        message,
    }
}

/// The fixed batch of a model's first input (`None` when dynamic).
fn fixed_batch(model: &Model) -> Option<usize> {
    model
        .inputs()
        .first()
        .and_then(|(_, s)| s.first())
        .and_then(|&b| usize::try_from(b).ok())
        .filter(|&b| b > 0)
}

fn take<'o>(outputs: &'o [Output], name: &str, index: usize) -> Option<&'o Output> {
    outputs
        .iter()
        .find(|o| o.name == name)
        .or_else(|| outputs.get(index))
}

/// A YOLO11 detection, segmentation or pose model.
#[derive(Debug)]
pub struct Yolo {
    model: Model,
    task: YoloTask,
    names: Vec<String>,
    /// Model input width and height.
    input_wh: [usize; 2],
    input_name: String,
    batch: Option<usize>,
    config: PostprocessConfig,
    /// The model input, reused across calls (the letterbox writes every value).
    input: Mutex<Vec<f32>>,
}

impl Yolo {
    /// Loads an ultralytics YOLO11 ONNX export (see the module docs for
    /// what is read from it).
    ///
    /// # Errors
    /// ONNX Runtime is missing, the file does not load, or its inputs,
    /// outputs or metadata do not look like a YOLO11 export.
    pub fn load(path: impl AsRef<Path>, options: &ModelOptions) -> Result<Self> {
        let model = Model::load(path, options)?;
        let (input_name, in_shape) = model
            .inputs()
            .first()
            .cloned()
            .ok_or_else(|| output_err(&model, "the model has no input".into()))?;
        if in_shape.len() != 4 || in_shape.get(1).is_some_and(|&c| c != 3 && c != -1) {
            return Err(output_err(
                &model,
                format!("input '{input_name}' is {in_shape:?}, not [N, 3, H, W]"),
            ));
        }
        let input_wh = match model.metadata("imgsz") {
            Some(t) => match parse_usize_list("imgsz", t)?.as_slice() {
                [h, w] => [*w, *h],
                [s] => [*s, *s],
                _ => return Err(output_err(&model, format!("imgsz {t:?} is not [h, w]"))),
            },
            None => {
                let dim = |i: usize| {
                    in_shape
                        .get(i)
                        .and_then(|&d| usize::try_from(d).ok())
                        .filter(|&d| d > 0)
                        .unwrap_or(640)
                };
                [dim(3), dim(2)]
            }
        };
        let out0 = model
            .outputs()
            .first()
            .map(|(_, s)| s.clone())
            .ok_or_else(|| output_err(&model, "the model has no output".into()))?;
        let channels = out0
            .get(1)
            .and_then(|&c| usize::try_from(c).ok())
            .ok_or_else(|| {
                output_err(
                    &model,
                    format!("output0 {out0:?} has no fixed channel count"),
                )
            })?;
        let kpt = match model.metadata("kpt_shape") {
            Some(t) => match parse_usize_list("kpt_shape", t)?.as_slice() {
                [k, d] if *d == 2 || *d == 3 => Some((*k, *d)),
                _ => {
                    return Err(output_err(
                        &model,
                        format!("kpt_shape {t:?} is not [k, 2|3]"),
                    ));
                }
            },
            None => None,
        };
        let task = match model.metadata("task") {
            Some("detect") => YoloTask::Detect,
            Some("segment") => YoloTask::Segment,
            Some("pose") => {
                let (keypoints, dims) = kpt.unwrap_or((17, 3));
                YoloTask::Pose { keypoints, dims }
            }
            Some(other) => {
                return Err(output_err(
                    &model,
                    format!("task {other:?} is not detect, segment or pose"),
                ));
            }
            None if model.outputs().len() >= 2 => YoloTask::Segment,
            None => match kpt {
                Some((keypoints, dims)) => YoloTask::Pose { keypoints, dims },
                None => YoloTask::Detect,
            },
        };
        let extra = match task {
            YoloTask::Detect => 0,
            YoloTask::Segment => 32,
            YoloTask::Pose { keypoints, dims } => keypoints * dims,
        };
        let names = match model.metadata("names") {
            Some(t) => parse_names(t)?,
            None => (0..channels.saturating_sub(4 + extra))
                .map(|i| format!("class{i}"))
                .collect(),
        };
        if names.is_empty() || 4 + names.len() + extra != channels {
            return Err(output_err(
                &model,
                format!(
                    "output0 has {channels} channels, but a {task:?} head with {} classes has {}",
                    names.len(),
                    4 + names.len() + extra
                ),
            ));
        }
        let batch = fixed_batch(&model);
        Ok(Self {
            model,
            task,
            names,
            input_wh,
            input_name,
            batch,
            config: PostprocessConfig::default(),
            input: Mutex::new(Vec::new()),
        })
    }

    /// Replaces the post-processing settings (thresholds, `retina_masks`).
    #[must_use]
    pub fn with_config(mut self, config: PostprocessConfig) -> Self {
        self.config = config;
        self
    }

    /// The post-processing settings.
    #[must_use]
    pub fn config(&self) -> &PostprocessConfig {
        &self.config
    }

    /// What the model detects.
    #[must_use]
    pub fn task(&self) -> YoloTask {
        self.task
    }

    /// Class names, indexed by [`Detection::class`].
    #[must_use]
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The model input's width and height.
    #[must_use]
    pub fn input_size(&self) -> [usize; 2] {
        self.input_wh
    }

    /// The underlying model.
    #[must_use]
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Detects in each image; one list of detections per image, highest
    /// score first.
    ///
    /// # Errors
    /// An empty image, a runtime failure, or outputs of the wrong shape.
    pub fn predict(&self, images: &[ImageView<'_>]) -> Result<Vec<Vec<Detection>>> {
        self.predict_timed(images).map(|(d, _)| d)
    }

    /// [`Yolo::predict`], also saying where the time went.
    ///
    /// # Errors
    /// As [`Yolo::predict`].
    pub fn predict_timed(
        &self,
        images: &[ImageView<'_>],
    ) -> Result<(Vec<Vec<Detection>>, Timings)> {
        let mut timings = Timings::default();
        let mut all = Vec::with_capacity(images.len());
        let mut input = self.input.lock().map_err(|_| Error::Poisoned {
            model: self.model.path().to_owned(),
        })?;
        let chunk = self.batch.unwrap_or(images.len().max(1));
        for group in images.chunks(chunk) {
            let t0 = Instant::now();
            let [w, h] = self.input_wh;
            let per = 3 * w * h;
            // A fixed-batch model gets its whole batch; unused slots are zero.
            let n = self.batch.unwrap_or(group.len());
            input.resize(n * per, 0.0);
            if let Some(unused) = input.get_mut(group.len() * per..) {
                unused.fill(0.0);
            }
            let mut geometries: Vec<LetterboxGeometry> = Vec::with_capacity(group.len());
            for (img, slot) in group.iter().zip(input.chunks_exact_mut(per)) {
                geometries.push(letterbox_into_tensor(img, [w, h], slot)?);
            }
            let t1 = Instant::now();
            let outputs =
                self.model
                    .run(&[(self.input_name.as_str(), &[n, 3, h, w], input.as_slice())])?;
            let t2 = Instant::now();
            let out0 = take(&outputs, "output0", 0)
                .ok_or_else(|| output_err(&self.model, "output0 is missing".into()))?;
            let [on, channels, anchors] = out0.shape.as_slice() else {
                return Err(output_err(
                    &self.model,
                    format!("output0 is {:?}, not [N, C, anchors]", out0.shape),
                ));
            };
            if *on != n {
                return Err(output_err(
                    &self.model,
                    format!("output0 has batch {on}, the input {n}"),
                ));
            }
            let protos_out = match self.task {
                YoloTask::Segment => Some(take(&outputs, "output1", 1).ok_or_else(|| {
                    output_err(&self.model, "output1 (prototypes) is missing".into())
                })?),
                _ => None,
            };
            for (i, geometry) in geometries.iter().enumerate() {
                let per_out = channels * anchors;
                let data = out0
                    .data
                    .get(i * per_out..(i + 1) * per_out)
                    .ok_or_else(|| output_err(&self.model, "output0 is too short".into()))?;
                let raw = RawOutput::new(data, *channels, *anchors)?;
                let protos = match protos_out {
                    Some(p) => {
                        let [pn, pc, ph, pw] = p.shape.as_slice() else {
                            return Err(output_err(
                                &self.model,
                                format!("output1 is {:?}, not [N, 32, h, w]", p.shape),
                            ));
                        };
                        if *pn != n {
                            return Err(output_err(
                                &self.model,
                                format!("output1 has batch {pn}, the input {n}"),
                            ));
                        }
                        let per_p = pc * ph * pw;
                        let data = p.data.get(i * per_p..(i + 1) * per_p).ok_or_else(|| {
                            output_err(&self.model, "output1 is too short".into())
                        })?;
                        Some(Protos {
                            data,
                            channels: *pc,
                            height: *ph,
                            width: *pw,
                        })
                    }
                    None => None,
                };
                all.push(postprocess(
                    self.task,
                    self.names.len(),
                    &raw,
                    protos.as_ref(),
                    geometry,
                    &self.config,
                )?);
            }
            let t3 = Instant::now();
            timings.preprocess_s += (t1 - t0).as_secs_f64();
            timings.run_s += (t2 - t1).as_secs_f64();
            timings.postprocess_s += (t3 - t2).as_secs_f64();
        }
        Ok((all, timings))
    }
}

/// The class scores of one clip.
#[derive(Clone, Debug, PartialEq)]
pub struct ActionScores {
    /// One probability per label (the mean over views of the softmax).
    pub scores: Vec<f32>,
    /// The index of the highest score (the first of equal ones).
    pub best: usize,
}

/// A SlowOnly action recogniser with its labels.
#[derive(Debug)]
pub struct SlowOnly {
    model: Model,
    input_name: String,
    labels: Vec<String>,
}

impl SlowOnly {
    /// Loads the model and its labels (see the module docs).
    ///
    /// # Errors
    /// ONNX Runtime is missing, the model does not load, its input is not
    /// `[N, views, 3, 8, 224, 224]`, or no labels are found.
    pub fn load(path: impl AsRef<Path>, options: &ModelOptions) -> Result<Self> {
        let path = path.as_ref();
        let model = Model::load(path, options)?;
        let (input_name, shape) = model
            .inputs()
            .first()
            .cloned()
            .ok_or_else(|| output_err(&model, "the model has no input".into()))?;
        let fixed = |i: usize, want: usize| {
            shape
                .get(i)
                .is_some_and(|&d| d == -1 || usize::try_from(d) == Ok(want))
        };
        if shape.len() != 6
            || !fixed(2, 3)
            || !fixed(3, CLIP_LEN)
            || !fixed(4, CROP)
            || !fixed(5, CROP)
        {
            return Err(output_err(
                &model,
                format!("input '{input_name}' is {shape:?}, not [N, views, 3, 8, 224, 224]"),
            ));
        }
        let labels = Self::find_labels(path, &model)?;
        Ok(Self {
            model,
            input_name,
            labels,
        })
    }

    fn find_labels(path: &Path, model: &Model) -> Result<Vec<String>> {
        let same_stem = path.with_extension("txt");
        if same_stem.is_file() {
            return slowonly::read_labels(same_stem);
        }
        if let Some(dir) = path.parent() {
            let l = dir.join("labels.txt");
            if l.is_file() {
                return slowonly::read_labels(l);
            }
        }
        if let Some(text) = model.metadata("classes") {
            return parse_json_strings(text).ok_or_else(|| {
                output_err(
                    model,
                    format!("metadata 'classes' {text:?} is not a JSON list of strings"),
                )
            });
        }
        Err(output_err(
            model,
            format!(
                "no labels: put one class name a line into {} or labels.txt next to the model",
                same_stem.display()
            ),
        ))
    }

    /// The class labels, in the model's output order.
    #[must_use]
    pub fn labels(&self) -> &[String] {
        &self.labels
    }

    /// The underlying model.
    #[must_use]
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Scores clips: `clips` holds `n` clips of `views` views each, every
    /// view `[3, 8, 224, 224]` as [`crate::slowonly::clip_tensor`] makes it,
    /// back to back (`n * views * 3 * 8 * 224 * 224` floats).
    ///
    /// # Errors
    /// A buffer of the wrong length, a runtime failure, or logits that do
    /// not match the labels.
    pub fn classify(&self, clips: &[f32], views: usize) -> Result<Vec<ActionScores>> {
        let per_view = 3 * CLIP_LEN * CROP * CROP;
        if views == 0 || clips.is_empty() || !clips.len().is_multiple_of(views * per_view) {
            return Err(Error::Buffer {
                what: "clips",
                message: format!(
                    "{} floats are not whole clips of {views} views x 3 x 8 x 224 x 224",
                    clips.len()
                ),
            });
        }
        let n = clips.len() / (views * per_view);
        let outputs = self.model.run(&[(
            self.input_name.as_str(),
            &[n, views, 3, CLIP_LEN, CROP, CROP],
            clips,
        )])?;
        let logits = outputs
            .first()
            .ok_or_else(|| output_err(&self.model, "no output".into()))?;
        if logits.data.len() != n * views * self.labels.len() {
            return Err(output_err(
                &self.model,
                format!(
                    "{} logits for {n} clips x {views} views x {} labels",
                    logits.data.len(),
                    self.labels.len()
                ),
            ));
        }
        Ok(slowonly::scores(&logits.data, views, self.labels.len())?
            .into_iter()
            .map(|scores| {
                let best = scores
                    .iter()
                    .enumerate()
                    .fold((0, f32::NEG_INFINITY), |(bi, bs), (i, &s)| {
                        if s > bs { (i, s) } else { (bi, bs) }
                    })
                    .0;
                ActionScores { scores, best }
            })
            .collect())
    }
}

/// `["a", "b"]` -> `vec!["a", "b"]` (the JSON form mmaction2 exports use).
fn parse_json_strings(text: &str) -> Option<Vec<String>> {
    let inner = text.trim().strip_prefix('[')?.strip_suffix(']')?;
    let mut out = Vec::new();
    let mut chars = inner.chars().peekable();
    loop {
        while chars.peek().is_some_and(|c| c.is_whitespace() || *c == ',') {
            chars.next();
        }
        match chars.next() {
            None => break,
            Some(q @ ('"' | '\'')) => {
                let mut s = String::new();
                loop {
                    match chars.next()? {
                        '\\' => s.push(chars.next()?),
                        c if c == q => break,
                        c => s.push(c),
                    }
                }
                out.push(s);
            }
            Some(_) => return None,
        }
    }
    (!out.is_empty()).then_some(out)
}
