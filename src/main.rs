//! The command line: parse flags, load the case, run, map errors to exit codes
//! (0 success, 1 the run failed or was interrupted, 2 bad input with nothing written).

use clap::Parser;
use sieveflow::run::{self, RunError, RunOptions};
use sieveflow::sim::Stop;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

#[derive(Parser, Debug)]
#[command(
    name = "sieveflow",
    version,
    about = "2D sieving filtration: free-surface flow, moving and trapping particles"
)]
struct Cli {
    /// The case file (TOML); see docs/case-format.md.
    case: PathBuf,
    /// MCAP recording [default: out/<case file stem>.mcap].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also write the summary JSON here.
    #[arg(long)]
    summary: Option<PathBuf>,
    /// Override a case key by its dotted path with a TOML value, e.g. --set trapping.stiffness=5e4
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// No progress bar and no report on stdout.
    #[arg(long)]
    quiet: bool,
    /// Also serve the run live to the Foxglove app over WebSocket, at ADDR [default:
    /// 127.0.0.1:8765]; write `--live=ADDR` for another address (needs the `live` feature).
    #[arg(
        long,
        value_name = "ADDR",
        num_args = 0..=1,
        require_equals = true,
        default_missing_value = sieveflow::record::DEFAULT_LIVE_ADDR
    )]
    live: Option<String>,
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let opts = RunOptions {
        progress: !cli.quiet && std::io::stderr().is_terminal(),
        case: cli.case,
        out: cli.out,
        summary: cli.summary,
        sets: cli.sets,
        quiet: cli.quiet,
        live: cli.live,
    };
    let case = match run::load(&opts) {
        Ok(c) => c,
        Err(e) => return report(e),
    };
    let interrupt = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupt.clone();
        // A second Ctrl-C while finishing the files is ignored; the run stops at the next step.
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed));
    }
    match run::execute(&opts, case, &interrupt) {
        Ok((summary, outputs)) => {
            if !opts.quiet {
                println!(
                    "{}: t = {:.4} s in {} steps, {:.2} s wall",
                    summary.case, summary.end_time, summary.steps, summary.wall_seconds
                );
                println!(
                    "recording: {} ({:.1} kB; recording took {:.3} s, {:.1} % of the run)",
                    outputs.mcap.display(),
                    outputs.mcap_bytes as f64 / 1e3,
                    outputs.record_seconds,
                    100.0 * outputs.record_seconds / outputs.run_seconds.max(1e-9)
                );
                if let Some(s) = &outputs.summary {
                    println!("summary:   {}", s.display());
                }
            }
            ExitCode::SUCCESS
        }
        Err(e) => report(e),
    }
}

fn report(e: RunError) -> ExitCode {
    match e {
        RunError::Input(msg) => {
            eprintln!("error: {msg}");
            ExitCode::from(2)
        }
        RunError::Output(msg) => {
            eprintln!("error: {msg}");
            ExitCode::from(1)
        }
        RunError::Stopped { stop, outputs } => {
            match stop {
                Stop::Failed(why) => eprintln!("run failed: {why}"),
                Stop::Interrupted => eprintln!("interrupted"),
            }
            eprintln!(
                "recording (valid up to the last good frame): {}",
                outputs.mcap.display()
            );
            if let Some(s) = outputs.summary {
                eprintln!("summary: {}", s.display());
            }
            ExitCode::from(1)
        }
    }
}
