//! `owas`: the OWAS table, and per-frame classification and session summaries of skeleton
//! sequence files.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use hrc_owas::session::{FrameRecord, SkeletonSession};
use hrc_owas::{PostureCode, StreamConfig};

/// OWAS ergonomic assessment of skeleton sequences.
#[derive(Parser)]
#[command(name = "owas", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print the 252-cell action-category table as CSV (back,arms,legs,load,ac).
    Table,
    /// Classify every frame of a skeleton session; one JSON object per line.
    Classify {
        /// Skeleton session file (JSON).
        file: PathBuf,
        /// Stream configuration (JSON, any subset of the fields of `StreamConfig`).
        #[arg(long)]
        config: Option<PathBuf>,
    },
    /// Print the session summary as JSON.
    Summary {
        /// Skeleton session file (JSON).
        file: PathBuf,
        /// Stream configuration (JSON, any subset of the fields of `StreamConfig`).
        #[arg(long)]
        config: Option<PathBuf>,
    },
}

type AppResult<T> = Result<T, Box<dyn std::error::Error>>;

fn open(path: &Path) -> AppResult<File> {
    File::open(path).map_err(|e| format!("cannot open {}: {e}", path.display()).into())
}

fn load(file: &Path, config_path: Option<&Path>) -> AppResult<(SkeletonSession, StreamConfig)> {
    let session = SkeletonSession::from_reader(open(file)?)
        .map_err(|e| format!("{}: {e}", file.display()))?;
    let config: StreamConfig = match config_path {
        Some(path) => serde_json::from_reader(open(path)?)
            .map_err(|e| format!("{}: invalid stream configuration: {e}", path.display()))?,
        None => StreamConfig::default(),
    };
    if let Some(path) = config_path {
        config
            .validate()
            .map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok((session, config))
}

fn run(cli: Cli) -> AppResult<()> {
    let stdout = io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    match cli.command {
        Command::Table => {
            writeln!(out, "back,arms,legs,load,ac")?;
            for code in PostureCode::all() {
                let (b, a, l, w) = (code.back, code.arms, code.legs, code.load);
                writeln!(out, "{b},{a},{l},{w},{}", code.action_category())?;
            }
        }
        Command::Classify { file, config } => {
            let (session, config) = load(&file, config.as_deref())?;
            let (frames, _) = session.assess(config)?;
            for (i, frame) in frames.iter().enumerate() {
                serde_json::to_writer(&mut out, &FrameRecord::new(i, frame))?;
                writeln!(out)?;
            }
        }
        Command::Summary { file, config } => {
            let (session, config) = load(&file, config.as_deref())?;
            let (_, summary) = session.assess(config)?;
            serde_json::to_writer_pretty(&mut out, &summary)?;
            writeln!(out)?;
        }
    }
    out.flush()?;
    Ok(())
}

/// Whether the error is a closed standard output (`owas table | head`): not a failure.
fn is_broken_pipe(e: &(dyn std::error::Error + 'static)) -> bool {
    e.downcast_ref::<io::Error>()
        .is_some_and(|e| e.kind() == io::ErrorKind::BrokenPipe)
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if is_broken_pipe(e.as_ref()) => ExitCode::SUCCESS,
        Err(e) => {
            #[allow(clippy::print_stderr)] // the program's error report
            {
                eprintln!("owas: error: {e}");
            }
            ExitCode::FAILURE
        }
    }
}
