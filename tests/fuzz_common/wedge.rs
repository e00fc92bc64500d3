//! The `wedge` target: random `--vary` and `--set` lists through the
//! binary's own wedge planning (`plan` of `src/cli/wedge.rs`, compiled into
//! the harness by [`super::cli`]): duplicate and empty values, long and
//! huge lists, values that clean to the same folder name, unicode, unknown
//! keys and sections, out-of-range values, many combinations.
//!
//! A case must end in an error (not empty) or in a plan with at most
//! [`MAX_VARIANTS`] variants, one folder, scene and manifest row per
//! variant, folder names that are unique, single path components and at
//! most 255 bytes, and scenes that hold what their labels say: for a
//! sample of variants, every varied key's value in the variant's scene
//! equals that key set alone to the labelled value on the base scene (and,
//! for numbers, the number typed).

use std::path::PathBuf;
use std::sync::Arc;

use firehair::scene::Scene;
use firehair::wedge::MAX_VARIANTS;
use serde::{Deserialize, Serialize};

use super::cli::wedge::{plan, WedgeArgs};
use super::mutate::{Rng, TOKENS};
use super::InProcess;

/// A case: the `--set` and `--vary` arguments.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Args {
    set: Vec<String>,
    vary: Vec<String>,
}

/// A scene key: `section.key`, its range, its default as TOML.
type Key = (String, Option<(f64, f64)>, String);

/// The target: every scene key with its range and default.
pub struct WedgeTarget {
    keys: Vec<Key>,
}

impl WedgeTarget {
    /// The target on the built-in scene's keys.
    pub fn new() -> WedgeTarget {
        let keys = Scene::reference()
            .into_iter()
            .flat_map(|(section, _, specs)| {
                specs
                    .into_iter()
                    .map(move |s| (format!("{section}.{}", s.key), s.range, s.default.clone()))
            })
            .collect();
        WedgeTarget { keys }
    }

    /// A key: mostly real, sometimes unknown, misspelt or odd.
    fn key(&self, rng: &mut Rng) -> String {
        match rng.below(40) {
            0 => rng
                .pick(&[
                    "pyro.nope",
                    "nosection.x",
                    "novalue",
                    "",
                    "pyro.vöxel_size",
                    "火.焰",
                    " pyro.voxel_size ",
                    "pyro.",
                    ".voxel_size",
                    "output.name",
                    "output.frame_end",
                ])
                .to_string(),
            _ => rng.pick(&self.keys).0.clone(),
        }
    }

    /// A value for `key`: one it takes (in its range, or its default),
    /// or, one time in `1 / bad`, an odd one.
    fn value(&self, rng: &mut Rng, key: &str, bad: usize) -> String {
        let spec = self.keys.iter().find(|k| k.0 == key);
        let range = spec.and_then(|k| k.1);
        let default = spec.map_or("1".to_string(), |k| k.2.clone());
        if bad == 0 || rng.below(bad) != 0 {
            let integer = default.parse::<i64>().is_ok();
            return match range {
                Some((lo, hi)) if default.parse::<f64>().is_ok() && rng.chance(80) => {
                    let (lo, hi) = (lo.max(-1e6), hi.min(1e6));
                    let x = lo + (hi - lo) * (rng.below(1001) as f64 / 1000.0);
                    if integer {
                        format!("{}", x.round() as i64)
                    } else {
                        format!("{x}")
                    }
                }
                _ => default,
            };
        }
        match rng.below(6) {
            0 => rng.pick(TOKENS).to_string(),
            1 => rng
                .pick(&[
                    "",
                    " ",
                    "é",
                    "火",
                    "🔥",
                    "\u{202e}abc",
                    "a b",
                    "a_b",
                    "a/b",
                    "..",
                    "\"x,y\"",
                    "[1,2]",
                    "{a=1}",
                    "'q'",
                    "0.1",
                    "0.10",
                    "1e-1",
                    "+0.1",
                ])
                .to_string(),
            2 => "x".repeat(1 + rng.below(400)),
            3 => format!("\"{}\"", "é".repeat(1 + rng.below(200))),
            _ => match range {
                Some((lo, hi)) => {
                    let v = *rng.pick(&[lo, hi, lo - 1e-3, hi + 1e-3, hi * 10.0]);
                    format!("{v}")
                }
                None => format!("{}", rng.below(2000) as f64 / 100.0),
            },
        }
    }

    /// One `--vary`: a key and a list of values, sometimes long or huge,
    /// with duplicates.
    fn vary(&self, rng: &mut Rng, bad: usize) -> String {
        let key = self.key(rng);
        let n = match rng.below(50) {
            0 => 50 + rng.below(2000),
            1..=5 => 8 + rng.below(40),
            _ => 1 + rng.below(5),
        };
        let mut values: Vec<String> = Vec::new();
        for _ in 0..n * 2 {
            let v = if !values.is_empty() && bad > 0 && rng.below(bad) == 0 {
                rng.pick(&values).clone()
            } else {
                self.value(rng, &key, bad)
            };
            // A repeat only when meant (an odd value): a key with one
            // value it takes (its default) gets one.
            if !values.contains(&v) || bad > 0 && rng.below(bad) == 0 {
                values.push(v);
            }
            if values.len() == n {
                break;
            }
        }
        let mut s = format!("{key}={}", values.join(","));
        if rng.chance(3) {
            s = s.replacen('=', "", 1);
        }
        s
    }
}

impl Default for WedgeTarget {
    fn default() -> Self {
        Self::new()
    }
}

impl InProcess for WedgeTarget {
    fn make(&self, rng: &mut Rng) -> Vec<u8> {
        // Half the cases have no odd value, the rest one in `bad`.
        let bad = if rng.chance(50) {
            0
        } else {
            *rng.pick(&[3, 10, 30, 100])
        };
        let sets = (0..rng.below(3))
            .map(|_| {
                let k = self.key(rng);
                format!("{k}={}", self.value(rng, &k, bad))
            })
            .collect();
        let varies = if rng.chance(2) {
            5 + rng.below(6)
        } else {
            rng.below(4)
        };
        let vary = (0..varies).map(|_| self.vary(rng, bad)).collect();
        serde_json::to_vec(&Args { set: sets, vary }).unwrap_or_default()
    }

    fn run(&self, bytes: &[u8]) -> Result<bool, String> {
        let a: Args = serde_json::from_slice(bytes).map_err(|e| format!("not a case: {e}"))?;
        let args = WedgeArgs {
            scene: None,
            vary: a.vary.clone(),
            out: PathBuf::from("wedge-out"),
            frames: None,
            sheet_frames: None,
            render: false,
            set: a.set.clone(),
        };
        let p = match plan(&args) {
            Ok(p) => p,
            Err(e) if e.message.trim().is_empty() => return Err("an empty error".into()),
            // Planning only checks the user's input: every refusal exits 2.
            Err(e) if e.exit_code() != 2 => return Err(format!("not an input error: {e}")),
            Err(_) => return Ok(false),
        };
        let n = p.manifest.variants.len();
        if n > MAX_VARIANTS {
            return Err(format!("a plan of {n} variants (at most {MAX_VARIANTS})"));
        }
        if p.scenes.len() != n || p.folders.len() != n {
            return Err(format!(
                "{n} variants, {} scenes, {} folders",
                p.scenes.len(),
                p.folders.len()
            ));
        }
        let mut names = std::collections::HashSet::new();
        for (k, (v, folder)) in p.manifest.variants.iter().zip(&p.folders).enumerate() {
            let name = v.folder();
            if folder != &args.out.join(&name) || name.len() > 255 || name.contains('/') {
                return Err(format!("variant {k}: folder {} ({name})", folder.display()));
            }
            if !names.insert(name.clone()) {
                return Err(format!("two variants share the folder {name}"));
            }
        }
        let mut base = Scene::builtin();
        for s in &a.set {
            base.apply_override(s)
                .map_err(|e| format!("a plan with a refused --set {s}: {e}"))?;
        }
        let mut sample: Vec<usize> = vec![0, n.saturating_sub(1), n / 2, n / 3];
        sample.dedup();
        for k in sample {
            check_variant(&base, &p.manifest.variants[k], &p.scenes[k])
                .map_err(|e| format!("variant {k} ({}): {e}", p.manifest.variants[k].label()))?;
        }
        Ok(true)
    }
}

/// `scene[section][key]` of a scene as JSON.
fn json_at(scene: &serde_json::Value, key: &str) -> Option<serde_json::Value> {
    let (section, name) = key.trim().split_once('.')?;
    scene.get(section)?.get(name).cloned()
}

/// The variant's scene holds what its label says.
fn check_variant(base: &Scene, v: &firehair::wedge::Variant, scene: &Scene) -> Result<(), String> {
    let label = v.assignments().join(" ");
    if v.label() != label {
        return Err(format!(
            "label {} is not its assignments {label}",
            v.label()
        ));
    }
    let got = serde_json::to_value(scene).map_err(|e| e.to_string())?;
    for (key, value) in &v.values {
        let mut alone = base.clone();
        alone
            .apply_override(&format!("{key}={value}"))
            .map_err(|e| format!("{key}={value} is refused alone: {e}"))?;
        let want = serde_json::to_value(&alone).map_err(|e| e.to_string())?;
        let (a, b) = (json_at(&got, key), json_at(&want, key));
        if a.is_none() || a != b {
            return Err(format!("{key} is {a:?} in its scene, {b:?} when set alone"));
        }
        if let (Some(x), Some(serde_json::Value::Number(n))) = (number(value), &a) {
            let y = n.as_f64().unwrap_or(f64::NAN);
            if x.abs() > 1e-30 && x.is_finite() && ((y - x) / x).abs() > 1e-6 {
                return Err(format!("{key} is {y} in its scene, labelled {value}"));
            }
        }
    }
    Ok(())
}

/// The number a value types, if it is one.
fn number(value: &str) -> Option<f64> {
    let t: toml::Table = toml::from_str(&format!("v = {value}")).ok()?;
    match t.get("v")? {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// The target as the runner takes it.
pub fn target() -> Arc<dyn InProcess> {
    Arc::new(WedgeTarget::new())
}
