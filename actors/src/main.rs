//! The `skyrelay` command line (see `skyrelay --help`).

use std::process::ExitCode;

fn main() -> ExitCode {
    match skyrelay_actors::cli::run() {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(skyrelay_actors::commands::EXIT_ERROR)
        }
    }
}
