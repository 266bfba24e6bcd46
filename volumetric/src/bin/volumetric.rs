//! `volumetric`: measure a parcel from a depth PNG and a mask PNG, or render a synthetic scene.
//!
//! ```text
//! volumetric estimate --depth DEPTH.png --mask MASK.png --intrinsics INTR.json
//!     [--depth-scale 0.001] [--factor 6000] [--mode metric|paper] [--dmax METRES]
//! volumetric render --out DIR [--size L,W,H] [--distance M] [--tilt-deg D] [--yaw-deg D]
//!     [--seed N] [--no-noise] [--intrinsics INTR.json]
//! ```

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use hrc_volumetric::{
    BoxSpec, Camera, Config, DepthImage, DepthNoise, Estimator, Intrinsics, Mask, Mode, Region,
    Scene,
};
use serde::Serialize;

#[derive(Parser)]
#[command(
    name = "volumetric",
    version,
    about = "Parcel size and volumetric weight from a mask and RealSense depth"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Measure the parcel in MASK.png from DEPTH.png; prints one JSON object.
    Estimate {
        /// 16-bit grey PNG of z16 depth units, aligned to the mask.
        #[arg(long, value_name = "DEPTH.png")]
        depth: PathBuf,
        /// 8-bit PNG of the same size: non-zero pixels are the parcel.
        #[arg(long, value_name = "MASK.png")]
        mask: PathBuf,
        /// RealSense-style intrinsics JSON.
        #[arg(long, value_name = "INTR.json")]
        intrinsics: PathBuf,
        /// Metres per depth unit.
        #[arg(long, default_value_t = 0.001)]
        depth_scale: f64,
        /// Volumetric factor, cm^3 per kg (6000, 5000, 4000, ...).
        #[arg(long, default_value_t = 6000.0)]
        factor: f64,
        /// `metric` (deprojection and a fitted support plane) or `paper` (the paper's formula).
        #[arg(long, default_value = "metric")]
        mode: String,
        /// Paper mode: distance from the camera to the support surface, metres.
        #[arg(long, value_name = "METRES")]
        dmax: Option<f64>,
    },
    /// Write a synthetic scene: DIR/depth.png, DIR/mask.png, DIR/intrinsics.json, DIR/truth.json.
    Render {
        /// Output directory (created if missing).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Box length, width and height in metres.
        #[arg(
            long,
            value_name = "L,W,H",
            default_value = "0.4,0.3,0.25",
            value_delimiter = ','
        )]
        size: Vec<f64>,
        /// Distance from the camera to the centre of the box top, metres.
        #[arg(long, default_value_t = 1.2)]
        distance: f64,
        /// Camera tilt from straight down, degrees.
        #[arg(long, default_value_t = 0.0)]
        tilt_deg: f64,
        /// Box yaw about the vertical, degrees.
        #[arg(long, default_value_t = 0.0)]
        yaw_deg: f64,
        /// Noise seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Exact depth (no D435 noise model).
        #[arg(long)]
        no_noise: bool,
        /// Intrinsics JSON (default: a D435 colour stream at 640 x 480).
        #[arg(long, value_name = "INTR.json")]
        intrinsics: Option<PathBuf>,
    },
}

/// The JSON the `estimate` command prints.
#[derive(Serialize)]
struct Output {
    length_m: f64,
    width_m: f64,
    height_m: f64,
    footprint_m2: f64,
    volume_m3: f64,
    volume_cm3: f64,
    weight_kg: f64,
    weight_uncertainty_kg: f64,
    valid_pixels: usize,
}

/// What `render` writes as truth.json.
#[derive(Serialize)]
struct Truth {
    length_m: f64,
    width_m: f64,
    height_m: f64,
    volume_m3: f64,
    volume_cm3: f64,
    weight_kg: f64,
    factor_cm3_per_kg: f64,
    mask_pixels: usize,
    touches_border: bool,
    dmax_m: f64,
    distance_m: f64,
    tilt_deg: f64,
    yaw_deg: f64,
    seed: u64,
    noise: bool,
}

fn fail(path: &Path, what: impl std::fmt::Display) -> String {
    format!("{}: {what}", path.display())
}

fn read_intrinsics(path: &Path) -> Result<Intrinsics, String> {
    let text = std::fs::read_to_string(path).map_err(|e| fail(path, e))?;
    let intr: Intrinsics = serde_json::from_str(&text).map_err(|e| fail(path, e))?;
    intr.validate().map_err(|e| fail(path, e))?;
    Ok(intr)
}

fn read_png(path: &Path) -> Result<image::DynamicImage, String> {
    image::ImageReader::open(path)
        .map_err(|e| fail(path, e))?
        .with_guessed_format()
        .map_err(|e| fail(path, e))?
        .decode()
        .map_err(|e| fail(path, e))
}

fn estimate(
    depth_path: &Path,
    mask_path: &Path,
    intr_path: &Path,
    depth_scale: f64,
    factor: f64,
    mode: &str,
    dmax: Option<f64>,
) -> Result<Output, String> {
    let intr = read_intrinsics(intr_path)?;
    let depth_img = match read_png(depth_path)? {
        image::DynamicImage::ImageLuma16(img) => img,
        other => {
            return Err(fail(
                depth_path,
                format!(
                    "is {:?}; expected a 16-bit grey PNG of z16 depth units",
                    other.color()
                ),
            ));
        }
    };
    let mask_img = read_png(mask_path)?;
    let mask_bytes: Vec<u8> = match &mask_img {
        image::DynamicImage::ImageLuma8(img) => img.as_raw().clone(),
        image::DynamicImage::ImageLumaA8(img) => img.pixels().map(|p| p.0[0]).collect(),
        image::DynamicImage::ImageRgb8(img) => img
            .pixels()
            .map(|p| p.0.iter().copied().max().unwrap_or(0))
            .collect(),
        image::DynamicImage::ImageRgba8(img) => img
            .pixels()
            .map(|p| p.0[..3].iter().copied().max().unwrap_or(0))
            .collect(),
        other => {
            return Err(fail(
                mask_path,
                format!("is {:?}; expected an 8-bit PNG", other.color()),
            ));
        }
    };
    let (w, h) = depth_img.dimensions();
    if mask_img.width() != w || mask_img.height() != h {
        return Err(fail(
            mask_path,
            format!(
                "is {} x {} but {} is {w} x {h}",
                mask_img.width(),
                mask_img.height(),
                depth_path.display()
            ),
        ));
    }
    if intr.width != w || intr.height != h {
        return Err(fail(
            intr_path,
            format!(
                "describes {} x {} images but {} is {w} x {h}",
                intr.width,
                intr.height,
                depth_path.display()
            ),
        ));
    }
    let depth = DepthImage::z16(depth_img.as_raw(), w, h, depth_scale)
        .map_err(|e| format!("--depth-scale: {e}"))?;
    let mask = Mask::new(&mask_bytes, w, h).map_err(|e| fail(mask_path, e))?;
    let mode: Mode = mode.parse().map_err(|e| format!("--mode: {e}"))?;
    let config = Config {
        mode,
        factor_cm3_per_kg: factor,
        dmax_m: dmax,
        ..Config::default()
    };
    let mut estimator = Estimator::new(config).map_err(|e| format!("options: {e}"))?;
    let e = estimator
        .estimate(&depth, Region::Mask(mask), &intr)
        .map_err(|e| format!("{} with {}: {e}", mask_path.display(), depth_path.display()))?;
    Ok(Output {
        length_m: e.length_m,
        width_m: e.width_m,
        height_m: e.height_m,
        footprint_m2: e.footprint_m2,
        volume_m3: e.volume_m3,
        volume_cm3: e.volume_cm3,
        weight_kg: e.weight_kg,
        weight_uncertainty_kg: e.weight_uncertainty_kg,
        valid_pixels: e.valid_pixels,
    })
}

#[allow(clippy::too_many_arguments)]
fn render(
    out: &Path,
    size: &[f64],
    distance: f64,
    tilt_deg: f64,
    yaw_deg: f64,
    seed: u64,
    no_noise: bool,
    intrinsics: Option<&Path>,
) -> Result<Truth, String> {
    let [l, w, h] =
        <[f64; 3]>::try_from(size).map_err(|_| "--size needs three numbers: L,W,H".to_owned())?;
    if !(distance.is_finite() && distance > h.min(0.0) && distance > 0.0) {
        return Err(format!(
            "--distance {distance}: must be a positive number of metres"
        ));
    }
    let intr = match intrinsics {
        Some(p) => read_intrinsics(p)?,
        None => Intrinsics::d435_colour_640x480(),
    };
    let camera = Camera::tilted(intr, [0.0, 0.0, h], distance, tilt_deg.to_radians())
        .ok_or_else(|| "the camera sits on its target".to_owned())?;
    let noise = if no_noise {
        DepthNoise::none()
    } else {
        DepthNoise::d435()
    };
    let scene = Scene {
        camera,
        boxes: vec![BoxSpec::on_floor([l, w, h], 0.0, 0.0, yaw_deg.to_radians())],
        noise,
        depth_scale_m: 0.001,
        seed,
    };
    let frame = scene.render().map_err(|e| e.to_string())?;
    let (Some(truth), Some(mask)) = (frame.truth.first(), frame.masks.first()) else {
        return Err("the scene has no box".to_owned());
    };
    std::fs::create_dir_all(out).map_err(|e| fail(out, e))?;
    let depth_path = out.join("depth.png");
    image::ImageBuffer::<image::Luma<u16>, _>::from_raw(
        frame.width,
        frame.height,
        frame.depth_z16.clone(),
    )
    .ok_or_else(|| "depth buffer size".to_owned())?
    .save(&depth_path)
    .map_err(|e| fail(&depth_path, e))?;
    let mask_path = out.join("mask.png");
    image::GrayImage::from_raw(frame.width, frame.height, mask.clone())
        .ok_or_else(|| "mask buffer size".to_owned())?
        .save(&mask_path)
        .map_err(|e| fail(&mask_path, e))?;
    let intr_path = out.join("intrinsics.json");
    let intr_json = serde_json::to_string_pretty(&intr).map_err(|e| e.to_string())?;
    std::fs::write(&intr_path, intr_json + "\n").map_err(|e| fail(&intr_path, e))?;
    let floor_under_box = scene
        .camera
        .world_from_camera
        .inverse()
        .transform_point(&nalgebra::Point3::origin());
    let factor = 6000.0;
    let t = Truth {
        length_m: truth.length_m,
        width_m: truth.width_m,
        height_m: truth.height_m,
        volume_m3: truth.volume_m3,
        volume_cm3: truth.volume_m3 * 1e6,
        weight_kg: truth.weight_kg(factor),
        factor_cm3_per_kg: factor,
        mask_pixels: truth.mask_pixels,
        touches_border: truth.touches_border,
        dmax_m: floor_under_box.z,
        distance_m: distance,
        tilt_deg,
        yaw_deg,
        seed,
        noise: !no_noise,
    };
    let truth_path = out.join("truth.json");
    let truth_json = serde_json::to_string_pretty(&t).map_err(|e| e.to_string())?;
    std::fs::write(&truth_path, truth_json + "\n").map_err(|e| fail(&truth_path, e))?;
    Ok(t)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Estimate {
            depth,
            mask,
            intrinsics,
            depth_scale,
            factor,
            mode,
            dmax,
        } => estimate(&depth, &mask, &intrinsics, depth_scale, factor, &mode, dmax)
            .and_then(|o| serde_json::to_string(&o).map_err(|e| e.to_string())),
        Command::Render {
            out,
            size,
            distance,
            tilt_deg,
            yaw_deg,
            seed,
            no_noise,
            intrinsics,
        } => render(
            &out,
            &size,
            distance,
            tilt_deg,
            yaw_deg,
            seed,
            no_noise,
            intrinsics.as_deref(),
        )
        .and_then(|t| serde_json::to_string(&t).map_err(|e| e.to_string())),
    };
    match result {
        Ok(json) => {
            let mut stdout = std::io::stdout().lock();
            // A closed pipe (`| head`) is not an error.
            let _ = writeln!(stdout, "{json}");
            ExitCode::SUCCESS
        }
        Err(message) => {
            let _ = writeln!(std::io::stderr(), "volumetric: error: {message}");
            ExitCode::FAILURE
        }
    }
}
