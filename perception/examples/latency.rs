//! End-to-end latency per frame of real models, against Python onnxruntime
//! on the same model and input in the same run.
//!
//! ```text
//! cargo run --release -p hrc-perception --features onnx --example latency -- \
//!     --image IMAGE [--runs 200] [--threads 0] [--python .venv/bin/python] MODEL.onnx...
//! ```
//!
//! For each model (a YOLO11 export, or MediaPipe's converted pose landmark,
//! hand landmark or palm detection model, told apart by their inputs), it
//! times the whole Rust call (preprocessing, ONNX Runtime, post-processing)
//! and, interleaved with it, the bare `Model::run` on the prepared tensor,
//! `--runs` times each on IMAGE; then `reference/bench_ort.py` times Python
//! onnxruntime's `session.run` on the very tensor the Rust side fed, with
//! the same thread count. The hand model runs on the hand region of the
//! first palm `palm_detection_full.onnx` (next to it) finds, as when
//! tracking. It prints a Markdown table of medians.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use hrc_perception::ImageView;
use hrc_perception::letterbox::letterbox_into_tensor;
use hrc_perception::mediapipe::{
    Border, HAND_INPUT_SIZE, HandLandmarker, PALM_INPUT_SIZE, POSE_INPUT_SIZE, PalmDetector,
    PoseLandmarker, Roi, image_to_tensor,
};
use hrc_perception::models::Yolo;
use hrc_perception::onnx::{Model, ModelOptions};

type Res<T> = Result<T, Box<dyn std::error::Error>>;

struct Args {
    image: PathBuf,
    runs: usize,
    threads: usize,
    python: PathBuf,
    models: Vec<PathBuf>,
}

fn parse() -> Res<Args> {
    let mut a = Args {
        image: PathBuf::new(),
        runs: 200,
        threads: 0,
        python: PathBuf::from(".venv/bin/python"),
        models: Vec::new(),
    };
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{arg} needs a value"));
        match arg.as_str() {
            "--image" => a.image = PathBuf::from(value()?),
            "--runs" => a.runs = value()?.parse()?,
            "--threads" => a.threads = value()?.parse()?,
            "--python" => a.python = PathBuf::from(value()?),
            s if s.starts_with("--") => return Err(format!("unknown option {s}").into()),
            _ => a.models.push(PathBuf::from(arg)),
        }
    }
    if a.image.as_os_str().is_empty() || a.models.is_empty() || a.runs == 0 {
        return Err(
            "usage: latency --image IMAGE [--runs N] [--threads T] [--python PY] MODEL.onnx..."
                .into(),
        );
    }
    Ok(a)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

/// A converted MediaPipe model and its whole call.
enum MediaPipe {
    Pose(PoseLandmarker),
    Hand(HandLandmarker),
    Palm(PalmDetector),
}

impl MediaPipe {
    fn model(&self) -> &Model {
        match self {
            Self::Pose(m) => m.model(),
            Self::Hand(m) => m.model(),
            Self::Palm(m) => m.model(),
        }
    }

    fn call(&self, view: &ImageView<'_>, roi: &Roi) -> Res<()> {
        match self {
            Self::Pose(m) => drop(std::hint::black_box(m.detect(view, roi)?)),
            Self::Hand(m) => drop(std::hint::black_box(m.detect(view, roi)?)),
            Self::Palm(m) => drop(std::hint::black_box(m.detect(view)?)),
        }
        Ok(())
    }
}

struct Row {
    model: String,
    kind: &'static str,
    whole: f64,
    run: f64,
    python_run: f64,
}

/// Medians of `whole` (the full Rust call) and `bare` (`Model::run` on the
/// prepared tensor), interleaved, after a warm-up.
fn compare(
    runs: usize,
    whole: &mut dyn FnMut() -> Res<()>,
    bare: &mut dyn FnMut() -> Res<()>,
) -> Res<(f64, f64)> {
    for _ in 0..10 {
        whole()?;
        bare()?;
    }
    let (mut a, mut b) = (Vec::with_capacity(runs), Vec::with_capacity(runs));
    for _ in 0..runs {
        let t = Instant::now();
        whole()?;
        a.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        bare()?;
        b.push(t.elapsed().as_secs_f64());
    }
    Ok((median(a), median(b)))
}

fn python_run(a: &Args, model: &Path, name: &str, shape: &[usize], tensor: &[f32]) -> Res<f64> {
    let file = std::env::temp_dir().join(format!("hrc-latency-{}.f32", std::process::id()));
    let bytes: Vec<u8> = tensor.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(&file, bytes)?;
    let shape_s: Vec<String> = shape.iter().map(ToString::to_string).collect();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("reference/bench_ort.py");
    let out = Command::new(&a.python)
        .arg(script)
        .arg("--model")
        .arg(model)
        .arg("--input")
        .arg(format!("{name}={}={}", shape_s.join("x"), file.display()))
        .args([
            "--runs",
            &a.runs.to_string(),
            "--threads",
            &a.threads.to_string(),
        ])
        .output()?;
    let _ = std::fs::remove_file(&file);
    if !out.status.success() {
        return Err(format!(
            "{}: {}",
            a.python.display(),
            String::from_utf8_lossy(&out.stderr)
        )
        .into());
    }
    let v: serde_json::Value = serde_json::from_slice(&out.stdout)?;
    v.get("median_s")
        .and_then(serde_json::Value::as_f64)
        .ok_or_else(|| "bench_ort.py printed no median".into())
}

fn main() -> Res<()> {
    let a = parse()?;
    let img = hrc_perception::view::load_rgb(&a.image)?;
    let view = ImageView::from_rgb_image(&img)?;
    let options = ModelOptions {
        threads: a.threads,
        ..ModelOptions::default()
    };
    let mut rows = Vec::new();
    for path in &a.models {
        let label = path
            .file_name()
            .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
        let model = Model::load(path, &options)?;
        let input = model.inputs().first().map(|(n, s)| (n.clone(), s.clone()));
        let (row, name, shape, tensor) = match input.as_ref().map(|(_, s)| s.as_slice()) {
            // The converted MediaPipe models: NHWC, batch 1, told apart by size.
            Some([1, s, _, 3]) => {
                let size = usize::try_from(*s)?;
                let (kind, border): (&'static str, Border) = match size {
                    POSE_INPUT_SIZE => ("MediaPipe pose landmark", Border::Replicate),
                    HAND_INPUT_SIZE => ("MediaPipe hand landmark", Border::Replicate),
                    PALM_INPUT_SIZE => ("MediaPipe palm detection", Border::Zero),
                    _ => return Err(format!("{label}: unknown NHWC model of size {size}").into()),
                };
                // The hand model on a rotated region around the first palm, as in tracking.
                let roi = if size == HAND_INPUT_SIZE {
                    let palm = PalmDetector::load(
                        path.with_file_name("palm_detection_full.onnx"),
                        &options,
                    )?;
                    palm.detect(&view)?
                        .first()
                        .map(|p| p.hand_roi(view.width(), view.height()))
                        .transpose()?
                        .unwrap_or(Roi::FULL_FRAME)
                } else {
                    Roi::FULL_FRAME
                };
                let mut tensor = vec![0f32; size * size * 3];
                image_to_tensor(&view, &roi, size, size, border, &mut tensor)?;
                let shape = vec![1, size, size, 3];
                let m = match size {
                    POSE_INPUT_SIZE => MediaPipe::Pose(PoseLandmarker::new(model)?),
                    HAND_INPUT_SIZE => MediaPipe::Hand(HandLandmarker::new(model)?),
                    _ => MediaPipe::Palm(PalmDetector::new(model)?),
                };
                let (whole, run) = compare(a.runs, &mut || m.call(&view, &roi), &mut || {
                    std::hint::black_box(m.model().run(&[("input_1", &shape, &tensor)])?);
                    Ok(())
                })?;
                (
                    Row {
                        model: label,
                        kind,
                        whole,
                        run,
                        python_run: 0.0,
                    },
                    "input_1".to_owned(),
                    shape,
                    tensor,
                )
            }
            _ => {
                let name = input.map_or_else(|| "images".to_owned(), |(n, _)| n);
                drop(model);
                let yolo = Yolo::load(path, &options)?;
                let [w, h] = yolo.input_size();
                let mut tensor = vec![0f32; 3 * w * h];
                letterbox_into_tensor(&view, [w, h], &mut tensor)?;
                let shape = vec![1, 3, h, w];
                let (whole, run) = compare(
                    a.runs,
                    &mut || {
                        std::hint::black_box(yolo.predict(std::slice::from_ref(&view))?);
                        Ok(())
                    },
                    &mut || {
                        std::hint::black_box(yolo.model().run(&[(
                            name.as_str(),
                            &shape,
                            &tensor,
                        )])?);
                        Ok(())
                    },
                )?;
                (
                    Row {
                        model: label,
                        kind: "YOLO11",
                        whole,
                        run,
                        python_run: 0.0,
                    },
                    name,
                    shape,
                    tensor,
                )
            }
        };
        let python_run = python_run(&a, path, &name, &shape, &tensor)?;
        rows.push(Row { python_run, ..row });
    }
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "image {} ({}x{}), {} runs, threads {}",
        a.image.display(),
        view.width(),
        view.height(),
        a.runs,
        if a.threads == 0 {
            "default".to_owned()
        } else {
            a.threads.to_string()
        }
    )?;
    writeln!(
        out,
        "| model | kind | Python onnxruntime `session.run` | Rust `Model::run` | Rust whole call | outside the run |"
    )?;
    writeln!(out, "|---|---|---|---|---|---|")?;
    for r in rows {
        writeln!(
            out,
            "| {} | {} | {:.2} ms | {:.2} ms | {:.2} ms | {:+.3} ms = {:+.1} % |",
            r.model,
            r.kind,
            r.python_run * 1e3,
            r.run * 1e3,
            r.whole * 1e3,
            (r.whole - r.run) * 1e3,
            100.0 * (r.whole - r.run) / r.run
        )?;
    }
    Ok(())
}
