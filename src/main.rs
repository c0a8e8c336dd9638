//! The `dronecoil` binary: the library's command line (`dronecoil::cli`), exit code 1 on error.

use std::process::ExitCode;

fn main() -> ExitCode {
    match dronecoil::cli::run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
