//! Replay of recorded measurements through the tracker: the CSV formats of `ukf-replay`.
//!
//! Input: a header, columns found by name, extra columns ignored: `k`, optionally `t`
//! (seconds), `omega_<b>_x|y|z` (rad/s, the body-frame rate over the interval ending at step
//! `k`) and `z_<b>_px|py|pz|qw|qx|qy|qz` for `<b>` in `parcel`, `lhand`, `rhand`. The row with
//! `k = 0` (the first) holds the initial pose: the filter starts there with zero velocity and
//! P0 and does no update. Each later row is `predict(dt)` (1/30 s, or the difference of `t`)
//! with that row's omega, then `update` with its z.
//!
//! Output: `k`, then `xpost_<b>_<c>` for every body and `<c>` in
//! `px,py,pz,vx,vy,vz,qw,qx,qy,qz` (quaternion model: then `wx,wy,wz`), then `Ppost_<b>_<c>`
//! (the diagonal of P) in the same order; one row per step `k >= 1`, 17 significant digits.

use std::io::{BufRead, Write};

use crate::error::{Error, Result};
use crate::tracker::{BODIES, BODY_NAMES, BodyPose, PAPER_DT_S, Tracker, TrackerModel};

/// One input row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputRow {
    /// Step index.
    pub k: i64,
    /// Time, seconds, if the file has a `t` column.
    pub t_s: Option<f64>,
    /// Body-frame angular rates, rad/s.
    pub omega_radps: [[f64; 3]; BODIES],
    /// Measured poses.
    pub z: [BodyPose; BODIES],
}

/// One output row: the posterior after step `k`.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputRow {
    /// Step index.
    pub k: i64,
    /// Posterior state values, in the order of [`output_header`] (after `k`).
    pub x: Vec<f64>,
    /// Posterior variances, same order.
    pub p: Vec<f64>,
}

const POSE_COMPONENTS: [&str; 7] = ["px", "py", "pz", "qw", "qx", "qy", "qz"];
const STATE_COMPONENTS: [&str; 10] = ["px", "py", "pz", "vx", "vy", "vz", "qw", "qx", "qy", "qz"];
const RATE_COMPONENTS: [&str; 3] = ["wx", "wy", "wz"];

fn csv_error(path: &str, row: usize, column: &str, reason: impl Into<String>) -> Error {
    Error::Csv {
        path: path.to_owned(),
        row,
        column: column.to_owned(),
        reason: reason.into(),
    }
}

fn read_error(path: &str, row: usize, e: std::io::Error) -> Error {
    Error::Read {
        path: path.to_owned(),
        row,
        source: e.into(),
    }
}

/// Reads an input file; `path` is only used in errors.
pub fn read_input(reader: impl BufRead, path: &str) -> Result<Vec<InputRow>> {
    let mut lines = reader.lines();
    let header = match lines.next() {
        Some(Ok(h)) => h,
        Some(Err(e)) => return Err(read_error(path, 1, e)),
        None => return Err(csv_error(path, 0, "", "the file is empty")),
    };
    // A byte-order mark and quoted names are tolerated (spreadsheet exports).
    let names: Vec<&str> = header
        .trim_start_matches('\u{feff}')
        .split(',')
        .map(|n| n.trim().trim_matches('"'))
        .collect();
    for (i, name) in names.iter().enumerate() {
        if !name.is_empty() && names.iter().take(i).any(|n| n == name) {
            return Err(csv_error(path, 1, name, "the column appears twice"));
        }
    }
    let find = |name: &str| {
        names
            .iter()
            .position(|n| *n == name)
            .ok_or_else(|| csv_error(path, 1, name, "missing column"))
    };
    let k_col = find("k")?;
    let t_col = names.iter().position(|n| *n == "t");
    // Per body: the 3 omega columns, then the 7 pose columns.
    let mut columns: Vec<(usize, String)> = Vec::with_capacity(BODIES * 10);
    for name in BODY_NAMES {
        for axis in ["x", "y", "z"] {
            let col = format!("omega_{name}_{axis}");
            columns.push((find(&col)?, col));
        }
        for comp in POSE_COMPONENTS {
            let col = format!("z_{name}_{comp}");
            columns.push((find(&col)?, col));
        }
    }
    let mut rows: Vec<InputRow> = Vec::new();
    for (i, line) in lines.enumerate() {
        let row_number = i + 2;
        let line = line.map_err(|e| read_error(path, row_number, e))?;
        if line.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let number = |col: usize, name: &str| -> Result<f64> {
            let cell = cells
                .get(col)
                .ok_or_else(|| csv_error(path, row_number, name, "missing cell"))?;
            let v: f64 = cell.parse().map_err(|_| {
                csv_error(path, row_number, name, format!("not a number: {cell:?}"))
            })?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(csv_error(
                    path,
                    row_number,
                    name,
                    format!("not finite: {cell:?}"),
                ))
            }
        };
        let k_value = number(k_col, "k")?;
        if k_value.fract() != 0.0 || k_value.abs() > 9.007_199_254_740_992e15 {
            return Err(csv_error(
                path,
                row_number,
                "k",
                format!("not an integer of at most 2^53: {k_value}"),
            ));
        }
        let k = k_value as i64;
        let t_s = t_col.map(|c| number(c, "t")).transpose()?;
        if let Some(prev) = rows.last() {
            if k <= prev.k {
                return Err(csv_error(
                    path,
                    row_number,
                    "k",
                    format!("k = {k} does not increase (previous {})", prev.k),
                ));
            }
            if let (Some(t), Some(pt)) = (t_s, prev.t_s)
                && t <= pt
            {
                return Err(csv_error(
                    path,
                    row_number,
                    "t",
                    format!("t = {t} does not increase (previous {pt})"),
                ));
            }
        } else if k != 0 {
            return Err(csv_error(
                path,
                row_number,
                "k",
                format!("the first row must have k = 0, got {k}"),
            ));
        }
        let values: Vec<f64> = columns
            .iter()
            .map(|(col, name)| number(*col, name))
            .collect::<Result<_>>()?;
        let mut omega = [[0.0; 3]; BODIES];
        let mut z = [BodyPose {
            position_m: [0.0; 3],
            orientation: [1.0, 0.0, 0.0, 0.0],
        }; BODIES];
        for ((w, pose), v) in omega
            .iter_mut()
            .zip(z.iter_mut())
            .zip(values.chunks_exact(10))
        {
            if let [wx, wy, wz, px, py, pz, qw, qx, qy, qz] = *v {
                *w = [wx, wy, wz];
                *pose = BodyPose {
                    position_m: [px, py, pz],
                    orientation: [qw, qx, qy, qz],
                };
            }
        }
        rows.push(InputRow {
            k,
            t_s,
            omega_radps: omega,
            z,
        });
    }
    if rows.is_empty() {
        return Err(csv_error(path, 0, "", "no data rows"));
    }
    Ok(rows)
}

/// The output header for a model.
#[must_use]
pub fn output_header(model: TrackerModel) -> Vec<String> {
    let comps: Vec<&str> = if model == TrackerModel::Quaternion {
        STATE_COMPONENTS
            .iter()
            .chain(&RATE_COMPONENTS)
            .copied()
            .collect()
    } else {
        STATE_COMPONENTS.to_vec()
    };
    let mut header = vec!["k".to_owned()];
    for prefix in ["xpost", "Ppost"] {
        for b in BODY_NAMES {
            header.extend(comps.iter().map(|c| format!("{prefix}_{b}_{c}")));
        }
    }
    header
}

/// Runs the tracker over the rows.
pub fn run(model: TrackerModel, rows: &[InputRow]) -> Result<Vec<OutputRow>> {
    let first = rows.first().ok_or(Error::LengthMismatch {
        what: "rows",
        got: 0,
        expected: 1,
    })?;
    let mut tracker = Tracker::new(model, &first.z)?;
    let mut out = Vec::with_capacity(rows.len().saturating_sub(1));
    for pair in rows.windows(2) {
        let [prev, row] = pair else { continue };
        let dt_s = match (prev.t_s, row.t_s) {
            (Some(a), Some(b)) => b - a,
            _ => PAPER_DT_S,
        };
        tracker
            .step(dt_s, &row.omega_radps, &row.z)
            .map_err(|e| Error::AtStep {
                k: row.k,
                source: Box::new(e),
            })?;
        let mut x = Vec::new();
        let mut p = Vec::new();
        for (body, (var, rate_var)) in tracker.bodies().iter().zip(tracker.variances()) {
            x.extend(
                body.position_m
                    .iter()
                    .chain(&body.velocity_mps)
                    .chain(&body.orientation),
            );
            x.extend(body.angular_velocity_radps.iter().flatten());
            p.extend(var.iter());
            p.extend(rate_var.iter().flatten());
        }
        out.push(OutputRow { k: row.k, x, p });
    }
    Ok(out)
}

/// Writes the output CSV.
pub fn write_output(
    mut writer: impl Write,
    model: TrackerModel,
    rows: &[OutputRow],
) -> std::io::Result<()> {
    writeln!(writer, "{}", output_header(model).join(","))?;
    for row in rows {
        write!(writer, "{}", row.k)?;
        for v in row.x.iter().chain(&row.p) {
            write!(writer, ",{}", format_g17(*v))?;
        }
        writeln!(writer)?;
    }
    Ok(())
}

/// A number with 17 significant digits in the shortest form of C's `%.17g`: fixed notation
/// for decimal exponents -4 to 16, scientific otherwise, trailing zeros removed.
#[must_use]
pub fn format_g17(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    // The exponent after rounding to 17 digits, as %g decides with it.
    let sci = format!("{v:.16e}");
    let Some((mantissa, exp)) = sci.split_once('e') else {
        return sci;
    };
    let exponent: i32 = exp.parse().unwrap_or(0);
    let trim = |s: &str| -> String {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_owned()
        } else {
            s.to_owned()
        }
    };
    if (-4..17).contains(&exponent) {
        let decimals = usize::try_from(16 - exponent).unwrap_or(0);
        trim(&format!("{v:.decimals$}"))
    } else {
        format!(
            "{}e{}{:02}",
            trim(mantissa),
            if exponent < 0 { '-' } else { '+' },
            exponent.abs()
        )
    }
}
