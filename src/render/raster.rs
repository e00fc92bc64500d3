//! An 8-bit sRGB raster: what the contact sheet ([`super::sheet`]) is drawn
//! on and the labels ([`super::font`]) are drawn into, written as a PNG
//! atomically.
//!
//! ```
//! use firehair::render::raster::Raster;
//! let mut r = Raster::new(4, 4, [0; 3]);
//! r.blit(&Raster::new(2, 2, [9; 3]), 3, 3); // clipped at the edge
//! assert_eq!((r.pixel(3, 3), r.pixel(2, 3)), ([9; 3], [0; 3]));
//! ```

use std::path::Path;

use super::image::write_png_rgb;
use super::{Image, RenderError};
use crate::files::atomic::write_atomic;

/// An 8-bit sRGB image, row-major from the top-left pixel.
#[derive(Debug, Clone, PartialEq)]
pub struct Raster {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// RGB bytes, three a pixel.
    pub rgb: Vec<u8>,
}

impl Raster {
    /// A raster filled with one colour.
    pub fn new(width: u32, height: u32, fill: [u8; 3]) -> Self {
        Self {
            width,
            height,
            rgb: fill.repeat(width as usize * height as usize),
        }
    }

    /// The beauty of a rendered frame over black.
    pub fn from_image(img: &Image) -> Self {
        Self {
            width: img.width,
            height: img.height,
            rgb: img.srgb8(),
        }
    }

    /// The colour at (`x`, `y`), black off the raster.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        if x >= self.width || y >= self.height {
            return [0; 3];
        }
        let i = 3 * (y as usize * self.width as usize + x as usize);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// Applies `f` to every pixel of the rectangle clipped to the raster.
    fn each_in_rect(&mut self, x: u32, y: u32, w: u32, h: u32, f: impl Fn(&mut [u8])) {
        let (x1, y1) = (
            x.saturating_add(w).min(self.width),
            y.saturating_add(h).min(self.height),
        );
        for py in y.min(y1)..y1 {
            for px in x.min(x1)..x1 {
                let i = 3 * (py as usize * self.width as usize + px as usize);
                f(&mut self.rgb[i..i + 3]);
            }
        }
    }

    /// Fills a rectangle (clipped to the raster).
    pub fn fill_rect(&mut self, x: u32, y: u32, w: u32, h: u32, rgb: [u8; 3]) {
        self.each_in_rect(x, y, w, h, |p| p.copy_from_slice(&rgb));
    }

    /// Scales the colours of a rectangle (clipped) by `keep` in 0..1.
    pub fn darken_rect(&mut self, x: u32, y: u32, w: u32, h: u32, keep: f32) {
        let k = keep.clamp(0.0, 1.0);
        self.each_in_rect(x, y, w, h, |p| {
            for c in p {
                *c = (*c as f32 * k + 0.5) as u8;
            }
        });
    }

    /// Copies `src` with its top-left at (`x`, `y`), clipped.
    pub fn blit(&mut self, src: &Raster, x: u32, y: u32) {
        if x >= self.width {
            return;
        }
        for sy in 0..src.height {
            let ty = y + sy;
            if ty >= self.height {
                break;
            }
            let n = src.width.min(self.width.saturating_sub(x)) as usize;
            let s = 3 * (sy as usize * src.width as usize);
            let t = 3 * (ty as usize * self.width as usize + x as usize);
            self.rgb[t..t + 3 * n].copy_from_slice(&src.rgb[s..s + 3 * n]);
        }
    }

    /// Writes the raster as an 8-bit RGB PNG, atomically.
    pub fn write_png(&self, path: &Path) -> Result<(), RenderError> {
        write_atomic(path, |tmp| {
            write_png_rgb(tmp, self.width, self.height, &self.rgb)
        })?;
        Ok(())
    }
}
