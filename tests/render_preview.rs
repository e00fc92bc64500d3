//! The preview renderer end to end: determinism across runs and thread
//! counts, ramp shading reproducing its control points in the image, the
//! blackbody hue of hot and cool flames, and the written files.

use firehair::grid::{Field, Topology, Transform};
use firehair::render::{
    contact_sheet, render, render_with_strands, RenderParameters, Shading, Volume,
};
use glam::{IVec3, Vec3};

/// One tile of constant fields in front of the camera.
fn cube(temperature: f32, heat: Option<f32>, density: f32) -> Volume {
    let mut topo = Topology::new(Transform::new(0.05, Vec3::ZERO));
    topo.insert_tiles([IVec3::ZERO]);
    let mut v = Volume::new(topo);
    // Background = the constant, so trilinear samples at the tile's faces
    // do not blend toward 0 (which would redden the flame there).
    let constant = |c: f32| {
        let mut f = Field::new(&v.topo, c);
        f.fill(c);
        f
    };
    v.temperature = Some(constant(temperature));
    v.heat = heat.map(constant);
    v.density = Some(constant(density));
    v
}

fn params() -> RenderParameters {
    RenderParameters {
        width: 48,
        height: 32,
        camera_position: Vec3::new(0.175, 0.175, 1.5),
        camera_look_at: Vec3::splat(0.175),
        ..Default::default()
    }
}

#[test]
fn same_frame_twice_and_on_one_or_two_threads() {
    let mut v = cube(1.0, None, 0.5);
    // Some structure so the jitter matters.
    let d = v.density.as_mut().unwrap();
    for (n, x) in d.tiles_mut()[0].iter_mut().enumerate() {
        *x = (n % 7) as f32 * 0.2;
    }
    let p = params();
    let a = render(&v, &p).unwrap();
    let b = render(&v, &p).unwrap();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let c = one.install(|| render(&v, &p).unwrap());
    assert!(a == b && a == c, "renders differ");
    assert!(a.alpha.iter().any(|&x| x > 0.5));
}

#[test]
fn ramp_mode_reproduces_control_point_colours() {
    let p = RenderParameters {
        shading: Shading::Ramp,
        absorption: Vec3::ZERO,
        scattering: Vec3::ZERO,
        ..params()
    };
    for &(u, colour) in p.flame_ramp.points() {
        let v = cube(1.0, Some(u * p.heat_max), 0.0);
        let img = render(&v, &p).unwrap();
        let c = img.emission[16 * 48 + 24];
        // Emission-only: colour × flame density × path length, so the hue is the ramp's.
        let k = c.x / colour.x;
        assert!(
            k > 0.0 && (c - colour * k).abs().max_element() < 1e-4 * k.max(1.0),
            "{u}: {c} vs {colour}"
        );
        println!("ramp point {u}: image {c} = {k:.4} × ramp {colour}");
    }
}

#[test]
fn hotter_flames_render_whiter() {
    let p = RenderParameters {
        absorption: Vec3::ZERO,
        scattering: Vec3::ZERO,
        temperature_offset: 0.0,
        kelvin_per_unit: 1000.0,
        ..params()
    };
    let blue_share = |kelvin: f32| {
        let img = render(
            &cube(kelvin / 1000.0, None, 0.0),
            &RenderParameters {
                emission_intensity: 1000.0 / kelvin,
                ..p.clone()
            },
        )
        .unwrap();
        let c = img.emission[16 * 48 + 24];
        println!("{kelvin} K flame: pixel {c}");
        (c.x / c.element_sum(), c.z / c.element_sum())
    };
    let (r1, b1) = blue_share(1000.0);
    let (r2, b2) = blue_share(3000.0);
    let (r3, b3) = blue_share(6500.0);
    assert!(r1 > r2 && r2 > r3 && b1 <= b2 && b2 < b3);
    assert!(
        (r3 - 1.0 / 3.0).abs() < 0.03 && (b3 - 1.0 / 3.0).abs() < 0.03,
        "6500 K near white"
    );
}

#[test]
fn writes_exr_png_and_contact_sheet() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("render_preview");
    std::fs::create_dir_all(&dir).unwrap();
    let p = params();
    let strand = vec![vec![Vec3::new(0.0, 0.0, 0.5), Vec3::new(0.35, 0.35, 0.5)]];
    let img = render_with_strands(&cube(1.0, None, 0.3), &p, &strand).unwrap();
    assert!(img.strands.iter().any(|s| s.w > 0.9));
    img.write_exr(&dir.join("f.0001.exr")).unwrap();
    img.write_png(&dir.join("f.0001.png")).unwrap();
    let sheet = contact_sheet(&[img.clone(), img.clone(), img.clone()], 2).unwrap();
    assert_eq!((sheet.width, sheet.height), (48, 32));
    sheet.write_png(&dir.join("sheet.png")).unwrap();
    let back = exr::prelude::read_all_flat_layers_from_file(dir.join("f.0001.exr")).unwrap();
    let names: Vec<String> = back.layer_data[0]
        .channel_data
        .list
        .iter()
        .map(|c| c.name.to_string())
        .collect();
    assert!(
        names.contains(&"strands.A".to_string()) && names.contains(&"smoke.R".to_string()),
        "{names:?}"
    );
    // Missing folder: an error, not a panic.
    assert!(img.write_png(&dir.join("missing/x.png")).is_err());
}
