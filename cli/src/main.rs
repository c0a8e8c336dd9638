//! The `dronecoil` binary: the command line over the `dronecoil` library ([`cli`]), exit code 1 on
//! error, 130 when stopped by SIGINT or SIGTERM.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    match cli::run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            // A run or sweep stopped by SIGINT/SIGTERM exits as a shell expects (128 + 2).
            if cli::interrupted() {
                ExitCode::from(130)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}
