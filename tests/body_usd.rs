//! The studio's character read from USD (`[shot]`): the shipped skinned
//! walker (`scenes/usd/walker.usdc`, Z up, centimetres) skinned by us equals
//! Pixar's `UsdSkel.BakeSkinning` (usd-core, `tests/usd/bake_skinning.py`)
//! in shot space at every sampled frame; a time-sampled mesh reads its
//! samples and interpolates between them; the units and axes land upright.
//!
//! ```text
//! cargo test --release --test body_usd
//! ```

mod usd_common;

use std::path::Path;

use firehair::body::{Body, ShotParameters};
use glam::Vec3;
use usd_common::{run_python, run_source, temp, walker};

fn walker_shot() -> ShotParameters {
    ShotParameters {
        usd_file: walker().display().to_string(),
        ..Default::default()
    }
}

#[test]
fn skinning_matches_pixar_bake_skinning() {
    let dir = temp("bake");
    let json = dir.join("baked.json");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/usd/bake_skinning.py");
    let frames = [1, 2, 12, 24, 37, 48, 60, 72];
    let list = frames.map(|f| f.to_string()).join(",");
    run_python(
        &script,
        &[
            &walker().display().to_string(),
            "/Walker/Body",
            "--frames",
            &list,
            &json.display().to_string(),
        ],
    );
    let baked: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(baked["upAxis"], "Z");
    let mpu = baked["metersPerUnit"].as_f64().unwrap();
    assert_eq!(mpu, 0.01);
    // Shot frame f reads time code f (24 fps stage, 24 fps shot, no offset).
    let body = Body::load(&walker_shot(), 24.0, 1, 72).unwrap();
    let rest = body.frame_points(1);
    let (lo, hi) = rest.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(a, b), p| (a.min(*p), b.max(*p)),
    );
    let height = hi.y - lo.y;
    assert!(
        (1.6..1.9).contains(&height),
        "height {height} m: not upright in metres"
    );
    let tolerance = 1e-5 * height;
    for f in frames {
        let theirs = baked["frames"][f.to_string()].as_array().unwrap();
        let ours = body.frame_points(f);
        assert_eq!(ours.len(), theirs.len());
        let worst = ours
            .iter()
            .zip(theirs)
            .map(|(p, q)| {
                let q: Vec<f64> = q
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|c| c.as_f64().unwrap())
                    .collect();
                // Z up, centimetres → Y up, metres.
                let q = Vec3::new(
                    (q[0] * mpu) as f32,
                    (q[2] * mpu) as f32,
                    (-q[1] * mpu) as f32,
                );
                p.distance(q)
            })
            .fold(0.0f32, f32::max);
        eprintln!("frame {f}: worst point {worst:.2e} m from Pixar's");
        assert!(
            worst <= tolerance,
            "frame {f}: worst point {worst:.3e} m from Pixar's, over {tolerance:.2e} m"
        );
    }
    // The walk goes forward (the stage's −Y front is our +z) and the head moves.
    let head = |f: i64| {
        let p = body.frame_points(f);
        let top: Vec<Vec3> = p.iter().copied().filter(|q| q.y > 1.55).collect();
        top.iter().copied().sum::<Vec3>() / top.len() as f32
    };
    let travel = head(48) - head(1);
    assert!(travel.z > 1.4 && travel.z < 1.8, "head travel {travel}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_time_sampled_mesh_is_read_and_interpolated() {
    let dir = temp("sampled");
    let stage = dir.join("cube.usda");
    run_source(
        &dir,
        r#"
import sys
from pxr import Usd, UsdGeom, Vt, Gf
stage = Usd.Stage.CreateNew(sys.argv[1])
UsdGeom.SetStageUpAxis(stage, "Y")
UsdGeom.SetStageMetersPerUnit(stage, 1.0)
stage.SetTimeCodesPerSecond(24)
root = UsdGeom.Xform.Define(stage, "/Char")
root.AddTranslateOp().Set(Gf.Vec3d(0, 1, 0))
mesh = UsdGeom.Mesh.Define(stage, "/Char/Body")
cube = [(x, y, z) for z in (0, 1) for y in (0, 1) for x in (0, 1)]
quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
mesh.CreateFaceVertexCountsAttr([4] * 6)
mesh.CreateFaceVertexIndicesAttr([i for q in quads for i in q])
pts = mesh.CreatePointsAttr()
for t in (1, 5):
    dx = 0.0 if t == 1 else 0.4
    pts.Set(Vt.Vec3fArray([Gf.Vec3f(x + dx, y, z) for x, y, z in cube]), t)
sub = UsdGeom.Subset.Define(stage, "/Char/Body/scalp")
sub.CreateElementTypeAttr("face")
sub.CreateIndicesAttr([3])
stage.GetRootLayer().Save()
"#,
        &[&stage.display().to_string()],
    );
    let shot = ShotParameters {
        usd_file: stage.display().to_string(),
        ..Default::default()
    };
    let body = Body::load(&shot, 24.0, 1, 8).unwrap();
    // The parent's translation applies; frame 3 is halfway between the samples.
    assert_eq!(body.frame_points(1)[7], Vec3::new(1.0, 2.0, 1.0));
    assert!((body.frame_points(3)[7] - Vec3::new(1.2, 2.0, 1.0)).length() < 1e-6);
    assert_eq!(body.frame_points(8)[0], Vec3::new(0.4, 1.0, 0.0));
    // The surface moves at 0.1 m per frame: 2.4 m/s along x.
    let (sf, s) = body.surface_at(2.5 / 24.0);
    let c = sf.closest(Vec3::new(0.5, 1.5, 1.5), s).unwrap();
    assert!(
        (c.velocity - Vec3::new(2.4, 0.0, 0.0)).length() < 1e-4,
        "{}",
        c.velocity
    );
    assert!((c.distance - 0.5).abs() < 1e-5);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_primvar_can_mark_the_scalp_instead_of_a_subset() {
    let dir = temp("primvar");
    run_source(
        &dir,
        r#"
import sys
from pxr import Sdf, Usd, UsdGeom, Vt
src, out = sys.argv[1], sys.argv[2]
stage = Usd.Stage.Open(src)
mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/Walker/Body"))
faces = set(UsdGeom.Subset(stage.GetPrimAtPath("/Walker/Body/scalp")).GetIndicesAttr().Get())
stage.RemovePrim("/Walker/Body/scalp")
n = len(mesh.GetFaceVertexCountsAttr().Get())
api = UsdGeom.PrimvarsAPI(mesh)
api.CreatePrimvar("scalp", Sdf.ValueTypeNames.FloatArray, UsdGeom.Tokens.uniform).Set(
    Vt.FloatArray([1.0 if f in faces else 0.0 for f in range(n)]))
counts, idx = mesh.GetFaceVertexCountsAttr().Get(), mesh.GetFaceVertexIndicesAttr().Get()
marked, at = set(), 0
for f, c in enumerate(counts):
    if f in faces:
        marked.update(idx[at:at + c])
    at += c
pts = len(mesh.GetPointsAttr().Get())
api.CreatePrimvar("hairline", Sdf.ValueTypeNames.IntArray, UsdGeom.Tokens.vertex).Set(
    Vt.IntArray([1 if v in marked else 0 for v in range(pts)]))
stage.GetRootLayer().Export(out)
"#,
        &[
            &walker().display().to_string(),
            &dir.join("pv.usdc").display().to_string(),
        ],
    );
    let subset = Body::load(&walker_shot(), 24.0, 1, 4).unwrap();
    let shot = |name: &str| ShotParameters {
        usd_file: dir.join("pv.usdc").display().to_string(),
        body_prim: "/Walker/Body".into(),
        scalp_subset: name.into(),
        ..Default::default()
    };
    let uniform = Body::load(&shot("scalp"), 24.0, 1, 4).unwrap();
    assert_eq!(uniform.scalp_triangles(), subset.scalp_triangles());
    let vertex = Body::load(&shot("hairline"), 24.0, 1, 4).unwrap();
    let (v, s) = (vertex.scalp_triangles(), subset.scalp_triangles());
    assert!(
        s.iter().all(|k| v.contains(k)),
        "a subset face is not marked"
    );
    assert!(
        v.len() <= s.len() + s.len() / 10,
        "{} marked, {} in the subset",
        v.len(),
        s.len()
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
