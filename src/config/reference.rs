//! The configuration reference: every key an ensemble file (or `--set`) takes, with its
//! meaning, unit, default, allowed values and the scenes that use it.
//! `docs/configuration.md` is [`markdown`]'s output (`langevin-sph keys > docs/configuration.md`);
//! tests fail when a key the parser accepts is missing here, when this lists a key the
//! parser refuses, or when the file is not this table's output.

/// One key of the reference.
pub struct Key {
    pub key: &'static str,
    /// Which scenes read it: `all`, `channel` (scene kind `poiseuille`), `turbulent
    /// channel`, `GLM channel`, `homogeneous` (`frozen-ou`, `homogeneous-shear`,
    /// `decaying-isotropic`).
    pub scenes: &'static str,
    pub unit: &'static str,
    pub default: &'static str,
    pub allowed: &'static str,
    pub meaning: &'static str,
}

impl Key {
    /// `allowed`, with the variant table's names in place of `{variants}`.
    pub fn allowed(&self) -> String {
        self.allowed
            .replace("{variants}", &super::Variant::allowed())
    }

    /// `default`, with the variants' own defaults of C1 and C2 in place of
    /// `{c1 defaults}`, `{c2 defaults}`.
    pub fn default(&self) -> String {
        let defaults = |base: f64, of: fn(&dyn crate::closure::variant::GModel) -> f64| {
            let own: Vec<String> = crate::closure::variant::ALL
                .iter()
                .filter(|v| of(**v) != base)
                .map(|v| format!("`{}` {}", v.name(), of(*v)))
                .collect();
            match own.is_empty() {
                true => base.to_string(),
                false => format!("{base} ({})", own.join(", ")),
            }
        };
        self.default
            .replace("{c1 defaults}", &defaults(1.8, |v| v.default_c1()))
            .replace("{c2 defaults}", &defaults(0.6, |v| v.default_c2()))
    }

    /// `meaning`, with each Langevin variant's summary in place of `{variant summaries}`.
    pub fn meaning(&self) -> String {
        let summaries: Vec<String> = crate::closure::variant::ALL
            .iter()
            .map(|v| format!("`{}` {}", v.name(), v.summary()))
            .collect();
        self.meaning
            .replace("{variant summaries}", &summaries.join("; "))
    }
}

macro_rules! keys {
    ($(($k:expr, $s:expr, $u:expr, $d:expr, $a:expr, $m:expr)),* $(,)?) => {
        &[$(Key { key: $k, scenes: $s, unit: $u, default: $d, allowed: $a, meaning: $m }),*]
    };
}

/// Every key, table by table, in the order the tables appear in a file.
pub const KEYS: &[Key] = keys![
    ("name", "all", "", "none", "text", "the ensemble's name (Slurm job name)"),
    ("description", "all", "", "none", "text", "free text"),
    // [scene]
    ("scene.kind", "all", "", "required", "`poiseuille`, `frozen-ou`, `homogeneous-shear`, `decaying-isotropic`", "the flow: start-up plane Poiseuille flow between walls (the channel, Fig. 1-3), or homogeneous turbulence with k, eps and grad U fixed, under shear, or decaying"),
    ("scene.dimension", "channel", "", "2", "2 or 3 (the turbulent channels: 2)", "space dimension of the SPH particles"),
    ("scene.nx", "channel", "", "40", "4 to 4000; turbulent channels: a first layer at y+ >= 30", "fluid particles across the channel; the whole layout scales with it"),
    ("scene.width", "channel", "m", "0.1", "> 0", "channel width 2e (walls at y = 0 and y = width)"),
    ("scene.length", "channel", "m", "scene.width", "> 0", "periodic length along x"),
    ("scene.depth", "channel", "m", "4 h rounded up to whole spacings", "> 0; only with dimension = 3", "periodic depth along z in 3-D"),
    ("scene.body_force", "channel", "m/s^2", "from scene.reynolds", "finite; not with scene.reynolds (a `--set` of one replaces the file's other)", "driving body force along x"),
    ("scene.reynolds", "channel", "", "laminar 10 (F = 2.4e-7 m/s^2, Fig. 1); turbulent 64000", "> 0; not with scene.body_force", "bulk Reynolds number e U_b / nu (half height); sets the body force through the steady solution (laminar U_b = F e^2 / (3 nu), turbulent the 1-D mixing-length channel)"),
    ("scene.density", "channel", "kg/m^3", "1000", "> 0", "reference density rho_0"),
    ("scene.viscosity", "channel", "m^2/s", "1e-6", "> 0", "kinematic viscosity nu"),
    ("scene.sound_speed", "channel", "m/s", "from the 1 % density criterion (10 x the fastest velocity scale)", "> 0", "numerical speed of sound c_0 of the weakly compressible SPH"),
    ("scene.h_over_dx", "channel", "", "1.5", "1 to 3", "smoothing length over particle spacing"),
    ("scene.kernel", "channel", "", "`wendland-c2`", "`wendland-c2`, `cubic-spline`", "SPH kernel"),
    ("scene.eta_over_h", "channel", "", "0.01", "1e-6 to 0.5", "eta / h in the viscous denominators r^2 + eta^2 (Morris et al. use 0.1)"),
    ("scene.initial", "channel", "", "laminar `rest`, turbulent `1d-solution`", "`rest`, `1d-solution`, `parabolic`", "initial velocity: at rest, the steady 1-D mixing-length profile, or the paper's parabola with the steady bulk velocity"),
    ("scene.background_pressure", "channel", "rho_0 c_0^2", "laminar 0, turbulent 0.002 (none with scene.transport_pressure)", "0 to 1; not with scene.transport_pressure (a `--set` of one replaces the file's other)", "background pressure in the momentum equation, a fraction of rho_0 c_0^2 (docs/validation.md)"),
    ("scene.transport_pressure", "channel", "rho_0 c_0^2", "none (the shipped eddy-viscosity channels set 0.2)", "0 to 10; not with scene.background_pressure; laminar or eddy-viscosity channel", "the transport-velocity formulation (Adami, Hu & Adams 2013): this background pressure moves the particles (their transport velocity, positions and continuity, with tau half the step) and not their momentum, whose background pressure is then zero"),
    ("scene.density_diffusion", "channel", "", "laminar 0, turbulent 0.1", "0 to 1", "delta of the delta-SPH density diffusion (Molteni & Colagrossi 2009); the step keeps to 0.25 h / (delta c_0)"),
    ("scene.pair_viscosity", "turbulent channel", "", "`logarithmic`", "`arithmetic`, `logarithmic`", "how a pair's viscosity is formed from the two particles' nu + nu_T"),
    ("scene.viscous_form", "channel", "", "`morris`", "`morris`, `monaghan` (the paper's eq. 2), `morris-corrected` (eddy-viscosity channel: the pair difference less its linear part `grad u_a . r_ab`, first-order consistent off the lattice)", "SPH form of the viscous term"),
    ("scene.wall_beta_max", "channel", "", "none (no limit)", "1 to 1e6", "Morris wall extrapolation limit beta_max (Morris et al. 1997 use 1.5)"),
    ("scene.particles", "homogeneous", "", "10000", "1 to 100000000", "particles per member"),
    ("scene.k", "homogeneous", "m^2/s^2", "1", "> 0", "turbulent kinetic energy: frozen (frozen-ou) or initial"),
    ("scene.omega", "homogeneous", "1/s", "1", "> 0", "turbulence frequency omega = eps / k (initial, with the eps equation)"),
    ("scene.shear_rate", "homogeneous", "1/s", "frozen-ou 1, homogeneous-shear 1, decaying-isotropic 0", "finite; 0 for decaying-isotropic", "mean shear S = dU/dy"),
    ("scene.epsilon_equation", "homogeneous", "", "false", "true, false", "evolve eps by its model equation (model.ceps1, model.ceps2) instead of holding omega fixed"),
    // [model]
    ("model.card", "all", "", "none", "a path relative to the ensemble file", "the turbulence-model card (models/*.toml) whose keys fill this table; keys given here win"),
    ("model.name", "all", "", "none", "text", "the card's name"),
    ("model.description", "all", "", "none", "text", "free text"),
    ("model.variant", "all", "", "required", "{variants}", "the closure: none (`laminar`), the eddy-viscosity (mixing-length / k-eps) model, or a Langevin G: {variant summaries}"),
    ("model.c0", "all", "", "lrr-ip `consistent`, else 2.1", "a number >= 0, or `consistent` (eq. 14)", "the diffusion constant C0"),
    ("model.c1", "all", "", "{c1 defaults}", "> 0", "return-to-isotropy constant C1"),
    ("model.c2", "all", "", "{c2 defaults}", "0 to 1", "isotropisation-of-production constant C2 (LRR-IP)"),
    ("model.c_mu", "all", "", "0.09", "> 0", "C_mu of the eddy viscosity and of eq. 17"),
    ("model.g", "all", "omega", "none", "a 3 x 3 array; variant `user-g` only (and needed there)", "the user-given G tensor, in units of omega = eps / k, row-major"),
    ("model.nu_t", "homogeneous", "", "`k-epsilon`", "`k-epsilon`, `mixing-length`", "(eddy-viscosity, homogeneous) nu_T = C_mu k^2 / eps, or L_m^2 |S|"),
    ("model.mixing_length", "homogeneous", "m", "none", "> 0", "the mixing length L_m for `nu_t = \"mixing-length\"`"),
    ("model.kappa", "turbulent channel", "", "0.41", "0.1 to 1", "von Karman's constant (L_m = kappa min(z, cap e) and the log law)"),
    ("model.mixing_length_cap", "turbulent channel", "e", "0.2", "0.01 to 1", "the mixing-length cap as a fraction of the half height e (0.2 in the paper)"),
    ("model.wall_function", "turbulent channel", "", "`stress`", "`stress`, `paper` (eq. 8), `reflection` (GLM only)", "the channel's wall condition"),
    ("model.ceps1", "homogeneous", "", "1.44", "> 0", "C_eps1 of the eps equation"),
    ("model.ceps2", "homogeneous", "", "1.92", "> 0", "C_eps2 of the eps equation"),
    ("model.k_from", "GLM channel", "", "`mixing-length`", "`mixing-length` (eq. 17), `particles`", "where the GLM's k comes from: eq. 17, or half the trace of the particles' own Reynolds stress"),
    ("model.epsilon", "GLM channel", "", "`mixing-length`", "`mixing-length` (eq. 17), `length-scale` (needs k_from = `particles`), `frequency` (needs k_from = `particles`, mean = `slab`, wall_function = `reflection`, scheme `kick-drift-kick`)", "where the GLM's eps comes from: eq. 17, C_mu^(3/4) k^(3/2) / L_m with the particles' k, or k <omega> with a turbulent frequency each particle carries (docs/theory.md)"),
    ("model.frequency", "GLM channel", "", "the published constants", "a table: `c3` (> 0, or `log-law`: the C3 that gives model.kappa), `c4` (above 0, at most 1), `c_omega1`, `c_omega2` (> 0), `mixing` (`interpolated`, `bin`: the mean the C3 term relaxes towards); needs epsilon = `frequency`; the kappa the constants imply must be model.kappa", "the carried frequency's constants (Jayesh & Pope 1995; Van Slooten, Jayesh & Pope 1998): default c3 = 1, c4 = 0.25, c_omega1 = 0.56, c_omega2 = 0.9"),
    ("model.mean", "GLM channel", "", "`kernel`", "`kernel` (eq. 16), `slab`, `ensemble-kernel`", "the mean operator that gives <u>, <p>, grad <u> and the Reynolds stress at a particle"),
    ("model.pressure", "GLM channel", "", "`kernel`", "`kernel` (eq. 15), `slab` (needs mean = `slab`), `cloud` (needs mean = `slab` or `ensemble-kernel` and wall_function = `reflection`)", "the pressure force: the SPH force of the kernel-averaged <p>, the slab's mean-field pressure, or the mean pressure by SPH over every member's particles (the slab's general-flow form)"),
    ("model.eddy_gradient", "eddy-viscosity channel", "", "`particle`", "`particle`, `slab`", "the gradient the mixing length's nu_T reads: eq. 7's at each particle, or the mean profile's (the particles' mean u in bins one spacing high, central differences interpolated to the particle's height)"),
    ("model.cloud_width", "GLM channel", "", "1", "1 to 4; needs pressure = `cloud`", "the cloud pressure's smoothing length over the SPH one: the kernel of the mean density and its gradient over every member's particles"),
    ("model.leave_one_out", "GLM channel", "", "false", "true, false; needs mean = `kernel`, not wall_function = `paper`", "<u> and grad <u> from the kernel-weighted linear fit over a particle's neighbours without itself (no own weight, first-order consistent at the wall), the stress over the same neighbours, instead of eq. 16"),
    ("model.wall_mean", "GLM channel", "", "`clamp`", "`clamp`, `log-law`; needs mean = `slab`", "the slab profile below the first bin centre: the first centre's values held, or the log law through the two outer centres"),
    ("model.conserve_momentum", "GLM channel", "", "false", "true, false; scheme `kick-drift-kick` only", "take each bin's mean of the Langevin step, its drift G (u - <u>) and its noise, out of its particles' (the member's bin with the kernel mean; every member's with a mean over the ensemble): the Langevin terms leave each bin's momentum unchanged"),
    ("model.c0_clip", "GLM channel", "", "false", "true, false; true needs c0 = `consistent`", "clip eq. 14's C0 at zero where P/eps < -(C1 - 1)/C2, counting the clipped particles, instead of stopping the run"),
    // [time]
    ("time.end", "all", "s", "required", "> 0", "simulated end time"),
    ("time.output_times", "all", "s", "none", "a sorted list in (0, time.end]; not with output_every", "the output times"),
    ("time.output_every", "all", "s", "none", "> 0, a divisor of time.end, at most 100000 outputs; not with output_times", "the interval between outputs"),
    // [integrator]
    ("integrator.scheme", "all", "", "channels `kick-drift-kick`; homogeneous `exponential` (the k-eps model: `weak2`)", "`kick-drift-kick` (particles), `exponential` (needs a linear part), `weak2`, `euler-maruyama`", "the SDE scheme"),
    ("integrator.dt", "all", "s", "cfl x the scheme's stable step", "> 0; channels: <= the scheme's stable step", "the time step"),
    ("integrator.cfl", "all", "", "0.25 (the shipped channels 0.8, the GLM 0.5)", "1e-6 to 1", "the automatic step as a fraction of the scheme's own stable step (channels: the acoustic, viscous, body-force and density-diffusion limits as the scheme tolerates them, at any nx; homogeneous: cfl / max(omega, abs(S)))"),
    ("integrator.brownian_step", "homogeneous, GLM channel", "s", "integrator.dt", "> 0; needs integrator.dt = brownian_step / 2^L, L = 0 to 20; runs with noise only", "the base step of every member's Wiener process: runs at dt and dt/2 see increments that sum pairwise (`sweep` sets it)"),
    // [ensemble]
    ("ensemble.members", "all", "", "1", "1 to 1000000; 1 for runs without noise", "seeded members"),
    ("ensemble.seed", "all", "", "0", "any u64", "the ensemble's seed: member m's streams come from it and m alone"),
    ("ensemble.first_member", "all", "", "0", "0 to 10000000", "index of the first member (a shard of a larger ensemble)"),
    ("ensemble.store_members", "all", "", "1", "0 to 1000000", "members 0 .. store_members of the whole ensemble keep their particle data in run.h5"),
    // [output]
    ("output.plot", "all", "", "true", "true, false", "write the PNG plots"),
    ("output.particles", "all", "", "true", "true, false", "store particle positions and velocities (statistics are always stored)"),
    ("output.average_from", "channel", "s", "the second half of the run", "0 to time.end, at an output time", "profiles are averaged over the outputs at or after this time"),
    ("output.checkpoint_every", "all", "s", "none", "> 0", "simulated time between checkpoints (NAME.checkpoint.h5); also keeps the final state so that `resume` can extend a finished run"),
];

/// The reference as Markdown, one table per section of a file.
pub fn markdown() -> String {
    let mut s = String::from(
        "# Configuration reference\n\n\
         Every key of an ensemble file (`ensembles/*.toml`) and of `--set KEY=VALUE`, by table.\n\
         Generated by `langevin-sph keys > docs/configuration.md` from `src/config/reference.rs`;\n\
         a test fails when a key the parser accepts is missing here or this file is stale.\n\
         Model cards (`models/*.toml`) hold the `[model]` keys. Keys a scene does not use are\n\
         refused, naming the key.\n",
    );
    let mut section = None;
    for k in KEYS {
        let head = k.key.split_once('.').map_or("", |(t, _)| t);
        if section != Some(head) {
            section = Some(head);
            let title = if head.is_empty() {
                "Top level".to_string()
            } else {
                format!("`[{head}]`")
            };
            s.push_str(&format!(
                "\n## {title}\n\n| key | scenes | unit | default | allowed | meaning |\n|---|---|---|---|---|---|\n"
            ));
        }
        s.push_str(&format!(
            "| `{}` | {} | {} | {} | {} | {} |\n",
            k.key,
            k.scenes,
            k.unit,
            k.default(),
            k.allowed().replace('|', "\\|"),
            k.meaning()
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::{markdown, KEYS};
    use crate::config::spec::*;
    use std::collections::BTreeSet;

    /// The keys a table's parser accepts, from its own refusal of an unknown one
    /// ("unknown field `zz`, expected one of `a`, `b`, ...").
    fn accepted<T: serde::de::DeserializeOwned>(prefix: &str, toml_text: &str) -> Vec<String> {
        let e = match toml::from_str::<T>(toml_text) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("{prefix}: the unknown key was accepted"),
        };
        let list = e
            .split_once("expected one of ")
            .or_else(|| e.split_once("expected "))
            .unwrap_or_else(|| panic!("{prefix}: {e}"))
            .1;
        list.split('`')
            .skip(1)
            .step_by(2)
            .map(|k| {
                if prefix.is_empty() {
                    k.to_string()
                } else {
                    format!("{prefix}.{k}")
                }
            })
            .collect()
    }

    #[test]
    fn every_key_the_parser_accepts_is_in_the_reference_and_no_other() {
        let mut parsed: BTreeSet<String> = BTreeSet::new();
        parsed.extend(accepted::<SceneSpec>(
            "scene",
            "kind = \"poiseuille\"\nzz = 1",
        ));
        parsed.extend(accepted::<ModelSpec>(
            "model",
            "variant = \"laminar\"\nzz = 1",
        ));
        parsed.extend(accepted::<TimeSpec>("time", "end = 1.0\nzz = 1"));
        parsed.extend(accepted::<IntegratorSpec>("integrator", "zz = 1"));
        parsed.extend(accepted::<EnsembleBlock>("ensemble", "zz = 1"));
        parsed.extend(accepted::<OutputSpec>("output", "zz = 1"));
        let top = accepted::<EnsembleSpec>("", "zz = 1");
        for t in ["scene", "model", "time", "integrator", "ensemble", "output"] {
            assert!(top.iter().any(|k| k == t), "table {t} not in {top:?}");
        }
        parsed.extend(top.into_iter().filter(|k| {
            !k.contains('.')
                && !matches!(
                    k.as_str(),
                    "scene" | "model" | "time" | "integrator" | "ensemble" | "output"
                )
        }));
        let listed: BTreeSet<String> = KEYS.iter().map(|k| k.key.to_string()).collect();
        assert_eq!(KEYS.len(), listed.len(), "a key listed twice");
        let missing: Vec<_> = parsed.difference(&listed).collect();
        let extra: Vec<_> = listed.difference(&parsed).collect();
        assert!(
            missing.is_empty(),
            "keys missing from the reference: {missing:?}"
        );
        assert!(extra.is_empty(), "keys the parser refuses: {extra:?}");
    }

    #[test]
    fn docs_configuration_md_is_the_references_output() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/configuration.md");
        let file = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            file == markdown(),
            "{} is stale: regenerate it with `langevin-sph keys > docs/configuration.md`",
            path.display()
        );
    }
}
