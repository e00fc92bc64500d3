//! A labelled sheet of renders, as the thesis' Fig 8.31 sets its four looks
//! side by side: a grid of cells (rows × columns, e.g. frames × caches),
//! each the sRGB beauty of one rendered frame with a label in its top-left
//! corner ([`super::font`]), on a dark grey background with gaps between
//! cells. Written as an 8-bit PNG, atomically.
//!
//! Cells are as large as the largest image; a smaller image sits in the
//! middle of its cell, and a cell without an image (a frame a cache lacks)
//! is drawn near black with its label only. Labels are drawn at scale
//! `max(1, cell width / 320)` so they read at the sheet's size.
//!
//! ```
//! use firehair::render::sheet::{labelled_sheet, Raster, SheetCell, GAP};
//! use firehair::render::Image;
//! let frame = Raster::from_image(&Image::new(40, 20));
//! let cell = |label: &str| SheetCell { image: Some(frame.clone()), label: label.into() };
//! let sheet = labelled_sheet(&[vec![cell("a"), cell("b")], vec![cell("c"), cell("d")]]).unwrap();
//! assert_eq!((sheet.width, sheet.height), (2 * 40 + 3 * GAP, 2 * 20 + 3 * GAP));
//! ```

use super::font::{draw_label, PADDING};
pub use super::raster::Raster;
use super::RenderError;

/// Gap between cells and around the sheet, pixels.
pub const GAP: u32 = 4;
/// Colour of the gaps (sRGB).
pub const BACKGROUND: [u8; 3] = [40, 40, 40];
/// Colour of a cell without an image (sRGB).
pub const MISSING: [u8; 3] = [12, 12, 12];
/// Cell width per step of label scale: labels are drawn at `max(1, width / this)`.
pub const LABEL_SCALE_WIDTH: u32 = 320;

/// One cell of a sheet: a rendered frame's beauty (none when the frame is
/// missing) and its label (lines split at `\n`).
#[derive(Debug, Clone, PartialEq)]
pub struct SheetCell {
    /// The frame ([`Raster::from_image`]), or `None` for a gap in the sheet.
    pub image: Option<Raster>,
    /// The label text.
    pub label: String,
}

/// Lays `rows` of cells out as a labelled grid. Every row must have the
/// same number of cells and at least one cell must have an image.
pub fn labelled_sheet(rows: &[Vec<SheetCell>]) -> Result<Raster, RenderError> {
    let cols = rows.first().map_or(0, Vec::len);
    if cols == 0 || rows.iter().any(|r| r.len() != cols) {
        return Err(RenderError::Image(
            "a sheet needs rows of the same, non-zero number of cells".into(),
        ));
    }
    let images = || rows.iter().flatten().filter_map(|c| c.image.as_ref());
    let (cw, ch) = images().fold((0, 0), |(w, h), i| (w.max(i.width), h.max(i.height)));
    if cw == 0 || ch == 0 {
        return Err(RenderError::Image(
            "a sheet needs at least one image".into(),
        ));
    }
    let (n_cols, n_rows) = (cols as u32, rows.len() as u32);
    let mut sheet = Raster::new(
        n_cols * (cw + GAP) + GAP,
        n_rows * (ch + GAP) + GAP,
        BACKGROUND,
    );
    let scale = (cw / LABEL_SCALE_WIDTH).max(1);
    for (r, row) in rows.iter().enumerate() {
        for (c, cell) in row.iter().enumerate() {
            let (x, y) = (GAP + c as u32 * (cw + GAP), GAP + r as u32 * (ch + GAP));
            sheet.fill_rect(x, y, cw, ch, MISSING);
            if let Some(img) = &cell.image {
                sheet.blit(img, x + (cw - img.width) / 2, y + (ch - img.height) / 2);
            }
            draw_label(
                &mut sheet,
                x + PADDING * scale,
                y + PADDING * scale,
                &cell.label,
                scale,
            );
        }
    }
    Ok(sheet)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::font::TEXT_COLOR;
    use crate::render::Image;
    use glam::Vec3;

    #[test]
    fn cells_sit_on_the_grid_with_their_labels() {
        let mut bright = Image::new(16, 12);
        bright.emission.fill(Vec3::ONE);
        let small = Image::new(4, 2);
        let cell = |image: Option<&Image>, label: &str| SheetCell {
            image: image.map(Raster::from_image),
            label: label.into(),
        };
        let rows = vec![
            vec![cell(Some(&bright), ""), cell(Some(&small), "")],
            vec![cell(None, "|"), cell(Some(&bright), "")],
        ];
        let s = labelled_sheet(&rows).unwrap();
        assert_eq!((s.width, s.height), (4 + 2 * (16 + 4), 4 + 2 * (12 + 4)));
        assert_eq!(s.pixel(0, 0), BACKGROUND);
        assert_eq!(s.pixel(4, 4), [255; 3]); // cell (0, 0): white image
        assert_eq!(s.pixel(19, 15), [255; 3]);
        assert_eq!(s.pixel(20, 4), BACKGROUND); // the gap
                                                // Cell (0, 1) at x = 24: the 4×2 black image in the middle of its 16×12 cell.
        assert_eq!(s.pixel(24, 4), MISSING);
        assert_eq!(s.pixel(24 + 6, 4 + 5), [0; 3]);
        // Cell (1, 0) at y = 20 has no image: its "|" label (column 2 of the
        // glyph) starts at the cell's corner + 2 px margin + 2 px padding.
        let (x, y) = (4, 20);
        assert_eq!(s.pixel(x + 4 + 2, y + 4), TEXT_COLOR);
        assert_eq!(s.pixel(x + 4 + 1, y + 4), [3, 3, 3]); // the backing box over MISSING
        assert_eq!(s.pixel(x, y), MISSING);
        assert!(labelled_sheet(&[vec![cell(None, "x")]]).is_err());
        // Blits off the raster are clipped.
        let mut r = Raster::new(4, 4, [0; 3]);
        r.blit(&Raster::new(3, 3, [9; 3]), 2, 3);
        r.blit(&Raster::new(3, 3, [9; 3]), 4, 0);
        assert_eq!(
            (r.pixel(3, 3), r.pixel(1, 3), r.pixel(3, 2)),
            ([9; 3], [0; 3], [0; 3])
        );
        assert!(labelled_sheet(&[vec![], vec![]]).is_err());
    }

    #[test]
    fn writes_a_png() {
        let dir = std::env::temp_dir().join(format!("fh-sheet-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let r = Raster::new(3, 2, [1, 2, 3]);
        r.write_png(&dir.join("s.png")).unwrap();
        let bytes = std::fs::read(dir.join("s.png")).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        assert!(r.write_png(&dir.join("missing/s.png")).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
