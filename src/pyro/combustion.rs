//! Combustion (thesis §2.6, after Houdini's Pyro and Nguyen et al. 2002):
//! where fuel > 0 and temperature > `ignition_temperature`, a fraction of the
//! fuel burns: `burned = fuel·(1 − e^(−burn_rate·dt))`, so unimpeded fuel
//! decays as `fuel₀·e^(−burn_rate·t)` whatever the substep count.
//!
//! The burned fuel then: leaves the fuel field except for
//! `fuel_inefficiency` of it; heats (`temperature_output` per unit); expands
//! (divergence target `gas_release·burned/dt`, burning gas pushes outward);
//! makes soot (`soot` per unit into density); and feeds the emissive `flame`
//! (Blender: flame += burned) and Houdini's `heat` (1 where burning); both
//! fade as e^(−t/flame_lifespan) once burning stops.
//!
//! ```
//! use firehair::pyro::combustion::burned;
//! use firehair::pyro::PyroParameters;
//! let p = PyroParameters::default();
//! assert_eq!(burned(&p, 1.0, 0.0, 1.0), 0.0); // too cold
//! let b = burned(&p, 1.0, 1.0, 1.0);
//! assert!((b - (1.0 - (-p.burn_rate).exp())).abs() < 1e-6);
//! ```

use rayon::prelude::*;

use crate::pyro::{PyroParameters, PyroState};

/// Fuel burned in one voxel over `dt`.
#[inline]
pub fn burned(p: &PyroParameters, fuel: f32, temperature: f32, dt: f32) -> f32 {
    if fuel > 0.0 && temperature > p.ignition_temperature {
        fuel * (1.0 - (-p.burn_rate * dt).exp())
    } else {
        0.0
    }
}

/// Burns the fuel of every voxel; sets the divergence target. Returns the
/// total fuel burned (per-tile sums in slot order).
pub fn combust(p: &PyroParameters, state: &mut PyroState, dt: f32) -> f64 {
    let decay = (-dt / p.flame_lifespan).exp();
    let keep = 1.0 - p.fuel_inefficiency;
    let per_tile: Vec<f64> = state
        .fuel
        .tiles_mut()
        .par_iter_mut()
        .zip(state.temperature.tiles_mut().par_iter_mut())
        .zip(state.density.tiles_mut().par_iter_mut())
        .zip(state.flame.tiles_mut().par_iter_mut())
        .zip(state.heat.tiles_mut().par_iter_mut())
        .zip(state.divergence.tiles_mut().par_iter_mut())
        .map(|(((((fu, te), de), fl), he), dv)| {
            let mut total = 0.0f64;
            for n in 0..fu.len() {
                let b = burned(p, fu[n], te[n], dt);
                fu[n] -= b * keep;
                te[n] += p.temperature_output * b;
                de[n] += p.soot * b;
                fl[n] = fl[n] * decay + b;
                he[n] = if b > 0.0 { 1.0 } else { he[n] * decay };
                dv[n] = if dt > 0.0 {
                    p.gas_release * b / dt
                } else {
                    0.0
                };
                total += b as f64;
            }
            total
        })
        .collect();
    per_tile.iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Transform;
    use glam::{IVec3, Vec3};

    #[test]
    fn burning_follows_the_exponential_law_and_releases_products() {
        let p = PyroParameters {
            soot: 0.1,
            ..Default::default()
        };
        let mut s = PyroState::new(Transform::new(0.1, Vec3::ZERO));
        s.insert_tiles([IVec3::ZERO]);
        s.fuel.fill(1.0);
        s.temperature.fill(1.0);
        let dt = 0.01;
        let mut total = 0.0;
        for _ in 0..100 {
            total += combust(&p, &mut s, dt);
        }
        let f = s.fuel.get(&s.topo, IVec3::ZERO);
        let expect = (-p.burn_rate * 1.0).exp();
        assert!((f - expect).abs() / expect < 1e-4, "{f} vs {expect}");
        assert!((total / 512.0 - (1.0 - expect) as f64).abs() < 1e-4);
        assert_eq!(s.heat.get(&s.topo, IVec3::ZERO), 1.0);
        assert!(s.density.get(&s.topo, IVec3::ZERO) > 0.0);
    }
}
