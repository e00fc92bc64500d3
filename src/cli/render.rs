//! `firehair render`: preview images of a cache folder or one `.vdb` file.

use std::path::{Path, PathBuf};

use firehair::progress::{Progress, ProgressMode};
use firehair::render::{cache, contact_sheet, RenderParameters};

/// The frame number of `<name>.<frame>.vdb`, if the name has one.
pub fn frame_of(path: &Path) -> Option<u32> {
    let stem = path.file_stem()?.to_str()?;
    stem.rsplit('.').next()?.parse().ok()
}

/// The `.vdb` files to render, sorted by frame, filtered by an inclusive range.
pub fn cache_files(input: &Path, frames: Option<(u32, u32)>) -> Result<Vec<PathBuf>, String> {
    if input.is_file() {
        return Ok(vec![input.to_path_buf()]);
    }
    let entries = std::fs::read_dir(input)
        .map_err(|e| format!("{}: cannot read the cache folder: {e}", input.display()))?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "vdb"))
        .filter(|p| match (frames, frame_of(p)) {
            (Some((a, b)), Some(f)) => (a..=b).contains(&f),
            (Some(_), None) => false,
            (None, _) => true,
        })
        .collect();
    files.sort_by_key(|p| (frame_of(p), p.clone()));
    if files.is_empty() {
        return Err(format!("{}: no .vdb files to render", input.display()));
    }
    Ok(files)
}

/// Renders every file to `out/<stem>.exr|png` and, for several frames, a contact sheet.
pub fn render_files(
    files: &[PathBuf],
    params: &RenderParameters,
    out: &Path,
    mode: ProgressMode,
) -> Result<(), String> {
    std::fs::create_dir_all(out)
        .map_err(|e| format!("{}: cannot create the output folder: {e}", out.display()))?;
    let mut progress = Progress::new(mode, files.len() as u64);
    let mut thumbs = Vec::new();
    for f in files {
        let img = cache::render_vdb(f, params).map_err(|e| e.to_string())?;
        let stem = f
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "frame".into());
        let [exr, _png] = cache::write_images(&img, out, &stem).map_err(|e| e.to_string())?;
        progress.frame_done(
            frame_of(f).unwrap_or(0),
            &format!("wrote {}", exr.display()),
        );
        if files.len() > 1 {
            // Thumbnails about 320 px wide keep the sheet readable at a glance.
            thumbs.push(img.downscale((params.width / 320).max(1)));
        }
    }
    if thumbs.len() > 1 {
        let cols = (thumbs.len() as f64).sqrt().ceil() as u32;
        let sheet = contact_sheet(&thumbs, cols).map_err(|e| e.to_string())?;
        let path = out.join("contact_sheet.png");
        sheet.write_png(&path).map_err(|e| e.to_string())?;
        progress.log(&format!("contact sheet: {}", path.display()));
    }
    progress.finish(&format!(
        "rendered {} frame(s) into {}",
        files.len(),
        out.display()
    ));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_numbers_come_from_the_name() {
        assert_eq!(frame_of(Path::new("out/firehair.0024.vdb")), Some(24));
        assert_eq!(frame_of(Path::new("out/shot.vdb")), None);
    }
}
