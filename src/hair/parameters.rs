//! The `[character]`, `[groom]` and `[hair]` sections.
//!
//! Character space: metres, y up, the character faces +z, feet at the origin.
//!
//! ```
//! use firehair::hair::{CharacterParameters, HairParameters};
//! assert_eq!(CharacterParameters::default().head_radius, 0.11);
//! assert_eq!(HairParameters::default().divisions, 16);
//! ```

use glam::Vec3;

use crate::params::ramp::{Interpolation, Ramp};
use crate::{param_enum, parameters};

param_enum! {
    /// How the character moves (thesis §8.5: slow catwalk, fast samba).
    pub enum Motion {
        /// Stands still.
        Still = "still",
        /// Slow walk: forward travel, bob and sway.
        Walk = "walk",
        /// Fast dance: turns, bounces and head whips.
        Dance = "dance",
        /// The `keyframes` list.
        Keyframes = "keyframes",
        /// Motion capture: the joint `bvh_joint` of `bvh_file` drives the character.
        Bvh = "bvh",
    }
}

param_enum! {
    /// Where strand roots are placed.
    pub enum Scalp {
        /// On the head sphere, inside the scalp cap.
        Sphere = "sphere",
        /// On an OBJ mesh: the vertices of `mesh_group`, or scattered over faces inside the cap.
        Mesh = "mesh",
    }
}

param_enum! {
    /// The shape every strand is copied from.
    pub enum StrandSource {
        /// The thesis' Helix asset (turns, radius, length, profile).
        Helix = "helix",
        /// The first polyline (chain of `l` elements) of the OBJ file `curve_file`.
        Obj = "obj",
        /// The `curve_points` list.
        Points = "points",
    }
}

param_enum! {
    /// The length an artist strand (`source = "obj"` or `"points"`) is groomed at.
    pub enum CurveLength {
        /// Scaled to `length` of arc (varied by `groom.length_variation`), whatever the curve's own.
        Scale = "scale",
        /// The curve's own arc length, in its file's units as metres (varied by
        /// `groom.length_variation`; `length` is not used).
        Keep = "keep",
    }
}

parameters! {
    /// The animated character the hair grows on: a head sphere and neck and torso capsules
    /// moving with one rigid transform.
    section "character";
    pub struct CharacterParameters {
        /// Head sphere centre in character space.
        head_centre: Vec3 = Vec3::new(0.0, 1.62, 0.0), "m", -100.0 => 100.0;
        /// Head sphere radius.
        head_radius: f32 = 0.11, "m", 0.01 => 10.0;
        /// Neck capsule: bottom end, top end (character space).
        neck: Vec<Vec3> = vec![Vec3::new(0.0, 1.38, 0.0), Vec3::new(0.0, 1.52, 0.0)], "m", -100.0 => 100.0;
        /// Neck capsule radius.
        neck_radius: f32 = 0.055, "m", 0.0 => 10.0;
        /// Torso capsule: bottom end, top end (character space).
        torso: Vec<Vec3> = vec![Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 1.25, 0.0)], "m", -100.0 => 100.0;
        /// Torso capsule radius.
        torso_radius: f32 = 0.16, "m", 0.0 => 10.0;
        /// The motion.
        motion: Motion = Motion::Walk, "";
        /// Walk speed of the `walk` preset.
        walk_speed: f32 = 0.8, "m/s", 0.0 => 10.0;
        /// Point the body rotates about (the hips), character space.
        pivot: Vec3 = Vec3::new(0.0, 1.0, 0.0), "m", -100.0 => 100.0;
        /// Keyframes `[[time, tx, ty, tz, rx, ry, rz], …]`: time in s, translation in m, rotation
        /// as Euler angles in degrees applied yaw (y), then pitch (x), then roll (z), about `pivot`.
        /// Interpolated by Catmull-Rom; held before the first and after the last key.
        keyframes: Vec<Vec<f32>> = Vec::new(), "s, m, deg";
        /// BVH motion-capture file (`motion = "bvh"`).
        bvh_file: String = String::new(), "";
        /// The BVH joint whose world transform moves the head and body (relative to its first frame).
        bvh_joint: String = "Head".to_string(), "";
        /// Scale from BVH units to metres (0.01 for centimetres).
        bvh_scale: f32 = 0.01, "m/unit", 0.0 => 1000.0;
    }
}

parameters! {
    /// How strands are copied onto the head (thesis §8.1: copy the strand to the head's points).
    section "groom";
    pub struct GroomParameters {
        /// Number of strands (the thesis used 20 to 40).
        strands: u32 = 30, "", 1 => 10000;
        /// Seed of every per-strand variation and of scattered roots.
        seed: u64 = 1, "";
        /// Root surface.
        scalp: Scalp = Scalp::Sphere, "";
        /// OBJ head mesh in character space (for `scalp = "mesh"`).
        mesh: String = String::new(), "";
        /// Group (`g` or `o`) whose vertices are the roots; empty scatters roots over faces inside the cap.
        mesh_group: String = String::new(), "";
        /// With `scalp = "mesh"`, the hair and the fire collide with the whole `mesh` (a
        /// signed-distance grid of its triangles, 64 cells along its longest side, moving with the
        /// head) instead of the head sphere; the mesh must be closed and wound outward (set-up warns
        /// when it is open or wound inward). `false` keeps the sphere. Renders and the USD stage
        /// draw the mesh either way.
        mesh_collider: bool = true, "";
        /// Half-angle of the scalp cap around `cap_direction`.
        cap_angle: f32 = 75.0, "deg", 0.0 => 180.0;
        /// Centre direction of the scalp cap (character space).
        cap_direction: Vec3 = Vec3::new(0.0, 1.0, -0.3), "", -1.0 => 1.0;
        /// Direction strands are combed toward (up: flames; down: hanging; -z: swept back).
        comb: Vec3 = Vec3::new(0.0, 1.0, 0.0), "", -1.0 => 1.0;
        /// How far each strand's leaving direction bends from its root normal toward `comb` (0 normal, 1 comb).
        comb_strength: f32 = 0.6, "", 0.0 => 1.0;
        /// Per-strand length variation (± fraction).
        length_variation: f32 = 0.2, "", 0.0 => 0.9;
        /// Per-strand turns variation (± fraction).
        turns_variation: f32 = 0.2, "", 0.0 => 0.9;
        /// Per-strand helix radius variation (± fraction).
        radius_variation: f32 = 0.2, "", 0.0 => 0.9;
        /// Per-strand phase variation (fraction of a full turn).
        phase_variation: f32 = 1.0, "", 0.0 => 1.0;
    }
}

parameters! {
    /// The strand shape (thesis Helix asset, §7.1, §8.1) and its rod dynamics (the thesis'
    /// Wire Solver, here Cosserat rods with a direct solve, Deul et al. 2018). Stiffness is
    /// physical: Young's and shear moduli with the strand thickness give EA, EI and GJ.
    section "hair";
    pub struct HairParameters {
        /// Strand shape source.
        source: StrandSource = StrandSource::Helix, "";
        /// Strand length from root to tip (helix axis length; an artist strand's arc length unless
        /// `curve_length = "keep"`).
        length: f32 = 0.35, "m", 0.001 => 10.0;
        /// Helix turns over the strand.
        turns: f32 = 1.5, "", 0.0 => 100.0;
        /// Helix radius (scaled by `profile`).
        radius: f32 = 0.025, "m", 0.0 => 1.0;
        /// Vertices per strand. The hair stage's work grows linearly with it at the same
        /// `substeps` (a 64-vertex strand costs 3.4–3.8 times a 16-vertex one).
        divisions: u32 = 16, "", 3 => 128;
        /// Helix radius ramp r(u)/radius over root (0) to tip (1): curls grow toward the tip.
        profile: Ramp = Ramp::new(Interpolation::CatmullRom, vec![(0.0, 0.0), (0.4, 0.35), (1.0, 1.0)]), "", 0.0 => 100.0;
        /// OBJ file of an artist-drawn strand (`source = "obj"`): root at its first vertex, axis along +z.
        curve_file: String = String::new(), "";
        /// Artist strand as points (`source = "points"`), root first, axis along +z.
        curve_points: Vec<Vec3> = Vec::new(), "m";
        /// Length of an artist strand (`curve_file` or `curve_points`): `scale` rescales it to
        /// `length` of arc (a 0.7 m curve becomes 0.35 m at the default), `keep` keeps its own.
        curve_length: CurveLength = CurveLength::Scale, "";
        /// Strand thickness radius at the root.
        thickness: f32 = 0.0005, "m", 0.000001 => 0.1;
        /// Thickness ramp (multiplies `thickness`) over root (0) to tip (1).
        thickness_profile: Ramp = Ramp::new(Interpolation::Linear, vec![(0.0, 1.0), (1.0, 0.6)]), "", 0.01 => 10.0;
        /// Young's modulus (stretch and bend; keratin ≈ 3.5 GPa).
        young_modulus: f32 = 3.5e9, "Pa", 0.0 => 1e12;
        /// Shear modulus (twist).
        shear_modulus: f32 = 1.3e9, "Pa", 0.0 => 1e12;
        /// Density (hair keratin ≈ 1300).
        density: f32 = 1300.0, "kg/m^3", 1.0 => 100000.0;
        /// Damping rate of motion relative to the head.
        damping: f32 = 3.0, "1/s", 0.0 => 1000.0;
        /// Air drag rate toward the wind velocity.
        drag: f32 = 0.5, "1/s", 0.0 => 1000.0;
        /// Wind velocity.
        wind: Vec3 = Vec3::ZERO, "m/s", -1000.0 => 1000.0;
        /// Friction coefficient against head and body.
        friction: f32 = 0.3, "", 0.0 => 10.0;
        /// Gravity.
        gravity: Vec3 = Vec3::new(0.0, -9.81, 0.0), "m/s^2", -1000.0 => 1000.0;
        /// Solver substeps per frame, for strands of any `divisions`. At 100 (150 before the
        /// direct rod solve allowed fewer) the default shot's tips stay within 1.0 mm of 150's
        /// over 48 frames, and every shipped look runs stably at 128 vertices (at 75 the long
        /// dance does not).
        substeps: u32 = 100, "", 1 => 100000;
        /// Constraint iterations per substep.
        iterations: u32 = 1, "", 1 => 1000;
        /// Segment strain limit |l − l₀|/l₀: after each substep's rod solve and collisions, a segment
        /// longer or shorter than its rest length by more than this fraction is brought back to it,
        /// mass-weighted with the roots held (Provot 1995 strain limiting); velocities follow the
        /// correction. 0 turns the pass off. A solve that moves a segment by over 50 % in one substep
        /// is reported as unstable, not limited.
        max_strain: f32 = 0.005, "", 0.0 => 0.5;
        /// Make the groomed shape the equilibrium under gravity (rest curvature compensates the weight).
        sag_free: bool = true, "";
        /// Sag-free refinement passes on the solver's own fixed point (each settles the strand for 0.2 s
        /// at init). 0 uses the analytic weight moments alone.
        sag_free_passes: u32 = 3, "", 0 => 20;
    }
}

/// Longest `time_offset` (s) of a crowd's instance ([`super::crowd`]): its hair is pre-rolled that long.
pub const MAX_TIME_OFFSET: f32 = 60.0;

/// Largest instance `seed`.
pub const MAX_SEED: f32 = 16_777_216.0;

/// Where a crowd puts a character ([`super::crowd`]): its whole motion
/// turned by `heading` about +y, then moved by `position`. The default (no
/// turn, no move) leaves every pose exactly as it is.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Placement {
    /// Where the character's origin goes, m.
    pub position: Vec3,
    /// Turn about +y, rad (0 faces +z).
    pub heading: f32,
}

impl Placement {
    /// Whether it moves nothing.
    pub fn is_identity(&self) -> bool {
        self.position == Vec3::ZERO && self.heading == 0.0
    }
}

/// What the hair stage reads of a scene: its three sections and, of
/// `[output]`, the cache name and the frame clock (the hair stage sits below
/// `io`, which owns `[output]`).
#[derive(Debug, Clone, Copy)]
pub struct HairSections<'a> {
    /// `[character]`.
    pub character: &'a CharacterParameters,
    /// `[groom]`.
    pub groom: &'a GroomParameters,
    /// `[hair]`.
    pub hair: &'a HairParameters,
    /// `output.name`: the strands are written as `<name>_hair.<frame:04>.obj`.
    pub name: &'a str,
    /// `output.fps`, frames per second.
    pub fps: f32,
    /// `output.frame_start`: the frame at time 0.
    pub frame_start: u32,
    /// `output.frame_end`: the last frame (the body is read up to it).
    pub frame_end: u32,
    /// `[shot]`: the studio's body, when it brings one.
    pub shot: &'a crate::body::ShotParameters,
    /// Where a crowd puts this character ([`super::crowd`]); the default
    /// leaves it where `[character]` has it.
    pub placement: Placement,
}
