//! The parameter kernel below every stage: every scene parameter's default,
//! unit, range and meaning, written once, and the value types sections
//! share ([`ramp`], [`source_mode`]).
//!
//! The [`parameters!`] macro turns one declaration into a `XxxParameters`
//! struct (with `Default` and serde `Serialize`), a table of [`ParamSpec`]s
//! that feeds the README's parameter reference and `firehair scene`, and a
//! validating setter used by the scene parser and `--set`. Its `section`
//! name is the section's one name ([`Section::NAME`]): the scene
//! aggregator ([`crate::scene::Scene`]) keys its tables by it.
//!
//! ```
//! use firehair::parameters;
//! parameters! {
//!     /// An example stage.
//!     section "example";
//!     pub struct ExampleParameters {
//!         /// How fast things fade.
//!         rate: f32 = 0.4, "1/s", 0.0 => 10.0;
//!         /// A label, any string.
//!         label: String = "x".to_string(), "";
//!     }
//! }
//! let p = ExampleParameters::default();
//! assert_eq!(p.rate, 0.4);
//! ```

pub mod ramp;
pub mod source_mode;

use glam::Vec3;

/// One parameter's description: the single source of its documentation.
#[derive(Debug, Clone)]
pub struct ParamSpec {
    /// Key inside its section.
    pub key: &'static str,
    /// Unit, empty when dimensionless.
    pub unit: &'static str,
    /// One-line meaning (the doc comment).
    pub doc: String,
    /// Inclusive numeric range, when the parameter has one.
    pub range: Option<(f64, f64)>,
    /// Human name of the accepted type (e.g. "number", "one of walk, dance").
    pub type_name: String,
    /// The default, as TOML text.
    pub default: String,
}

impl ParamSpec {
    /// The allowed range as text ("0 to 10", "≥ 0"), or the accepted type.
    pub fn allowed(&self) -> String {
        match self.range {
            Some((lo, hi)) if lo.is_finite() && hi.is_finite() => {
                format!("{} from {} to {}", self.type_name, fmt_num(lo), fmt_num(hi))
            }
            Some((lo, _)) if lo.is_finite() => format!("{} ≥ {}", self.type_name, fmt_num(lo)),
            Some((_, hi)) if hi.is_finite() => format!("{} ≤ {}", self.type_name, fmt_num(hi)),
            _ => self.type_name.clone(),
        }
    }
}

fn fmt_num(v: f64) -> String {
    if v == v.trunc() && v.abs() < 1e15 {
        format!("{}", v as i64)
    } else {
        format!("{v}")
    }
}

/// Why a TOML value cannot be a parameter's value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ValueError {
    /// Another type or shape than the parameter's.
    #[error("expected {expected}, found {found}")]
    Expected {
        /// What the parameter takes.
        expected: String,
        /// What was given (its type, or the value).
        found: String,
    },
    /// A negative integer (or one too large) for a count.
    #[error("{0} does not fit a non-negative integer")]
    NotNonNegative(i64),
    /// A string that is not one of the names the parameter takes.
    #[error("\"{value}\" is not one of {names}")]
    NotOneOf {
        /// The string.
        value: String,
        /// The names, comma-separated.
        names: String,
    },
    /// An item of a list or vector (`item 2`, `in [x, y, z]`, `ramp point 1`).
    #[error("{at}: {error}")]
    In {
        /// Which item.
        at: String,
        /// What is wrong with it.
        error: Box<ValueError>,
    },
    /// A ramp table that is not one.
    #[error(transparent)]
    Ramp(#[from] RampError),
    /// The value is outside the parameter's range (the value as written).
    #[error("{0} is out of range")]
    OutOfRange(String),
}

/// Why a table is not a ramp ([`ramp::Ramp`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RampError {
    /// `points` is not a list.
    #[error("ramp points must be a list")]
    PointsNotAList,
    /// A point of the wrong width.
    #[error("ramp point {point} needs {needed} numbers [u, value…], found {found}")]
    Width {
        /// The point (1-based).
        point: usize,
        /// How many numbers a point has.
        needed: usize,
        /// How many it has.
        found: usize,
    },
    /// A point's position outside 0 to 1.
    #[error("ramp point {point}: position {u} is outside 0 to 1")]
    Position {
        /// The point (1-based).
        point: usize,
        /// Its position.
        u: f32,
    },
    /// A point with a NaN or an infinity.
    #[error("ramp point {0} is not finite")]
    NotFinite(usize),
    /// `points = []`.
    #[error("a ramp needs at least one point")]
    NoPoint,
    /// A key other than `interpolation` and `points`.
    #[error("unknown ramp key `{0}` (allowed: interpolation, points)")]
    UnknownKey(String),
    /// No `points` key.
    #[error("a ramp needs `points`")]
    NoPoints,
}

impl ValueError {
    /// `expected` something else than `found`.
    pub fn expected(expected: impl Into<String>, found: impl ToString) -> Self {
        ValueError::Expected {
            expected: expected.into(),
            found: found.to_string(),
        }
    }

    /// This error about item `at` of a list.
    pub fn within(self, at: impl Into<String>) -> Self {
        ValueError::In {
            at: at.into(),
            error: Box::new(self),
        }
    }
}

/// A value type a scene parameter may have.
pub trait ParamValue: Sized {
    /// Human name of the accepted TOML type.
    fn type_name() -> String;
    /// Converts from TOML, or says what is wrong.
    fn from_toml(v: &toml::Value) -> Result<Self, ValueError>;
    /// Converts to TOML (for printing the commented scene).
    fn to_toml(&self) -> toml::Value;
    /// The numbers the parameter's range applies to.
    fn range_values(&self) -> Vec<f64> {
        Vec::new()
    }
}

impl ParamValue for f32 {
    fn type_name() -> String {
        "number".into()
    }
    fn from_toml(v: &toml::Value) -> Result<Self, ValueError> {
        let x = match v {
            toml::Value::Float(f) => *f as f32,
            toml::Value::Integer(i) => *i as f32,
            other => return Err(ValueError::expected("a number", other.type_str())),
        };
        // NaN and ±inf (also a float too large for f32) never enter a scene.
        if x.is_finite() {
            Ok(x)
        } else {
            Err(ValueError::expected("a finite number", v))
        }
    }
    fn to_toml(&self) -> toml::Value {
        // Round-trip through the shortest f32 text so 0.4 prints as 0.4.
        toml::Value::Float(format!("{self}").parse::<f64>().unwrap_or(*self as f64))
    }
    fn range_values(&self) -> Vec<f64> {
        vec![*self as f64]
    }
}

impl ParamValue for u32 {
    fn type_name() -> String {
        "integer".into()
    }
    fn from_toml(v: &toml::Value) -> Result<Self, ValueError> {
        match v {
            toml::Value::Integer(i) => {
                u32::try_from(*i).map_err(|_| ValueError::NotNonNegative(*i))
            }
            other => Err(ValueError::expected("an integer", other.type_str())),
        }
    }
    fn to_toml(&self) -> toml::Value {
        toml::Value::Integer(*self as i64)
    }
    fn range_values(&self) -> Vec<f64> {
        vec![*self as f64]
    }
}

impl ParamValue for u64 {
    fn type_name() -> String {
        "integer".into()
    }
    fn from_toml(v: &toml::Value) -> Result<Self, ValueError> {
        match v {
            toml::Value::Integer(i) => {
                u64::try_from(*i).map_err(|_| ValueError::NotNonNegative(*i))
            }
            other => Err(ValueError::expected("an integer", other.type_str())),
        }
    }
    fn to_toml(&self) -> toml::Value {
        toml::Value::Integer(*self as i64)
    }
    fn range_values(&self) -> Vec<f64> {
        vec![*self as f64]
    }
}

impl ParamValue for bool {
    fn type_name() -> String {
        "boolean".into()
    }
    fn from_toml(v: &toml::Value) -> Result<Self, ValueError> {
        v.as_bool()
            .ok_or_else(|| ValueError::expected("true or false", v.type_str()))
    }
    fn to_toml(&self) -> toml::Value {
        toml::Value::Boolean(*self)
    }
}

impl ParamValue for String {
    fn type_name() -> String {
        "string".into()
    }
    fn from_toml(v: &toml::Value) -> Result<Self, ValueError> {
        v.as_str()
            .map(str::to_owned)
            .ok_or_else(|| ValueError::expected("a string", v.type_str()))
    }
    fn to_toml(&self) -> toml::Value {
        toml::Value::String(self.clone())
    }
}

impl ParamValue for Vec3 {
    fn type_name() -> String {
        "[x, y, z]".into()
    }
    fn from_toml(v: &toml::Value) -> Result<Self, ValueError> {
        let arr = v
            .as_array()
            .ok_or_else(|| ValueError::expected("[x, y, z]", v.type_str()))?;
        if arr.len() != 3 {
            return Err(ValueError::expected("3 numbers [x, y, z]", arr.len()));
        }
        let mut out = [0.0f32; 3];
        for (o, item) in out.iter_mut().zip(arr) {
            *o = f32::from_toml(item).map_err(|e| e.within("in [x, y, z]"))?;
        }
        Ok(Vec3::from(out))
    }
    fn to_toml(&self) -> toml::Value {
        toml::Value::Array(self.to_array().iter().map(|c| c.to_toml()).collect())
    }
    fn range_values(&self) -> Vec<f64> {
        self.to_array().iter().map(|&c| c as f64).collect()
    }
}

impl<T: ParamValue> ParamValue for Vec<T> {
    fn type_name() -> String {
        format!("list of {}", T::type_name())
    }
    fn from_toml(v: &toml::Value) -> Result<Self, ValueError> {
        let arr = v
            .as_array()
            .ok_or_else(|| ValueError::expected("a list", v.type_str()))?;
        arr.iter()
            .enumerate()
            .map(|(i, item)| T::from_toml(item).map_err(|e| e.within(format!("item {}", i + 1))))
            .collect()
    }
    fn to_toml(&self) -> toml::Value {
        toml::Value::Array(self.iter().map(ParamValue::to_toml).collect())
    }
    fn range_values(&self) -> Vec<f64> {
        self.iter().flat_map(ParamValue::range_values).collect()
    }
}

/// A section of the scene file, generated by [`parameters!`].
pub trait Section: Default {
    /// The TOML table name.
    const NAME: &'static str;
    /// What the section is for.
    fn doc() -> &'static str;
    /// Every parameter's description, in declaration order.
    fn specs() -> Vec<ParamSpec>;
    /// Sets one parameter from TOML after checking its type and range.
    fn set(&mut self, key: &str, value: &toml::Value) -> Result<(), SetError>;
    /// Reads one parameter back as TOML.
    fn get(&self, key: &str) -> Option<toml::Value>;
}

/// Why a parameter could not be set.
#[derive(Debug, Clone, PartialEq)]
pub enum SetError {
    /// No parameter of that name in the section.
    UnknownKey,
    /// The value has the wrong type or shape.
    Type(ValueError),
    /// The value is outside the allowed range.
    Range(ValueError),
}

/// Checks a value against a parameter's range. Used by the generated setters.
///
/// A documented end is allowed exactly as written: the value (an `f32` for
/// number parameters) is also compared with the ends rounded to `f32`, so
/// `0.01` passes a range that starts at 0.01 although `0.01f32 < 0.01f64`.
pub fn check_range<T: ParamValue>(value: &T, range: Option<(f64, f64)>) -> Result<(), ValueError> {
    let Some((lo, hi)) = range else {
        return Ok(());
    };
    let (lo32, hi32) = (lo as f32 as f64, hi as f32 as f64);
    for v in value.range_values() {
        let below = v < lo && v < lo32;
        let above = v > hi && v > hi32;
        if !v.is_finite() || below || above {
            return Err(ValueError::OutOfRange(fmt_value(v)));
        }
    }
    Ok(())
}

/// A value as the user wrote it: integers whole, others at `f32` precision
/// (`0.0099999997` reads back as `0.01`).
fn fmt_value(v: f64) -> String {
    if v == v.trunc() && v.abs() < 1e15 {
        format!("{}", v as i64)
    } else {
        format!("{}", v as f32)
    }
}

/// Declares a scene section. See the module documentation.
#[macro_export]
macro_rules! parameters {
    (
        $(#[doc = $sdoc:literal])*
        section $section:literal;
        pub struct $name:ident {
            $(
                $(#[doc = $doc:literal])*
                $field:ident : $ty:ty = $default:expr, $unit:literal $(, $lo:expr => $hi:expr)? ;
            )*
        }
    ) => {
        $(#[doc = $sdoc])*
        #[derive(Debug, Clone, PartialEq, serde::Serialize)]
        pub struct $name {
            $(
                $(#[doc = $doc])*
                #[doc = concat!("\n\nUnit: `", $unit, "`. Default: `", stringify!($default), "`.")]
                pub $field: $ty,
            )*
        }

        impl Default for $name {
            fn default() -> Self {
                Self { $($field: $default,)* }
            }
        }

        impl $crate::params::Section for $name {
            const NAME: &'static str = $section;
            fn doc() -> &'static str {
                concat!($($sdoc, "\n",)*)
            }
            fn specs() -> Vec<$crate::params::ParamSpec> {
                let d = Self::default();
                vec![$(
                    $crate::params::ParamSpec {
                        key: stringify!($field),
                        unit: $unit,
                        doc: [$($doc),*].iter().map(|l| l.trim()).collect::<Vec<_>>().join(" "),
                        range: $crate::__param_range!($($lo => $hi)?),
                        type_name: <$ty as $crate::params::ParamValue>::type_name(),
                        default: $crate::params::ParamValue::to_toml(&d.$field).to_string(),
                    },
                )*]
            }
            fn set(
                &mut self,
                key: &str,
                value: &toml::Value,
            ) -> Result<(), $crate::params::SetError> {
                use $crate::params::{ParamValue, SetError};
                match key {
                    $(
                        stringify!($field) => {
                            let v = <$ty as ParamValue>::from_toml(value).map_err(SetError::Type)?;
                            let r: Option<(f64, f64)> = $crate::__param_range!($($lo => $hi)?);
                            $crate::params::check_range(&v, r).map_err(SetError::Range)?;
                            self.$field = v;
                            Ok(())
                        }
                    )*
                    _ => Err(SetError::UnknownKey),
                }
            }
            fn get(&self, key: &str) -> Option<toml::Value> {
                match key {
                    $( stringify!($field) => Some($crate::params::ParamValue::to_toml(&self.$field)), )*
                    _ => None,
                }
            }
        }
    };
}

/// The optional range of a parameter declaration (internal to [`parameters!`]).
#[doc(hidden)]
#[macro_export]
macro_rules! __param_range {
    () => {
        None
    };
    ($lo:expr => $hi:expr) => {
        Some(($lo as f64, $hi as f64))
    };
}

/// Declares an enum parameter type whose TOML form is one of a fixed set of strings.
#[macro_export]
macro_rules! param_enum {
    (
        $(#[doc = $edoc:literal])*
        pub enum $name:ident {
            $( $(#[doc = $doc:literal])* $variant:ident = $text:literal ),+ $(,)?
        }
    ) => {
        $(#[doc = $edoc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum $name {
            $( $(#[doc = $doc])* $variant, )+
        }

        impl $name {
            /// Every accepted spelling, in declaration order.
            pub const NAMES: &'static [&'static str] = &[$($text),+];
            /// The TOML spelling.
            pub fn as_str(self) -> &'static str {
                match self { $( Self::$variant => $text, )+ }
            }
        }

        impl serde::Serialize for $name {
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_str(self.as_str())
            }
        }

        impl $crate::params::ParamValue for $name {
            fn type_name() -> String {
                format!("one of {}", Self::NAMES.join(", "))
            }
            fn from_toml(v: &toml::Value) -> Result<Self, $crate::params::ValueError> {
                use $crate::params::ValueError;
                let names = || Self::NAMES.join(", ");
                let s = v.as_str().ok_or_else(|| {
                    ValueError::expected(format!("one of {}", names()), v.type_str())
                })?;
                match s {
                    $( $text => Ok(Self::$variant), )+
                    other => Err(ValueError::NotOneOf {
                        value: other.to_string(),
                        names: names(),
                    }),
                }
            }
            fn to_toml(&self) -> toml::Value {
                toml::Value::String(self.as_str().to_string())
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    param_enum! {
        /// Test enum.
        pub enum Mode { Add = "add", Max = "max" }
    }

    parameters! {
        /// Test section.
        section "t";
        pub struct TestParameters {
            /// A rate.
            rate: f32 = 0.4, "1/s", 0.0 => 1.0;
            /// Count.
            count: u32 = 3, "", 1 => 10;
            /// Mode.
            mode: Mode = Mode::Add, "";
            /// Offset.
            offset: Vec3 = Vec3::ZERO, "m";
        }
    }

    #[test]
    fn defaults_and_specs_come_from_one_declaration() {
        let p = TestParameters::default();
        assert_eq!(p.rate, 0.4);
        let specs = TestParameters::specs();
        assert_eq!(specs.len(), 4);
        assert_eq!(specs[0].key, "rate");
        assert_eq!(specs[0].default, "0.4");
        assert_eq!(specs[0].range, Some((0.0, 1.0)));
        assert_eq!(specs[0].allowed(), "number from 0 to 1");
        assert_eq!(specs[2].type_name, "one of add, max");
        assert_eq!(specs[3].default, "[0.0, 0.0, 0.0]");
    }

    #[test]
    fn setter_checks_type_and_range() {
        let mut p = TestParameters::default();
        assert_eq!(p.set("rate", &toml::Value::Float(0.5)), Ok(()));
        assert_eq!(p.rate, 0.5);
        assert!(matches!(
            p.set("rate", &toml::Value::Float(2.0)),
            Err(SetError::Range(_))
        ));
        assert!(matches!(
            p.set("rate", &toml::Value::Boolean(true)),
            Err(SetError::Type(_))
        ));
        assert!(matches!(
            p.set("count", &toml::Value::Integer(-1)),
            Err(SetError::Type(_))
        ));
        assert!(matches!(
            p.set("nope", &toml::Value::Integer(1)),
            Err(SetError::UnknownKey)
        ));
        assert_eq!(p.set("mode", &toml::Value::String("max".into())), Ok(()));
        assert_eq!(p.mode, Mode::Max);
        assert!(matches!(
            p.set("mode", &toml::Value::String("min".into())),
            Err(SetError::Type(_))
        ));
        assert_eq!(p.get("count"), Some(toml::Value::Integer(3)));
    }
}
