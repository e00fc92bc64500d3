//! Checks a scene beyond one key's type and range: the rules a single
//! declaration cannot say (a file name, a list without repeats), the rules
//! between keys (a box with its lower corner below its upper one, a camera
//! that sees something) and the input files a shot reads (curve, mesh,
//! motion capture). Every failure is a user error naming the key and what
//! is allowed, before anything is simulated or written.
//!
//! ```
//! use firehair::scene::Scene;
//! let mut s = Scene::builtin();
//! assert!(s.apply_override("output.name=../elsewhere").is_err());
//! s.apply_override("pyro.bbox_min=[0, 0, 0]").unwrap();
//! s.apply_override("pyro.bbox_max=[0, 5, 5]").unwrap();
//! let e = s.validate("shot.toml").unwrap_err();
//! assert!(e.to_string().contains("pyro.bbox_min"), "{e}");
//! ```

use glam::Vec3;

use super::{Scene, SceneError, SceneErrors};
use crate::hair::character::{body_of, Character};
use crate::hair::crowd::CrowdError;
use crate::hair::groom::{groom_body, groom_checked};
use crate::hair::parameters::Scalp;
use crate::render::camera::Camera;

/// Longest `output.name`, in bytes (file systems allow 255 for a whole name).
pub const MAX_NAME_BYTES: usize = 200;

/// Characters that show nothing (or only move others): Unicode's format
/// characters (zero-width spaces and joiners, direction marks and
/// overrides, the byte-order mark, invisible operators, tags), the
/// combining grapheme joiner and the Hangul fillers. In a file name they
/// make two names that look the same.
fn is_invisible(c: char) -> bool {
    matches!(
        c as u32,
        0x00AD
            | 0x034F
            | 0x0600..=0x0605
            | 0x061C
            | 0x06DD
            | 0x070F
            | 0x0890..=0x0891
            | 0x08E2
            | 0x115F..=0x1160
            | 0x180E
            | 0x200B..=0x200F
            | 0x202A..=0x202E
            | 0x2060..=0x2064
            | 0x2066..=0x206F
            | 0x3164
            | 0xFEFF
            | 0xFFA0
            | 0xFFF9..=0xFFFB
            | 0x110BD
            | 0x110CD
            | 0x13430..=0x1343F
            | 0x1BCA0..=0x1BCA3
            | 0x1D173..=0x1D17A
            | 0xE0001
            | 0xE0020..=0xE007F
    )
}

/// Checks `output.name`: one plain file name of visible characters, so
/// every output stays inside `--out`, is visible and cannot be mistaken for
/// another name.
pub fn check_output_name(name: &str) -> Result<(), KeyError> {
    let odd = |f: fn(char) -> bool| name.chars().find(|&c| f(c)).map(|c| c as u32);
    let why = if name.is_empty() {
        Some("is empty".to_string())
    } else if name.trim().is_empty() {
        Some("is blank (only whitespace)".to_string())
    } else if name.len() > MAX_NAME_BYTES {
        Some(format!(
            "is {} bytes long, over {MAX_NAME_BYTES}",
            name.len()
        ))
    } else if name.contains(['/', '\\']) {
        Some("contains a path separator".to_string())
    } else if name.starts_with('.') {
        Some("starts with `.`".to_string())
    } else if let Some(c) = odd(char::is_control) {
        Some(format!("contains a control character (U+{c:04X})"))
    } else if let Some(c) = odd(is_invisible) {
        Some(format!("contains an invisible character (U+{c:04X})"))
    } else if let Some(c) = odd(|c| c.is_whitespace() && c != ' ') {
        Some(format!("contains a space other than ` ` (U+{c:04X})"))
    } else if name.trim() != name {
        Some("starts or ends with a space".to_string())
    } else {
        None
    };
    match why {
        Some(why) => Err(KeyError::OutputName {
            name: name.to_string(),
            why,
        }),
        None => Ok(()),
    }
}

/// Why a key's value is refused by a check its declaration cannot say
/// ([`Scene::check_key`]); the scene parser and `--set` add where it is.
#[derive(Debug, thiserror::Error)]
pub enum KeyError {
    /// `output.name` is not a plain file name.
    #[error(
        "{name:?} {why} (allowed: a plain file name of visible characters: not blank, not \
         starting with `.`, spaces only between other characters, without `/`, `\\`, control \
         or invisible characters)"
    )]
    OutputName {
        /// The name.
        name: String,
        /// What is wrong with it.
        why: String,
    },
    /// A grid listed twice in `output.grids`.
    #[error("`{0}` is listed twice (allowed: each grid at most once)")]
    GridTwice(String),
    /// A keyframe that is not seven numbers.
    #[error("item {item}: needs 7 numbers [time, tx, ty, tz, rx, ry, rz], found {found}")]
    KeyframeLength {
        /// The keyframe (1-based).
        item: usize,
        /// How many numbers it has.
        found: usize,
    },
    /// Keyframe times out of order.
    #[error("item {item}: time {time} does not come after {before} (allowed: increasing times)")]
    KeyframeOrder {
        /// The keyframe (1-based).
        item: usize,
        /// Its time.
        time: f32,
        /// The time of the one before.
        before: f32,
    },
    /// `crowd.instances` or `crowd.only`.
    #[error(transparent)]
    Crowd(#[from] CrowdError),
}

impl Scene {
    /// The checks of one key that its declaration cannot say; run by the
    /// scene parser and `--set` after the key's type and range passed.
    pub(crate) fn check_key(&self, section: &str, key: &str) -> Result<(), KeyError> {
        match (section, key) {
            ("output", "name") => check_output_name(&self.output.name),
            ("output", "grids") => {
                let g = &self.output.grids;
                match (1..g.len()).find(|&i| g[..i].contains(&g[i])) {
                    Some(i) => Err(KeyError::GridTwice(g[i].as_str().to_string())),
                    None => Ok(()),
                }
            }
            ("character", "keyframes") => {
                let k = &self.character.keyframes;
                if let Some((i, item)) = k.iter().enumerate().find(|(_, k)| k.len() != 7) {
                    return Err(KeyError::KeyframeLength {
                        item: i + 1,
                        found: item.len(),
                    });
                }
                match (1..k.len()).find(|&i| k[i][0] <= k[i - 1][0]) {
                    Some(i) => Err(KeyError::KeyframeOrder {
                        item: i + 1,
                        time: k[i][0],
                        before: k[i - 1][0],
                    }),
                    None => Ok(()),
                }
            }
            ("crowd", "instances") => Ok(self.crowd.check()?),
            ("crowd", "only") => Ok(self.crowd.check_only()?),
            _ => Ok(()),
        }
    }

    /// Checks between keys, without reading any file: frame order, substep
    /// bounds, the world box, the camera and the render size
    /// ([`Camera::new`]). `file` names
    /// the scene in the messages.
    pub fn validate(&self, file: &str) -> Result<(), SceneErrors> {
        let mut errors = Vec::new();
        let mut fail = |key: &str, message: String| {
            errors.push(SceneError {
                file: file.to_string(),
                line: 0,
                column: 0,
                key: Some(key.to_string()),
                message,
            })
        };
        let o = &self.output;
        if o.frame_end < o.frame_start {
            fail(
                "output.frame_end",
                format!(
                    "{} comes before output.frame_start ({})",
                    o.frame_end, o.frame_start
                ),
            );
        }
        let p = &self.pyro;
        if p.min_substeps > p.max_substeps {
            fail(
                "pyro.min_substeps",
                format!(
                    "{} is above pyro.max_substeps ({})",
                    p.min_substeps, p.max_substeps
                ),
            );
        }
        if !p.bbox_min.cmplt(p.bbox_max).all() {
            fail(
                "pyro.bbox_min",
                format!(
                    "{} must lie below pyro.bbox_max {} on every axis",
                    fmt_vec(p.bbox_min),
                    fmt_vec(p.bbox_max)
                ),
            );
        }
        if self.crowd.is_crowd() {
            if let Err(e) = crate::hair::crowd::refuse_shot(&self.hair_sections()) {
                fail("crowd.instances", e.to_string());
            }
        }
        if self.crowd.is_part() {
            if let Some(e) = self.refuse_part() {
                fail("crowd.only", e);
            }
        }
        if let Err(e) = Camera::new(&self.render) {
            errors.push(SceneError {
                file: file.to_string(),
                line: 0,
                column: 0,
                key: None,
                message: e.to_string(),
            });
        }
        match errors.is_empty() {
            true => Ok(()),
            false => Err(SceneErrors(errors)),
        }
    }

    /// Reads the files the shot needs (curve, mesh, motion capture), builds
    /// the character and the groom, and checks that the world box holds the
    /// head and its hair at the first frame, and some of the hair's fuel
    /// source ([`super::fuel_box`]). Errors are user errors; the `Ok` value
    /// holds the warnings to show (one line each, without `warning: `): a
    /// head mesh that is open or wound inward
    /// ([`crate::hair::mesh_shape::MeshShape::warning`]).
    pub fn check_inputs(&self, file: &str) -> Result<Vec<String>, SceneErrors> {
        let err = |key: Option<&str>, message: String| {
            SceneErrors(vec![SceneError {
                file: file.to_string(),
                line: 0,
                column: 0,
                key: key.map(str::to_string),
                message,
            }])
        };
        let character = Character::new(&self.character).map_err(|e| err(None, e.to_string()))?;
        let c = &self.character;
        let strand_reach = self.hair.length * (1.0 + self.groom.length_variation);
        // The head and a strand's reach around it at the first frame.
        let body = body_of(&self.hair_sections()).map_err(|e| err(None, e.to_string()))?;
        // Where the head comes from, for the message: a studio's body names its source.
        let whose = body.as_ref().map_or("the character".to_string(), |b| {
            format!("the body of {}", b.description())
        });
        let mut warnings = Vec::new();
        let (head, reach) = match body {
            Some(body) => {
                if self.groom.scalp == Scalp::Mesh {
                    return Err(err(
                        Some("groom.scalp"),
                        "\"mesh\" and a [shot] body both give the head: the hair grows on the \
                         body's scalp (shot.scalp_subset); leave groom.scalp at \"sphere\""
                            .into(),
                    ));
                }
                groom_body(&self.groom, &self.hair, &body).map_err(|e| err(None, e.to_string()))?;
                let rest = body.frame_points(body.rest_frame());
                let topo = body.topology();
                let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
                for &k in body.scalp_triangles() {
                    for v in topo.triangles[k as usize] {
                        lo = lo.min(rest[v as usize]);
                        hi = hi.max(rest[v as usize]);
                    }
                }
                ((lo + hi) * 0.5, 0.5 * lo.distance(hi) + strand_reach)
            }
            None => {
                let (_, w) = groom_checked(&self.groom, &self.hair, c.head_centre, c.head_radius)
                    .map_err(|e| err(None, e.to_string()))?;
                warnings = w;
                (
                    character.pose(0.0).point(c.head_centre),
                    c.head_radius + strand_reach,
                )
            }
        };
        let p = &self.pyro;
        let nearest = head.clamp(p.bbox_min, p.bbox_max);
        let gap = nearest.distance(head);
        self.check_crowd_in_box(&character, reach)
            .map_err(|(key, e)| err(Some(key), e))?;
        // A crowd's instances were checked instead of the unplaced character.
        let crowd = self.crowd.is_crowd();
        if !crowd && (gap.is_nan() || gap > reach) {
            return Err(err(
                Some("pyro.bbox_min"),
                format!(
                    "the box {} to {} misses the character: the head of {whose} is at {} at the \
                     first frame (allowed: a box within {} m of it)",
                    fmt_vec(p.bbox_min),
                    fmt_vec(p.bbox_max),
                    fmt_vec(head),
                    reach
                ),
            ));
        }
        // The hair is near the box, but the box must hold some of its fuel.
        let outside = match crowd {
            true => None,
            false => {
                super::fuel_box::fuel_outside_box(self).map_err(|e| err(None, e.to_string()))?
            }
        };
        if let Some((lo, hi)) = outside {
            return Err(err(
                Some("pyro.bbox_min"),
                format!(
                    "the box {} to {} (pyro.bbox_min to pyro.bbox_max) holds none of the fuel \
                     source at the first frame ({}): the fuel lies within {} to {}; no fire \
                     could start",
                    fmt_vec(p.bbox_min),
                    fmt_vec(p.bbox_max),
                    self.output.frame_start,
                    fmt_vec(lo),
                    fmt_vec(hi)
                ),
            ));
        }
        Ok(warnings)
    }
}

impl Scene {
    /// Why this scene cannot run as a part of its crowd (`crowd.only`): only
    /// a procedural crowd's instances are independent, and only its fire
    /// grids can be merged.
    fn refuse_part(&self) -> Option<String> {
        use crate::io::output::CacheGrid;
        if !self.procedural.enabled {
            return Some(
                "a part of a crowd is procedural (set procedural.enabled = true or pass \
                 --procedural): simulated, the instances' fire is one flow and cannot be split"
                    .into(),
            );
        }
        let unmergeable = [CacheGrid::ControlVel, CacheGrid::FuelSource];
        (self.output.grids.iter())
            .find(|g| unmergeable.contains(g))
            .map(|g| {
                format!(
                    "a part of a crowd cannot write the grid \"{}\": it is a weighted mean \
                     over every instance's strands, which the merge cannot rebuild; leave it \
                     out of output.grids",
                    g.as_str()
                )
            })
    }

    /// Every crowd instance's head within `reach` of the world box at the
    /// first frame (the single character is checked by the caller).
    fn check_crowd_in_box(
        &self,
        character: &Character,
        reach: f32,
    ) -> Result<(), (&'static str, String)> {
        if !self.crowd.is_crowd() {
            return Ok(());
        }
        let p = &self.pyro;
        let instances = (self.crowd.instances()).map_err(|e| ("crowd.instances", e.to_string()))?;
        for (k, i) in instances.iter().enumerate() {
            let placed = character.clone().with_placement(i.placement);
            let head = placed.pose(i.time_offset).point(self.character.head_centre);
            let gap = head.clamp(p.bbox_min, p.bbox_max).distance(head);
            if gap.is_nan() || gap > reach {
                return Err((
                    "crowd.instances",
                    format!(
                        "item {}: its head is at {} at the first frame, outside the box {} to {} \
                         (pyro.bbox_min to pyro.bbox_max; allowed: within {reach:.2} m of it)",
                        k + 1,
                        fmt_vec(head),
                        fmt_vec(p.bbox_min),
                        fmt_vec(p.bbox_max),
                    ),
                ));
            }
        }
        Ok(())
    }
}

fn fmt_vec(v: Vec3) -> String {
    format!("[{}, {}, {}]", v.x, v.y, v.z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn output_names_stay_plain() {
        for bad in [
            "",
            "../x",
            "/tmp/x",
            ".hidden",
            "a\nb",
            "a\\b",
            &"n".repeat(201),
        ] {
            assert!(check_output_name(bad).is_err(), "{bad:?}");
        }
        for good in ["shot010", "fire hair", "a.b", "ü", "火の髪", "shot-❤️"] {
            assert!(check_output_name(good).is_ok(), "{good:?}");
        }
    }

    #[test]
    fn blank_and_invisible_names_are_refused() {
        // Each was a valid output.name before (issue #25).
        for (bad, why) in [
            (" ", "is blank"),
            ("   ", "is blank"),
            ("\u{200B}", "invisible character (U+200B)"),
            ("shot\u{200B}010", "invisible character (U+200B)"),
            ("\u{FEFF}shot", "invisible character (U+FEFF)"),
            ("shot\u{202E}010", "invisible character (U+202E)"),
            ("a\u{2060}b", "invisible character (U+2060)"),
            ("\u{3164}", "invisible character (U+3164)"),
            ("a\u{AD}b", "invisible character (U+00AD)"),
            ("a\u{E0041}", "invisible character (U+E0041)"),
            ("a\u{A0}b", "space other than ` ` (U+00A0)"),
            ("a\u{3000}b", "space other than ` ` (U+3000)"),
            ("a\u{2028}b", "space other than ` ` (U+2028)"),
            ("a\tb", "control character (U+0009)"),
            ("a\u{85}b", "control character (U+0085)"),
            (" shot", "starts or ends with a space"),
            ("shot ", "starts or ends with a space"),
        ] {
            let e = check_output_name(bad).unwrap_err().to_string();
            assert!(
                e.contains(why) && e.contains("allowed: a plain file name"),
                "{bad:?}: {e}"
            );
        }
        let e = Scene::from_str("[output]\nname = \"\u{200B}\"\n", "s.toml").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("s.toml:2:8: output.name: \"\\u{200b}\" contains an invisible"),
            "{e}"
        );
        let e = Scene::from_str("[output]\nname = \" \"\n", "s.toml").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("s.toml:2:8: output.name: \" \" is blank"),
            "{e}"
        );
    }

    #[test]
    fn key_checks_run_for_files_and_overrides() {
        let mut s = Scene::builtin();
        let e = s.apply_override("output.name=\"\"").unwrap_err();
        assert!(e.to_string().contains("is empty"), "{e}");
        let e = s
            .apply_override("output.grids=[\"density\", \"vel\", \"density\"]")
            .unwrap_err();
        assert!(e.to_string().contains("`density` is listed twice"), "{e}");
        let e = Scene::from_str("[output]\nname = \"a/b\"\n", "s.toml").unwrap_err();
        assert!(e.to_string().starts_with("s.toml:2:8: output.name:"), "{e}");
        let e = s
            .apply_override("character.keyframes=[[0,0,0,0,0,0,0],[0,0,0,0,0,0,0]]")
            .unwrap_err();
        assert!(e.to_string().contains("increasing times"), "{e}");
    }

    #[test]
    fn cross_key_checks() {
        let mut s = Scene::builtin();
        assert!(s.validate("s").is_ok());
        s.pyro.min_substeps = 5;
        s.pyro.max_substeps = 2;
        s.pyro.bbox_min = Vec3::new(0.0, -1.0, -1.0);
        s.pyro.bbox_max = Vec3::new(0.0, 1.0, 1.0);
        s.render.camera_look_at = s.render.camera_position;
        let e = s.validate("s").unwrap_err();
        assert_eq!(e.0.len(), 3, "{e}");
        let mut s = Scene::builtin();
        s.render.width = 8192;
        s.render.height = 8192;
        assert!(s.validate("s").unwrap_err().to_string().contains("pixels"));
    }

    #[test]
    fn a_box_away_from_the_head_is_refused() {
        let mut s = Scene::builtin();
        assert!(s.check_inputs("s").is_ok());
        s.pyro.bbox_min = Vec3::splat(5.0);
        s.pyro.bbox_max = Vec3::splat(9.0);
        let e = s.check_inputs("s").unwrap_err();
        assert!(e.to_string().contains("misses the character"), "{e}");
    }
}
