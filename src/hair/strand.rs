//! The hair stage's output for one instant: every strand's vertex positions
//! and velocities in world space, root first. This is what the control
//! field and the fuel source read.
//!
//! ```
//! use firehair::hair::strand::{HairFrame, Strand};
//! use glam::Vec3;
//! let s = Strand { points: vec![Vec3::ZERO, Vec3::Y], velocities: vec![Vec3::ZERO; 2], radius: 0.001 };
//! assert_eq!(s.length(), 1.0);
//! let f = HairFrame { time: 0.0, strands: vec![s] };
//! assert_eq!(f.vertex_count(), 2);
//! ```

use glam::Vec3;

/// One strand at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct Strand {
    /// Vertex positions, root first (m).
    pub points: Vec<Vec3>,
    /// Vertex velocities (m/s), same length as `points`.
    pub velocities: Vec<Vec3>,
    /// Strand thickness radius at the root (m).
    pub radius: f32,
}

impl Strand {
    /// Polyline length (m).
    pub fn length(&self) -> f32 {
        self.points.windows(2).map(|w| w[0].distance(w[1])).sum()
    }
}

/// Every strand at one instant.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HairFrame {
    /// Time of this state (s from the start of the shot).
    pub time: f32,
    /// The strands.
    pub strands: Vec<Strand>,
}

impl HairFrame {
    /// Total vertices over all strands.
    pub fn vertex_count(&self) -> usize {
        self.strands.iter().map(|s| s.points.len()).sum()
    }
}
