//! The `skyrelay` command line (see `skyrelay --help`).

use std::process::ExitCode;

use clap::Parser as _;

fn main() -> ExitCode {
    skyrelay_actors::supervisor::quiet_injected_panics();
    let cli = skyrelay_actors::cli::Cli::parse();
    match skyrelay_actors::commands::dispatch(&cli) {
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
