//! The `firehair` command line. Every user error is one clear line on
//! stderr and a non-zero exit code; nothing panics on user input. Each
//! command lives in its own file of `src/cli/`; every one returns a
//! [`cli::CliError`], whose kind is the exit code ([`cli::error::Kind::exit_code`]).

mod cli;

use std::process::ExitCode;

use clap::Parser;

use cli::{out, Cli, CliError, Command};

fn main() -> ExitCode {
    cli::allocator::fix_mmap_threshold();
    cli::stage_probe::install();
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            for line in e.lines() {
                out::err_line!("{line}");
            }
            ExitCode::from(e.exit_code())
        }
    }
}

/// Runs the command the arguments name.
fn run(cli: Cli) -> Result<(), CliError> {
    let quiet = cli.quiet;
    match cli.command {
        Command::Scene { markdown, from } => cli::inspect::scene(markdown, from.as_deref()),
        Command::Simulate(args) => cli::simulate::run(args, quiet),
        Command::Merge { parts, out } => cli::merge::run(&parts, &out, quiet),
        Command::Usd { dir, name } => cli::usd::run(&dir, name.as_deref(), quiet),
        Command::Wedge(c) => cli::wedge::run(&c.wedge, c.resume, quiet),
        Command::Farm { action } => cli::farm::run(action, quiet),
        Command::ProbeStage(args) => cli::stage_probe::run(args),
        Command::Inspect(args) => cli::inspect::run(&args),
        Command::Render(args) => cli::render::run(&args, &cli::score::sheet_label, quiet),
        Command::Score(args) => cli::score::run(args),
    }
}
