//! The `skyrelay` command line (see `skyrelay --help`).

use std::process::ExitCode;

fn main() -> ExitCode {
    match skyrelay_actors::cli::run() {
        Ok(code) => code,
        // The reader of stdout went away (`skyrelay plan … | head`): nothing left to say.
        Err(e) if skyrelay_actors::commands::is_broken_pipe(&e) => {
            ExitCode::from(skyrelay_actors::commands::EXIT_OK)
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(skyrelay_actors::commands::EXIT_ERROR)
        }
    }
}
