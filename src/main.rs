//! The `firehair` command line. Every user error is one clear line on
//! stderr and a non-zero exit code; nothing panics on user input.

mod cli;

use std::process::ExitCode;

use clap::Parser;
use firehair::scene::reference;

use cli::frames::{parse_frame_list, parse_frames};
use cli::{load_scene, out, progress_mode, thread_pool, Cli, Command, Failure};

fn main() -> ExitCode {
    cli::allocator::fix_mmap_threshold();
    cli::stage_probe::install();
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) if f.code >= 128 => {
            // Stopped by a signal: one plain line saying how to go on.
            out::err_line!("{}", f.message);
            ExitCode::from(f.code)
        }
        Err(f) => {
            for line in f.message.lines() {
                out::err_line!("error: {line}");
            }
            ExitCode::from(f.code)
        }
    }
}

fn run(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Command::Scene { markdown, from } => {
            let text = if markdown {
                reference::markdown()
            } else {
                let scene = load_scene(from.as_deref(), &[])?;
                reference::commented_scene(&scene)
            };
            cli::inspect::print(&text).map_err(Failure::run)
        }
        Command::Simulate(args) => cli::simulate::run(args, cli.quiet),
        Command::Merge { parts, out } => cli::merge::run(&parts, &out, cli.quiet),
        Command::Usd { dir, name } => {
            let scene = cli::usd::cache_scene(&dir, name.as_deref()).map_err(Failure::input)?;
            let report = firehair::usd::write_stage(&dir, &scene).map_err(|e| match e {
                firehair::usd::UsdError::Input(m) => Failure::input(m),
                e => Failure::run(e),
            })?;
            if !cli.quiet {
                out::err_line!("{}", cli::usd::summary(&report));
            }
            Ok(())
        }
        Command::Wedge(c) => cli::wedge::run(&c.wedge, c.resume, cli.quiet)
            .map_err(|(message, code)| Failure { message, code }),
        Command::Farm { action } => {
            cli::farm::run(action, cli.quiet).map_err(|(message, code)| Failure { message, code })
        }
        Command::ProbeStage {
            file,
            prim,
            subset,
            offset,
            groom_curves,
            hair_curves,
            camera,
            fps,
            first,
            last,
        } => {
            let shot = firehair::body::ShotParameters {
                usd_file: file,
                body_prim: prim,
                scalp_subset: subset,
                frame_offset: offset,
                groom_curves,
                hair_curves,
                camera_prim: camera,
                ..Default::default()
            };
            cli::stage_probe::run(&shot, fps, first, last).map_err(Failure::input)
        }
        Command::Inspect { files, json } => {
            let mut reports = Vec::new();
            for f in &files {
                reports.push(firehair::io::vdb::inspect(f).map_err(Failure::input)?);
            }
            let text = if json {
                let text = serde_json::to_string_pretty(&reports)
                    .map_err(|e| Failure::run(format!("cannot format JSON: {e}")))?;
                text + "\n"
            } else {
                reports.iter().map(cli::inspect::text).collect()
            };
            cli::inspect::print(&text).map_err(Failure::run)
        }
        Command::Render {
            inputs,
            scene,
            frames,
            out,
            sheet,
            set,
            threads,
        } => {
            let ranges = frames
                .as_deref()
                .map(parse_frame_list)
                .transpose()
                .map_err(Failure::input)?;
            thread_pool(threads)?;
            let job = cli::render::RenderJob {
                inputs: &inputs,
                frames: ranges.as_deref(),
                scene: scene.as_deref(),
                overrides: &set,
                out: &out,
                sheet: sheet.as_deref(),
                label: &cli::score::sheet_label,
                mode: progress_mode(cli.quiet),
            };
            cli::render::render(&job).map_err(|f| match f {
                cli::render::RenderFailure::Input(m) => Failure::input(m),
                cli::render::RenderFailure::Run(m) => Failure::run(m),
            })
        }
        Command::Score {
            inputs,
            json,
            frames,
            scene,
            set,
        } => {
            let range = frames
                .as_deref()
                .map(parse_frames)
                .transpose()
                .map_err(Failure::input)?;
            let explicit = scene
                .as_deref()
                .map(|p| load_scene(Some(p), &set))
                .transpose()?;
            let files = cli::score::cache_files(&inputs, range).map_err(Failure::input)?;
            let report =
                cli::score::score_files(&files, explicit.as_ref(), &set).map_err(Failure::input)?;
            let text = if json {
                let text = serde_json::to_string_pretty(&report)
                    .map_err(|e| Failure::run(format!("cannot format JSON: {e}")))?;
                text + "\n"
            } else {
                cli::score::text(&report)
            };
            cli::inspect::print(&text).map_err(Failure::run)
        }
    }
}
