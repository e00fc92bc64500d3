//! The strand layer: hair polylines projected by the render camera and drawn
//! as anti-aliased lines of constant pixel width (coverage from the distance
//! to the segment), composited over each other in order.
//!
//! ```
//! use firehair::render::{camera::Camera, strands::draw_strands, RenderParameters};
//! use glam::Vec3;
//! let p = RenderParameters { width: 32, height: 32, camera_position: Vec3::Z * 2.0,
//!     camera_look_at: Vec3::ZERO, ..Default::default() };
//! let cam = Camera::new(&p).unwrap();
//! let layer = draw_strands(&cam, &p, &[vec![Vec3::new(0.0, -0.3, 0.0), Vec3::new(0.0, 0.3, 0.0)]]);
//! assert!(layer[16 * 32 + 16].w > 0.5 && layer[16 * 32 + 2].w == 0.0);
//! ```

use glam::{Vec2, Vec3, Vec4};

use super::camera::Camera;
use super::RenderParameters;

/// Premultiplied RGBA layer of the strands, row-major from the top-left.
pub fn draw_strands(cam: &Camera, p: &RenderParameters, strands: &[Vec<Vec3>]) -> Vec<Vec4> {
    let (w, h) = (p.width as i32, p.height as i32);
    let mut out = vec![Vec4::ZERO; (w * h) as usize];
    let half = p.strand_width * 0.5;
    if half <= 0.0 {
        return out;
    }
    for strand in strands {
        for seg in strand.windows(2) {
            let (Some(a), Some(b)) = (cam.project(seg[0]), cam.project(seg[1])) else {
                continue;
            };
            let (a, b) = (Vec2::new(a.0, a.1), Vec2::new(b.0, b.1));
            let lo = (a.min(b) - half - 1.0).floor().max(Vec2::ZERO);
            let hi = (a.max(b) + half + 1.0)
                .ceil()
                .min(Vec2::new(w as f32, h as f32));
            for y in lo.y as i32..hi.y as i32 {
                for x in lo.x as i32..hi.x as i32 {
                    let c = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                    let ab = b - a;
                    let t = ((c - a).dot(ab) / ab.length_squared().max(1e-12)).clamp(0.0, 1.0);
                    let dist = (a + ab * t - c).length();
                    let cover = (half + 0.5 - dist).clamp(0.0, 1.0);
                    if cover > 0.0 {
                        let px = &mut out[(y * w + x) as usize];
                        // Max coverage: consecutive segments of one strand do not double up.
                        if cover > px.w {
                            *px = (p.strand_color * cover).extend(cover);
                        }
                    }
                }
            }
        }
    }
    out
}
