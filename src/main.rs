//! `shellflutter`: the binary. Exit codes (SPEC §3): 0 success (even if some
//! jobs recorded an error), 2 bad study file or arguments (a changed plan
//! on an existing output included), 1 otherwise; a run stopped by SIGINT or
//! SIGTERM exits with 130 or 143 after writing out what it did.

mod cli;

use std::process::ExitCode;

use clap::Parser;
use shellflutter::study::StudyError;

fn main() -> ExitCode {
    // clap itself exits with 2 on bad arguments.
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(code) => code,
        Err(e) => {
            // The chain, each cause once (a message may already quote its source).
            let mut msg = e.to_string();
            for cause in e.chain().skip(1) {
                let c = cause.to_string();
                if !msg.contains(&c) {
                    msg = format!("{msg}: {c}");
                }
            }
            // A closed stderr must not turn the exit code into a panic's.
            let _ =
                std::io::Write::write_fmt(&mut std::io::stderr(), format_args!("error: {msg}\n"));
            let bad_input = e.chain().any(|c| {
                c.downcast_ref::<StudyError>()
                    .is_some_and(StudyError::is_bad_input)
            });
            ExitCode::from(if bad_input { 2 } else { 1 })
        }
    }
}
