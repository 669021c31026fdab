//! The layering the module docs promise (issue 19 item 4): the configuration is parsed
//! and validated without the integrator, the SPH or the scenes, and everything past
//! `run::resolve` reads the resolved values, not the spec's optional keys.

use std::path::Path;

fn sources(dir: &Path, out: &mut Vec<(String, String)>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push((
                p.display().to_string(),
                std::fs::read_to_string(&p).unwrap(),
            ));
        }
    }
}

fn files(under: &str) -> Vec<(String, String)> {
    let mut v = Vec::new();
    sources(&Path::new(env!("CARGO_MANIFEST_DIR")).join(under), &mut v);
    assert!(!v.is_empty(), "no sources under {under}");
    v
}

#[test]
fn configuration_depends_on_neither_the_integrator_nor_the_sph_nor_the_scenes() {
    for (path, text) in files("src/config") {
        for layer in ["crate::sde", "crate::sph", "crate::scene", "crate::run"] {
            assert!(!text.contains(layer), "{path} uses {layer}");
        }
    }
    let choice =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("src/choice.rs"))
            .unwrap();
    assert!(!choice.contains("crate::"), "src/choice.rs is a leaf");
}

/// The code of a file without its tests (`#[cfg(test)]` on).
fn code(text: &str) -> &str {
    text.split("#[cfg(test)]").next().unwrap_or(text)
}

#[test]
fn the_integrator_the_sph_and_the_closures_depend_on_no_configuration() {
    for (dir, layers) in [
        (
            "src/sde",
            &[
                "crate::config",
                "crate::sph",
                "crate::scene",
                "crate::run",
                "crate::closure",
            ][..],
        ),
        (
            "src/sph",
            &["crate::config", "crate::scene", "crate::run"][..],
        ),
        // The closures know no configuration (`config::closure` builds them from a card):
        // the configuration reads the variants' table, not the other way round.
        (
            "src/closure",
            &["crate::config", "crate::sph", "crate::scene", "crate::run"][..],
        ),
    ] {
        for (path, text) in files(dir) {
            for layer in layers {
                assert!(!code(&text).contains(layer), "{path} uses {layer}");
            }
        }
    }
}

#[test]
fn nothing_past_resolve_builds_a_scene_or_fills_a_default_from_the_spec() {
    for (path, text) in files("src/run") {
        if path.ends_with("loaded.rs") {
            continue;
        }
        for built in [
            "Poiseuille::from_spec",
            "Homogeneous::from_spec",
            "model.closure()",
            "carried_frequency()",
        ] {
            assert!(
                !text.contains(built),
                "{path} calls {built}: read Loaded::resolved"
            );
        }
        for key in [
            "spec.integrator.dt",
            "spec.integrator.cfl",
            "spec.output.average_from",
            "spec.output.particles",
            "spec.output.checkpoint_every",
            "spec.scheme()",
            "spec.members()",
            "spec.noise_refine()",
            "spec.time.outputs()",
            "spec.model.mean",
            "spec.scene.reynolds",
        ] {
            assert!(
                !text.contains(key),
                "{path} reads {key}: read Loaded::resolved"
            );
        }
    }
}
