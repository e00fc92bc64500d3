//! Pressure projection: a random velocity inside an irregular sparse region
//! (with a sphere collider) becomes divergence-free to the tolerance, and a
//! closed box keeps its smoke.
//! Run `cargo test --test pyro_projection -- --nocapture` for the numbers.

use firehair::grid::neighbours::Neighbours;
use firehair::grid::{offset_to_local, tile_origin, Field, Topology, Transform};
use firehair::pyro::container::centroid;
use firehair::pyro::pcg_projection::{project, Preconditioner, Projection, ProjectionScratch};
use firehair::pyro::poisson::{divergence, Cells};
use firehair::pyro::scratch::PyroScratch;
use firehair::pyro::{Collider, PyroParameters, PyroSolver, PyroState, Sources, SphereCollider};
use firehair::tools::noise::random01;
use glam::{IVec3, Vec3};

fn norm(f: &Field<f32>) -> f64 {
    f.tiles()
        .iter()
        .flatten()
        .map(|&v| (v as f64).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// The irregular region of tiles: a (5×4×4)·`scale` block with a
/// pseudo-random ~30 % of tiles missing, a random velocity in [−1, 1]³ and
/// a sphere collider (scaled with the region).
fn irregular(scale: i32, holes: bool) -> (Topology, Field<Vec3>, SphereCollider) {
    let mut topo = Topology::new(Transform::new(0.05, Vec3::ZERO));
    let (nx, ny, nz) = (5 * scale, 4 * scale, 4 * scale);
    let tiles: Vec<IVec3> = (0..nx * ny * nz)
        .map(|i| IVec3::new(i % nx, (i / nx) % ny, i / (nx * ny)))
        .filter(|t| {
            !holes
                || random01(7, (t.x * 16 * scale * scale + t.y * 4 * scale + t.z) as u64) > 0.3
                || *t == IVec3::new(2, 2, 2) * scale
        })
        .collect();
    topo.insert_tiles(tiles);
    let mut vel = Field::new(&topo, Vec3::ZERO);
    for (s, t) in vel.tiles_mut().iter_mut().enumerate() {
        for (n, v) in t.iter_mut().enumerate() {
            let id = ((s * 512 + n) * 3) as u64;
            *v = Vec3::new(random01(1, id), random01(1, id + 1), random01(1, id + 2)) * 2.0
                - Vec3::ONE;
        }
    }
    let sphere = SphereCollider {
        centre: Vec3::splat(0.8 * scale as f32),
        radius: 0.2 * scale as f32,
        velocity: Vec3::new(0.3, 0.0, 0.0),
    };
    (topo, vel, sphere)
}

#[test]
fn multigrid_needs_fewer_iterations_than_tile_cholesky_and_scales() {
    let tol = 1e-4;
    let mut mg_iterations = Vec::new();
    for (scale, holes) in [(1, true), (1, false), (2, false), (4, false)] {
        let (topo, vel, sphere) = irregular(scale, holes);
        let colliders: [&dyn Collider; 1] = [&sphere];
        let nb = Neighbours::new(&topo);
        let cells = Cells::classify(&topo, &nb, &colliders);
        // Gas release in a ball (smooth, like a burning fire): low
        // frequencies dominate, which block-Jacobi cannot reach quickly.
        let mut target = Field::new(&topo, 0.0f32);
        let (c, rad) = (Vec3::new(0.5, 0.6, 0.5) * scale as f32, 0.3 * scale as f32);
        let coords = topo.coords().to_vec();
        for (s, t) in target.tiles_mut().iter_mut().enumerate() {
            for (n, v) in t.iter_mut().enumerate() {
                let w = topo
                    .transform
                    .index_to_world(tile_origin(coords[s]) + offset_to_local(n));
                *v = (1.0 - (w - c).length() / rad).max(0.0) * 50.0;
            }
        }
        let mut s = PyroScratch::copies(&target);
        let mut work = ProjectionScratch::default();
        let mut run = |preconditioner| {
            let solve = Projection {
                topo: &topo,
                neighbours: &nb,
                cells: &cells,
                colliders: &colliders,
                target: &target,
                tolerance: tol,
                max_iterations: 5000,
                preconditioner,
            };
            project(
                &solve,
                &mut vel.clone(),
                &mut Field::new(&topo, 0.0f32),
                &mut s,
                &mut work,
            )
        };
        // (Jacobi is left out at ×4: hundreds of iterations on 2.5 M unknowns.)
        let j = (scale < 4).then(|| run(Preconditioner::Jacobi));
        let [c, m] = [Preconditioner::TileCholesky, Preconditioner::Multigrid].map(&mut run);
        println!(
            "region ×{scale}{}: {} tiles, {} unknowns; CG iterations to {tol:.0e}: Jacobi {}, tile Cholesky {}, multigrid {} (residual {:.2e}); multigrid {} bytes ({:.2} per voxel)",
            if holes { " with holes" } else { "" },
            topo.len(),
            m.unknowns,
            j.map_or("-".to_string(), |j| j.iterations.to_string()),
            c.iterations,
            m.iterations,
            m.residual,
            work.multigrid.bytes(),
            work.multigrid.bytes() as f64 / topo.active_voxels() as f64
        );
        assert!(m.residual <= tol && c.residual <= tol);
        assert!(j.is_none_or(|j| j.residual <= tol && c.iterations < j.iterations));
        assert!(m.iterations < c.iterations, "{m:?} {c:?}");
        mg_iterations.push(m.iterations);
    }
    // 64× the unknowns: tile Cholesky's count grows like the region's
    // width; multigrid's barely moves.
    let (first, last) = (mg_iterations[1], *mg_iterations.last().unwrap());
    assert!(last <= first + first / 2 + 2, "{mg_iterations:?}");
}

#[test]
fn random_velocity_in_an_irregular_region_is_made_divergence_free() {
    let (topo, mut vel, sphere) = irregular(1, true);
    let colliders: [&dyn Collider; 1] = [&sphere];
    let nb = Neighbours::new(&topo);
    let cells = Cells::classify(&topo, &nb, &colliders);
    let mut div = Field::new(&topo, 0.0f32);
    divergence(&topo, &nb, &cells, &vel, &mut div);
    let before = norm(&div);
    let mut p = Field::new(&topo, 0.0f32);
    let target = p.clone();
    let mut s = PyroScratch::copies(&p);
    let tol = 1e-4;
    let mut work = ProjectionScratch::default();
    let mut vel_jacobi = vel.clone();
    let solve = |preconditioner| Projection {
        topo: &topo,
        neighbours: &nb,
        cells: &cells,
        colliders: &colliders,
        target: &target,
        tolerance: tol,
        max_iterations: 2000,
        preconditioner,
    };
    let rj = project(
        &solve(Preconditioner::Jacobi),
        &mut vel_jacobi,
        &mut p.clone(),
        &mut s,
        &mut work,
    );
    let r = project(
        &solve(Preconditioner::TileCholesky),
        &mut vel,
        &mut p,
        &mut s,
        &mut work,
    );
    println!(
        "CG iterations: Jacobi {}, tile incomplete Cholesky {}",
        rj.iterations, r.iterations
    );
    assert!(
        rj.residual <= tol && r.iterations <= rj.iterations,
        "{rj:?} {r:?}"
    );
    divergence(&topo, &nb, &cells, &vel, &mut div);
    let after = norm(&div);
    let max_after = div
        .tiles()
        .iter()
        .flatten()
        .fold(0.0f32, |m, v| m.max(v.abs()));
    // Solid faces carry the collider velocity.
    let inside = topo.transform.world_to_voxel(sphere.centre);
    let face = vel.get(&topo, inside);
    println!(
        "projection: {} tiles, {} unknowns, {} CG iterations, residual {:.2e}, ‖div‖ {:.3e} → {:.3e} (ratio {:.2e}), max |div| {:.2e} 1/s",
        topo.len(), r.unknowns, r.iterations, r.residual, before, after, after / before, max_after
    );
    assert!(r.residual <= tol, "{r:?}");
    assert!(
        after / before < 3.0 * tol as f64,
        "ratio {}",
        after / before
    );
    assert!((face.x - 0.3).abs() < 1e-6 && face.y.abs() < 1e-6, "{face}");
}

/// Solid everywhere outside an axis-aligned box: a closed container.
struct BoxWalls {
    lo: Vec3,
    hi: Vec3,
}

impl Collider for BoxWalls {
    fn signed_distance(&self, p: Vec3) -> f32 {
        // Positive inside the box (fluid), negative outside (wall).
        (p - self.lo).min(self.hi - p).min_element()
    }
    fn velocity(&self, _: Vec3) -> Vec3 {
        Vec3::ZERO
    }
}

/// The voxels of `topo` whose centres lie inside `walls` (solid), by world position.
fn is_solid(walls: &BoxWalls, topo: &Topology, ijk: IVec3) -> bool {
    walls.signed_distance(topo.transform.index_to_world(ijk)) < 0.0
}

/// Largest |face velocity| on the faces between a fluid and a solid cell
/// (the flux through the walls) and how many such faces there are.
fn wall_flux(state: &PyroState, walls: &BoxWalls) -> (f32, usize) {
    let topo = &state.topo;
    let (mut worst, mut faces) = (0.0f32, 0);
    for (s, &c) in topo.coords().iter().enumerate() {
        for n in 0..512 {
            let ijk = tile_origin(c) + offset_to_local(n);
            for a in 0..3 {
                // Component a of voxel ijk sits on the face between ijk − eₐ and ijk.
                let behind = ijk - IVec3::AXES[a];
                if topo.slot(firehair::grid::tile_of(behind)).is_none() {
                    continue;
                }
                if is_solid(walls, topo, ijk) != is_solid(walls, topo, behind) {
                    faces += 1;
                    worst = worst.max(state.vel.tiles()[s][n][a].abs());
                }
            }
        }
    }
    (worst, faces)
}

/// ‖∇·u − target‖₂ over the fluid cells (the projection's own classification).
fn fluid_divergence(state: &PyroState, colliders: &[&dyn Collider]) -> f64 {
    let nb = Neighbours::new(&state.topo);
    let cells = Cells::classify(&state.topo, &nb, colliders);
    let mut div = Field::new(&state.topo, 0.0f32);
    divergence(&state.topo, &nb, &cells, &state.vel, &mut div);
    let mut sum = 0.0f64;
    for (s, t) in div.tiles().iter().enumerate() {
        for (n, &d) in t.iter().enumerate() {
            if cells.fluid[s].get(n) {
                sum += ((d - state.divergence.tiles()[s][n]) as f64).powi(2);
            }
        }
    }
    sum.sqrt()
}

/// Smoke in the fluid cells and in the walls.
fn smoke(state: &PyroState, walls: &BoxWalls) -> (f64, f64) {
    let (mut fluid, mut wall) = (0.0f64, 0.0f64);
    for (s, &c) in state.topo.coords().iter().enumerate() {
        for n in 0..512 {
            let ijk = tile_origin(c) + offset_to_local(n);
            let d = state.density.tiles()[s][n] as f64;
            if is_solid(walls, &state.topo, ijk) {
                wall += d;
            } else {
                fluid += d;
            }
        }
    }
    (fluid, wall)
}

/// A closed box of hot smoke: buoyancy lifts it against the lid, the
/// projection keeps the flow divergence-free, and nothing leaves. Checked
/// every substep: (1) no flux through the walls (every fluid–wall face
/// carries the walls' zero velocity), (2) ‖∇·u‖ on the fluid cells is at
/// most the pressure tolerance times the unprojected field's (the same
/// state stepped by a twin solver allowed no CG iteration), (3) the smoke
/// stays inside (the walls hold none) and its mass changes only by the
/// advection's non-conservation (bound below).
#[test]
fn closed_box_of_hot_smoke_keeps_its_smoke_and_stays_divergence_free() {
    let params = PyroParameters {
        voxel_size: 0.05,
        dissipation: 0.0,
        cooling: 0.0,
        buoyancy_lift: 8.0,
        ..Default::default()
    };
    let mut state = PyroState::new(Transform::new(0.05, Vec3::ZERO));
    state.insert_tiles((0..27).map(|i| IVec3::new(i % 3, (i / 3) % 3, i / 9)));
    let coords = state.topo.coords().to_vec();
    let walls = BoxWalls {
        lo: Vec3::splat(0.1),
        hi: Vec3::splat(1.1),
    };
    // A hot smoke ball below the middle of the box (voxels 0..23, walls
    // outside 0.1..1.1 m), none in the walls.
    for (s, &c) in coords.iter().enumerate() {
        for n in 0..512 {
            let ijk = tile_origin(c) + offset_to_local(n);
            let r = (ijk.as_vec3() - Vec3::new(12.0, 8.0, 12.0)).length();
            let v = if is_solid(&walls, &state.topo, ijk) {
                0.0
            } else {
                (-(r * r) / 12.0).exp()
            };
            state.density.tiles_mut()[s][n] = v;
            state.temperature.tiles_mut()[s][n] = v;
        }
    }
    let colliders: [&dyn Collider; 1] = [&walls];
    let mut solver = PyroSolver::new(&params);
    solver.resize_container = false;
    let mut unprojected = PyroSolver::new(&PyroParameters {
        pressure_max_iterations: 0,
        ..params.clone()
    });
    unprojected.resize_container = false;
    let sources = Sources::empty(state.topo.transform);
    let (m0, w0) = smoke(&state, &walls);
    assert_eq!(w0, 0.0);
    let steps = 24;
    let dt = 1.0 / 48.0;
    let (mut worst_flux, mut worst_ratio, mut worst_wall_smoke) = (0.0f32, 0.0f64, 0.0f64);
    let mut top_speed = 0.0f32;
    for _ in 0..steps {
        let mut twin = state.clone();
        twin.pressure.fill(0.0);
        unprojected
            .step(&mut twin, &sources, &colliders, dt)
            .unwrap();
        let r = solver.step(&mut state, &sources, &colliders, dt).unwrap();
        top_speed = top_speed.max(r.max_speed);
        let (flux, faces) = wall_flux(&state, &walls);
        assert!(faces > 6 * 20 * 20, "{faces} wall faces");
        worst_flux = worst_flux.max(flux);
        let (before, after) = (
            fluid_divergence(&twin, &colliders),
            fluid_divergence(&state, &colliders),
        );
        assert!(before > 0.0);
        worst_ratio = worst_ratio.max(after / before);
        worst_wall_smoke = worst_wall_smoke.max(smoke(&state, &walls).1);
    }
    let (m1, _) = smoke(&state, &walls);
    let rel = (m1 - m0) / m0;
    let lift = centroid(&state.topo, &state.density).unwrap().y;
    println!(
        "closed box, {steps} steps of {dt:.4} s: top speed {top_speed:.3} m/s, smoke centroid at y = {lift:.3} m; \
         largest wall-face speed {worst_flux:.2e} m/s; ‖div u‖/‖div u*‖ at most {worst_ratio:.2e} (tolerance {:.0e}); \
         smoke in the walls at most {worst_wall_smoke:.2e}; fluid smoke {m0:.4} → {m1:.4} ({:+.3}%)",
        params.pressure_tolerance,
        100.0 * rel
    );
    // Every check is reported, not only the first that fails.
    let checks = [
        // The fire moved: a still box would pass with every stage idle.
        (top_speed > 0.3, "the smoke barely moved"),
        (worst_flux == 0.0, "flux through the walls"),
        (
            worst_ratio <= params.pressure_tolerance as f64,
            "divergence above the tolerance",
        ),
        (worst_wall_smoke == 0.0, "smoke got into the walls"),
        (
            rel.abs() <= MASS_BOUND,
            "smoke mass changed beyond the bound",
        ),
    ];
    let failed: Vec<&str> = checks.iter().filter(|c| !c.0).map(|c| c.1).collect();
    assert!(failed.is_empty(), "{failed:?}");
}

/// Smoke mass change allowed in the closed box. With no sources, no
/// dissipation or sharpening and walls that hold none, only the advection
/// scheme changes the total: clamped MacCormack is not conservative, and
/// `pyro_advection` bounds its error at 2 % for a blob of this size carried
/// 24 voxels or a quarter turn (measured there 0.5–0.9 %); here the smoke
/// travels less than that in 24 steps (measured −0.58 %).
const MASS_BOUND: f64 = 0.02;
