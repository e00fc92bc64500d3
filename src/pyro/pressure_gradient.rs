//! The last step of a pressure projection ([`super::pcg_projection`]):
//! u −= ∇p on every face next to a fluid cell and away from solids, with
//! p = 0 in air. A tile with no solid in it or behind it (−x, −y, −z)
//! finds each face's other cell by offset arithmetic
//! ([`subtract_gradient_open`]); the others look each one up
//! ([`subtract_gradient_lookup`]); both give the same bits.

use glam::Vec3;

use crate::grid::neighbours::Neighbours;
use crate::grid::par::par_tiles;
use crate::grid::{offset_to_local, Field, Topology};
use crate::pyro::poisson::Cells;

/// u −= ∇p on faces next to a fluid cell and away from solids (p = 0 in air).
pub fn subtract_gradient(
    topo: &Topology,
    nb: &Neighbours,
    cells: &Cells,
    vel: &mut Field<Vec3>,
    p: &Field<f32>,
) {
    let inv_dx = 1.0 / topo.transform.voxel_size;
    par_tiles(topo, vel, |s, _, tile| {
        let ns = nb.of(s);
        let behind = [ns[1], ns[3], ns[5]];
        if cells.solid[s].is_empty()
            && behind
                .iter()
                .all(|&t| t != u32::MAX && cells.solid[t as usize].is_empty())
        {
            subtract_gradient_open(cells, s, behind, tile, p, inv_dx);
        } else {
            subtract_gradient_lookup(nb, cells, s, tile, p, inv_dx);
        }
    });
}

/// [`subtract_gradient`] on tile `s` with a neighbour lookup per face.
fn subtract_gradient_lookup(
    nb: &Neighbours,
    cells: &Cells,
    s: usize,
    tile: &mut [Vec3; 512],
    p: &Field<f32>,
    inv_dx: f32,
) {
    for (n, v) in tile.iter_mut().enumerate() {
        if cells.solid[s].get(n) {
            continue;
        }
        let l = offset_to_local(n);
        let here_fluid = cells.fluid[s].get(n);
        let p1 = if here_fluid { p.tiles()[s][n] } else { 0.0 };
        for a in 0..3 {
            let at = nb.step(s, l, 2 * a + 1);
            if cells.is_solid(at) {
                continue;
            }
            let other_fluid = cells.is_fluid(at);
            if !here_fluid && !other_fluid {
                continue;
            }
            let p0 = match at {
                Some((s2, o2)) if other_fluid => p.tiles()[s2][o2],
                _ => 0.0,
            };
            v[a] -= (p1 - p0) * inv_dx;
        }
    }
}

/// [`subtract_gradient`] on tile `s` when neither it nor its −x, −y, −z
/// neighbours `behind` (all allocated) hold a solid: the face's other cell
/// is found by offset arithmetic instead of a lookup per face.
fn subtract_gradient_open(
    cells: &Cells,
    s: usize,
    behind: [u32; 3],
    tile: &mut [Vec3; 512],
    p: &Field<f32>,
    inv_dx: f32,
) {
    let fl = &cells.fluid;
    let [bx, by, bz] = behind.map(|t| t as usize);
    let p = p.tiles();
    for i in 0..8 {
        for j in 0..8 {
            let n0 = i * 64 + j * 8;
            let x = if i > 0 {
                (s, n0 - 64)
            } else {
                (bx, 448 + j * 8)
            };
            let y = if j > 0 {
                (s, n0 - 8)
            } else {
                (by, i * 64 + 56)
            };
            for k in 0..8 {
                let n = n0 + k;
                let z = if k > 0 { (s, n - 1) } else { (bz, n0 + 7) };
                let here_fluid = fl[s].get(n);
                let p1 = if here_fluid { p[s][n] } else { 0.0 };
                let v = &mut tile[n];
                for (a, (t, o)) in [(x.0, x.1 + k), (y.0, y.1 + k), z].into_iter().enumerate() {
                    let other_fluid = fl[t].get(o);
                    if !here_fluid && !other_fluid {
                        continue;
                    }
                    let p0 = if other_fluid { p[t][o] } else { 0.0 };
                    v[a] -= (p1 - p0) * inv_dx;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    // 4³ tiles with a sphere inside and random velocities and pressures.
    use crate::pyro::poisson::tests::setup;

    #[test]
    fn open_tile_gradient_matches_the_lookups() {
        let (topo, nb, cells, vel, p) = setup();
        let mut open = 0;
        for s in 0..topo.len() {
            let ns = nb.of(s);
            let behind = [ns[1], ns[3], ns[5]];
            let clear = cells.solid[s].is_empty()
                && behind
                    .iter()
                    .all(|&t| t != u32::MAX && cells.solid[t as usize].is_empty());
            if !clear {
                continue;
            }
            open += 1;
            let (mut a, mut b) = (vel.tiles()[s], vel.tiles()[s]);
            subtract_gradient_open(&cells, s, behind, &mut a, &p, 10.0);
            subtract_gradient_lookup(&nb, &cells, s, &mut b, &p, 10.0);
            assert!(a
                .iter()
                .zip(&b)
                .all(|(x, y)| x.to_array().map(f32::to_bits) == y.to_array().map(f32::to_bits)));
            assert!(a != vel.tiles()[s], "the gradient changed the tile");
        }
        assert!(open > 4 && open < 27, "{open} open tiles");
    }
}
