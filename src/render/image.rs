//! A rendered frame's layers and how they leave the program: a multi-layer
//! EXR that Nuke reads, an sRGB PNG of the beauty over black, and a contact
//! sheet of downscaled frames. Files are written atomically.
//!
//! The EXR's channels (one part, ZIP compressed):
//!
//! | channels | type | what |
//! |---|---|---|
//! | `R,G,B,A` | half | beauty |
//! | `emission.R/G/B` | half | light emitted by the flame |
//! | `smoke.R/G/B` | half | light scattered by the smoke |
//! | `character.R/G/B/A` | half | the character, when drawn |
//! | `strands.R/G/B/A` | half | the strands, when drawn |
//! | `Z` | float | camera-space z-depth, m (Nuke's `depth.Z`); `+∞` where nothing shows |
//! | `forward.u`, `forward.v` | half | forward motion, pixels per frame, `u` right, `v` up (Nuke's `forward`/`motion`) |
//!
//! Half-float channels are clamped to ±65504, the largest finite half
//! ([`HALF_MAX`]): a brighter pixel (a light or emission of 1e6, both in
//! range) is written as 65504, never as +Inf. Only `Z` is full float and
//! holds `+∞`, by design, where nothing shows.
//!
//! `Z` and `forward` are written for every render ([`super::aov`] gives the
//! conventions; zero motion for a still scene); downscaled images and
//! contact sheets have neither, as a box filter of depths means nothing.
//!
//! Layers are linear and premultiplied; beauty = emission + smoke (the fire
//! in front of the character) over the surfaces behind it:
//! `beauty = fire + (1 − alpha) · (strands + (1 − strands.a) · character)`,
//! alpha likewise, so the character's silhouette has beauty alpha 1.
//!
//! ```
//! use firehair::render::{contact_sheet, Image};
//! use glam::Vec3;
//! let mut a = Image::new(4, 2);
//! a.emission[0] = Vec3::ONE;
//! let sheet = contact_sheet(&[a.clone(), a.clone(), a], 2).unwrap();
//! assert_eq!((sheet.width, sheet.height), (4, 2)); // 2×2 cells of 2×1
//! assert_eq!(sheet.emission[0], Vec3::splat(0.25)); // mean of 2×2 pixels
//! ```

use std::path::Path;

use exr::prelude::{
    AnyChannel, AnyChannels, Encoding, FlatSamples, LayerAttributes, SmallVec, WritableImage,
};
use glam::{Vec2, Vec3, Vec4};

use super::RenderError;

/// The largest finite half float. Half channels are clamped to ±this.
pub const HALF_MAX: f32 = 65504.0;

/// A linear value as a half float, clamped to ±[`HALF_MAX`]: a value beyond
/// half's range (in-range settings such as `render.emission_intensity =
/// 1e6` reach it) becomes 65504, not +Inf, which compositing would spread
/// through every filter. NaN stays NaN (the renderer makes none).
pub fn to_half(v: f32) -> exr::prelude::f16 {
    exr::prelude::f16::from_f32(v.clamp(-HALF_MAX, HALF_MAX))
}
use crate::files::atomic::write_atomic;

/// One rendered frame, row-major from the top-left pixel.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Light emitted by the flame (linear RGB).
    pub emission: Vec<Vec3>,
    /// Light scattered by the smoke (linear RGB).
    pub smoke: Vec<Vec3>,
    /// Coverage of the volume, 1 − mean transmittance.
    pub alpha: Vec<f32>,
    /// Strand layer, premultiplied RGBA (empty when strands are not drawn).
    pub strands: Vec<Vec4>,
    /// Character layer: the shaded head, neck and torso, premultiplied RGBA
    /// (empty when the character is not drawn).
    pub character: Vec<Vec4>,
    /// Camera-space z-depth, m ([`super::aov`]; empty when not rendered).
    pub depth: Vec<f32>,
    /// Forward motion, pixels per frame, `x` right and `y` up
    /// ([`super::aov`]; empty when not rendered).
    pub motion: Vec<Vec2>,
}

impl Image {
    /// A black, transparent image.
    pub fn new(width: u32, height: u32) -> Self {
        let n = width as usize * height as usize;
        Self {
            width,
            height,
            emission: vec![Vec3::ZERO; n],
            smoke: vec![Vec3::ZERO; n],
            alpha: vec![0.0; n],
            strands: Vec::new(),
            character: Vec::new(),
            depth: Vec::new(),
            motion: Vec::new(),
        }
    }

    /// The optional RGBA layers by EXR name, drawn or not.
    fn rgba_layers(&self) -> [(&'static str, &Vec<Vec4>); 2] {
        [("character", &self.character), ("strands", &self.strands)]
    }

    fn rgba_layers_mut(&mut self) -> [&mut Vec<Vec4>; 2] {
        [&mut self.character, &mut self.strands]
    }

    /// Beauty RGBA of pixel `i` (premultiplied).
    pub fn beauty(&self, i: usize) -> Vec4 {
        let fire = (self.emission[i] + self.smoke[i]).extend(self.alpha[i]);
        let strands = self.strands.get(i).copied().unwrap_or(Vec4::ZERO);
        let character = self.character.get(i).copied().unwrap_or(Vec4::ZERO);
        fire + (strands + character * (1.0 - strands.w)) * (1.0 - self.alpha[i])
    }

    /// Writes the multi-layer EXR (ZIP compressed): half-float colour and
    /// motion (clamped to ±[`HALF_MAX`], see [`to_half`]), full-float depth.
    pub fn write_exr(&self, path: &Path) -> Result<(), RenderError> {
        let n = self.alpha.len();
        let beauty: Vec<Vec4> = (0..n).map(|i| self.beauty(i)).collect();
        let half =
            |f: &dyn Fn(usize) -> f32| FlatSamples::F16((0..n).map(|i| to_half(f(i))).collect());
        let mut list: SmallVec<[AnyChannel<FlatSamples>; 4]> = SmallVec::new();
        for (c, name) in ["R", "G", "B", "A"].iter().enumerate() {
            list.push(AnyChannel::new(*name, half(&|i| beauty[i][c])));
        }
        for (c, name) in ["R", "G", "B"].iter().enumerate() {
            list.push(AnyChannel::new(
                format!("emission.{name}").as_str(),
                half(&|i| self.emission[i][c]),
            ));
            list.push(AnyChannel::new(
                format!("smoke.{name}").as_str(),
                half(&|i| self.smoke[i][c]),
            ));
        }
        for (layer, data) in self.rgba_layers() {
            if data.len() == n {
                for (c, name) in ["R", "G", "B", "A"].iter().enumerate() {
                    list.push(AnyChannel::new(
                        format!("{layer}.{name}").as_str(),
                        half(&|i| data[i][c]),
                    ));
                }
            }
        }
        if self.depth.len() == n {
            let z = FlatSamples::F32(self.depth.clone());
            list.push(AnyChannel::new("Z", z));
        }
        if self.motion.len() == n {
            list.push(AnyChannel::new("forward.u", half(&|i| self.motion[i].x)));
            list.push(AnyChannel::new("forward.v", half(&|i| self.motion[i].y)));
        }
        let layer = exr::prelude::Layer::new(
            (self.width as usize, self.height as usize),
            LayerAttributes::default(),
            Encoding::SMALL_LOSSLESS,
            AnyChannels::sort(list),
        );
        let image = exr::prelude::Image::from_layer(layer);
        write_atomic(path, |tmp| image.write().to_file(tmp))?;
        Ok(())
    }

    /// The beauty over black as 8-bit sRGB bytes (RGB, row-major).
    pub fn srgb8(&self) -> Vec<u8> {
        (0..self.alpha.len())
            .flat_map(|i| {
                let b = self.beauty(i);
                [b.x, b.y, b.z].map(linear_to_srgb8)
            })
            .collect()
    }

    /// Writes the beauty over black as an 8-bit sRGB PNG.
    pub fn write_png(&self, path: &Path) -> Result<(), RenderError> {
        let data = self.srgb8();
        write_atomic(path, |tmp| {
            write_png_rgb(tmp, self.width, self.height, &data)
        })?;
        Ok(())
    }

    /// The image shrunk by an integer `factor` with a box filter (edges
    /// that do not fill a whole box are dropped).
    pub fn downscale(&self, factor: u32) -> Image {
        let f = factor.max(1);
        let (w, h) = ((self.width / f).max(1), (self.height / f).max(1));
        let mut out = Image::new(w, h);
        let drawn = self.rgba_layers().map(|(_, l)| l.len() == self.alpha.len());
        for (layer, &on) in out.rgba_layers_mut().into_iter().zip(&drawn) {
            if on {
                *layer = vec![Vec4::ZERO; (w * h) as usize];
            }
        }
        let src = self.rgba_layers().map(|(_, l)| l);
        for y in 0..h {
            for x in 0..w {
                let o = (y * w + x) as usize;
                let mut count = 0.0;
                let mut sums = [Vec4::ZERO; 2];
                for sy in (y * f)..((y + 1) * f).min(self.height) {
                    for sx in (x * f)..((x + 1) * f).min(self.width) {
                        let i = (sy * self.width + sx) as usize;
                        out.emission[o] += self.emission[i];
                        out.smoke[o] += self.smoke[i];
                        out.alpha[o] += self.alpha[i];
                        for (sum, l) in sums.iter_mut().zip(&src) {
                            *sum += l.get(i).copied().unwrap_or(Vec4::ZERO);
                        }
                        count += 1.0;
                    }
                }
                let inv = 1.0 / f32::max(count, 1.0);
                out.emission[o] *= inv;
                out.smoke[o] *= inv;
                out.alpha[o] *= inv;
                for (layer, sum) in out.rgba_layers_mut().into_iter().zip(sums) {
                    if let Some(px) = layer.get_mut(o) {
                        *px = sum * inv;
                    }
                }
            }
        }
        out
    }
}

/// A grid of frames, `cols` to a row, each shrunk by `cols` so the sheet is
/// about as wide as one frame; frames in reading order.
pub fn contact_sheet(frames: &[Image], cols: u32) -> Result<Image, RenderError> {
    let first = frames
        .first()
        .ok_or_else(|| RenderError::Image("no frames for the contact sheet".into()))?;
    if cols == 0 {
        return Err(RenderError::Image(
            "a contact sheet needs at least one column".into(),
        ));
    }
    if frames
        .iter()
        .any(|f| (f.width, f.height) != (first.width, first.height))
    {
        return Err(RenderError::Image(
            "contact sheet frames differ in size".into(),
        ));
    }
    let thumbs: Vec<Image> = frames.iter().map(|f| f.downscale(cols)).collect();
    let (tw, th) = (thumbs[0].width, thumbs[0].height);
    let rows = (frames.len() as u32).div_ceil(cols);
    let mut sheet = Image::new(tw * cols, th * rows);
    let n = sheet.alpha.len();
    for k in 0..2 {
        if thumbs.iter().any(|t| !t.rgba_layers()[k].1.is_empty()) {
            *sheet.rgba_layers_mut()[k] = vec![Vec4::ZERO; n];
        }
    }
    for (n, t) in thumbs.iter().enumerate() {
        let (cx, cy) = (n as u32 % cols * tw, n as u32 / cols * th);
        for y in 0..th {
            for x in 0..tw {
                let (i, o) = (
                    (y * tw + x) as usize,
                    ((cy + y) * sheet.width + cx + x) as usize,
                );
                sheet.emission[o] = t.emission[i];
                sheet.smoke[o] = t.smoke[i];
                sheet.alpha[o] = t.alpha[i];
                let src = t.rgba_layers().map(|(_, l)| l.get(i).copied());
                for (layer, px) in sheet.rgba_layers_mut().into_iter().zip(src) {
                    if let (Some(out), Some(px)) = (layer.get_mut(o), px) {
                        *out = px;
                    }
                }
            }
        }
    }
    Ok(sheet)
}

/// Linear → 8-bit sRGB transfer (IEC 61966-2-1), clamped.
pub fn linear_to_srgb8(v: f32) -> u8 {
    let v = v.clamp(0.0, 1.0);
    let s = if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0 + 0.5) as u8
}

/// Writes 8-bit RGB pixels as a PNG file at `path` (not atomic; callers wrap it).
pub fn write_png_rgb(
    path: &Path,
    width: u32,
    height: u32,
    rgb: &[u8],
) -> Result<(), png::EncodingError> {
    let file = std::fs::File::create(path)?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), width, height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header()?;
    w.write_image_data(rgb)?;
    w.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_channels_clamp_to_the_largest_finite_half() {
        assert_eq!(to_half(1e6).to_f32(), HALF_MAX);
        assert_eq!(to_half(f32::INFINITY).to_f32(), HALF_MAX);
        assert_eq!(to_half(-1e9).to_f32(), -HALF_MAX);
        assert_eq!(to_half(65504.0).to_f32(), HALF_MAX);
        assert_eq!(to_half(0.5).to_f32(), 0.5);
        assert!(to_half(f32::NAN).to_f32().is_nan());
    }

    #[test]
    fn srgb_transfer_endpoints() {
        assert_eq!(linear_to_srgb8(0.0), 0);
        assert_eq!(linear_to_srgb8(1.0), 255);
        assert_eq!(linear_to_srgb8(0.2159), 128); // sRGB 128 is linear 0.2159
        assert_eq!(linear_to_srgb8(-1.0), 0);
    }

    #[test]
    fn exr_and_png_round_trip() {
        let dir = std::env::temp_dir().join(format!("fh-img-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut img = Image::new(3, 2);
        img.emission[1] = Vec3::new(0.5, 0.25, 2.0);
        img.smoke[1] = Vec3::splat(0.25);
        img.alpha[1] = 0.75;
        img.write_exr(&dir.join("a.exr")).unwrap();
        let back = exr::prelude::read_all_flat_layers_from_file(dir.join("a.exr")).unwrap();
        let ch = &back.layer_data[0].channel_data.list;
        let names: Vec<String> = ch.iter().map(|c| c.name.to_string()).collect();
        for n in [
            "A",
            "B",
            "G",
            "R",
            "emission.B",
            "emission.G",
            "emission.R",
            "smoke.B",
            "smoke.G",
            "smoke.R",
        ] {
            assert!(names.contains(&n.to_string()), "{names:?}");
        }
        let r = ch.iter().find(|c| c.name.to_string() == "R").unwrap();
        assert_eq!(r.sample_data.value_by_flat_index(1).to_f32(), 0.75);
        img.write_png(&dir.join("a.png")).unwrap();
        let bytes = std::fs::read(dir.join("a.png")).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
