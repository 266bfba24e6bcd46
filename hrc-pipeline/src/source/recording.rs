//! Recorded sessions: a directory of aligned colour and depth images with a
//! `recording.json` manifest, read back as a [`FrameSource`] ([`RecordingSource`]) and written
//! by [`write_recording`]. `docs/recording.md` documents the format and how to record one
//! from a RealSense camera.
//!
//! ```text
//! session/
//!   recording.json
//!   colour/000000.png   8-bit RGB (PNG or JPEG; other colour types are converted to RGB8)
//!   depth/000000.png    16-bit grayscale PNG of z16 units, aligned to the colour image
//!   ...
//! ```
//!
//! ```json
//! {
//!   "rate_hz": 30.0,
//!   "depth_scale_m": 0.001,
//!   "intrinsics": { "width": 640, "height": 480, "ppx": 319.5, "ppy": 239.5,
//!                   "fx": 615.0, "fy": 615.0, "model": "inverse_brown_conrady",
//!                   "coeffs": [0.0, 0.0, 0.0, 0.0, 0.0] },
//!   "world_from_camera": { "translation_m": [0.0, 0.0, 1.2],
//!                          "rotation_wxyz": [0.7071067811865476, -0.7071067811865476, 0.0, 0.0] },
//!   "frames": [ { "timestamp_s": 0.0, "colour": "colour/000000.png", "depth": "depth/000000.png" } ]
//! }
//! ```
//!
//! Image paths are relative to the directory (absolute paths are accepted too). The
//! intrinsics are those of the colour stream the depth is aligned to, and every image must be
//! of their size. [`RecordingSource::open`] checks the manifest and that every file exists
//! before the first frame; each image is decoded and checked when its frame is read.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};

use hrc_volumetric::Intrinsics;

use crate::error::{Error, Result};
use crate::frame::{Clock, ColourImage, DepthFrame, Frame, FrameSource};

/// The manifest's file name inside a recording directory.
pub const MANIFEST: &str = "recording.json";

/// What a recording says about its camera, besides the frames.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordingMeta {
    /// The nominal frame rate, Hz (real-time pacing follows the timestamps).
    pub rate_hz: f64,
    /// Metres per z16 depth unit (0.001 on a D435 by default).
    pub depth_scale_m: f64,
    /// Intrinsics of the colour stream the depth is aligned to (librealsense fields).
    pub intrinsics: Intrinsics,
    /// Pose of the camera: world from camera (OpenCV axes: x right, y down, z forward; the
    /// world has z up and the floor at z = 0).
    pub world_from_camera: Isometry3<f64>,
}

/// One frame of a recording, as its manifest lists it.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedFrame {
    /// Sensor time, seconds (strictly increasing).
    pub timestamp_s: f64,
    /// The colour image file (resolved against the recording directory).
    pub colour: PathBuf,
    /// The depth image file (resolved against the recording directory).
    pub depth: PathBuf,
}

/// `recording.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    rate_hz: f64,
    depth_scale_m: f64,
    intrinsics: Intrinsics,
    world_from_camera: PoseJson,
    frames: Vec<FrameJson>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PoseJson {
    translation_m: [f64; 3],
    rotation_wxyz: [f64; 4],
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FrameJson {
    timestamp_s: f64,
    colour: String,
    depth: String,
}

/// Checks the camera description shared by reading and writing; `name` says whose.
fn check_meta(name: &str, rate_hz: f64, depth_scale_m: f64, intrinsics: &Intrinsics) -> Result<()> {
    let bad = |message: String| Error::Config {
        name: name.to_owned(),
        message,
    };
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return Err(bad(format!("rate_hz {rate_hz}: must be finite and > 0")));
    }
    if !(depth_scale_m.is_finite() && depth_scale_m > 0.0) {
        return Err(bad(format!(
            "depth_scale_m {depth_scale_m}: must be finite and > 0"
        )));
    }
    intrinsics.validate().map_err(|e| Error::Invalid {
        what: format!("configuration {name}: intrinsics"),
        source: Box::new(e),
    })
}

/// The pose from a translation and a (w, x, y, z) quaternion, normalised; `Err` is the
/// message.
fn pose_from_json(p: &PoseJson) -> std::result::Result<Isometry3<f64>, String> {
    let [tx, ty, tz] = p.translation_m;
    if ![tx, ty, tz].iter().all(|v| v.is_finite()) {
        return Err(format!(
            "world_from_camera.translation_m {:?}: must be finite",
            p.translation_m
        ));
    }
    let [w, x, y, z] = p.rotation_wxyz;
    let q = Quaternion::new(w, x, y, z);
    let norm = q.norm();
    if !(norm.is_finite() && norm > 1e-9) {
        return Err(format!(
            "world_from_camera.rotation_wxyz {:?}: not a rotation quaternion (its norm is {norm}; \
             it must be finite and non-zero)",
            p.rotation_wxyz
        ));
    }
    Ok(Isometry3::from_parts(
        Translation3::new(tx, ty, tz),
        UnitQuaternion::from_quaternion(q),
    ))
}

fn pose_to_json(pose: &Isometry3<f64>) -> PoseJson {
    let t = pose.translation.vector;
    let q = pose.rotation.quaternion();
    PoseJson {
        translation_m: [t.x, t.y, t.z],
        rotation_wxyz: [q.w, q.i, q.j, q.k],
    }
}

/// A recorded session as a [`FrameSource`]: the frames of `recording.json` in order, each
/// decoded when it is read; `capture_ns` is the clock's time when both images are loaded.
/// Frames carry colour and depth; `simulated` and `truth` are `None`.
#[derive(Debug, Clone)]
pub struct RecordingSource {
    dir: PathBuf,
    manifest_path: PathBuf,
    meta: RecordingMeta,
    frames: Vec<RecordedFrame>,
    next: usize,
}

impl RecordingSource {
    /// Opens the recording in `dir` and checks it whole before any frame is read: the
    /// manifest parses, the rate, depth scale and intrinsics are valid
    /// (`hrc_volumetric::Intrinsics::validate`), the rotation quaternion is finite and
    /// non-zero (it is normalised), there is at least one frame, the timestamps are finite
    /// and strictly increasing, and every image file exists. Errors name the file and the
    /// frame.
    pub fn open(dir: &Path) -> Result<Self> {
        let manifest_path = dir.join(MANIFEST);
        let name = manifest_path.display().to_string();
        let bad = |message: String| Error::Config {
            name: name.clone(),
            message,
        };
        if !dir.is_dir() {
            return Err(bad(format!(
                "the recording directory {} does not exist",
                dir.display()
            )));
        }
        let text = std::fs::read_to_string(&manifest_path).map_err(|e| Error::Invalid {
            what: format!(
                "configuration {name}: cannot read the manifest (a recording directory holds \
                 {MANIFEST}, see docs/recording.md)"
            ),
            source: Box::new(e),
        })?;
        let m: Manifest = serde_json::from_str(&text).map_err(|source| Error::Json {
            what: name.clone(),
            source,
        })?;
        check_meta(&name, m.rate_hz, m.depth_scale_m, &m.intrinsics)?;
        let world_from_camera = pose_from_json(&m.world_from_camera).map_err(&bad)?;
        if m.frames.is_empty() {
            return Err(bad("the recording has no frames".into()));
        }
        let mut frames = Vec::with_capacity(m.frames.len());
        let mut last: Option<f64> = None;
        for (i, f) in m.frames.iter().enumerate() {
            let t = f.timestamp_s;
            if !t.is_finite() {
                return Err(bad(format!("frame {i}: timestamp_s {t} is not finite")));
            }
            if let Some(prev) = last
                && t <= prev
            {
                return Err(bad(format!(
                    "frame {i}: timestamp_s {t} is not after frame {}'s {prev} (timestamps must \
                     be strictly increasing)",
                    i - 1
                )));
            }
            last = Some(t);
            let resolve = |what: &str, rel: &str| -> Result<PathBuf> {
                if rel.is_empty() {
                    return Err(bad(format!(
                        "frame {i} (t = {t} s): the {what} path is empty"
                    )));
                }
                let p = dir.join(rel);
                if !p.is_file() {
                    return Err(bad(format!(
                        "frame {i} (t = {t} s): the {what} image {} does not exist",
                        p.display()
                    )));
                }
                Ok(p)
            };
            let colour = resolve("colour", &f.colour)?;
            let depth = resolve("depth", &f.depth)?;
            frames.push(RecordedFrame {
                timestamp_s: t,
                colour,
                depth,
            });
        }
        Ok(Self {
            dir: dir.to_owned(),
            manifest_path,
            meta: RecordingMeta {
                rate_hz: m.rate_hz,
                depth_scale_m: m.depth_scale_m,
                intrinsics: m.intrinsics,
                world_from_camera,
            },
            frames,
            next: 0,
        })
    }

    /// Keeps only the frames within `seconds` of the first one.
    #[must_use]
    pub fn with_duration(mut self, seconds: f64) -> Self {
        if let Some(t0) = self.frames.first().map(|f| f.timestamp_s) {
            self.frames.retain(|f| f.timestamp_s - t0 <= seconds);
        }
        self
    }

    /// The recording directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The camera description.
    pub fn meta(&self) -> &RecordingMeta {
        &self.meta
    }

    /// Every frame, as listed.
    pub fn frames(&self) -> &[RecordedFrame] {
        &self.frames
    }

    /// The number of frames.
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// Whether there are no frames (never after [`RecordingSource::open`], which refuses an
    /// empty recording; possible after [`RecordingSource::with_duration`] with a negative
    /// duration).
    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    /// Decodes and checks frame `index`: both images of the intrinsics' size, the colour
    /// converted to RGB8, the depth 16-bit grayscale (its `version` is `index + 1`).
    pub fn load(&self, index: usize) -> Result<(ColourImage, DepthFrame)> {
        let f = self.frames.get(index).ok_or_else(|| Error::Stage {
            stage: "camera",
            message: format!(
                "recording {}: frame {index} does not exist ({} frames)",
                self.manifest_path.display(),
                self.frames.len()
            ),
        })?;
        let fail = |what: &str, path: &Path, message: String| Error::Stage {
            stage: "camera",
            message: format!(
                "recording {}: frame {index} (t = {} s): {what} image {}: {message}",
                self.manifest_path.display(),
                f.timestamp_s,
                path.display()
            ),
        };
        let (w, h) = (self.meta.intrinsics.width, self.meta.intrinsics.height);
        let decode = |what: &str, path: &Path| -> Result<image::DynamicImage> {
            let image_err = |source: image::ImageError| Error::Image {
                what: format!(
                    "recording {}: frame {index} (t = {} s): {what}",
                    self.manifest_path.display(),
                    f.timestamp_s
                ),
                path: path.to_path_buf(),
                source: Box::new(source),
            };
            let img = image::ImageReader::open(path)
                .map_err(|e| image_err(image::ImageError::IoError(e)))?
                .with_guessed_format()
                .map_err(|e| image_err(image::ImageError::IoError(e)))?
                .decode()
                .map_err(image_err)?;
            if (img.width(), img.height()) != (w, h) {
                return Err(fail(
                    what,
                    path,
                    format!(
                        "{} x {} pixels, but the intrinsics are {w} x {h} (depth must be aligned \
                         to the colour stream the intrinsics describe)",
                        img.width(),
                        img.height()
                    ),
                ));
            }
            Ok(img)
        };
        let colour = decode("colour", &f.colour)?.to_rgb8();
        let depth = match decode("depth", &f.depth)? {
            image::DynamicImage::ImageLuma16(d) => d,
            other => {
                return Err(fail(
                    "depth",
                    &f.depth,
                    format!(
                        "{:?} pixels, but depth must be 16-bit grayscale (z16 units)",
                        other.color()
                    ),
                ));
            }
        };
        Ok((
            ColourImage {
                width: w,
                height: h,
                rgb: colour.into_raw(),
            },
            DepthFrame {
                width: w,
                height: h,
                depth_z16: depth.into_raw(),
                depth_scale_m: self.meta.depth_scale_m,
                version: u64::try_from(index).unwrap_or(u64::MAX).saturating_add(1),
            },
        ))
    }
}

impl FrameSource for RecordingSource {
    fn name(&self) -> String {
        let leaf = self.dir.file_name().map_or_else(
            || self.dir.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        format!("recording {leaf}")
    }

    fn rate_hz(&self) -> f64 {
        self.meta.rate_hz
    }

    fn next_frame(&mut self, clock: &Clock) -> Result<Option<Frame>> {
        let index = self.next;
        let Some(f) = self.frames.get(index) else {
            return Ok(None);
        };
        let timestamp_s = f.timestamp_s;
        let (colour, depth) = self.load(index)?;
        let capture_ns = clock.now_ns();
        self.next += 1;
        Ok(Some(Frame {
            index: u64::try_from(index).unwrap_or(u64::MAX),
            capture_ns,
            timestamp_s,
            intrinsics: self.meta.intrinsics,
            world_from_camera: self.meta.world_from_camera,
            colour: Some(Arc::new(colour)),
            depth: Some(Arc::new(depth)),
        }))
    }

    fn next_timestamp_s(&self) -> Option<f64> {
        self.frames.get(self.next).map(|f| f.timestamp_s)
    }
}

/// Writes a recording into `dir` (created if needed): `colour/NNNNNN.png` (8-bit RGB),
/// `depth/NNNNNN.png` (16-bit grayscale) and, last, `recording.json`. Each frame is
/// `(timestamp_s, colour, depth)`; the images must be of the intrinsics' size, the depth
/// scale that of `meta`, the timestamps finite and strictly increasing. Existing files of the
/// same names are replaced.
///
/// Timestamps and the pose are written as JSON numbers in their shortest exact form; reading
/// them back gives the same values for numbers of up to 15 significant digits (see
/// `docs/recording.md`).
pub fn write_recording<'a>(
    dir: &Path,
    meta: &RecordingMeta,
    frames: impl IntoIterator<Item = (f64, &'a ColourImage, &'a DepthFrame)>,
) -> Result<()> {
    let name = format!("recording {}", dir.display());
    let bad = |message: String| Error::Config {
        name: name.clone(),
        message,
    };
    check_meta(&name, meta.rate_hz, meta.depth_scale_m, &meta.intrinsics)?;
    let pose = pose_to_json(&meta.world_from_camera);
    pose_from_json(&pose).map_err(&bad)?;
    let mut frames = frames.into_iter().peekable();
    if frames.peek().is_none() {
        return Err(bad("no frames to write".into()));
    }
    let (w, h) = (meta.intrinsics.width, meta.intrinsics.height);
    let pixels = usize::try_from(u64::from(w) * u64::from(h))
        .map_err(|_| bad(format!("{w} x {h} pixels do not fit in memory")))?;
    for sub in ["colour", "depth"] {
        let d = dir.join(sub);
        std::fs::create_dir_all(&d).map_err(|e| Error::io(&d, e))?;
    }
    let mut listed = Vec::new();
    let mut last: Option<f64> = None;
    for (i, (t, colour, depth)) in frames.enumerate() {
        if !t.is_finite() {
            return Err(bad(format!("frame {i}: timestamp {t} is not finite")));
        }
        if let Some(prev) = last
            && t <= prev
        {
            return Err(bad(format!(
                "frame {i}: timestamp {t} s is not after the previous frame's {prev} s"
            )));
        }
        last = Some(t);
        if (colour.width, colour.height) != (w, h) || colour.rgb.len() != 3 * pixels {
            return Err(bad(format!(
                "frame {i}: the colour image is {} x {} with {} bytes, but the intrinsics are \
                 {w} x {h} ({} bytes of RGB8)",
                colour.width,
                colour.height,
                colour.rgb.len(),
                3 * pixels
            )));
        }
        if (depth.width, depth.height) != (w, h) || depth.depth_z16.len() != pixels {
            return Err(bad(format!(
                "frame {i}: the depth image is {} x {} with {} values, but the intrinsics are \
                 {w} x {h}",
                depth.width,
                depth.height,
                depth.depth_z16.len()
            )));
        }
        if depth.depth_scale_m != meta.depth_scale_m {
            return Err(bad(format!(
                "frame {i}: depth scale {} m, but the recording's is {} m (one scale per \
                 recording)",
                depth.depth_scale_m, meta.depth_scale_m
            )));
        }
        let colour_rel = format!("colour/{i:06}.png");
        let depth_rel = format!("depth/{i:06}.png");
        let colour_path = dir.join(&colour_rel);
        let depth_path = dir.join(&depth_rel);
        let rgb = image::RgbImage::from_raw(w, h, colour.rgb.clone())
            .ok_or_else(|| bad(format!("frame {i}: the colour buffer is too short")))?;
        rgb.save_with_format(&colour_path, image::ImageFormat::Png)
            .map_err(|e| image_write_error(&colour_path, e))?;
        let z16 = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_raw(
            w,
            h,
            depth.depth_z16.clone(),
        )
        .ok_or_else(|| bad(format!("frame {i}: the depth buffer is too short")))?;
        z16.save_with_format(&depth_path, image::ImageFormat::Png)
            .map_err(|e| image_write_error(&depth_path, e))?;
        listed.push(FrameJson {
            timestamp_s: t,
            colour: colour_rel,
            depth: depth_rel,
        });
    }
    let manifest = Manifest {
        rate_hz: meta.rate_hz,
        depth_scale_m: meta.depth_scale_m,
        intrinsics: meta.intrinsics,
        world_from_camera: pose,
        frames: listed,
    };
    let path = dir.join(MANIFEST);
    let text = serde_json::to_string_pretty(&manifest).map_err(|e| Error::Json {
        what: path.display().to_string(),
        source: e,
    })?;
    // Written under another name and renamed, so a directory never holds a partial manifest.
    let tmp = dir.join(format!("{MANIFEST}.partial"));
    std::fs::write(&tmp, text + "\n").map_err(|e| Error::io(&tmp, e))?;
    std::fs::rename(&tmp, &path).map_err(|e| Error::io(&path, e))
}

fn image_write_error(path: &Path, e: image::ImageError) -> Error {
    Error::Image {
        what: "writing the".into(),
        path: path.to_path_buf(),
        source: Box::new(e),
    }
}
