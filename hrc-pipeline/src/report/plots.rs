//! The report's plots, each written as PNG and SVG with [`plotters`].
//!
//! | stem | what it shows |
//! | --- | --- |
//! | `owas_distribution` | share of frames in OWAS action categories 1-4, measured and (when known) ground truth |
//! | `owas_trend` | the OWAS category per frame over time and its median over windows of 4 samples |
//! | `pose_latency` | pose update latency (capture -> OWAS result) per frame, with mean and p99 |
//! | `response_times` | response time to each risky situation (risky assessment -> robot command) |
//!
//! Text is drawn with DejaVu Sans, embedded through the [`dejavu`] crate (the crate is MIT OR
//! Apache-2.0; the font itself is under the Bitstream Vera licence with DejaVu's changes in the
//! public domain, a permissive licence that allows embedding and redistribution). No system font
//! is needed and nothing is loaded at run time.

use std::ops::Range;
use std::path::Path;
use std::sync::OnceLock;

use plotters::backend::{BitMapBackend, RGBPixel, SVGBackend};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::data::{OwasSample, PlotData, PlotFile};
use crate::{Error, Result};

/// Image width, pixels.
const WIDTH: u32 = 1000;
/// Image height, pixels.
const HEIGHT: u32 = 600;
/// The font family every text uses; [`ensure_font`] registers it.
const FONT: &str = "sans-serif";
/// The largest magnitude drawn (times in s, latencies in ms); larger values are drawn at it.
/// Keeps every coordinate within what the backends can map to pixels.
const LIMIT: f64 = 1e9;
/// Up to this many frames, the OWAS trend marks each frame with a dot.
const MAX_DOTS: usize = 2000;

const MEASURED: RGBColor = RGBColor(31, 119, 180);
const TRUTH: RGBColor = RGBColor(255, 127, 14);
const SMOOTHED: RGBColor = RGBColor(214, 39, 40);
const MEAN: RGBColor = RGBColor(255, 127, 14);
const P99: RGBColor = RGBColor(110, 110, 110);

/// The plots, in the order [`write_plots`] writes them.
#[derive(Debug, Clone, Copy)]
enum Kind {
    Distribution,
    Trend,
    Latency,
    Response,
}

impl Kind {
    const ALL: [Self; 4] = [
        Self::Distribution,
        Self::Trend,
        Self::Latency,
        Self::Response,
    ];

    fn stem(self) -> &'static str {
        match self {
            Self::Distribution => "owas_distribution",
            Self::Trend => "owas_trend",
            Self::Latency => "pose_latency",
            Self::Response => "response_times",
        }
    }

    fn name(self) -> &'static str {
        match self {
            Self::Distribution => "OWAS action category distribution",
            Self::Trend => "OWAS action category over time",
            Self::Latency => "pose update latency (capture \u{2192} OWAS result)",
            Self::Response => "response time to risky situations",
        }
    }
}

/// Writes the four plots into `dir` (created when missing), each as `STEM.png` and `STEM.svg`
/// (1000x600), and returns them in the order distribution, trend, pose latency, response times.
///
/// Empty series, single samples, constant values and non-finite numbers are all drawn (the
/// latter skipped); only I/O ([`Error::Io`]) and backend or font failures ([`Error::Plot`]) fail.
pub fn write_plots(dir: &Path, data: &PlotData) -> Result<Vec<PlotFile>> {
    ensure_font()?;
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    Kind::ALL
        .iter()
        .map(|&kind| write_plot(dir, kind, data))
        .collect()
}

/// Registers the embedded DejaVu Sans as [`FONT`], once per process.
fn ensure_font() -> Result<()> {
    static REGISTERED: OnceLock<std::result::Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular())
                .map_err(|_| "the embedded DejaVu Sans font is invalid".to_owned())
        })
        .clone()
        .map_err(|message| Error::Plot {
            plot: "font".to_owned(),
            source: message.into(),
        })
}

fn write_plot(dir: &Path, kind: Kind, data: &PlotData) -> Result<PlotFile> {
    let stem = kind.stem();
    let title = if data.title.is_empty() {
        kind.name().to_owned()
    } else {
        format!("{}: {}", data.title, kind.name())
    };
    let plot_error = |source: Box<dyn std::error::Error + Send + Sync>| Error::Plot {
        plot: stem.to_owned(),
        source,
    };

    // PNG: draw into an RGB buffer and encode it with `image` (already in the tree, unlike the
    // `image` 0.24 that plotters' own encoder would bring).
    let mut pixels = vec![0_u8; WIDTH as usize * HEIGHT as usize * 3];
    {
        let backend =
            BitMapBackend::<RGBPixel>::with_buffer_and_format(&mut pixels, (WIDTH, HEIGHT))
                .map_err(|e| plot_error(Box::new(e)))?;
        let root = backend.into_drawing_area();
        draw(&root, kind, &title, data).map_err(|e| plot_error(Box::new(e)))?;
        root.present().map_err(|e| plot_error(Box::new(e)))?;
    }
    let mut png_bytes = Vec::new();
    {
        use image::ImageEncoder as _;
        image::codecs::png::PngEncoder::new(&mut png_bytes)
            .write_image(&pixels, WIDTH, HEIGHT, image::ExtendedColorType::Rgb8)
            .map_err(|e| plot_error(Box::new(e)))?;
    }
    let png = dir.join(format!("{stem}.png"));
    std::fs::write(&png, &png_bytes).map_err(|e| Error::io(&png, e))?;

    let mut svg_text = String::new();
    {
        let root = SVGBackend::with_string(&mut svg_text, (WIDTH, HEIGHT)).into_drawing_area();
        draw(&root, kind, &title, data).map_err(|e| plot_error(Box::new(e)))?;
        root.present().map_err(|e| plot_error(Box::new(e)))?;
    }
    let svg = dir.join(format!("{stem}.svg"));
    std::fs::write(&svg, svg_text.as_bytes()).map_err(|e| Error::io(&svg, e))?;

    Ok(PlotFile {
        stem,
        title,
        png,
        svg,
    })
}

/// The legend box every plot draws, upper right.
fn draw_legend<'a, DB, CT>(chart: &mut ChartContext<'a, DB, CT>) -> DrawResult<DB>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT, 16))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

type DrawResult<DB> =
    std::result::Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    kind: Kind,
    title: &str,
    data: &PlotData,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    match kind {
        Kind::Distribution => draw_distribution(root, title, data),
        Kind::Trend => draw_trend(root, title, &data.owas),
        Kind::Latency => draw_latency(root, title, &data.pose_latency),
        Kind::Response => draw_response(root, title, &data.response),
    }
}

fn draw_distribution<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    data: &PlotData,
) -> DrawResult<DB> {
    let measured = data.category_share.map(percent);
    let truth = data.truth_share.map(|share| share.map(percent));
    let highest = measured
        .iter()
        .chain(truth.iter().flatten())
        .fold(0.0_f64, |acc, &v| acc.max(v));
    // Round the top up to the next 10 % above the highest bar (at least 10 %, at most 100 %).
    let top = ((highest * 1.12 / 10.0).ceil() * 10.0).clamp(10.0, 100.0);

    let mut chart = ChartBuilder::on(root)
        .caption(title, (FONT, 24))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(CategoryAxis::default(), 0.0_f64..top)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_desc("OWAS action category")
        .y_desc("share of frames (%)")
        .y_label_formatter(&|v| format!("{v:.0}"))
        .max_light_lines(4)
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .draw()?;

    let (width, measured_offset, truth_offset) = if truth.is_some() {
        (0.36, -0.37, 0.01)
    } else {
        (0.5, -0.25, 0.0)
    };
    let bars = |shares: [f64; 4], offset: f64, color: RGBColor| {
        (1_u8..=4).zip(shares).map(move |(category, value)| {
            let x = f64::from(category) + offset;
            Rectangle::new([(x, 0.0), (x + width, value)], color.filled())
        })
    };
    let labels = |shares: [f64; 4], offset: f64| {
        (1_u8..=4).zip(shares).map(move |(category, value)| {
            let x = f64::from(category) + offset + width / 2.0;
            // Above the bar, or inside its top where the plot has no room above it.
            let (color, v_pos) = if value + top * 0.06 > top {
                (WHITE, VPos::Top)
            } else {
                (BLACK, VPos::Bottom)
            };
            Text::new(
                format!("{value:.1} %"),
                (x, value),
                (FONT, 15)
                    .into_font()
                    .color(&color)
                    .pos(Pos::new(HPos::Center, v_pos)),
            )
        })
    };
    chart
        .draw_series(bars(measured, measured_offset, MEASURED))?
        .label("measured")
        .legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 16, y + 6)], MEASURED.filled()));
    chart.draw_series(labels(measured, measured_offset))?;
    if let Some(truth) = truth {
        chart
            .draw_series(bars(truth, truth_offset, TRUTH))?
            .label("ground truth")
            .legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 16, y + 6)], TRUTH.filled()));
        chart.draw_series(labels(truth, truth_offset))?;
    }
    draw_legend(&mut chart)
}

fn draw_trend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    samples: &[OwasSample],
) -> DrawResult<DB> {
    let raw = runs(samples, |s| s.category);
    let smoothed = runs(samples, |s| s.smoothed);
    let x_range = time_range(raw.iter().chain(&smoothed).flatten().map(|&(t, _)| t));

    let mut chart = ChartBuilder::on(root)
        .caption(title, (FONT, 24))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(x_range.clone(), CategoryAxis::default())?;
    chart
        .configure_mesh()
        .x_desc("sensor time (s)")
        .y_desc("OWAS action category")
        .max_light_lines(4)
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .draw()?;

    let light = MEASURED.mix(0.45);
    chart
        .draw_series(
            raw.iter()
                .map(|run| PathElement::new(steps(run), light.stroke_width(1))),
        )?
        .label("per frame")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], light.stroke_width(1)));
    // Dots mark single frames between gaps; past a few thousand frames they would only bloat
    // the SVG.
    let raw_points = raw.iter().map(Vec::len).sum::<usize>();
    if raw_points <= MAX_DOTS {
        chart.draw_series(
            raw.iter()
                .flatten()
                .map(|&point| Circle::new(point, 2, light.filled())),
        )?;
    }
    chart
        .draw_series(
            smoothed
                .iter()
                .map(|run| PathElement::new(steps(run), SMOOTHED.stroke_width(3))),
        )?
        .label("median of 4 samples")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], SMOOTHED.stroke_width(3)));
    // A smoothed run of one sample has no line to draw: mark it.
    chart.draw_series(
        smoothed
            .iter()
            .filter(|run| run.len() == 1)
            .flatten()
            .map(|&point| Circle::new(point, 3, SMOOTHED.filled())),
    )?;
    if raw.is_empty() && smoothed.is_empty() {
        let message = if samples.is_empty() {
            "no assessed frames"
        } else {
            "no frame with a known category"
        };
        no_data(&chart, &x_range, &(0.5..4.5), message)?;
    }
    draw_legend(&mut chart)
}

fn draw_latency<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    latency: &[(f64, f64)],
) -> DrawResult<DB> {
    let points = finite_points(latency);
    let stats = Stats::of(points.iter().map(|&(_, ms)| ms));
    let x_range = time_range(points.iter().map(|&(t, _)| t));
    let y_range = ms_range(points.iter().map(|&(_, ms)| ms));

    let mut chart = ChartBuilder::on(root)
        .caption(title, (FONT, 24))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(x_range.clone(), y_range.clone())?;
    chart
        .configure_mesh()
        .x_desc("sensor time (s)")
        .y_desc("latency (ms)")
        .max_light_lines(4)
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .draw()?;

    chart
        .draw_series(LineSeries::new(
            points.iter().copied(),
            MEASURED.stroke_width(1),
        ))?
        .label(format!("per frame (n = {})", points.len()))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], MEASURED.stroke_width(1)));
    if points.len() == 1 {
        chart.draw_series(points.iter().map(|&p| Circle::new(p, 3, MEASURED.filled())))?;
    }
    match stats {
        Some(stats) => {
            horizontal_line(&mut chart, &x_range, stats.mean, MEAN, false)?
                .label(format!("mean {:.1} ms", stats.mean))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], MEAN.stroke_width(2)));
            horizontal_line(&mut chart, &x_range, stats.p99, P99, true)?
                .label(format!("p99 {:.1} ms", stats.p99))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], P99.stroke_width(2)));
        }
        None => no_data(&chart, &x_range, &y_range, "no latency samples")?,
    }
    draw_legend(&mut chart)
}

fn draw_response<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    response: &[(f64, f64)],
) -> DrawResult<DB> {
    let points = finite_points(response);
    let stats = Stats::of(points.iter().map(|&(_, ms)| ms));
    let x_range = time_range(points.iter().map(|&(t, _)| t));
    let y_range = ms_range(points.iter().map(|&(_, ms)| ms));
    let caption = if points.is_empty() {
        format!("{title} \u{2014} no risky situations")
    } else {
        title.to_owned()
    };

    let mut chart = ChartBuilder::on(root)
        .caption(caption, (FONT, 24))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(x_range.clone(), y_range.clone())?;
    chart
        .configure_mesh()
        .x_desc("sensor time of the risky situation (s)")
        .y_desc("response time (ms)")
        .max_light_lines(4)
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .draw()?;

    match stats {
        Some(stats) => {
            // A stem from zero to each event's response time, topped by a dot.
            let y0 = y_range.start.max(0.0);
            chart.draw_series(points.iter().map(|&(t, ms)| {
                PathElement::new(vec![(t, y0), (t, ms)], MEASURED.mix(0.5).stroke_width(1))
            }))?;
            chart
                .draw_series(points.iter().map(|&p| Circle::new(p, 5, MEASURED.filled())))?
                .label(format!("risky situation (n = {})", points.len()))
                .legend(|(x, y)| Circle::new((x + 10, y), 5, MEASURED.filled()));
            horizontal_line(&mut chart, &x_range, stats.mean, MEAN, false)?
                .label(format!(
                    "mean {:.1} ms (max {:.1} ms)",
                    stats.mean, stats.max
                ))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], MEAN.stroke_width(2)));
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .label_font((FONT, 16))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()?;
        }
        None => no_data(&chart, &x_range, &y_range, "no risky situations")?,
    }
    Ok(())
}

/// An axis over the OWAS action categories: 0.5-4.5 with ticks and labels at 1, 2, 3 and 4.
struct CategoryAxis(RangedCoordf64);

impl Default for CategoryAxis {
    fn default() -> Self {
        Self((0.5..4.5).into())
    }
}

impl Ranged for CategoryAxis {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.0.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            vec![1.0, 2.0, 3.0, 4.0]
        }
    }

    fn range(&self) -> Range<f64> {
        self.0.range()
    }
}

impl ValueFormatter<f64> for CategoryAxis {
    fn format(value: &f64) -> String {
        format!("{}", value.round())
    }
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws a horizontal line across the chart at `y` (dashed when `dashed`) and returns its series
/// for a legend entry.
fn horizontal_line<'a, 'b, DB: DrawingBackend>(
    chart: &'b mut Chart<'a, DB>,
    x_range: &Range<f64>,
    y: f64,
    color: RGBColor,
    dashed: bool,
) -> std::result::Result<
    &'b mut plotters::chart::SeriesAnno<'a, DB>,
    DrawingAreaErrorKind<DB::ErrorType>,
> {
    let line = [(x_range.start, y), (x_range.end, y)];
    if dashed {
        chart.draw_series(DashedLineSeries::new(line, 10, 6, color.stroke_width(2)))
    } else {
        chart.draw_series(LineSeries::new(line, color.stroke_width(2)))
    }
}

/// Writes `message` in the middle of an empty chart.
fn no_data<DB: DrawingBackend, X: Ranged<ValueType = f64>, Y: Ranged<ValueType = f64>>(
    chart: &ChartContext<'_, DB, Cartesian2d<X, Y>>,
    x_range: &Range<f64>,
    y_range: &Range<f64>,
    message: &str,
) -> DrawResult<DB> {
    let centre = (
        (x_range.start + x_range.end) / 2.0,
        (y_range.start + y_range.end) / 2.0,
    );
    chart.plotting_area().draw(&Text::new(
        message.to_owned(),
        centre,
        (FONT, 28)
            .into_font()
            .color(&P99)
            .pos(Pos::new(HPos::Center, VPos::Center)),
    ))
}

/// A share (fraction 0-1) as a percentage, clamped to 0-100; non-finite shares count as 0.
fn percent(share: f64) -> f64 {
    if share.is_finite() {
        (share * 100.0).clamp(0.0, 100.0)
    } else {
        0.0
    }
}

/// The samples whose value (by `value`) is a category 1-4 and whose time is finite, split into
/// runs at unknown values, as `(t_s, category)` points.
fn runs(samples: &[OwasSample], value: impl Fn(&OwasSample) -> Option<u8>) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut current = Vec::new();
    for sample in samples {
        match value(sample).filter(|c| (1..=4).contains(c)) {
            Some(category) if sample.t_s.is_finite() => {
                current.push((limit(sample.t_s), f64::from(category)));
            }
            _ => {
                if !current.is_empty() {
                    runs.push(std::mem::take(&mut current));
                }
            }
        }
    }
    if !current.is_empty() {
        runs.push(current);
    }
    runs
}

/// A categorical run as a step line: each value holds until the next sample. Only right
/// angles, so a one-frame spike of a thick line cannot grow a long miter point.
fn steps(run: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(run.len() * 2);
    for (i, &(t, v)) in run.iter().enumerate() {
        if i > 0
            && let Some(&(_, prev)) = out.last()
            && prev != v
        {
            out.push((t, prev));
        }
        out.push((t, v));
    }
    out
}

/// The points with both coordinates finite, clamped to +-[`LIMIT`].
fn finite_points(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    points
        .iter()
        .filter(|(t, v)| t.is_finite() && v.is_finite())
        .map(|&(t, v)| (limit(t), limit(v)))
        .collect()
}

/// `value` clamped to +-[`LIMIT`].
fn limit(value: f64) -> f64 {
    value.clamp(-LIMIT, LIMIT)
}

/// The smallest and largest finite value, clamped to +-[`LIMIT`]; `None` when there is none.
fn min_max(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .map(limit)
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// Whether `lo..hi` is too narrow to draw ticks on (empty, or below float resolution).
fn too_narrow(lo: f64, hi: f64) -> bool {
    hi - lo <= 1e-9 * lo.abs().max(hi.abs()).max(1.0)
}

/// A time axis covering `times`: 0-1 when empty, +-0.5 s around a single time (or times too
/// close to tell apart), otherwise the span with 2 % either side.
fn time_range(times: impl Iterator<Item = f64>) -> Range<f64> {
    let Some((lo, hi)) = min_max(times) else {
        return 0.0..1.0;
    };
    let (lo, hi) = if too_narrow(lo, hi) {
        let centre = lo / 2.0 + hi / 2.0;
        (centre - 0.5, centre + 0.5)
    } else {
        let pad = (hi - lo) * 0.02;
        (lo - pad, hi + pad)
    };
    checked_range(lo, hi)
}

/// A millisecond axis from 0 (or the lowest value, when negative) to 10 % above the highest
/// value (or 0); 0-1 when empty or all zero.
fn ms_range(values: impl Iterator<Item = f64>) -> Range<f64> {
    let Some((lo, hi)) = min_max(values) else {
        return 0.0..1.0;
    };
    let (lo, hi) = (lo.min(0.0), hi.max(0.0));
    if too_narrow(lo, hi) {
        checked_range(lo, lo + 1.0)
    } else {
        checked_range(lo, hi + (hi - lo) * 0.1)
    }
}

/// `lo..hi`, or 0-1 should it be empty or not finite (which the callers rule out).
fn checked_range(lo: f64, hi: f64) -> Range<f64> {
    if (hi - lo).is_finite() && hi > lo {
        lo..hi
    } else {
        0.0..1.0
    }
}

/// Mean, p99 (nearest rank) and maximum of a series.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Stats {
    mean: f64,
    p99: f64,
    max: f64,
}

impl Stats {
    /// The statistics of the finite `values`, `None` when there is none.
    fn of(values: impl Iterator<Item = f64>) -> Option<Self> {
        let mut sorted: Vec<f64> = values.filter(|v| v.is_finite()).collect();
        sorted.sort_by(f64::total_cmp);
        let n = sorted.len();
        let max = *sorted.last()?;
        // An incremental mean: cannot overflow where a sum of huge values would.
        let mean = sorted
            .iter()
            .enumerate()
            .fold(0.0, |mean, (i, &v)| mean + (v - mean) / (i + 1) as f64);
        let rank = ((0.99 * n as f64).ceil() as usize).clamp(1, n);
        let p99 = sorted.get(rank - 1).copied().unwrap_or(max);
        Some(Self { mean, p99, max })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]
mod tests {
    use super::*;

    use crate::report::test_dir::TempDir;

    fn sample_data() -> PlotData {
        let owas = (0..200)
            .map(|i| {
                let t_s = f64::from(i) / 30.0;
                let category = if (60..70).contains(&i) {
                    None
                } else {
                    Some(1 + u8::try_from((i / 25) % 4).unwrap())
                };
                let smoothed = if (60..72).contains(&i) {
                    None
                } else {
                    category
                };
                OwasSample {
                    t_s,
                    category,
                    smoothed,
                }
            })
            .collect();
        PlotData {
            title: "Lifting & <b>scenario</b>".to_owned(),
            owas,
            truth_share: Some([0.4, 0.3, 0.2, 0.1]),
            category_share: [0.375, 0.25, 0.3, 0.075],
            pose_latency: (0..200)
                .map(|i| (f64::from(i) / 30.0, 20.0 + f64::from(i % 7) * 1.5))
                .collect(),
            response: vec![(1.0, 80.0), (2.5, 120.0), (5.0, 95.5)],
            trials: Vec::new(),
        }
    }

    /// Checks the 8 files exist, the PNGs are valid 1000x600 images and the SVGs hold text.
    fn check_files(dir: &Path, plots: &[PlotFile], expect_in_svg: &str) {
        let stems: Vec<&str> = plots.iter().map(|p| p.stem).collect();
        assert_eq!(
            stems,
            [
                "owas_distribution",
                "owas_trend",
                "pose_latency",
                "response_times"
            ]
        );
        for plot in plots {
            assert_eq!(plot.png, dir.join(format!("{}.png", plot.stem)));
            assert_eq!(plot.svg, dir.join(format!("{}.svg", plot.stem)));
            let png = std::fs::read(&plot.png).unwrap();
            assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{}", plot.stem);
            assert_eq!(&png[12..16], b"IHDR");
            assert_eq!(u32::from_be_bytes(png[16..20].try_into().unwrap()), WIDTH);
            assert_eq!(u32::from_be_bytes(png[20..24].try_into().unwrap()), HEIGHT);
            let image = image::load_from_memory_with_format(&png, image::ImageFormat::Png)
                .unwrap()
                .to_rgb8();
            assert_eq!(image.dimensions(), (WIDTH, HEIGHT));
            // Something besides the white background was drawn, including dark (text) pixels.
            assert!(
                image.pixels().any(|p| p.0.iter().all(|&c| c < 80)),
                "{}",
                plot.stem
            );
            let svg = std::fs::read_to_string(&plot.svg).unwrap();
            assert!(svg.contains("<svg"), "{}", plot.stem);
            assert!(svg.contains("<text"), "{}", plot.stem);
            assert!(
                svg.contains(expect_in_svg),
                "{}: {expect_in_svg}",
                plot.stem
            );
        }
        let count = std::fs::read_dir(dir).unwrap().count();
        assert_eq!(count, 8);
    }

    #[test]
    fn writes_all_plots() {
        let tmp = TempDir::new("full");
        let dir = tmp.0.clone();
        let data = sample_data();
        let plots = write_plots(&dir, &data).unwrap();
        check_files(&dir, &plots, "Lifting &amp; &lt;b&gt;scenario&lt;/b&gt;");
        assert!(plots.iter().all(|p| p.title.starts_with(&data.title)));
        let latency = std::fs::read_to_string(dir.join("pose_latency.svg")).unwrap();
        assert!(latency.contains("mean"));
        assert!(latency.contains("p99"));
        let response = std::fs::read_to_string(dir.join("response_times.svg")).unwrap();
        assert!(response.contains("mean 98.5 ms"));
        drop(tmp);
        assert!(!dir.exists());
    }

    #[test]
    fn empty_data_draws_axes() {
        let tmp = TempDir::new("empty");
        let dir = tmp.0.clone();
        let data = PlotData {
            title: "Empty".to_owned(),
            ..PlotData::default()
        };
        let plots = write_plots(&dir, &data).unwrap();
        check_files(&dir, &plots, "Empty");
        let response = std::fs::read_to_string(dir.join("response_times.svg")).unwrap();
        assert!(response.contains("no risky situations"));
        assert!(!response.contains("NaN"));
        // Also without a title at all.
        let plots = write_plots(&dir, &PlotData::default()).unwrap();
        check_files(&dir, &plots, "</text>");
        drop(tmp);
        assert!(!dir.exists());
    }

    #[test]
    fn degenerate_series() {
        let tmp = TempDir::new("degenerate");
        let dir = tmp.0.clone();
        let unknown = OwasSample {
            t_s: 3.0,
            category: None,
            smoothed: None,
        };
        let cases = [
            // Single points.
            PlotData {
                title: "Single".to_owned(),
                owas: vec![OwasSample {
                    t_s: 1.0,
                    category: Some(2),
                    smoothed: Some(2),
                }],
                truth_share: Some([1.0, 0.0, 0.0, 0.0]),
                category_share: [0.0, 1.0, 0.0, 0.0],
                pose_latency: vec![(1.0, 15.0)],
                response: vec![(1.0, 0.0)],
                trials: Vec::new(),
            },
            // Constant values at one time, unknown categories, non-finite numbers.
            PlotData {
                title: "Constant".to_owned(),
                owas: vec![
                    unknown,
                    unknown,
                    OwasSample {
                        t_s: f64::NAN,
                        ..unknown
                    },
                ],
                truth_share: Some([f64::NAN, f64::INFINITY, -1.0, 2.0]),
                category_share: [f64::NAN; 4],
                pose_latency: vec![
                    (2.0, 10.0),
                    (2.0, 10.0),
                    (f64::NAN, 3.0),
                    (4.0, f64::INFINITY),
                ],
                response: vec![(f64::NAN, f64::NAN), (1.0, -5.0)],
                trials: Vec::new(),
            },
            // Out-of-range categories and huge values.
            PlotData {
                title: "Huge".to_owned(),
                owas: vec![
                    OwasSample {
                        t_s: -1e308,
                        category: Some(9),
                        smoothed: Some(0),
                    },
                    OwasSample {
                        t_s: 1e308,
                        category: Some(4),
                        smoothed: Some(4),
                    },
                ],
                truth_share: None,
                category_share: [0.0; 4],
                pose_latency: vec![(0.0, 1e308), (1.0, 1e308)],
                response: vec![(-1e308, 1e308), (1e308, -1e308)],
                trials: Vec::new(),
            },
        ];
        for data in &cases {
            let plots = write_plots(&dir, data).unwrap();
            check_files(&dir, &plots, &data.title);
            for plot in &plots {
                let svg = std::fs::read_to_string(&plot.svg).unwrap();
                assert!(!svg.contains("NaN"), "{}: {}", data.title, plot.stem);
            }
        }
        drop(tmp);
        assert!(!dir.exists());
    }

    #[test]
    fn ranges_are_never_empty_or_nan() {
        assert_eq!(time_range(std::iter::empty()), 0.0..1.0);
        assert_eq!(time_range([2.0].into_iter()), 1.5..2.5);
        assert_eq!(time_range([0.0, 10.0].into_iter()), -0.2..10.2);
        assert_eq!(time_range([1e9, 1e9 + 1e-7].into_iter()).start, 1e9 - 0.5);
        assert_eq!(time_range([f64::NAN].into_iter()), 0.0..1.0);
        assert_eq!(ms_range([0.0, 0.0].into_iter()), 0.0..1.0);
        assert_eq!(ms_range([10.0].into_iter()), 0.0..11.0);
        for range in [
            time_range([-1e308, 1e308].into_iter()),
            time_range([f64::MIN, f64::MIN].into_iter()),
            ms_range([-1e308, 1e308].into_iter()),
            ms_range([f64::MAX].into_iter()),
            ms_range([1e-300].into_iter()),
        ] {
            assert!(range.start.is_finite() && range.end.is_finite() && range.end > range.start);
        }
    }

    #[test]
    fn stats() {
        assert_eq!(Stats::of(std::iter::empty()), None);
        let s = Stats::of((1..=100).map(f64::from)).unwrap();
        assert_eq!((s.mean, s.p99, s.max), (50.5, 99.0, 100.0));
        let s = Stats::of([7.0, f64::NAN].into_iter()).unwrap();
        assert_eq!((s.mean, s.p99, s.max), (7.0, 7.0, 7.0));
        let s = Stats::of([f64::MAX, f64::MAX].into_iter()).unwrap();
        assert_eq!(s.mean, f64::MAX);
    }

    #[test]
    fn categorical_runs_are_drawn_as_steps() {
        assert_eq!(
            steps(&[(0.0, 1.0), (1.0, 1.0), (2.0, 4.0), (3.0, 1.0)]),
            vec![
                (0.0, 1.0),
                (1.0, 1.0),
                (2.0, 1.0),
                (2.0, 4.0),
                (3.0, 4.0),
                (3.0, 1.0)
            ]
        );
        assert!(steps(&[]).is_empty());
    }

    #[test]
    fn runs_split_at_unknown() {
        let sample = |t_s, category| OwasSample {
            t_s,
            category,
            smoothed: None,
        };
        let samples = [
            sample(0.0, Some(1)),
            sample(1.0, Some(2)),
            sample(2.0, None),
            sample(3.0, Some(5)),
            sample(4.0, Some(4)),
        ];
        assert_eq!(
            runs(&samples, |s| s.category),
            vec![vec![(0.0, 1.0), (1.0, 2.0)], vec![(4.0, 4.0)]]
        );
        assert!(runs(&samples, |s| s.smoothed).is_empty());
    }
}
