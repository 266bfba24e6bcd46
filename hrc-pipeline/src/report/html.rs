//! `report.html`: one self-contained page (inline CSS, no script, nothing fetched) with the
//! summary's figures as a table and the plots embedded from their SVG files beside it.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::Value;

use super::plots::PlotFile;
use crate::{Error, Result};

/// The page's file name inside the report directory.
const FILE_NAME: &str = "report.html";

/// Nested objects deeper than this are shown as JSON in a `<pre>` instead of a sub-table.
const MAX_TABLE_DEPTH: usize = 3;

/// Arrays of up to this many scalars are shown inline, comma-separated; longer ones as JSON.
const MAX_INLINE_ARRAY: usize = 8;

const STYLE: &str = "\
body { font-family: sans-serif; margin: 2em auto; max-width: 1060px; color: #222; }
h1 { font-size: 1.6em; }
h2 { font-size: 1.25em; margin-top: 2em; }
table { border-collapse: collapse; margin: 0.5em 0; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: left; vertical-align: top; }
th { background: #f3f3f3; font-weight: normal; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
pre { margin: 0; font-size: 0.9em; white-space: pre-wrap; }
figure { margin: 1.5em 0; }
figure img { max-width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { font-size: 0.95em; margin-top: 0.3em; }
";

/// Writes `dir/report.html` and returns its path.
///
/// The page shows `title`, the figures of `summary` (a JSON object: scalar fields as rows,
/// nested objects as sub-tables, long arrays and deep nesting as JSON; anything else as JSON)
/// and each of `plots` as `<img src="STEM.svg">` (relative, so the directory can be moved as
/// a whole) with its title and a link to its PNG. Every string taken from the arguments is
/// HTML-escaped. `dir` is created when missing.
pub fn write_html(dir: &Path, title: &str, summary: &Value, plots: &[PlotFile]) -> Result<PathBuf> {
    let page = render(title, summary, plots);
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let path = dir.join(FILE_NAME);
    std::fs::write(&path, page.as_bytes()).map_err(|e| Error::io(&path, e))?;
    Ok(path)
}

/// The page's text.
fn render(title: &str, summary: &Value, plots: &[PlotFile]) -> String {
    let title = escape(title);
    let mut page = String::with_capacity(8192);
    page.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    page.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
    push(&mut page, format_args!("<title>{title}</title>\n"));
    push(&mut page, format_args!("<style>\n{STYLE}</style>\n"));
    page.push_str("</head>\n<body>\n");
    push(&mut page, format_args!("<h1>{title}</h1>\n"));

    page.push_str("<h2>Summary</h2>\n");
    match summary {
        Value::Object(_) => render_value(&mut page, summary, 0),
        _ => push(
            &mut page,
            format_args!("<pre>{}</pre>\n", escape(&pretty(summary))),
        ),
    }

    if !plots.is_empty() {
        page.push_str("<h2>Plots</h2>\n");
    }
    for plot in plots {
        let svg = file_name(&plot.svg, plot.stem, "svg");
        let png = file_name(&plot.png, plot.stem, "png");
        let plot_title = escape(&plot.title);
        push(
            &mut page,
            format_args!(
                "<figure id=\"{stem}\">\n<img src=\"{svg}\" alt=\"{plot_title}\" width=\"1000\" \
                 height=\"600\">\n<figcaption>{plot_title} (<a href=\"{png}\">PNG</a>)\
                 </figcaption>\n</figure>\n",
                stem = escape(plot.stem),
                svg = escape(&svg),
                png = escape(&png),
            ),
        );
    }
    page.push_str("</body>\n</html>\n");
    page
}

/// Appends formatted text (writing to a `String` cannot fail).
fn push(page: &mut String, args: std::fmt::Arguments<'_>) {
    let _ = page.write_fmt(args);
}

/// The file name of `path` (the page sits in the same directory), or `STEM.EXT` should it have
/// none.
fn file_name(path: &Path, stem: &str, ext: &str) -> String {
    path.file_name()
        .map(|name| name.to_string_lossy().into_owned())
        .unwrap_or_else(|| format!("{stem}.{ext}"))
}

/// Appends `value` as table content: objects as a table (recursively up to
/// [`MAX_TABLE_DEPTH`]), short scalar arrays inline, scalars as text, the rest as JSON.
fn render_value(page: &mut String, value: &Value, depth: usize) {
    match value {
        Value::Object(map) if depth < MAX_TABLE_DEPTH => {
            if map.is_empty() {
                page.push_str("<em>(empty)</em>");
                return;
            }
            page.push_str("<table>\n");
            for (key, field) in map {
                let class = if field.is_number() {
                    " class=\"num\""
                } else {
                    ""
                };
                push(
                    page,
                    format_args!("<tr><th>{}</th><td{class}>", escape(key)),
                );
                render_value(page, field, depth + 1);
                page.push_str("</td></tr>\n");
            }
            page.push_str("</table>\n");
        }
        Value::Array(items) if items.len() <= MAX_INLINE_ARRAY && items.iter().all(is_scalar) => {
            let text: Vec<String> = items.iter().map(scalar_text).collect();
            page.push_str(&escape(&text.join(", ")));
        }
        Value::Object(_) | Value::Array(_) => {
            push(page, format_args!("<pre>{}</pre>", escape(&pretty(value))));
        }
        _ => page.push_str(&escape(&scalar_text(value))),
    }
}

fn is_scalar(value: &Value) -> bool {
    !matches!(value, Value::Object(_) | Value::Array(_))
}

/// A scalar as shown in the table: strings without quotes, `null` as an em dash, integers
/// exactly and other numbers with at most 4 decimals.
fn scalar_text(value: &Value) -> String {
    match value {
        Value::Null => "\u{2014}".to_owned(),
        Value::Bool(b) => b.to_string(),
        Value::String(s) => s.clone(),
        Value::Number(n) => {
            if n.is_i64() || n.is_u64() {
                n.to_string()
            } else {
                n.as_f64().map_or_else(|| n.to_string(), format_float)
            }
        }
        Value::Array(_) | Value::Object(_) => pretty(value),
    }
}

/// `v` with at most 4 decimals, trailing zeros dropped; very small or large magnitudes as JSON
/// writes them.
fn format_float(v: f64) -> String {
    let magnitude = v.abs();
    if v == 0.0 || !(1e-3..1e15).contains(&magnitude) {
        return serde_json::Number::from_f64(v).map_or_else(|| v.to_string(), |n| n.to_string());
    }
    let text = format!("{v:.4}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    text.to_owned()
}

fn pretty(value: &Value) -> String {
    serde_json::to_string_pretty(value).unwrap_or_else(|_| value.to_string())
}

/// `text` with `& < > " '` replaced by entities: safe in element content and quoted attributes.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]
mod tests {
    use super::*;
    use crate::report::plots::write_plots;
    use crate::report::{OwasSample, PlotData};
    use serde_json::json;

    use crate::report::test_dir::TempDir;

    fn summary() -> Value {
        json!({
            "scenario": "lift <b>&</b> carry",
            "frames": 1234,
            "mean_latency_ms": 21.456789,
            "tiny": 0.00001,
            "ok": true,
            "missing": null,
            "category_share": [0.375, 0.25, 0.3, 0.075],
            "response": { "count": 3, "mean_ms": 98.5, "worst": { "t_s": 2.5, "ms": 120.0 } },
            "long": (0..20).collect::<Vec<i32>>(),
            "deep": { "a": { "b": { "c": { "d": "<i>deep</i>" } } } },
        })
    }

    #[test]
    fn writes_page_with_plots_and_escaped_text() {
        let tmp = TempDir::new("page");
        let dir = tmp.0.clone();
        let data = PlotData {
            title: "<script>alert(1)</script>".to_owned(),
            owas: vec![OwasSample {
                t_s: 0.0,
                category: Some(2),
                smoothed: Some(2),
            }],
            category_share: [0.0, 1.0, 0.0, 0.0],
            ..PlotData::default()
        };
        let plots = write_plots(&dir, &data).unwrap();
        let path = write_html(
            &dir,
            "Run <script>alert('x')</script> & more",
            &summary(),
            &plots,
        )
        .unwrap();
        assert_eq!(path, dir.join("report.html"));
        let html = std::fs::read_to_string(&path).unwrap();

        assert!(html.starts_with("<!DOCTYPE html>"));
        assert!(!html.contains("<script"), "unescaped script in:\n{html}");
        assert!(html.contains("Run &lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt; &amp; more"));
        assert!(html.contains("&lt;script&gt;alert(1)&lt;/script&gt;: OWAS"));
        // Self-contained: nothing fetched from elsewhere.
        assert!(!html.contains("http://") && !html.contains("https://"));
        assert!(!html.contains("<link"));
        for stem in [
            "owas_distribution",
            "owas_trend",
            "pose_latency",
            "response_times",
        ] {
            assert!(html.contains(&format!("<img src=\"{stem}.svg\"")), "{stem}");
            assert!(html.contains(&format!("<a href=\"{stem}.png\">")), "{stem}");
            assert!(dir.join(format!("{stem}.svg")).is_file());
        }
        assert_eq!(html.matches("<img ").count(), 4);

        // Summary figures.
        assert!(html.contains("<th>scenario</th><td>lift &lt;b&gt;&amp;&lt;/b&gt; carry</td>"));
        assert!(html.contains("<th>frames</th><td class=\"num\">1234</td>"));
        assert!(html.contains("<td class=\"num\">21.4568</td>"));
        assert!(html.contains("<td class=\"num\">0.00001</td>"));
        assert!(html.contains("<th>missing</th><td>\u{2014}</td>"));
        assert!(html.contains("0.375, 0.25, 0.3, 0.075"));
        assert!(html.contains("<th>mean_ms</th><td class=\"num\">98.5</td>"));
        assert!(html.contains("<th>ms</th><td class=\"num\">120</td>"));
        assert!(html.contains("<pre>[\n  0,"));
        assert!(html.contains("&lt;i&gt;deep&lt;/i&gt;"));
        assert!(!html.contains("<i>deep"));
        drop(tmp);
        assert!(!dir.exists());
    }

    #[test]
    fn non_object_summary_and_no_plots() {
        let tmp = TempDir::new("scalar");
        let dir = tmp.0.clone();
        let path = write_html(&dir, "plain", &json!(["<x>", 1]), &[]).unwrap();
        let html = std::fs::read_to_string(&path).unwrap();
        assert!(html.contains("<pre>[\n  &quot;&lt;x&gt;&quot;,\n  1\n]</pre>"));
        assert!(!html.contains("<img"));
        let path = write_html(&dir, "empty", &json!({}), &[]).unwrap();
        let html = std::fs::read_to_string(&path).unwrap();
        assert!(html.contains("(empty)"));
        drop(tmp);
        assert!(!dir.exists());
    }

    #[test]
    fn escapes_and_formats() {
        assert_eq!(escape("a<b>&\"c'"), "a&lt;b&gt;&amp;&quot;c&#39;");
        assert_eq!(format_float(1.5), "1.5");
        assert_eq!(format_float(2.0), "2");
        assert_eq!(format_float(-0.12345), "-0.1235");
        assert_eq!(format_float(0.0), "0.0");
        assert_eq!(format_float(1e20), "1e+20");
    }
}
