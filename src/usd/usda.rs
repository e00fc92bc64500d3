//! A small writer of USD's text format (`.usda`, USD 1.0 grammar): layer
//! metadata, nested prim specs (`def` and `over`) with metadata, typed
//! attributes with a default value or time samples, relationships and
//! asset paths. It writes the subset the shot's stage needs, always in the
//! same order, so the same data gives the same bytes.
//!
//! Floats are written with Rust's shortest round-trip formatting: an `f32`
//! read back by USD as `float` is the same `f32`.
//!
//! ```
//! use firehair::usd::usda::{Layer, Value};
//! let mut l = Layer::new(&[("upAxis", Value::token("Y"))]);
//! l.open("def Xform", "Shot", &[]);
//! l.attribute("double", "radius", &Value::Double(0.5));
//! l.close();
//! let text = l.finish();
//! assert!(text.starts_with("#usda 1.0\n(\n    upAxis = \"Y\"\n)\n"));
//! assert!(text.contains("def Xform \"Shot\"\n{\n    double radius = 0.5\n}\n"));
//! ```

use std::fmt::Write as _;

use glam::{Mat4, Vec3};

/// A value as USD text.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// `double`.
    Double(f64),
    /// `float`.
    Float(f32),
    /// `int`.
    Int(i64),
    /// `bool`.
    Bool(bool),
    /// A quoted string (`string` or `token`).
    Str(String),
    /// `@path@`.
    Asset(String),
    /// `</path>`.
    Path(String),
    /// `float3`, `point3f`, `vector3f`, `color3f`.
    Vec3(Vec3),
    /// `float2`.
    Float2([f32; 2]),
    /// `double2`.
    Double2([f64; 2]),
    /// `matrix4d`, written from a column-major glam matrix: USD's row `i` is
    /// glam's column `i` (USD multiplies row vectors on the left).
    Matrix(Mat4),
    /// `T[]`.
    Array(Vec<Value>),
    /// `dictionary`: (type, key, value) entries.
    Dict(Vec<(String, String, Value)>),
    /// A reference `@asset@</prim> (offset = o)`: the prim of another
    /// layer, its times shifted by `offset` time codes.
    Reference {
        /// The layer.
        asset: String,
        /// The prim in it.
        prim: String,
        /// Stage time = layer time + offset.
        offset: f64,
    },
}

impl Value {
    /// A token or string value.
    pub fn token(s: &str) -> Value {
        Value::Str(s.to_string())
    }
    /// An array of 3-vectors.
    pub fn vec3s(v: &[Vec3]) -> Value {
        Value::Array(v.iter().map(|p| Value::Vec3(*p)).collect())
    }
    /// An array of floats.
    pub fn floats(v: &[f32]) -> Value {
        Value::Array(v.iter().map(|x| Value::Float(*x)).collect())
    }
    /// An array of ints.
    pub fn ints(v: &[i64]) -> Value {
        Value::Array(v.iter().map(|x| Value::Int(*x)).collect())
    }
    /// An array of tokens or strings.
    pub fn tokens(v: &[&str]) -> Value {
        Value::Array(v.iter().map(|x| Value::token(x)).collect())
    }

    /// Appends the value's text to `out` (`indent` for dictionaries).
    pub fn write(&self, out: &mut String, indent: usize) {
        match self {
            Value::Double(x) => out.push_str(&real(*x)),
            Value::Float(x) => out.push_str(&float(*x)),
            Value::Int(x) => {
                let _ = write!(out, "{x}");
            }
            Value::Bool(b) => out.push_str(if *b { "true" } else { "false" }),
            Value::Str(s) => quote(out, s),
            Value::Asset(p) => {
                // '@' cannot be escaped inside @…@; such paths take the @@@ form.
                if p.contains('@') {
                    let _ = write!(out, "@@@{}@@@", p.replace("@@@", "\\@@@"));
                } else {
                    let _ = write!(out, "@{p}@");
                }
            }
            Value::Path(p) => {
                let _ = write!(out, "<{p}>");
            }
            Value::Reference {
                asset,
                prim,
                offset,
            } => {
                Value::Asset(asset.clone()).write(out, indent);
                let _ = write!(out, "<{prim}> (offset = {})", real(*offset));
            }
            Value::Vec3(v) => {
                let _ = write!(out, "({}, {}, {})", float(v.x), float(v.y), float(v.z));
            }
            Value::Float2(v) => {
                let _ = write!(out, "({}, {})", float(v[0]), float(v[1]));
            }
            Value::Double2(v) => {
                let _ = write!(out, "({}, {})", real(v[0]), real(v[1]));
            }
            Value::Matrix(m) => {
                out.push('(');
                for (i, c) in m.to_cols_array_2d().iter().enumerate() {
                    if i > 0 {
                        out.push_str(", ");
                    }
                    let r: Vec<String> = c.iter().map(|x| float(*x)).collect();
                    let _ = write!(out, "({})", r.join(", "));
                }
                out.push(')');
            }
            Value::Array(items) => {
                out.push('[');
                for (i, v) in items.iter().enumerate() {
                    if i > 0 {
                        out.push_str(", ");
                    }
                    v.write(out, indent);
                }
                out.push(']');
            }
            Value::Dict(entries) => {
                out.push_str("{\n");
                for (ty, key, v) in entries {
                    pad(out, indent + 1);
                    let _ = write!(out, "{ty} ");
                    ident_or_quoted(out, key);
                    out.push_str(" = ");
                    v.write(out, indent + 1);
                    out.push('\n');
                }
                pad(out, indent);
                out.push('}');
            }
        }
    }
}

/// An `f32` as the shortest text that reads back as the same `f32`.
fn float(x: f32) -> String {
    finite_or(x as f64, format!("{x}"))
}

/// An `f64` as the shortest text that reads back as the same `f64`.
fn real(x: f64) -> String {
    finite_or(x, format!("{x}"))
}

/// USD spells the non-finite values `inf`, `-inf` and `nan`.
fn finite_or(x: f64, text: String) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        text
    }
}

fn pad(out: &mut String, indent: usize) {
    for _ in 0..indent {
        out.push_str("    ");
    }
}

/// A double-quoted string with `\`, `"` and control characters escaped.
fn quote(out: &mut String, s: &str) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\x{:02x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
}

/// Whether `s` is a USD identifier (a prim or property name part).
pub fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// `s` turned into an identifier: other characters become `_`, and a leading digit gets one.
pub fn identifier(s: &str) -> String {
    let mut id: String = s
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if !id.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_') {
        id.insert(0, '_');
    }
    id
}

fn ident_or_quoted(out: &mut String, key: &str) {
    if is_identifier(key) {
        out.push_str(key);
    } else {
        quote(out, key);
    }
}

/// One `.usda` layer being written.
#[derive(Debug, Clone)]
pub struct Layer {
    text: String,
    depth: usize,
}

impl Layer {
    /// A layer with these layer metadata (name, value) entries.
    pub fn new(metadata: &[(&str, Value)]) -> Self {
        let mut text = String::from("#usda 1.0\n");
        if !metadata.is_empty() {
            text.push_str("(\n");
            for (k, v) in metadata {
                pad(&mut text, 1);
                let _ = write!(text, "{k} = ");
                v.write(&mut text, 1);
                text.push('\n');
            }
            text.push_str(")\n");
        }
        Self { text, depth: 0 }
    }

    /// Opens a prim spec: `specifier` is e.g. `def Xform`, `def` or `over`;
    /// `metadata` are (name, value) entries such as `("kind", "assembly")`.
    pub fn open(&mut self, specifier: &str, name: &str, metadata: &[(&str, Value)]) {
        let t = &mut self.text;
        t.push('\n');
        pad(t, self.depth);
        let _ = write!(t, "{specifier} ");
        quote(t, name);
        if !metadata.is_empty() {
            t.push_str(" (\n");
            for (k, v) in metadata {
                pad(t, self.depth + 1);
                let _ = write!(t, "{k} = ");
                v.write(t, self.depth + 1);
                t.push('\n');
            }
            pad(t, self.depth);
            t.push(')');
        }
        t.push('\n');
        pad(t, self.depth);
        t.push_str("{\n");
        self.depth += 1;
    }

    /// Closes the innermost open prim.
    pub fn close(&mut self) {
        self.depth = self.depth.saturating_sub(1);
        pad(&mut self.text, self.depth);
        self.text.push_str("}\n");
    }

    /// `type name = value` (`type` may carry `uniform`).
    pub fn attribute(&mut self, ty: &str, name: &str, value: &Value) {
        self.attribute_with(ty, name, value, &[]);
    }

    /// `type name = value (metadata)`, e.g. `interpolation = "vertex"`.
    pub fn attribute_with(&mut self, ty: &str, name: &str, value: &Value, meta: &[(&str, Value)]) {
        let d = self.depth;
        let t = &mut self.text;
        pad(t, d);
        let _ = write!(t, "{ty} {name} = ");
        value.write(t, d);
        if !meta.is_empty() {
            t.push_str(" (\n");
            for (k, v) in meta {
                pad(t, d + 1);
                let _ = write!(t, "{k} = ");
                v.write(t, d + 1);
                t.push('\n');
            }
            pad(t, d);
            t.push(')');
        }
        t.push('\n');
    }

    /// A declaration without a value: `type name`.
    pub fn declare(&mut self, ty: &str, name: &str) {
        pad(&mut self.text, self.depth);
        let _ = writeln!(self.text, "{ty} {name}");
    }

    /// `type name.timeSamples = { time: value, … }`.
    pub fn time_samples(&mut self, ty: &str, name: &str, samples: &[(f64, Value)]) {
        let d = self.depth;
        let t = &mut self.text;
        pad(t, d);
        let _ = writeln!(t, "{ty} {name}.timeSamples = {{");
        for (time, v) in samples {
            pad(t, d + 1);
            let _ = write!(t, "{}: ", real(*time));
            v.write(t, d + 1);
            t.push_str(",\n");
        }
        pad(t, d);
        t.push_str("}\n");
    }

    /// `rel name = </target>`.
    pub fn relationship(&mut self, name: &str, target: &str) {
        pad(&mut self.text, self.depth);
        let _ = writeln!(self.text, "rel {name} = <{target}>");
    }

    /// The finished text (every open prim closed).
    pub fn finish(mut self) -> String {
        while self.depth > 0 {
            self.close();
        }
        self.text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(v: &Value) -> String {
        let mut s = String::new();
        v.write(&mut s, 0);
        s
    }

    #[test]
    fn values_round_trip_as_text() {
        assert_eq!(text(&Value::Float(0.1)), "0.1");
        assert_eq!(text(&Value::Float(1.0)), "1");
        assert_eq!(text(&Value::Double(f64::INFINITY)), "inf");
        assert_eq!(text(&Value::Float(f32::NAN)), "nan");
        // The shortest text that reads back as the same f32.
        let x = 0.123_456_79_f32;
        assert_eq!(text(&Value::Float(x)).parse::<f32>().unwrap(), x);
        assert_eq!(
            text(&Value::Vec3(Vec3::new(1.0, -2.5, 0.0))),
            "(1, -2.5, 0)"
        );
        assert_eq!(text(&Value::token("a\"b\\c\nd")), "\"a\\\"b\\\\c\\nd\"");
        assert_eq!(text(&Value::Asset("./a.vdb".into())), "@./a.vdb@");
        assert_eq!(text(&Value::Asset("a@b.vdb".into())), "@@@a@b.vdb@@@");
        assert_eq!(text(&Value::ints(&[3, 4])), "[3, 4]");
        assert_eq!(text(&Value::Array(vec![])), "[]");
    }

    #[test]
    fn matrices_are_row_vector_convention() {
        let m = Mat4::from_translation(Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(
            text(&Value::Matrix(m)),
            "((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (1, 2, 3, 1))"
        );
    }

    #[test]
    fn identifiers() {
        assert!(is_identifier("firehair_1") && !is_identifier("1a") && !is_identifier(""));
        assert_eq!(identifier("my shot.v2"), "my_shot_v2");
        assert_eq!(identifier("2d"), "_2d");
    }

    #[test]
    fn layers_nest_prims_samples_and_dictionaries() {
        let mut l = Layer::new(&[("startTimeCode", Value::Double(1.0))]);
        l.open(
            "def BasisCurves",
            "Hair",
            &[(
                "clips",
                Value::Dict(vec![(
                    "dictionary".into(),
                    "default".into(),
                    Value::Dict(vec![(
                        "double".into(),
                        "templateStride".into(),
                        Value::Double(1.0),
                    )]),
                )]),
            )],
        );
        l.time_samples(
            "float",
            "w",
            &[(1.0, Value::Float(0.5)), (2.0, Value::Float(1.5))],
        );
        l.relationship("field:density", "/Shot/Fire/density");
        l.attribute_with(
            "float[]",
            "widths",
            &Value::floats(&[0.1]),
            &[("interpolation", Value::token("vertex"))],
        );
        let s = l.finish();
        let want = "#usda 1.0\n(\n    startTimeCode = 1\n)\n\ndef BasisCurves \"Hair\" (\n    clips = {\n        dictionary default = {\n            double templateStride = 1\n        }\n    }\n)\n{\n    float w.timeSamples = {\n        1: 0.5,\n        2: 1.5,\n    }\n    rel field:density = </Shot/Fire/density>\n    float[] widths = [0.1] (\n        interpolation = \"vertex\"\n    )\n}\n";
        assert_eq!(s, want);
    }
}
