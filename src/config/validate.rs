//! Range checks: every message names the file, the key and the allowed range.

use super::spec::*;
use crate::error::ConfigError;
use std::path::Path;

struct Check<'a> {
    file: &'a Path,
}

impl Check<'_> {
    fn range(&self, key: &str, value: impl std::fmt::Display, allowed: &str) -> ConfigError {
        ConfigError::Range {
            file: self.file.to_path_buf(),
            key: key.to_string(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        }
    }
    fn key(&self, key: &str, message: impl Into<String>) -> ConfigError {
        ConfigError::Key {
            file: self.file.to_path_buf(),
            key: key.to_string(),
            message: message.into(),
        }
    }
    fn positive(&self, key: &str, v: Option<f64>) -> Result<(), ConfigError> {
        match v {
            Some(x) if !(x.is_finite() && x > 0.0) => Err(self.range(key, x, "> 0 (finite)")),
            _ => Ok(()),
        }
    }
    fn within(&self, key: &str, v: Option<f64>, lo: f64, hi: f64) -> Result<(), ConfigError> {
        match v {
            Some(x) if !(x.is_finite() && x >= lo && x <= hi) => {
                Err(self.range(key, x, &format!("{lo} to {hi}")))
            }
            _ => Ok(()),
        }
    }
    fn count(&self, key: &str, v: Option<usize>, lo: usize, hi: usize) -> Result<(), ConfigError> {
        match v {
            Some(x) if x < lo || x > hi => Err(self.range(key, x, &format!("{lo} to {hi}"))),
            _ => Ok(()),
        }
    }
    fn unused(&self, kind: &str, keys: &[(&str, bool)]) -> Result<(), ConfigError> {
        for (k, given) in keys {
            if *given {
                return Err(self.key(
                    &format!("scene.{k}"),
                    format!("not used by scene kind `{kind}`"),
                ));
            }
        }
        Ok(())
    }
}

pub fn validate(spec: &EnsembleSpec, file: &Path) -> Result<(), ConfigError> {
    let c = Check { file };
    time(&c, spec)?;
    integrator_and_ensemble(&c, spec)?;
    model(&c, spec)?;
    let s = &spec.scene;
    let channel_keys = [
        ("dimension", s.dimension.is_some()),
        ("nx", s.nx.is_some()),
        ("width", s.width.is_some()),
        ("length", s.length.is_some()),
        ("depth", s.depth.is_some()),
        ("body_force", s.body_force.is_some()),
        ("density", s.density.is_some()),
        ("viscosity", s.viscosity.is_some()),
        ("sound_speed", s.sound_speed.is_some()),
        ("h_over_dx", s.h_over_dx.is_some()),
        ("kernel", s.kernel.is_some()),
        ("eta_over_h", s.eta_over_h.is_some()),
        ("reynolds", s.reynolds.is_some()),
        ("initial", s.initial.is_some()),
        ("viscous_form", s.viscous_form.is_some()),
        ("wall_beta_max", s.wall_beta_max.is_some()),
        ("pair_viscosity", s.pair_viscosity.is_some()),
        ("background_pressure", s.background_pressure.is_some()),
        ("transport_pressure", s.transport_pressure.is_some()),
        ("density_diffusion", s.density_diffusion.is_some()),
    ];
    let homogeneous_keys = [
        ("particles", s.particles.is_some()),
        ("k", s.k.is_some()),
        ("omega", s.omega.is_some()),
        ("shear_rate", s.shear_rate.is_some()),
        ("epsilon_equation", s.epsilon_equation.is_some()),
    ];
    match s.kind {
        SceneKind::Poiseuille => {
            c.unused("poiseuille", &homogeneous_keys)?;
            channel(&c, spec)
        }
        kind => {
            c.unused("homogeneous", &channel_keys)?;
            homogeneous(&c, spec, kind)
        }
    }
}

/// `[time]` and the checkpoint interval.
fn time(c: &Check, spec: &EnsembleSpec) -> Result<(), ConfigError> {
    let t = &spec.time;
    c.positive("time.end", Some(t.end))?;
    if t.output_times.is_some() && t.output_every.is_some() {
        return Err(c.key(
            "time.output_every",
            "give either time.output_times or time.output_every, not both",
        ));
    }
    if let Some(times) = &t.output_times {
        if times.is_empty() {
            return Err(c.key("time.output_times", "empty list"));
        }
        for &x in times {
            if !(x.is_finite() && x > 0.0 && x <= t.end) {
                return Err(c.range(
                    "time.output_times",
                    x,
                    &format!("> 0 and <= time.end = {}", t.end),
                ));
            }
        }
    }
    c.positive("time.output_every", t.output_every)?;
    if let Some(e) = t.output_every {
        if e > t.end {
            return Err(c.range("time.output_every", e, &format!("<= time.end = {}", t.end)));
        }
        if t.end / e > 100_000.0 {
            return Err(c.range("time.output_every", e, "at most 100000 outputs"));
        }
        // The outputs must land on time.end: an interval that does not divide it would
        // stop the run early.
        let k = t.end / e;
        if (k - k.round()).abs() > 1e-9 * k.max(1.0) {
            // The nearest divisors on either side with at most 3 significant digits.
            let short = |v: f64| {
                let m = 10f64.powi(2 - v.log10().floor() as i32);
                ((v * m).round() / m - v).abs() <= 1e-12 * v
            };
            let divisors: Vec<f64> = (1..=(4.0 * k) as usize + 4)
                .map(|n| t.end / n as f64)
                .filter(|&v| short(v))
                .collect();
            let fine = divisors
                .iter()
                .copied()
                .filter(|&v| v < e)
                .fold(0.0, f64::max);
            let coarse = divisors
                .iter()
                .copied()
                .filter(|&v| v > e)
                .fold(t.end, f64::min);
            return Err(c.range(
                "time.output_every",
                e,
                &format!(
                    "a divisor of time.end = {} (with {e} the last output would be {}), e.g. {} or {}",
                    t.end,
                    crate::io::plot::short(k.floor() * e),
                    crate::io::plot::short(fine),
                    crate::io::plot::short(coarse)
                ),
            ));
        }
    }
    Ok(())
}

/// `[integrator]` and `[ensemble]`.
fn integrator_and_ensemble(c: &Check, spec: &EnsembleSpec) -> Result<(), ConfigError> {
    c.positive("output.checkpoint_every", spec.output.checkpoint_every)?;
    c.positive("integrator.dt", spec.integrator.dt)?;
    c.within("integrator.cfl", Some(spec.integrator.cfl), 1e-6, 1.0)?;
    if let Some(h) = spec.integrator.brownian_step {
        c.positive("integrator.brownian_step", Some(h))?;
        if matches!(
            spec.members(),
            MemberKind::SphChannel | MemberKind::EddyViscosityOde
        ) {
            return Err(c.key(
                "integrator.brownian_step",
                "only for members with noise (a Langevin model): this run draws no random numbers",
            ));
        }
        let Some(dt) = spec.integrator.dt else {
            return Err(c.key(
                "integrator.brownian_step",
                "needs integrator.dt: the run steps at dt = brownian_step / 2^L",
            ));
        };
        if crate::choice::refinement(h, dt).is_none() {
            return Err(c.range(
                "integrator.brownian_step",
                h,
                &format!(
                    "integrator.dt x 2^L with L = 0 to {} (integrator.dt = {dt})",
                    crate::choice::MAX_REFINE
                ),
            ));
        }
    }
    let e = &spec.ensemble;
    c.count("ensemble.members", Some(e.members), 1, 1_000_000)?;
    c.count("ensemble.first_member", Some(e.first_member), 0, 10_000_000)?;
    // Members 0..store_members of the whole ensemble keep their particles: a run or shard
    // stores those in its range, so the shards of one ensemble share the value.
    c.count(
        "ensemble.store_members",
        Some(e.store_members),
        0,
        1_000_000,
    )?;

    Ok(())
}

/// What a scheme cannot serve, and the model card's constants on any scene.
fn model(c: &Check, spec: &EnsembleSpec) -> Result<(), ConfigError> {
    let m = &spec.model;
    if spec.integrator.scheme == Some(crate::choice::Scheme::Exponential) {
        if let Some(why) = spec.no_linear_part() {
            return Err(c.range(
                "integrator.scheme",
                "\"exponential\"",
                &format!(
                    "{} or \"euler-maruyama\": {why}",
                    if spec.no_positions().is_none() {
                        "\"kick-drift-kick\" (default), \"weak2\""
                    } else {
                        "\"weak2\" (default)"
                    }
                ),
            ));
        }
    }
    if spec.integrator.scheme == Some(crate::choice::Scheme::KickDriftKick) {
        if let Some(why) = spec.no_positions() {
            return Err(c.range(
                "integrator.scheme",
                "\"kick-drift-kick\"",
                &format!("\"exponential\", \"weak2\" or \"euler-maruyama\": {why}"),
            ));
        }
    }
    match m.c0 {
        Some(C0Spec::Value(x)) if !(x.is_finite() && x >= 0.0) => {
            return Err(c.range("model.c0", x, "\"consistent\" or a number >= 0"))
        }
        _ => {}
    }
    c.positive("model.c1", m.c1)?;
    c.within("model.c2", m.c2, 0.0, 1.0)?;
    c.positive("model.c_mu", m.c_mu)?;
    c.positive("model.mixing_length", m.mixing_length)?;
    c.positive("model.ceps1", m.ceps1)?;
    c.positive("model.ceps2", m.ceps2)?;

    Ok(())
}

/// A channel scene (`poiseuille`): its geometry and fluid, then the GLM's, the
/// turbulent channels' or the laminar channel's keys, in that order (the first error
/// found is the one reported).
fn channel(c: &Check, spec: &EnsembleSpec) -> Result<(), ConfigError> {
    let (s, m, e) = (&spec.scene, &spec.model, &spec.ensemble);
    channel_scene(c, spec)?;
    let turbulent = m.variant != Variant::Laminar;
    let glm = spec.glm_channel();
    if glm {
        glm_channel(c, spec)?;
    } else {
        for (key, given) in glm_keys(m) {
            if given {
                return Err(c.key(
                    key,
                    format!(
                        "only used by the GLM on SPH particles (model.variant = {})",
                        langevin_names(&[])
                    ),
                ));
            }
        }
    }
    if m.eddy_gradient.is_some() && m.variant != Variant::EddyViscosity {
        return Err(c.key(
            "model.eddy_gradient",
            "only used by the eddy-viscosity channel (model.variant = \"eddy-viscosity\")",
        ));
    }
    if s.viscous_form == Some(crate::choice::ViscousForm::MorrisCorrected)
        && m.variant != Variant::EddyViscosity
    {
        return Err(c.range(
            "scene.viscous_form",
            "\"morris-corrected\"",
            "`morris` or `monaghan` unless model.variant = \"eddy-viscosity\" (the correction is eq. 7's velocity gradient, which only the eddy-viscosity channel computes)",
        ));
    }
    if turbulent {
        turbulent_channel(c, spec, glm)?;
    } else {
        laminar_channel(c, spec)?;
    }
    if e.members != 1 && !glm {
        let which = if turbulent {
            "the eddy-viscosity model"
        } else {
            "a laminar scene"
        };
        return Err(c.range(
            "ensemble.members",
            e.members,
            &format!("1 for {which} (no noise: every member would be the same)"),
        ));
    }
    // What only the built scene decides (the wall function's first layer, a
    // given dt against the scheme's stable step) is checked by `run::resolve`.
    Ok(())
}

/// The channel's geometry, fluid and pressure keys.
fn channel_scene(c: &Check, spec: &EnsembleSpec) -> Result<(), ConfigError> {
    let (s, m) = (&spec.scene, &spec.model);
    c.count("scene.dimension", s.dimension, 2, 3)?;
    c.count("scene.nx", s.nx, 4, 4000)?;
    c.positive("scene.width", s.width)?;
    c.positive("scene.length", s.length)?;
    c.positive("scene.depth", s.depth)?;
    c.positive("scene.density", s.density)?;
    c.positive("scene.viscosity", s.viscosity)?;
    c.positive("scene.sound_speed", s.sound_speed)?;
    c.within("scene.h_over_dx", s.h_over_dx, 1.0, 3.0)?;
    c.within("scene.eta_over_h", s.eta_over_h, 1e-6, 0.5)?;
    c.within("scene.wall_beta_max", s.wall_beta_max, 1.0, 1e6)?;
    if let Some(f) = s.body_force {
        if !f.is_finite() {
            return Err(c.range("scene.body_force", f, "finite"));
        }
    }
    if s.dimension == Some(2) && s.depth.is_some() {
        return Err(c.key("scene.depth", "only used when scene.dimension = 3"));
    }
    c.positive("scene.reynolds", s.reynolds)?;
    c.within("scene.background_pressure", s.background_pressure, 0.0, 1.0)?;
    c.within("scene.transport_pressure", s.transport_pressure, 0.0, 10.0)?;
    if s.transport_pressure.is_some() {
        let refused = [
            (
                s.background_pressure.is_some(),
                "not with scene.background_pressure: the transport-velocity formulation takes the background pressure out of the momentum equation (it is zero there)",
            ),
            (
                m.variant.is_langevin(),
                "only for the laminar and eddy-viscosity channels (the GLM's particles are samples of the flow's PDF, not fluid volumes to regularise)",
            ),
        ];
        if let Some((_, why)) = refused.iter().find(|(bad, _)| *bad) {
            return Err(c.key("scene.transport_pressure", *why));
        }
    }
    c.within("scene.density_diffusion", s.density_diffusion, 0.0, 1.0)?;
    if s.reynolds.is_some() && s.body_force.is_some() {
        return Err(c.key(
            "scene.reynolds",
            "give either scene.reynolds or scene.body_force, not both",
        ));
    }
    Ok(())
}

/// The GLM channel's model keys and their combinations.
fn glm_channel(c: &Check, spec: &EnsembleSpec) -> Result<(), ConfigError> {
    let (m, e) = (&spec.model, &spec.ensemble);
    if m.wall_function == Some(crate::choice::WallFunction::Paper)
        && m.mean.unwrap_or_default() != crate::config::MeanKind::Kernel
    {
        return Err(c.range(
            "model.wall_function",
            "\"paper\"",
            &format!(
                "\"stress\" or \"reflection\" with model.mean = \"{}\" (the paper's boundary particles enter the kernel mean of eq. 16 as neighbours: use model.mean = \"kernel\")",
                m.mean.unwrap_or_default().name()
            ),
        ));
    }
    if m.nu_t.is_some() {
        return Err(c.key(
            "model.nu_t",
            "not used by the GLM on SPH particles: nu_T of eq. 17 is always the mixing length's",
        ));
    }
    langevin_constants(c, m)?;
    if m.c0_clip == Some(true) && !matches!(m.c0, Some(C0Spec::Word(_))) {
        return Err(c.range(
            "model.c0_clip",
            "true",
            "false unless model.c0 = \"consistent\" (only eq. 14's C0 can fall below zero)",
        ));
    }
    if m.epsilon == Some(crate::config::EpsFrom::LengthScale)
        && m.k_from != Some(crate::config::KFrom::Particles)
    {
        return Err(c.range(
            "model.epsilon",
            "\"length-scale\"",
            "\"mixing-length\" unless model.k_from = \"particles\" (the length-scale eps is built on the particles' k)",
        ));
    }
    frequency(c, spec)?;
    if m.pressure == Some(crate::config::PressureKind::Slab)
        && m.mean != Some(crate::config::MeanKind::Slab)
    {
        return Err(c.range(
            "model.pressure",
            "\"slab\"",
            &format!(
                "\"kernel\" with model.mean = \"{}\" (the slab pressure is built on the slab profile: set model.mean = \"slab\" too)",
                m.mean.unwrap_or_default().name()
            ),
        ));
    }
    if let Some(w) = m.cloud_width {
        if m.pressure != Some(crate::config::PressureKind::Cloud) {
            return Err(c.key(
                "model.cloud_width",
                "only used by the cloud's mean pressure (set model.pressure = \"cloud\")",
            ));
        }
        if !(1.0..=4.0).contains(&w) {
            return Err(c.range("model.cloud_width", w.to_string(), "1 to 4"));
        }
    }
    if m.pressure == Some(crate::config::PressureKind::Cloud) {
        let mean = m.mean.unwrap_or_default();
        if mean == crate::config::MeanKind::Kernel {
            return Err(c.range(
                "model.pressure",
                "\"cloud\"",
                "\"kernel\" with model.mean = \"kernel\" (the cloud's pressure couples the members: set model.mean = \"slab\" or \"ensemble-kernel\")",
            ));
        }
        if m.wall_function != Some(crate::choice::WallFunction::Reflection) {
            return Err(c.range(
                "model.pressure",
                "\"cloud\"",
                &format!(
                    "\"kernel\" with model.wall_function = \"{}\" (the cloud is mirrored at the reflection planes: set model.wall_function = \"reflection\")",
                    m.wall_function.unwrap_or_default().name()
                ),
            ));
        }
    }
    if m.wall_mean.is_some() && m.mean != Some(crate::config::MeanKind::Slab) {
        return Err(c.key(
            "model.wall_mean",
            "only used by the slab mean (set model.mean = \"slab\")",
        ));
    }
    if m.leave_one_out == Some(true) {
        if m.mean.unwrap_or_default() != crate::config::MeanKind::Kernel {
            return Err(c.range(
                "model.leave_one_out",
                "true",
                &format!(
                    "false with model.mean = \"{}\" (the leave-one-out fit replaces the kernel mean of eq. 16: use model.mean = \"kernel\")",
                    m.mean.unwrap_or_default().name()
                ),
            ));
        }
        if m.wall_function == Some(crate::choice::WallFunction::Paper) {
            return Err(c.range(
                "model.leave_one_out",
                "true",
                "false with model.wall_function = \"paper\" (the paper's boundary particles enter eq. 16's mean, which the fit replaces): use \"stress\" or \"reflection\"",
            ));
        }
    }
    if m.conserve_momentum == Some(true) && spec.scheme() != crate::choice::Scheme::KickDriftKick {
        // Only the splitting's O step takes each bin's mean out of both parts of the
        // Langevin step, the drift and the noise (`sde::split::OuBlocks::group`), and sums
        // it over the ensemble where the mean is the ensemble's (`sde::together`). The other
        // schemes take each particle's step alone: their noise would leave each bin's
        // streamwise mean to random-walk, and the exponential scheme's exact step cannot
        // take a bin's mean out at all.
        return Err(c.range(
            "model.conserve_momentum",
            "true",
            "false with a scheme other than integrator.scheme = \"kick-drift-kick\" (only its O step takes each bin's mean out of the Langevin drift and noise, and sums it over every member where the mean is the ensemble's): use \"kick-drift-kick\"",
        ));
    }
    if m.mean == Some(crate::config::MeanKind::EnsembleKernel) && e.members < 2 {
        return Err(c.range(
            "ensemble.members",
            e.members,
            ">= 2 for model.mean = \"ensemble-kernel\" (it fits over every member's neighbours; one member's near a wall are too few for the fit, which stopped such a run at t = 0.1 s: use the kernel mean)",
        ));
    }
    Ok(())
}

/// The turbulent channels' keys (the GLM's and the eddy-viscosity one's).
fn turbulent_channel(c: &Check, spec: &EnsembleSpec, glm: bool) -> Result<(), ConfigError> {
    let (s, m) = (&spec.scene, &spec.model);
    if !glm && m.nu_t == Some(NuTSource::KEpsilon) {
        return Err(c.range(
            "model.nu_t",
            "\"k-epsilon\"",
            "\"mixing-length\" for scene kind `poiseuille` (eqs. 5-6)",
        ));
    }
    if m.mixing_length.is_some() {
        return Err(c.key(
            "model.mixing_length",
            "not used by the channel: L_m = kappa min(z, model.mixing_length_cap e)",
        ));
    }
    c.within("model.kappa", m.kappa, 0.1, 1.0)?;
    c.within("model.mixing_length_cap", m.mixing_length_cap, 0.01, 1.0)?;
    if s.body_force.is_some_and(|f| f <= 0.0) {
        return Err(c.range(
            "scene.body_force",
            s.body_force.unwrap_or(0.0),
            "> 0 for the turbulent channel",
        ));
    }
    if s.dimension == Some(3) {
        return Err(c.range(
            "scene.dimension",
            3,
            "2 for the turbulent channel (3-D is not validated)",
        ));
    }
    if !glm && m.wall_function == Some(crate::choice::WallFunction::Reflection) {
        return Err(c.range(
            "model.wall_function",
            "\"reflection\"",
            "\"stress\" or \"paper\" for the eddy-viscosity channel (the reflection acts on the fluctuations the GLM's particles carry)",
        ));
    }
    Ok(())
}

/// The laminar channel: no turbulence model's keys, and its start from rest.
fn laminar_channel(c: &Check, spec: &EnsembleSpec) -> Result<(), ConfigError> {
    let (s, m) = (&spec.scene, &spec.model);
    for (key, given) in [
        ("model.kappa", m.kappa.is_some()),
        ("model.mixing_length_cap", m.mixing_length_cap.is_some()),
        ("model.wall_function", m.wall_function.is_some()),
        ("scene.pair_viscosity", s.pair_viscosity.is_some()),
    ] {
        if given {
            return Err(c.key(
                key,
                format!(
                    "only used by the turbulent channels (model.variant = {})",
                    langevin_names(&["eddy-viscosity"])
                ),
            ));
        }
    }
    if s.initial.is_some_and(|i| i != InitialProfile::Rest) {
        return Err(c.range(
            "scene.initial",
            "not \"rest\"",
            "\"rest\" for the laminar channel (its reference, the Morris series, starts from rest)",
        ));
    }
    Ok(())
}

/// A homogeneous scene: its keys, and the model keys only a channel uses.
fn homogeneous(c: &Check, spec: &EnsembleSpec, kind: SceneKind) -> Result<(), ConfigError> {
    let (s, m, e) = (&spec.scene, &spec.model, &spec.ensemble);
    for (key, given) in glm_keys(m) {
        if given {
            return Err(c.key(
                key,
                "only used by the GLM on SPH particles (scene kind `poiseuille`)",
            ));
        }
    }
    c.count("scene.particles", s.particles, 1, 100_000_000)?;
    c.positive("scene.k", s.k)?;
    c.positive("scene.omega", s.omega)?;
    if let Some(x) = s.shear_rate {
        if !x.is_finite() {
            return Err(c.range("scene.shear_rate", x, "finite"));
        }
        if kind == SceneKind::DecayingIsotropic && x != 0.0 {
            return Err(c.range("scene.shear_rate", x, "0 for decaying-isotropic"));
        }
    }
    if m.variant == Variant::Laminar {
        return Err(c.range(
            "model.variant",
            "laminar",
            &format!(
                "{} for a homogeneous scene",
                langevin_names(&["eddy-viscosity"])
            ),
        ));
    }
    if let Some(v) = m.variant.langevin().filter(|v| v.reads_stress()) {
        if kind == SceneKind::FrozenOu {
            return Err(c.range(
                "model.variant",
                format!("\"{}\"", v.name()),
                "a variant whose G does not read the stress for frozen-ou (this G follows P/eps, which frozen-ou cannot freeze); use homogeneous-shear",
            ));
        }
    }
    if m.variant == Variant::EddyViscosity && e.members != 1 {
        return Err(c.range(
            "ensemble.members",
            e.members,
            "1 for the eddy-viscosity model (no noise)",
        ));
    }
    if s.epsilon_equation == Some(true) {
        if kind == SceneKind::FrozenOu {
            return Err(c.range(
                "scene.epsilon_equation",
                "true",
                "false for frozen-ou (k and eps are held fixed)",
            ));
        }
        if m.variant == Variant::EddyViscosity && m.nu_t == Some(NuTSource::MixingLength) {
            return Err(c.range(
                "scene.epsilon_equation",
                "true",
                "false with model.nu_t = \"mixing-length\" (eps would not enter nu_T)",
            ));
        }
    }
    langevin_constants(c, m)?;
    if !m.variant.langevin().is_some_and(|v| v.takes_g()) && m.g.is_some() {
        return Err(c.key("model.g", takes_g()));
    }
    Ok(())
}

/// The model keys only the GLM on SPH particles reads, and whether each is given.
fn glm_keys(m: &ModelSpec) -> [(&'static str, bool); 9] {
    [
        ("model.k_from", m.k_from.is_some()),
        ("model.mean", m.mean.is_some()),
        ("model.pressure", m.pressure.is_some()),
        ("model.epsilon", m.epsilon.is_some()),
        ("model.c0_clip", m.c0_clip.is_some()),
        ("model.conserve_momentum", m.conserve_momentum.is_some()),
        ("model.leave_one_out", m.leave_one_out.is_some()),
        ("model.wall_mean", m.wall_mean.is_some()),
        ("model.cloud_width", m.cloud_width.is_some()),
    ]
}

/// What the Langevin variants need of their constants, on any scene.
fn langevin_constants(c: &Check, m: &crate::config::ModelSpec) -> Result<(), ConfigError> {
    let Some(v) = m.variant.langevin() else {
        return Ok(());
    };
    if let Some((key, value, allowed)) = v.refuse(&m.closure()) {
        return Err(c.range(key, value, allowed));
    }
    if v.takes_g() && m.g.is_none() {
        return Err(c.key(
            "model.g",
            format!("variant \"{}\" needs a 3 x 3 array model.g", v.name()),
        ));
    }
    Ok(())
}

/// The carried frequency (`model.epsilon = "frequency"`): what it needs of the rest of
/// the model (k from the particles, the slab's `<omega>`, the reflection's wall condition,
/// the splitting's O step), its constants, and one von Kármán constant for the whole
/// model: the one its constants imply is the run's `model.kappa` (the log law of `u*` at
/// the reflection and of the reference channel).
fn frequency(c: &Check, spec: &EnsembleSpec) -> Result<(), ConfigError> {
    use crate::config::{EpsFrom, KFrom, MeanKind};
    let m = &spec.model;
    if m.epsilon != Some(EpsFrom::Frequency) {
        if m.frequency.is_some() {
            return Err(c.key(
                "model.frequency",
                "only used by the carried frequency (set model.epsilon = \"frequency\")",
            ));
        }
        return Ok(());
    }
    let needs = [
        (
            "model.k_from",
            m.k_from == Some(KFrom::Particles),
            "\"particles\" (eps = k <omega> with the particles' k)",
        ),
        (
            "model.mean",
            m.mean == Some(MeanKind::Slab),
            "\"slab\" (the carried frequency's <omega> is the slab's)",
        ),
        (
            "model.wall_function",
            m.wall_function == Some(crate::choice::WallFunction::Reflection),
            "\"reflection\" (the frequency's wall condition is applied at the reflection plane)",
        ),
        (
            "integrator.scheme",
            spec.scheme() == crate::choice::Scheme::KickDriftKick,
            "\"kick-drift-kick\" (the frequency is stepped in its O step)",
        ),
    ];
    for (key, ok, allowed) in needs {
        if !ok {
            return Err(c.key(
                key,
                format!("model.epsilon = \"frequency\" needs {key} = {allowed}"),
            ));
        }
    }
    let carried = m.carried_frequency().map_err(|(k, e)| c.key(k, e))?;
    if let Err((key, value, allowed)) = carried.model.check() {
        return Err(c.range(&format!("model.frequency.{key}"), value, allowed));
    }
    let kappa = m.kappa.unwrap_or(crate::closure::wall::KAPPA);
    let implied = carried.log_law.kappa;
    if ((implied - kappa) / kappa).abs() > 1e-3 {
        return Err(c.key(
            "model.kappa",
            format!(
                "{kappa}, but the frequency model's constants imply kappa = {implied:.4} (log-law slope {:.3}): set model.kappa = {implied:.4}, or model.frequency.c3 = \"log-law\" for the C3 that gives model.kappa",
                1.0 / implied
            ),
        ));
    }
    Ok(())
}

/// Which variants take `model.g`.
fn takes_g() -> String {
    let names: Vec<String> = crate::closure::variant::ALL
        .iter()
        .filter(|v| v.takes_g())
        .map(|v| format!("\"{}\"", v.name()))
        .collect();
    format!("only used by variant {}", names.join(" or "))
}

/// `first` and every Langevin variant's name, quoted: `"a", "b" or "c"`.
fn langevin_names(first: &[&str]) -> String {
    let names: Vec<String> = first
        .iter()
        .copied()
        .chain(crate::closure::variant::ALL.iter().map(|v| v.name()))
        .map(|n| format!("\"{n}\""))
        .collect();
    match names.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        _ => names.join(""),
    }
}
