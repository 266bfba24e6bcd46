//! `ukf-replay`: runs recorded parcel and hand measurements through the tracker and writes
//! the posterior state and variances of every step as CSV.

use std::fs::File;
use std::io::{BufReader, BufWriter, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, ValueEnum};
use hrc_ukf::replay;
use hrc_ukf::tracker::TrackerModel;

/// Replay measurements through the parcel and hands tracker.
#[derive(Parser)]
#[command(name = "ukf-replay", version, about)]
struct Cli {
    /// The tracker model.
    #[arg(long, value_enum)]
    model: Model,
    /// Input CSV: columns `k`, `omega_B_x|y|z`, `z_B_px|py|pz|qw|qx|qy|qz` (B: parcel, lhand, rhand), optional `t`.
    #[arg(long)]
    input: PathBuf,
    /// Output CSV.
    #[arg(long)]
    output: PathBuf,
}

#[derive(Clone, Copy, ValueEnum)]
enum Model {
    /// The paper's 30-state filter, as filterpy runs it.
    Paper,
    /// The paper's filter with the predicted quaternions normalised.
    PaperNormalised,
    /// The corrected filter on the quaternion manifold.
    Quaternion,
}

fn run(cli: &Cli) -> Result<(), Box<dyn std::error::Error>> {
    let model = match cli.model {
        Model::Paper => TrackerModel::Paper,
        Model::PaperNormalised => TrackerModel::PaperNormalised,
        Model::Quaternion => TrackerModel::Quaternion,
    };
    let path = cli.input.display().to_string();
    let file = File::open(&cli.input).map_err(|e| format!("cannot open {path}: {e}"))?;
    let rows = replay::read_input(BufReader::new(file), &path)?;
    let out = replay::run(model, &rows)?;
    let file = File::create(&cli.output)
        .map_err(|e| format!("cannot create {}: {e}", cli.output.display()))?;
    let mut writer = BufWriter::new(file);
    replay::write_output(&mut writer, model, &out)?;
    writer.flush()?;
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            #[allow(clippy::print_stderr)] // the program's error report
            {
                let mut report = e.to_string();
                let mut source = e.source();
                while let Some(s) = source {
                    report = format!("{report}: {s}");
                    source = s.source();
                }
                eprintln!("ukf-replay: error: {report}");
            }
            ExitCode::FAILURE
        }
    }
}
