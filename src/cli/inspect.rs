//! `firehair inspect`: a human-readable (or JSON) description of `.vdb` files;
//! `firehair scene`: the commented default scene or the parameter reference;
//! and [`print`], which writes a command's output to stdout without
//! panicking when the reader goes away (`firehair inspect … | head -1`).

use std::fmt::Write;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use clap::Args;
use firehair::scene::reference;

use super::{load_scene, CliError};

/// Writes `text` to stdout. A reader that stopped reading (a broken pipe)
/// ends the output quietly: `Ok`, the rest is not wanted. Any other write
/// error is a run failure.
pub fn print(text: &str) -> Result<(), CliError> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(CliError::run(format!(
            "cannot write to standard output: {e}"
        ))),
        _ => Ok(()),
    }
}

/// A command's report as pretty JSON with a final newline.
pub fn json(report: &impl serde::Serialize) -> Result<String, CliError> {
    let text = serde_json::to_string_pretty(report)
        .map_err(|e| CliError::run(format!("cannot format JSON: {e}")))?;
    Ok(text + "\n")
}

/// The arguments of `firehair inspect`.
#[derive(Debug, Clone, Args)]
pub struct InspectArgs {
    /// Files to describe.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Print JSON for machines instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `firehair inspect`: every file described, as text or JSON.
pub fn run(args: &InspectArgs) -> Result<(), CliError> {
    let mut reports = Vec::new();
    for f in &args.files {
        reports.push(firehair::io::vdb::inspect(f).map_err(CliError::input)?);
    }
    let text = match args.json {
        true => json(&reports)?,
        false => reports.iter().map(self::text).collect(),
    };
    print(&text)
}

/// Runs `firehair scene`: the parameter reference as Markdown, or the
/// commented scene (the default one, or `from`'s effective values).
pub fn scene(markdown: bool, from: Option<&Path>) -> Result<(), CliError> {
    let text = match markdown {
        true => reference::markdown(),
        false => reference::commented_scene(&load_scene(from, &[])?),
    };
    print(&text)
}

use firehair::io::vdb::{matrix_text, FileReport, MetaValue};

fn meta_text(v: &MetaValue) -> String {
    match v {
        MetaValue::Str(s) => format!("\"{s}\""),
        MetaValue::Float(f) => format!("{f}"),
        MetaValue::Int(i) => format!("{i}"),
        MetaValue::Other(o) => o.clone(),
    }
}

/// The text form of one file's report.
pub fn text(r: &FileReport) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{}: {} bytes, {} compression, {} grid(s)",
        r.path,
        r.file_bytes,
        r.compression.map_or("mixed", |c| c.as_str()),
        r.grids.len()
    );
    for (k, v) in &r.metadata {
        let _ = writeln!(out, "  file {k} = {}", meta_text(v));
    }
    for g in &r.grids {
        let _ = writeln!(
            out,
            "  grid {:?}: {:?} {:?}{}, {} active voxels in {} leaves, {} floats, {} compression",
            g.name,
            g.class,
            g.value_type,
            g.vector_type
                .map(|v| format!(" ({v:?})"))
                .unwrap_or_default(),
            g.active_voxels,
            g.leaf_count,
            if g.half_float { "half" } else { "full" },
            g.compression.as_str()
        );
        let _ = writeln!(
            out,
            "    voxel size {:?} m; values {}; world bbox {}",
            g.voxel_size,
            g.value_range
                .map(|[a, b]| format!("{a} to {b}"))
                .unwrap_or_else(|| "none".into()),
            g.world_bbox
                .map(|[a, b]| format!("{a:.4?} to {b:.4?} m"))
                .unwrap_or_else(|| "empty".into()),
        );
        if g.nan_voxels + g.infinite_voxels > 0 {
            let _ = writeln!(
                out,
                "    non-finite: {} NaN and {} infinite active voxel(s), not in the values above",
                g.nan_voxels, g.infinite_voxels
            );
        }
        if !g.axis_aligned {
            let _ = writeln!(
                out,
                "    transform: index to world {} (rotated, sheared or non-cubic: render refuses it)",
                matrix_text(&g.index_to_world)
            );
        }
        if let Some(b) = g.memory_bytes_per_active_voxel {
            let _ = writeln!(
                out,
                "    in memory: {b:.2} bytes per active voxel (sparse tiles + topology)"
            );
        }
        let ours: Vec<_> = g
            .metadata
            .iter()
            .filter(|(k, _)| {
                !k.starts_with("file_") && k.as_str() != "class" && k.as_str() != "name"
            })
            .map(|(k, v)| format!("{k} = {}", meta_text(v)))
            .collect();
        if !ours.is_empty() {
            let _ = writeln!(out, "    metadata: {}", ours.join(", "));
        }
    }
    out
}
