//! The scene file: every artist control in one TOML file, the thesis'
//! Houdini digital asset rebuilt as text.
//!
//! A scene has one table per pipeline stage (`output`, `character`, `groom`,
//! `hair`, `control`, `fuel`, `pyro`, `render`). A missing key takes its
//! default; an unknown key, a wrong type or an out-of-range value is an
//! error naming the file, line, column, key and allowed range (a misspelt
//! key or section names the nearest known one: "did you mean voxel_size?",
//! [`suggest`]; with none close, every known one). The default
//! scene is embedded in the binary (`scenes/default.toml`).
//!
//! ```
//! use firehair::scene::Scene;
//! let scene = Scene::from_str("[pyro]\ndissipation = 0.5\n", "shot.toml").unwrap();
//! assert_eq!(scene.pyro.dissipation, 0.5);
//! let err = Scene::from_str("[pyro]\ndissipation = 7\n", "shot.toml").unwrap_err();
//! assert!(err.to_string().starts_with("shot.toml:2:15: pyro.dissipation"));
//! ```

mod error;
mod fuel_box;
pub mod reference;
mod suggest;
pub mod validate;

use error::LineIndex;
pub use error::{SceneError, SceneErrors, MAX_REPORTED_ERRORS};

use std::collections::BTreeMap;
use std::path::Path;

use serde::ser::SerializeStruct;
use serde::Serialize;
use toml::Spanned;

use crate::body::ShotParameters;
use crate::control::ControlParameters;
use crate::hair::{
    CharacterParameters, CrowdParameters, GroomParameters, HairParameters, HairSections,
};
use crate::io::OutputParameters;
use crate::params::{ParamSpec, Section, SetError};
use crate::procedural::ProceduralParameters;
use crate::pyro::PyroParameters;
use crate::render::RenderParameters;
use crate::score::ScoreParameters;
use crate::source::FuelParameters;

/// The built-in default scene, embedded at compile time.
pub const DEFAULT_SCENE: &str = include_str!("../../scenes/default.toml");

/// Largest scene file read, bytes (the shipped scenes are a few KiB; a
/// keyframe is about 60 bytes). Parsing takes about 80 times the file's size.
pub const MAX_SCENE_BYTES: u64 = 4 << 20;

type SpannedSection = BTreeMap<Spanned<String>, Spanned<toml::Value>>;

macro_rules! scene_sections {
    ($( $field:ident : $ty:ty ),* $(,)?) => {
        /// A whole scene: one parameter struct per pipeline stage. Each
        /// field is named after its section's [`Section::NAME`] (checked at
        /// compile time), and every lookup by name goes through `NAME`.
        #[derive(Debug, Clone, PartialEq, Default)]
        pub struct Scene {
            $(
                #[doc = concat!("The `[", stringify!($field), "]` table.")]
                pub $field: $ty,
            )*
        }

        // A section renamed in its `parameters!` declaration must rename the field too.
        $(
            const _: () = assert!(
                same_name(stringify!($field), <$ty as Section>::NAME),
                concat!("Scene field `", stringify!($field), "` differs from its section's NAME"),
            );
        )*

        impl Serialize for Scene {
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                let mut out = s.serialize_struct("Scene", Scene::SECTIONS.len())?;
                $( out.serialize_field(<$ty as Section>::NAME, &self.$field)?; )*
                out.end()
            }
        }

        impl Scene {
            /// The field names, as written in [`scene_sections!`].
            #[cfg(test)]
            const FIELDS: &'static [&'static str] = &[$(stringify!($field)),*];

            /// Names of every section, in pipeline order.
            pub const SECTIONS: &'static [&'static str] = &[$(<$ty as Section>::NAME),*];

            fn section_set(
                &mut self,
                section: &str,
                key: &str,
                value: &toml::Value,
            ) -> Option<Result<(), SetError>> {
                $( if section == <$ty as Section>::NAME {
                    return Some(self.$field.set(key, value));
                } )*
                None
            }

            fn section_specs(section: &str) -> Vec<ParamSpec> {
                $( if section == <$ty as Section>::NAME {
                    return <$ty as Section>::specs();
                } )*
                Vec::new()
            }

            /// Every section's (name, doc, specs), in pipeline order: the
            /// single source of the parameter reference.
            pub fn reference() -> Vec<(&'static str, &'static str, Vec<ParamSpec>)> {
                vec![$( (
                    <$ty as Section>::NAME,
                    <$ty as Section>::doc(),
                    <$ty as Section>::specs(),
                ), )*]
            }

            /// Reads one parameter back as TOML.
            pub fn get(&self, section: &str, key: &str) -> Option<toml::Value> {
                $( if section == <$ty as Section>::NAME {
                    return self.$field.get(key);
                } )*
                None
            }
        }
    };
}

/// Whether two names are the same (`==` on `str` in a constant).
const fn same_name(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

scene_sections! {
    output: OutputParameters,
    character: CharacterParameters,
    crowd: CrowdParameters,
    shot: ShotParameters,
    groom: GroomParameters,
    hair: HairParameters,
    control: ControlParameters,
    fuel: FuelParameters,
    pyro: PyroParameters,
    procedural: ProceduralParameters,
    render: RenderParameters,
}

impl Scene {
    /// The embedded default scene.
    pub fn builtin() -> Scene {
        Scene::from_str(DEFAULT_SCENE, "<default scene>")
            .expect("the embedded default scene is valid (checked by a unit test)")
    }

    /// The names of the runs whose effective scene (`<name>.scene.toml`,
    /// written by `simulate`) is in `dir`, sorted.
    pub fn run_names(dir: &Path) -> std::io::Result<Vec<String>> {
        let mut names: Vec<String> = std::fs::read_dir(dir)?
            .filter_map(|e| e.ok())
            .filter_map(|e| {
                let f = e.file_name().to_string_lossy().into_owned();
                f.strip_suffix(".scene.toml").map(str::to_string)
            })
            .collect();
        names.sort();
        Ok(names)
    }

    /// Reads and validates a scene file.
    pub fn load(path: &Path) -> Result<Scene, SceneErrors> {
        let name = path.display().to_string();
        let text = crate::files::obj::read_text(path, MAX_SCENE_BYTES).map_err(|e| {
            SceneErrors(vec![SceneError {
                file: name.clone(),
                line: 0,
                column: 0,
                key: None,
                message: format!("cannot read the scene: {e}"),
            }])
        })?;
        Scene::from_str(&text, &name)
    }

    /// Parses and validates scene text; `file` names it in errors.
    #[allow(clippy::should_implement_trait)]
    pub fn from_str(text: &str, file: &str) -> Result<Scene, SceneErrors> {
        let mut scene = Scene::default();
        scene.merge_str(text, file)?;
        Ok(scene)
    }

    /// Applies the keys present in `text` on top of this scene.
    pub fn merge_str(&mut self, text: &str, file: &str) -> Result<(), SceneErrors> {
        let lines = LineIndex::new(text);
        let at = |offset: usize, key: Option<String>, message: String| {
            let (line, column) = lines.line_col(offset);
            SceneError {
                file: file.to_string(),
                line,
                column,
                key,
                message,
            }
        };
        // First pass: every top-level item must be a table.
        let top: BTreeMap<Spanned<String>, Spanned<toml::Value>> =
            toml::from_str(text).map_err(|e| {
                let offset = e.span().map_or(0, |s| s.start);
                SceneErrors(vec![at(
                    offset,
                    None,
                    format!("not valid TOML: {}", e.message()),
                )])
            })?;
        let mut errors = Vec::new();
        let mut tables = Vec::new();
        for (name, value) in &top {
            let known = Scene::SECTIONS.contains(&name.get_ref().as_str());
            if !known {
                errors.push(at(
                    name.span().start,
                    Some(name.get_ref().clone()),
                    unknown_section_message(name.get_ref()),
                ));
            } else if !value.get_ref().is_table() {
                errors.push(at(
                    value.span().start,
                    Some(name.get_ref().clone()),
                    format!(
                        "expected a table [{}], found {}",
                        name.get_ref(),
                        value.get_ref().type_str()
                    ),
                ));
            } else {
                tables.push(name.get_ref().clone());
            }
        }
        if errors.is_empty() {
            // Second pass with spans for each key of each section.
            let nested: BTreeMap<String, SpannedSection> = toml::from_str(text).map_err(|e| {
                let offset = e.span().map_or(0, |s| s.start);
                SceneErrors(vec![at(offset, None, e.message().to_string())])
            })?;
            for (section, keys) in &nested {
                for (key, value) in keys {
                    let full = format!("{section}.{}", key.get_ref());
                    let result = self
                        .section_set(section, key.get_ref(), value.get_ref())
                        .expect("sections were checked in the first pass");
                    if result.is_ok() {
                        if let Err(e) = self.check_key(section, key.get_ref()) {
                            errors.push(at(value.span().start, Some(full), e.to_string()));
                            continue;
                        }
                    }
                    if let Err(e) = result {
                        let (offset, message) = match e {
                            SetError::UnknownKey => (
                                key.span().start,
                                unknown_key_message(section, key.get_ref()),
                            ),
                            other => (
                                value.span().start,
                                self.describe(section, key.get_ref(), other),
                            ),
                        };
                        errors.push(at(offset, Some(full), message));
                    }
                }
            }
        }
        if errors.is_empty() {
            Ok(())
        } else {
            errors.sort_by_key(|e| (e.line, e.column));
            Err(SceneErrors(errors))
        }
    }

    fn describe(&self, section: &str, key: &str, e: SetError) -> String {
        let allowed = Scene::section_specs(section)
            .into_iter()
            .find(|s| s.key == key)
            .map(|s| s.allowed())
            .unwrap_or_default();
        match e {
            SetError::Type(m) => format!("{m} (allowed: {allowed})"),
            SetError::Range(m) => format!("{m} (allowed: {allowed})"),
            SetError::UnknownKey => unknown_key_message(section, key),
        }
    }

    /// Applies one `section.key=value` override from the command line, with
    /// the same validation as the file. A value that is not TOML is taken as
    /// a string, so `--set output.name=shot010` works unquoted.
    pub fn apply_override(&mut self, assignment: &str) -> Result<(), SceneError> {
        let err = |key: Option<String>, message: String| SceneError {
            file: format!("--set {assignment}"),
            line: 0,
            column: 0,
            key,
            message,
        };
        let (path, raw) = assignment
            .split_once('=')
            .ok_or_else(|| err(None, "expected section.key=value".into()))?;
        let path = path.trim();
        let (section, key) = path
            .split_once('.')
            .ok_or_else(|| err(None, format!("`{path}` is not section.key")))?;
        if !Scene::SECTIONS.contains(&section) {
            return Err(err(Some(path.into()), unknown_section_message(section)));
        }
        let raw = raw.trim();
        let value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
            Ok(mut t) => t.remove("v").expect("parsed one key"),
            Err(_) => toml::Value::String(raw.to_string()),
        };
        match self.section_set(section, key, &value) {
            Some(Ok(())) => self
                .check_key(section, key)
                .map_err(|e| err(Some(path.into()), e.to_string())),
            Some(Err(e)) => Err(err(Some(path.into()), self.describe(section, key, e))),
            None => unreachable!("section checked above"),
        }
    }

    /// What the hair stage reads: `[character]`, `[groom]`, `[hair]` and
    /// the cache name and clock of `[output]`.
    pub fn hair_sections(&self) -> HairSections<'_> {
        HairSections {
            character: &self.character,
            groom: &self.groom,
            hair: &self.hair,
            name: &self.output.name,
            fps: self.output.fps,
            frame_start: self.output.frame_start,
            frame_end: self.output.frame_end,
            shot: &self.shot,
            placement: Default::default(),
        }
    }

    /// The emission score's values: the control tube of `[control]`, the
    /// emission weights of `[render]`.
    pub fn score_parameters(&self) -> ScoreParameters {
        ScoreParameters {
            tube_radius: self.control.tube_thickness,
            temperature_weight: self.render.temperature_weight,
            flame_weight: self.render.flame_weight,
            reverse: self.control.reverse,
        }
    }

    /// A stable 64-bit hash of every parameter (FNV-1a over the JSON form),
    /// stamped into each cache file so a pipeline can tell shots apart.
    pub fn hash(&self) -> u64 {
        let json = serde_json::to_string(self).unwrap_or_default();
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in json.bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        h
    }
}

/// The message for `key`, unknown in `section`: the nearest known key when
/// one is close ("did you mean"), else every key the section has.
fn unknown_key_message(section: &str, key: &str) -> String {
    let keys: Vec<_> = Scene::section_specs(section)
        .iter()
        .map(|s| s.key)
        .collect();
    if keys.is_empty() {
        format!("unknown key: [{section}] has no parameters yet")
    } else if let Some(near) = suggest::nearest(key, keys.iter().copied()) {
        format!("unknown key; did you mean {near}?")
    } else {
        format!("unknown key (known in [{section}]: {})", keys.join(", "))
    }
}

/// The message for an unknown `section`: the nearest known one when one is
/// close, else every section.
fn unknown_section_message(section: &str) -> String {
    match suggest::nearest(section, Scene::SECTIONS.iter().copied()) {
        Some(near) => format!("unknown section; did you mean [{near}]?"),
        None => format!("unknown section (known: {})", Scene::SECTIONS.join(", ")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_scene_parses() {
        let s = Scene::builtin();
        assert_eq!(s.output.name, "firehair");
    }

    #[test]
    fn every_field_is_keyed_by_its_sections_name() {
        assert_eq!(Scene::FIELDS, Scene::SECTIONS);
        let scene = Scene::builtin();
        let json = serde_json::to_value(&scene).unwrap();
        let keys: Vec<&String> = json.as_object().unwrap().keys().collect();
        assert_eq!(keys.len(), Scene::SECTIONS.len());
        // Parse, `--set`, get and serialise reach the section that declares each key.
        for (name, _, specs) in Scene::reference() {
            assert!(!specs.is_empty(), "[{name}] has no parameters");
            for spec in specs {
                let key = format!("{name}.{}", spec.key);
                let value = scene.get(name, spec.key).unwrap_or_else(|| panic!("{key}"));
                assert!(json[name].get(spec.key).is_some(), "{key}");
                let mut again = scene.clone();
                let text = format!("[{name}]\n{} = {value}\n", spec.key);
                again.merge_str(&text, "s.toml").unwrap();
                again.apply_override(&format!("{key}={value}")).unwrap();
                assert_eq!(again, scene, "{key}");
            }
            let fields = json[name].as_object().unwrap().len();
            assert_eq!(Scene::section_specs(name).len(), fields, "[{name}]");
        }
    }

    #[test]
    fn unknown_key_wrong_type_and_range_are_located() {
        let text = "[output]\nname = \"a\"\nnmae = 3\nfps = \"x\"\n";
        let e = Scene::from_str(text, "s.toml").unwrap_err();
        assert_eq!(e.0.len(), 2);
        assert_eq!((e.0[0].line, e.0[0].column), (3, 1));
        assert_eq!(e.0[0].key.as_deref(), Some("output.nmae"));
        assert_eq!(e.0[0].message, "unknown key; did you mean name?");
        assert_eq!((e.0[1].line, e.0[1].column), (4, 7));
        assert!(e.0[1].message.contains("expected a number"), "{}", e.0[1]);
        // Nothing close: every key of the section is listed.
        let e = Scene::from_str("[output]\ncolour = 3\n", "s.toml").unwrap_err();
        assert!(
            e.0[0].message.contains("known in [output]: name,"),
            "{}",
            e.0[0]
        );
        let e = Scene::from_str("[output]\nfps = 0\n", "s.toml").unwrap_err();
        assert!(e.first().message.contains("from 1 to"), "{}", e.first());
    }

    #[test]
    fn unknown_section_and_bad_toml() {
        let e = Scene::from_str("[pyrro]\nx = 1\n", "s.toml").unwrap_err();
        assert!(e.to_string().contains("did you mean [pyro]?"), "{e}");
        assert!(
            e.to_string()
                .starts_with("s.toml:1:2: pyrro: unknown section"),
            "{e}"
        );
        let e = Scene::from_str("[output\n", "s.toml").unwrap_err();
        assert!(e.to_string().starts_with("s.toml:1:"), "{e}");
        assert!(e.to_string().contains("not valid TOML"), "{e}");
        let e = Scene::from_str("output = 3\n", "s.toml").unwrap_err();
        assert!(e.to_string().contains("expected a table"), "{e}");
    }

    #[test]
    fn overrides_validate_like_the_file() {
        let mut s = Scene::default();
        s.apply_override("output.name=shot010").unwrap();
        assert_eq!(s.output.name, "shot010");
        s.apply_override("output.fps = 30").unwrap();
        assert_eq!(s.output.fps, 30.0);
        let e = s.apply_override("output.fps=-1").unwrap_err();
        assert!(e.to_string().contains("out of range"), "{e}");
        assert!(s.apply_override("output.zzz=1").is_err());
        assert!(s.apply_override("nosection.x=1").is_err());
        assert!(s.apply_override("novalue").is_err());
    }

    #[test]
    fn hash_changes_with_parameters() {
        let a = Scene::default();
        let mut b = Scene::default();
        b.output.fps = 25.0;
        assert_ne!(a.hash(), b.hash());
        assert_eq!(a.hash(), Scene::default().hash());
    }

    #[test]
    fn documented_range_ends_are_accepted() {
        // `head_radius = 0.01` read back as 0.0099999997 and was refused.
        let mut refused = Vec::new();
        for (section, _, specs) in Scene::reference() {
            for spec in specs {
                let Some((lo, hi)) = spec.range else { continue };
                for end in [lo, hi].into_iter().filter(|e| e.is_finite()) {
                    let num = match spec.type_name.as_str() {
                        "integer" => toml::Value::Integer(end as i64),
                        _ => toml::Value::Float(end),
                    };
                    let v3 = toml::Value::Array(vec![num.clone(); 3]);
                    let value = match spec.type_name.as_str() {
                        "number" | "integer" => num,
                        "[x, y, z]" => v3,
                        "list of [x, y, z]" => toml::Value::Array(vec![v3; 2]),
                        _ => continue,
                    };
                    let mut scene = Scene::builtin();
                    let text = format!("{section}.{}={value}", spec.key);
                    if let Err(e) = scene.apply_override(&text) {
                        refused.push(e.to_string());
                    }
                }
            }
        }
        assert!(refused.is_empty(), "{}", refused.join("\n"));
        // Just past an end is still refused, and the message shows the value as written.
        let e = Scene::builtin()
            .apply_override("character.head_radius=0.0099")
            .unwrap_err();
        assert!(
            e.to_string()
                .contains("0.0099 is out of range (allowed: number from 0.01 to 10)"),
            "{e}"
        );
    }

    #[test]
    fn non_finite_numbers_are_refused_everywhere() {
        for set in [
            "render.absorption=[inf, inf, inf]",
            "render.camera_position=[nan, 0, 0]",
            "character.keyframes=[[nan, 0, 0, 0, 0, 0, 0]]",
            "hair.curve_points=[[0, 0, 0], [0, nan, 1]]",
            "pyro.bbox_min=[nan, 0, 0]",
            "hair.wind=[1e39, 0, 0]",
        ] {
            let e = Scene::builtin().apply_override(set).unwrap_err();
            assert!(e.to_string().contains("finite"), "{set}: {e}");
        }
    }
}
