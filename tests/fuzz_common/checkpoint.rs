//! The `ckpt` target: checkpoints a small real run wrote ([`super::resume::RunFolder`])
//! mutated and decoded in-process exactly as `--resume` decodes them
//! ([`checkpoint::read`], [`state::decode_crowd`], [`state::decode_pyro`],
//! [`Crowd::from_checkpoint`]).
//!
//! Mutations: the byte-level ones ([`mutate_binary`]: bit flips, interesting
//! integers, inserts, deletes, truncations, splices from the other seeds),
//! and structure-aware edits of the header (format version, frame, scene
//! hash, the two string lengths, the two section lengths) and inside the
//! sections (the hair's rod count and every per-rod vector length, the
//! fire's voxel size, origin, tile count, tile coordinates, values). Most
//! structure-aware cases get their checksum recomputed, so the decoder past
//! the checksum runs on them.
//!
//! A case must give an error or a state `--resume` can continue: the hair
//! steps one frame without a panic, and the memory decoding allocated stays
//! under [`ALLOC_FACTOR`] times the file plus [`ALLOC_SLACK`] (a forged
//! count must not allocate gigabytes). The case is also the only
//! checkpoint of a copy of the run, and [`resume_point`] (on every case
//! that decodes, and one in 16 of the rest that pass the checksum) must not
//! continue from a checkpoint that does not decode or whose fire grid is
//! not the scene's.

use std::path::PathBuf;
use std::sync::Arc;

use firehair::hair::Crowd;
use firehair::io::checkpoint::{self, state, Checksum, MAGIC};
use firehair::pipeline::resume_point;
use firehair::scene::Scene;

use super::alloc;
use super::mutate::{mutate_binary, Rng};
use super::resume::{RunFolder, FRAMES};
use super::InProcess;

/// Most bytes a case may allocate per byte of the file (the file is read,
/// its sections copied, the state decoded: about four).
pub const ALLOC_FACTOR: usize = 16;
/// Plus this much.
pub const ALLOC_SLACK: usize = 32 << 20;

/// The target: the run's checkpoints, and a copy of the run (without
/// them) where a case is written as the only checkpoint.
pub struct CheckpointTarget {
    scene: Scene,
    seeds: Vec<Vec<u8>>,
    work: PathBuf,
}

impl CheckpointTarget {
    /// The target on `run`'s checkpoints; cases go to `dir`.
    pub fn new(run: &RunFolder, dir: &std::path::Path) -> CheckpointTarget {
        let work = dir.join("work");
        run.lay_out(&work);
        CheckpointTarget {
            scene: run.scene.clone(),
            seeds: run.checkpoints.iter().map(|(_, b)| b.clone()).collect(),
            work,
        }
    }
}

/// Where the fields of a checkpoint are: (offset, width) of every length
/// or count field, and the two sections' byte ranges.
#[derive(Debug, Default)]
struct Layout {
    fields: Vec<(usize, usize)>,
    hair: (usize, usize),
    pyro: (usize, usize),
}

fn u64_at(b: &[u8], at: usize) -> Option<u64> {
    Some(u64::from_le_bytes(b.get(at..at + 8)?.try_into().ok()?))
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(b.get(at..at + 4)?.try_into().ok()?))
}

/// The layout of an intact checkpoint (`None` if it is not one).
fn layout(b: &[u8]) -> Option<Layout> {
    let mut l = Layout::default();
    // version, frame, scene hash
    l.fields.extend([(8, 4), (12, 4), (16, 8)]);
    let mut at = 24;
    for _ in 0..2 {
        l.fields.push((at, 4));
        at += 4 + u32_at(b, at)? as usize;
    }
    for k in 0..2 {
        l.fields.push((at, 8));
        let n = u64_at(b, at)? as usize;
        let range = (at + 8, at + 8 + n);
        if range.1 > b.len() {
            return None;
        }
        if k == 0 {
            l.hair = range;
        } else {
            l.pyro = range;
        }
        at = range.1;
    }
    hair_fields(b, l.hair, &mut l.fields);
    // voxel size, origin, step index, time, tile count
    let p = l.pyro.0;
    l.fields.extend([
        (p, 4),
        (p + 4, 4),
        (p + 8, 4),
        (p + 12, 4),
        (p + 16, 8),
        (p + 24, 4),
        (p + 28, 8),
    ]);
    Some(l)
}

/// The rod count and every per-rod vector length of the hair section.
fn hair_fields(b: &[u8], (start, end): (usize, usize), out: &mut Vec<(usize, usize)>) {
    const ITEMS: [usize; 12] = [24, 24, 8, 8, 8, 32, 24, 8, 8, 24, 8, 24];
    let Some(rods) = u64_at(b, start + 8) else {
        return;
    };
    out.push((start + 8, 8));
    let mut at = start + 16;
    for _ in 0..rods.min(64) {
        at += 24 + 32;
        for item in ITEMS {
            let Some(n) = u64_at(b, at) else { return };
            out.push((at, 8));
            at += 8 + (n as usize).saturating_mul(item);
            if at > end {
                return;
            }
        }
        let Some(tag) = u32_at(b, at) else { return };
        at += 4 + if tag == 0 { 0 } else { 32 } + 48;
    }
}

/// Values written over a field.
const EDITS: &[u64] = &[
    0,
    1,
    2,
    3,
    4,
    5,
    0x7fff_ffff,
    0xffff_ffff,
    0x1_0000_0000,
    0x0fff_ffff_ffff,
    u64::MAX / 16,
    u64::MAX,
];

/// f32 bit patterns for the fire's voxel size, origin and time.
const FLOATS: &[f32] = &[f32::NAN, f32::INFINITY, -1.0, 0.0, 1e-30, 1e30, 0.06, 0.015];

/// A structure-aware edit; true when one was made.
fn edit(rng: &mut Rng, b: &mut [u8]) -> bool {
    let Some(l) = layout(b) else { return false };
    match rng.below(4) {
        // A length, count or header field set to another value, or nudged.
        0 | 1 => {
            let (at, w) = *rng.pick(&l.fields);
            let old = match w {
                4 => u32_at(b, at).map(u64::from),
                _ => u64_at(b, at),
            }
            .unwrap_or(0);
            let v = match rng.below(3) {
                0 => old.wrapping_add(1),
                1 => old.wrapping_sub(1),
                _ => *rng.pick(EDITS),
            };
            if let Some(field) = b.get_mut(at..at + w) {
                field.copy_from_slice(&v.to_le_bytes()[..w]);
            }
        }
        // A float of the fire's header.
        2 => {
            let at = l.pyro.0 + 4 * rng.below(4) + if rng.chance(20) { 20 } else { 0 };
            if at + 4 <= b.len() {
                b[at..at + 4].copy_from_slice(&rng.pick(FLOATS).to_bits().to_le_bytes());
            }
        }
        // A tile's coordinates copied over another's, or a value set to NaN.
        _ => {
            let tiles = u64_at(b, l.pyro.0 + 28).unwrap_or(0) as usize;
            let first = l.pyro.0 + 36;
            let fit = tiles.min(b.len().saturating_sub(first + 12) / 76);
            if fit >= 2 && rng.chance(50) {
                let (i, j) = (rng.below(fit), rng.below(fit));
                let src = b[first + i * 76..first + i * 76 + 12].to_vec();
                b[first + j * 76..first + j * 76 + 12].copy_from_slice(&src);
            } else if l.pyro.1 > l.pyro.0 + 4 {
                let at = l.pyro.0 + rng.below(l.pyro.1 - l.pyro.0 - 4);
                b[at..at + 4].copy_from_slice(&f32::NAN.to_bits().to_le_bytes());
            }
        }
    }
    true
}

/// A checkpoint with its fire grid's voxel size set to `voxel_size` and its
/// checksum recomputed (`None` if it is not an intact checkpoint).
pub fn with_voxel_size(bytes: &[u8], voxel_size: f32) -> Option<Vec<u8>> {
    let l = layout(bytes)?;
    let mut b = bytes.to_vec();
    b.get_mut(l.pyro.0..l.pyro.0 + 4)?
        .copy_from_slice(&voxel_size.to_le_bytes());
    reseal(&mut b);
    Some(b)
}

/// Replaces the last 8 bytes with the checksum of the rest.
fn reseal(b: &mut [u8]) {
    if b.len() < MAGIC.len() + 8 {
        return;
    }
    let n = b.len() - 8;
    let mut sum = Checksum::default();
    sum.update(&b[..n]);
    b[n..].copy_from_slice(&sum.finish().to_le_bytes());
}

impl InProcess for CheckpointTarget {
    fn make(&self, rng: &mut Rng) -> Vec<u8> {
        // The small seeds more often: they are faster to write and read.
        let k = if rng.chance(70) {
            0
        } else {
            rng.below(self.seeds.len())
        };
        let mut b = self.seeds[k].clone();
        let structured = rng.chance(60);
        if structured {
            for _ in 0..1 + rng.below(2) {
                edit(rng, &mut b);
            }
        }
        if !structured || rng.chance(20) {
            mutate_binary(rng, &mut b, &self.seeds);
        }
        if structured && rng.chance(85) || rng.chance(10) {
            reseal(&mut b);
        }
        b
    }

    fn run(&self, bytes: &[u8]) -> Result<bool, String> {
        // The case is the folder's only checkpoint, named by the frame it
        // says it holds (when that is one of the run's).
        for f in 1..=FRAMES {
            let _ = std::fs::remove_file(self.work.join(checkpoint::file_name("firehair", f)));
        }
        let frame = u32_at(bytes, 12)
            .filter(|f| (1..=FRAMES).contains(f))
            .unwrap_or(FRAMES);
        let file = self.work.join(checkpoint::file_name("firehair", frame));
        std::fs::write(&file, bytes).map_err(|e| format!("cannot write the case: {e}"))?;
        let before = alloc::start_case();
        let outcome = decode(&self.scene, &file);
        let used = alloc::peak_since(before);
        let most = ALLOC_FACTOR * bytes.len() + ALLOC_SLACK;
        if used > most {
            return Err(format!(
                "decoding a {}-byte checkpoint allocated {used} bytes (more than {most})",
                bytes.len()
            ));
        }
        let accepted = matches!(outcome, Decoded::State(..));
        let foreign = match &outcome {
            Decoded::Foreign(why) => Some(why.clone()),
            _ => None,
        };
        // Resume itself, on the cases that decode (and one in 16 of the
        // rest that pass the checksum): it continues only from a good state.
        let checked = accepted || foreign.is_some() || bytes.len() % 16 == 0;
        if checked && checkpoint::read(&file).is_ok() {
            let resumed = resume_point(&self.scene, &self.work)
                .map(|p| p.resumed_from)
                .unwrap_or(None);
            match (resumed, &foreign) {
                (Some(_), Some(why)) => return Err(format!("resume continued from {why}")),
                (Some(f), None) if !accepted => {
                    return Err(format!(
                        "resume continued from checkpoint {f}, which does not decode"
                    ))
                }
                _ => {}
            }
        }
        if let Decoded::State(mut hair) = outcome {
            // The state resume would continue from steps on.
            let next = hair.frame_time(self.scene.output.frame_start + 2);
            let _ = hair.advance_to(next);
        }
        Ok(accepted)
    }
}

/// What decoding a checkpoint gave.
enum Decoded {
    /// An error, as `--resume` would report (skipping it or refusing).
    Refused,
    /// A state `--resume` may continue from.
    State(Box<Crowd>),
    /// A state whose fire grid is not the scene's (resume must refuse it).
    Foreign(String),
}

/// Decodes as `--resume` does; checks the fire's grid against the scene.
fn decode(scene: &Scene, path: &std::path::Path) -> Decoded {
    let Ok(ck) = checkpoint::read(path) else {
        return Decoded::Refused;
    };
    let (Ok(hair), Ok(fire)) = (state::decode_crowd(&ck.hair), state::decode_pyro(&ck.pyro)) else {
        return Decoded::Refused;
    };
    let Ok(hair) = Crowd::from_checkpoint(scene.hair_sections(), &scene.crowd, hair) else {
        return Decoded::Refused;
    };
    let t = fire.topo.transform;
    if t.voxel_size != scene.pyro.voxel_size || t.origin != glam::Vec3::ZERO {
        return Decoded::Foreign(format!(
            "a fire grid of {} m at {} (the scene's is {} m at 0)",
            t.voxel_size, t.origin, scene.pyro.voxel_size
        ));
    }
    Decoded::State(Box::new(hair))
}

/// The target as the runner takes it.
pub fn target(run: &RunFolder, dir: &std::path::Path) -> Arc<dyn InProcess> {
    Arc::new(CheckpointTarget::new(run, dir))
}
