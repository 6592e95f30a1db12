//! The `glint` command: arguments to library calls, errors to stderr, exit codes. Nothing else.

// Input must never panic the renderer: no unwrap/expect outside tests.
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]

mod cli;

use clap::Parser;
use cli::args::{Cli, Command};
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // clap's own message, but a value it quotes back is cut and escaped as glint's are.
        Err(e) => {
            let text = e.render().to_string();
            let shown = match e.use_stderr() {
                true => glint::names::shortened(&text),
                false => text,
            };
            match e.use_stderr() {
                true => eprint!("{shown}"),
                false => print!("{shown}"),
            }
            return ExitCode::from(e.exit_code() as u8);
        }
    };
    let result = match cli.command {
        Command::Render(args) => cli::render::run(*args),
        Command::Check(args) => cli::check::run(*args),
        Command::Merge(args) => cli::merge::run(args),
        Command::Explain(args) => cli::explain::run(*args),
        Command::Serve(args) => cli::serve::run(*args),
        Command::Bench(args) => cli::bench::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("{}", cli::message(&msg));
            ExitCode::FAILURE
        }
    }
}
