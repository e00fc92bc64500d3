//! Ramps: artist-drawn curves over a position in [0, 1] (thesis Fig 8.16–8.18).
//!
//! One type serves every ramp in a scene: the helix profile, the control
//! field's tube shape and velocity ramps, the fuel radius ramp and the
//! render colour ramp. Interpolation is `constant`, `linear` (the default)
//! or `catmull-rom`, as in Houdini's ramp parameter.
//!
//! In a scene file a scalar ramp reads
//! `profile = { interpolation = "catmull-rom", points = [[0.0, 0.1], [1.0, 1.0]] }`
//! and a colour ramp `points = [[0.0, 1.0, 0.9, 0.4], [1.0, 0.3, 0.05, 0.02]]`.
//!
//! ```
//! use firehair::params::ramp::{Interpolation, Ramp};
//! let r = Ramp::new(Interpolation::Linear, vec![(0.0, 0.0), (1.0, 2.0)]);
//! assert_eq!(r.eval(0.25), 0.5);
//! ```

use glam::Vec3;

use super::{ParamValue, RampError, ValueError};
use crate::param_enum;

param_enum! {
    /// How a ramp interpolates between its control points.
    pub enum Interpolation {
        /// Steps: each point's value holds until the next point.
        Constant = "constant",
        /// Straight lines between points.
        Linear = "linear",
        /// A Catmull-Rom spline through the points.
        CatmullRom = "catmull-rom",
    }
}

/// A value a ramp can carry: a scalar or an RGB colour.
pub trait RampValue:
    Copy
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<f32, Output = Self>
{
    /// Number of TOML numbers after the position.
    const WIDTH: usize;
    /// Builds a value from `WIDTH` numbers.
    fn from_slice(v: &[f32]) -> Self;
    /// The value's numbers.
    fn to_vec(self) -> Vec<f32>;
}

impl RampValue for f32 {
    const WIDTH: usize = 1;
    fn from_slice(v: &[f32]) -> Self {
        v[0]
    }
    fn to_vec(self) -> Vec<f32> {
        vec![self]
    }
}

impl RampValue for Vec3 {
    const WIDTH: usize = 3;
    fn from_slice(v: &[f32]) -> Self {
        Vec3::new(v[0], v[1], v[2])
    }
    fn to_vec(self) -> Vec<f32> {
        self.to_array().to_vec()
    }
}

/// A ramp of values over [0, 1], sorted by position.
#[derive(Debug, Clone, PartialEq)]
pub struct Ramp<T: RampValue = f32> {
    /// How values between points are found.
    pub interpolation: Interpolation,
    points: Vec<(f32, T)>,
}

/// A colour ramp (RGB, linear).
pub type ColorRamp = Ramp<Vec3>;

impl<T: RampValue> Ramp<T> {
    /// A ramp through `points` (position, value); positions are sorted here.
    /// An empty list is replaced by nothing; callers validate via the scene.
    pub fn new(interpolation: Interpolation, mut points: Vec<(f32, T)>) -> Self {
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        Self {
            interpolation,
            points,
        }
    }

    /// A ramp that is `v` everywhere.
    pub fn constant(v: T) -> Self {
        Self::new(Interpolation::Linear, vec![(0.0, v), (1.0, v)])
    }

    /// The control points, sorted by position.
    pub fn points(&self) -> &[(f32, T)] {
        &self.points
    }

    /// The ramp's value at `u` (clamped to the first and last points).
    pub fn eval(&self, u: f32) -> T {
        let p = &self.points;
        if p.len() == 1 || u <= p[0].0 {
            return p[0].1;
        }
        let last = p.len() - 1;
        if u >= p[last].0 {
            return p[last].1;
        }
        // Index of the segment [i, i + 1] holding u.
        let i = p.partition_point(|q| q.0 <= u) - 1;
        let (x0, v0) = p[i];
        let (x1, v1) = p[i + 1];
        let span = x1 - x0;
        let t = if span > 0.0 { (u - x0) / span } else { 1.0 };
        match self.interpolation {
            Interpolation::Constant => v0,
            Interpolation::Linear => v0 + (v1 - v0) * t,
            Interpolation::CatmullRom => {
                // Non-uniform Catmull-Rom tangents, scaled to this segment.
                let tangent = |k: usize| -> T {
                    let (a, b) = (k.saturating_sub(1), (k + 1).min(last));
                    let dx = p[b].0 - p[a].0;
                    if dx > 0.0 {
                        (p[b].1 - p[a].1) * (span / dx)
                    } else {
                        p[b].1 - p[a].1
                    }
                };
                let (m0, m1) = (tangent(i), tangent(i + 1));
                let (t2, t3) = (t * t, t * t * t);
                v0 * (2.0 * t3 - 3.0 * t2 + 1.0)
                    + m0 * (t3 - 2.0 * t2 + t)
                    + v1 * (-2.0 * t3 + 3.0 * t2)
                    + m1 * (t3 - t2)
            }
        }
    }
}

impl<T: RampValue> ParamValue for Ramp<T> {
    fn type_name() -> String {
        if T::WIDTH == 1 {
            "ramp { interpolation, points = [[u, value], …] }".into()
        } else {
            "colour ramp { interpolation, points = [[u, r, g, b], …] }".into()
        }
    }

    fn from_toml(v: &toml::Value) -> Result<Self, ValueError> {
        let table = v
            .as_table()
            .ok_or_else(|| ValueError::expected("a ramp table", v.type_str()))?;
        let mut interpolation = Interpolation::Linear;
        let mut points = None;
        for (key, item) in table {
            match key.as_str() {
                "interpolation" => interpolation = Interpolation::from_toml(item)?,
                "points" => {
                    let arr = item.as_array().ok_or(RampError::PointsNotAList)?;
                    let mut pts = Vec::with_capacity(arr.len());
                    for (n, row) in arr.iter().enumerate() {
                        let nums = Vec::<f32>::from_toml(row)
                            .map_err(|e| e.within(format!("ramp point {}", n + 1)))?;
                        let point = n + 1;
                        if nums.len() != 1 + T::WIDTH {
                            return Err(RampError::Width {
                                point,
                                needed: 1 + T::WIDTH,
                                found: nums.len(),
                            }
                            .into());
                        }
                        if !(0.0..=1.0).contains(&nums[0]) {
                            return Err(RampError::Position { point, u: nums[0] }.into());
                        }
                        if nums.iter().any(|x| !x.is_finite()) {
                            return Err(RampError::NotFinite(point).into());
                        }
                        pts.push((nums[0], T::from_slice(&nums[1..])));
                    }
                    if pts.is_empty() {
                        return Err(RampError::NoPoint.into());
                    }
                    points = Some(pts);
                }
                other => return Err(RampError::UnknownKey(other.to_string()).into()),
            }
        }
        let points = points.ok_or(RampError::NoPoints)?;
        Ok(Ramp::new(interpolation, points))
    }

    fn to_toml(&self) -> toml::Value {
        let mut t = toml::map::Map::new();
        t.insert("interpolation".into(), self.interpolation.to_toml());
        let rows = self
            .points
            .iter()
            .map(|(u, v)| {
                let mut row = vec![*u];
                row.extend(v.to_vec());
                row.to_toml()
            })
            .collect();
        t.insert("points".into(), toml::Value::Array(rows));
        toml::Value::Table(t)
    }

    fn range_values(&self) -> Vec<f64> {
        self.points
            .iter()
            .flat_map(|(_, v)| v.to_vec())
            .map(|x| x as f64)
            .collect()
    }
}

impl<T: RampValue> serde::Serialize for Ramp<T> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut st = s.serialize_struct("Ramp", 2)?;
        st.serialize_field("interpolation", &self.interpolation)?;
        let pts: Vec<Vec<f32>> = self
            .points
            .iter()
            .map(|(u, v)| std::iter::once(*u).chain(v.to_vec()).collect())
            .collect();
        st.serialize_field("points", &pts)?;
        st.end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pts() -> Vec<(f32, f32)> {
        vec![(0.0, 0.0), (0.5, 1.0), (1.0, 0.0)]
    }

    #[test]
    fn linear_constant_and_clamping() {
        let r = Ramp::new(Interpolation::Linear, pts());
        assert_eq!(r.eval(0.25), 0.5);
        assert_eq!(r.eval(-1.0), 0.0);
        assert_eq!(r.eval(2.0), 0.0);
        let c = Ramp::new(Interpolation::Constant, pts());
        assert_eq!(c.eval(0.49), 0.0);
        assert_eq!(c.eval(0.51), 1.0);
    }

    #[test]
    fn catmull_rom_passes_through_points_and_is_smooth() {
        let r = Ramp::new(Interpolation::CatmullRom, pts());
        for (u, v) in pts() {
            assert!((r.eval(u) - v).abs() < 1e-6);
        }
        // Symmetric data, zero tangent at the peak: the curve stays below 1.
        assert!(r.eval(0.45) < 1.0 && r.eval(0.45) > 0.9);
        // Collinear points reproduce the line.
        let line = Ramp::new(
            Interpolation::CatmullRom,
            vec![(0.0, 0.0), (0.3, 0.3), (1.0, 1.0)],
        );
        assert!((line.eval(0.6) - 0.6).abs() < 1e-6);
    }

    #[test]
    fn toml_round_trip_and_errors() {
        let r = ColorRamp::new(
            Interpolation::CatmullRom,
            vec![(0.0, Vec3::ONE), (1.0, Vec3::new(0.3, 0.05, 0.0))],
        );
        let back = ColorRamp::from_toml(&r.to_toml()).unwrap();
        assert_eq!(back, r);
        let bad: toml::Value =
            toml::from_str::<toml::Table>("r = { points = [[1.5, 1.0]] }").unwrap()["r"].clone();
        assert_eq!(
            Ramp::<f32>::from_toml(&bad).unwrap_err().to_string(),
            "ramp point 1: position 1.5 is outside 0 to 1"
        );
    }
}
