//! The `[pyro]` section: every control of the fire solver, its default, unit
//! and range (thesis §8.3; names follow Houdini's Pyro and Blender's fire).
//!
//! ```
//! use firehair::pyro::{GuideMode, PyroParameters};
//! let p = PyroParameters::default();
//! assert_eq!((p.dissipation, p.shredding, p.ratio), (0.4, 0.02, 1.0));
//! assert_eq!(p.guide_mode, GuideMode::Add);
//! ```

use glam::Vec3;

use crate::{param_enum, parameters};

param_enum! {
    /// How the control field's velocity steers the fire (stage 5).
    pub enum GuideMode {
        /// Add `ratio × weight × control velocity` (thesis §7.2, 1:1).
        Add = "add",
        /// Turn the fire's velocity toward the control direction, keeping its speed (thesis §9.1).
        Direction = "direction",
    }
}

param_enum! {
    /// Advection scheme (Selle et al. 2008 MacCormack by default).
    pub enum Scheme {
        /// MacCormack, correction clamped to the sampled range.
        MacCormack = "maccormack",
        /// MacCormack, semi-Lagrangian where the correction leaves the sampled range.
        MacCormackRevert = "maccormack_revert",
        /// First-order semi-Lagrangian.
        SemiLagrangian = "semi_lagrangian",
    }
}

param_enum! {
    /// Preconditioner of the pressure solve's conjugate gradients.
    pub enum Preconditioner {
        /// Incomplete Cholesky of each tile's block, tiles independent (block-Jacobi).
        TileCholesky = "tile_cholesky",
        /// Diagonal.
        Jacobi = "jacobi",
        /// Multigrid V-cycle over 2× coarser levels (MGPCG, McAdams et al. 2010):
        /// iterations almost independent of the region's size.
        Multigrid = "multigrid",
    }
}

param_enum! {
    /// What happens when the container would exceed `max_active_voxels`.
    pub enum BudgetMode {
        /// Stop the run with an error.
        Error = "error",
        /// Keep the budget's worth of tiles: the fire's own first, then the padding nearest to it.
        Clamp = "clamp",
    }
}

parameters! {
    /// The fire simulation (thesis §8.3).
    section "pyro";
    pub struct PyroParameters {
        /// Edge length of one voxel.
        voxel_size: f32 = 0.01, "m", 0.0005 => 1.0;
        /// Fraction of smoke density removed per second: d ← d·(1 − dissipation)^dt (thesis §8.3.1 default 0.4).
        dissipation: f32 = 0.4, "1/s", 0.0 => 1.0;
        /// Shredding (thesis §8.3.2 default 0.02; Houdini's *Gas Shred* Scale): the velocity change
        /// −shredding·k·∇T per 1/24 s frame, spread over the substeps, ∇T the temperature gradient
        /// in 1/m, k = +1 below `shred_threshold` (gas pushed away from the heat: stretch) and −1
        /// above it (pushed into the heat: squash). A unit temperature step across 2 cm (∇T = 50/m)
        /// at 0.02 changes the velocity by 1 m/s a frame; the pressure solve keeps only its curl,
        /// which tears the flame's edge into streaks and licks.
        shredding: f32 = 0.02, "m²/s", 0.0 => 10.0;
        /// Weight of the control field against the fire's own (thesis 1:1): scales the control
        /// velocity (`add`, `max`), its blend (`set`) and the strand confinement; 0 = no control field.
        ratio: f32 = 1.0, "", 0.0 => 100.0;
        /// How the control field steers the fire: add (thesis) or direction (turn without speeding up).
        guide_mode: GuideMode = GuideMode::Add, "";
        /// Time over which the control velocity is added in full (one frame at 24 fps: Houdini's per-frame add).
        control_time: f32 = 1.0 / 24.0, "s", 0.001 => 10.0;
        /// Advection scheme of every field.
        advection: Scheme = Scheme::MacCormack, "";
        /// CFL number: the largest distance in voxels a value travels per substep, at the
        /// faster of the fire's and the control field's top speed. 4 as in Mantaflow
        /// (Blender's default): MacCormack backtraces stay accurate over a few voxels and
        /// every stage is unconditionally stable, so more substeps buy little.
        cfl: f32 = 4.0, "voxels", 0.05 => 20.0;
        /// Fewest substeps per frame.
        min_substeps: u32 = 1, "", 1 => 100;
        /// Most substeps per frame (Mantaflow's default 4: faster fire overshoots the CFL
        /// a little instead of costing more substeps).
        max_substeps: u32 = 4, "", 1 => 100;
        /// Temperature above which fuel burns.
        ignition_temperature: f32 = 0.1, "", 0.0 => 1000.0;
        /// Fraction of the fuel that burns per second where it is hot enough: fuel ← fuel·e^(−burn_rate·dt).
        burn_rate: f32 = 4.0, "1/s", 0.0 => 1000.0;
        /// Fraction of the burned fuel left in the fuel field (unburned).
        fuel_inefficiency: f32 = 0.0, "", 0.0 => 1.0;
        /// Fraction of the fuel lost per second where it is too cold to burn (temperature at or below
        /// `ignition_temperature`): fuel ← fuel·e^(−cold_fuel_decay·dt), as cooling takes the heat.
        /// Unburned gas mixes into the air below its flammability limit, so fuel left behind a moving
        /// fire fades instead of holding the container's tiles forever. Burning fuel is untouched.
        /// 0 = the thesis (cold fuel lasts until heat reaches it).
        cold_fuel_decay: f32 = 5.0, "1/s", 0.0 => 1000.0;
        /// Temperature added per unit of burned fuel.
        temperature_output: f32 = 1.5, "", 0.0 => 1000.0;
        /// Expansion (divergence target, 1/s) per unit of fuel burned per second.
        gas_release: f32 = 1.0, "", 0.0 => 1000.0;
        /// Smoke density added per unit of burned fuel.
        soot: f32 = 0.0, "", 0.0 => 1000.0;
        /// Time for the flame (and heat) to fall to 1/e once burning stops.
        flame_lifespan: f32 = 0.15, "s", 0.001 => 100.0;
        /// Upward acceleration per unit of temperature above ambient.
        buoyancy_lift: f32 = 0.5, "m/s²", -1000.0 => 1000.0;
        /// Downward acceleration per unit of smoke density.
        smoke_weight: f32 = 0.0, "m/s²", -1000.0 => 1000.0;
        /// Temperature of the surrounding air.
        ambient_temperature: f32 = 0.0, "", -1000.0 => 1000.0;
        /// Direction of buoyancy (up).
        up: Vec3 = Vec3::Y, "", -1.0 => 1.0;
        /// Vorticity confinement strength ε (Fedkiw et al. 2001).
        vorticity: f32 = 0.2, "", 0.0 => 100.0;
        /// Curl-noise turbulence acceleration, scaled by temperature (capped at 1).
        turbulence: f32 = 0.0, "m/s²", 0.0 => 1000.0;
        /// Spatial frequency of the turbulence.
        turbulence_frequency: f32 = 4.0, "1/m", 0.0 => 10000.0;
        /// Seed of the turbulence and disturbance noise.
        seed: u32 = 0, "";
        /// Disturbance: random per-block acceleration that averages to zero over time, scaled by temperature.
        disturbance: f32 = 0.0, "m/s²", 0.0 => 1000.0;
        /// Edge of one disturbance block.
        disturbance_block: u32 = 4, "voxels", 1 => 256;
        /// Temperature below which shredding stretches (pushes down the temperature gradient) and
        /// above which it squashes (pushes up it): Houdini's Temperature Threshold.
        shred_threshold: f32 = 0.5, "", -1000.0 => 1000.0;
        /// Width of the temperature band around `shred_threshold` over which shredding blends from
        /// stretch to squash (Houdini's Threshold Width); 0 = a step.
        shred_width: f32 = 0.2, "", 0.0 => 1000.0;
        /// Fraction of the velocity removed per second: v ← v·e^(−drag·dt).
        drag: f32 = 3.0, "1/s", 0.0 => 1000.0;
        /// Kinematic viscosity (explicit diffusion of velocity).
        viscosity: f32 = 0.0, "m²/s", 0.0 => 10.0;
        /// Relative residual ‖b − Ap‖/‖b‖ at which the pressure solve stops: the divergence
        /// left is this fraction of the divergence before the projection (Mantaflow's
        /// `cgAccuracy`, which Blender's smoke runs at, is 1e-3 too, on its own measure). Warm
        /// started from the last substep's pressure, the default shot takes about 10 iterations
        /// a substep at 1e-3 and 13 at 1e-4, its renders the same to 3e-5 RMS.
        pressure_tolerance: f32 = 1e-3, "", 1e-9 => 0.1;
        /// Preconditioner of the pressure solve.
        pressure_preconditioner: Preconditioner = Preconditioner::Multigrid, "";
        /// Most conjugate-gradient iterations per pressure solve.
        pressure_max_iterations: u32 = 400, "", 1 => 100000;
        /// Fraction of temperature lost per second: T ← T·e^(−cooling·dt).
        cooling: f32 = 5.0, "1/s", 0.0 => 1000.0;
        /// Strand confinement: extra cooling of temperature, flame, heat and fuel, per second, times the
        /// strand mask (0 in the control tubes, 1 beyond `control.mask_outer`): fire that leaves the
        /// hair dies within a few centimetres instead of gathering into a plume. Acts at `ratio`.
        /// 0 = the thesis (no confinement).
        strand_cooling: f32 = 60.0, "1/s", 0.0 => 10000.0;
        /// Strand confinement of smoke: extra dissipation of density, per second, times the strand mask.
        strand_dissipation: f32 = 60.0, "1/s", 0.0 => 10000.0;
        /// Local-contrast sharpening of density and flame (total kept), per substep.
        sharpening: f32 = 0.0, "", 0.0 => 1.0;
        /// Value of density, flame, fuel or temperature that keeps a tile alive (with `padding`
        /// around it); a tile where all four are below it, and no source acts, is retired.
        activation_threshold: f32 = 1e-3, "", 0.0 => 1000.0;
        /// Voxels of padding around live voxels and sources, added to how far the local
        /// flow travels in the substep.
        padding: u32 = 2, "voxels", 0 => 64;
        /// Lower corner of the world box the fire may fill: voxels whose centre lies outside the box
        /// are inactive and hold nothing (tiles that straddle it are partly active).
        bbox_min: Vec3 = Vec3::splat(-10.0), "m";
        /// Upper corner of the world box the fire may fill.
        bbox_max: Vec3 = Vec3::splat(10.0), "m";
        /// Most voxels the container may allocate (whole 8³ tiles).
        max_active_voxels: u64 = 32_000_000, "voxels", 512 => 1e12;
        /// At the budget: stop with an error, or clamp the container to the budget (the padding
        /// farthest from the fire goes first, then the weakest tiles).
        budget_mode: BudgetMode = BudgetMode::Error, "";
    }
}
