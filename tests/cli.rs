#![allow(clippy::needless_range_loop)]
//! The command line: errors a user will make get one clear line, a non-zero exit and no
//! output directory; a run that blows up says where and when and keeps the last good state.

mod common;
use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_langevin-sph"))
}

fn ensemble() -> PathBuf {
    common::repo().join("ensembles/poiseuille-laminar.toml")
}

/// Run with `args`, expect failure; return stderr. The output directory must not exist.
fn fails(args: &[&str], out: &Path) -> String {
    let o = bin()
        .args(args)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .output()
        .unwrap();
    assert!(!o.status.success(), "{args:?} succeeded");
    assert!(!out.exists(), "{args:?} left {}", out.display());
    String::from_utf8(o.stderr).unwrap()
}

/// `run` the default ensemble with `--set` overrides and `extra` flags into `out`.
fn run_default(sets: &[&str], extra: &[&str], out: &Path) -> std::process::Output {
    common::run_cli("poiseuille-laminar.toml", sets, extra, out)
}

fn read_summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// Check a one-line error containing every needle.
fn one_line_error(err: &str, what: &str, needles: &[&str]) {
    assert_eq!(err.trim().lines().count(), 1, "{what}: {err}");
    for n in needles {
        assert!(err.contains(n), "{what}: `{err}` lacks `{n}`");
    }
}

#[test]
fn bad_input_gets_a_clear_error_and_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let err = fails(&["run", "no/such/file.toml"], &out);
    one_line_error(&err, "missing file", &["no/such/file.toml", "cannot read"]);
    let cases: &[(&str, &[&str])] = &[
        ("scene.viscosity=-1e-6", &["scene.viscosity", "> 0"]),
        ("scene.viscosity=0", &["scene.viscosity", "> 0"]),
        ("scene.nx=0", &["scene.nx", "4 to 4000"]),
        ("scene.width=-0.1", &["scene.width", "> 0"]),
        ("time.end=0", &["time.end", "> 0"]),
        ("time.end=50", &["time.output_times", "<= time.end"]),
        ("scene.colour=3", &["scene", "unknown field `colour`"]),
        (
            "integrator.scheme=\"rk4\"",
            &["integrator.scheme", "unknown variant"],
        ),
        (
            "ensemble.members=4",
            &["ensemble.members", "1 for a laminar scene"],
        ),
        ("scene.shear_rate=1", &["scene.shear_rate", "not used"]),
        (
            "model.viscous_form=\"morris\"",
            &["model.viscous_form", "scene.viscous_form"],
        ),
    ];
    for (set, needles) in cases {
        let o = run_default(&[set], &[], &out);
        assert!(!o.status.success(), "{set} succeeded");
        assert!(!out.exists(), "{set} left {}", out.display());
        one_line_error(&String::from_utf8(o.stderr).unwrap(), set, needles);
    }
    // Homogeneous keys where they cannot apply.
    let frozen = common::repo().join("ensembles/frozen-ou.toml");
    let frozen = frozen.to_str().unwrap();
    let err = fails(
        &["run", frozen, "--set", "scene.epsilon_equation=true"],
        &out,
    );
    one_line_error(
        &err,
        "eps equation on frozen-ou",
        &["--set scene.epsilon_equation=true", "false for frozen-ou"],
    );
    let err = fails(
        &[
            "run",
            frozen,
            "--set",
            "integrator.scheme=\"kick-drift-kick\"",
        ],
        &out,
    );
    one_line_error(
        &err,
        "kick-drift-kick on a homogeneous ensemble",
        &["integrator.scheme", "\"weak2\"", "no positions"],
    );
    // A cfl is a fraction of the scheme's own stable step: above 1 is refused.
    let o = run_default(
        &["integrator.cfl=1.2", "integrator.scheme=\"weak2\""],
        &[],
        &out,
    );
    assert!(!o.status.success() && !out.exists());
    one_line_error(
        &String::from_utf8(o.stderr).unwrap(),
        "cfl above 1",
        &["integrator.cfl", "1.2"],
    );
    let err = fails(&["sweep", frozen, "--members", "1"], &out);
    one_line_error(&err, "sweep with one member", &["--members 1", "2 or more"]);
    // Refused before the output directory exists (`fails` checks that it does not).
    let err = fails(&["sweep", frozen, "--particles", "0"], &out);
    one_line_error(
        &err,
        "sweep with no particles",
        &["--particles", "1 or more"],
    );
    // A GLM channel is not swept (before, each of its 18 rows failed for want of a
    // random stream and the sweep exited 0), and a sweep whose every row fails or is
    // refused is a failed command.
    let glm = common::repo().join("ensembles/channel-glm.toml");
    let err = fails(&["sweep", glm.to_str().unwrap()], &out);
    one_line_error(
        &err,
        "sweep of a GLM channel",
        &["channel-glm.toml", "model.variant", "not yet a GLM channel"],
    );
    let err = fails(
        &[
            "sweep",
            frozen,
            "--schemes",
            "euler-maruyama",
            "--dt",
            "50",
            "--set",
            "time.end=100",
        ],
        &out,
    );
    one_line_error(
        &err,
        "sweep of refused rows",
        &["every row of the sweep failed or was refused"],
    );
    // c0-check where there is nothing to check.
    let channel = ensemble();
    let decay = common::repo().join("ensembles/decaying-isotropic.toml");
    for (file, needles) in [
        (
            channel.to_str().unwrap(),
            &["poiseuille-laminar.toml", "homogeneous scene"][..],
        ),
        (frozen, &["frozen-ou.toml", "holds it fixed"][..]),
        (
            decay.to_str().unwrap(),
            &["model.variant", "SLM satisfies eq. 14"][..],
        ),
    ] {
        let err = fails(&["c0-check", file], &out);
        one_line_error(&err, "c0-check", needles);
    }
}

#[test]
fn bad_toml_names_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("bad.toml");
    std::fs::write(&f, "[scene]\nkind = \"poiseuille\"\nnx = 40 40\n").unwrap();
    let err = fails(&["run", f.to_str().unwrap()], &dir.path().join("out"));
    assert!(err.contains("bad.toml:3:"), "{err}");
    assert!(err.contains("invalid TOML"), "{err}");
}

#[test]
fn check_prints_the_resolved_configuration() {
    let o = bin()
        .args(["check"])
        .arg(ensemble())
        .args(["--set", "time.end=500", "--set", "time.output_times=[500]"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let s = String::from_utf8(o.stdout).unwrap();
    assert!(s.contains("end = 500"), "{s}");
    assert!(s.contains("Molecular viscosity only"), "card merged: {s}");
    assert!(s.contains("\"dt\""), "{s}");
}

/// A channel whose particles leave the near-wall bins (Re = 10^6 without the layers'
/// stabilisation: by t = 0.1 s no fluid particle is within 5 mm of a wall) has no
/// profile there: the run says so on stderr and in `summary.json` instead of leaving a
/// null error figure unexplained; an ordinary run lists no empty bin.
#[test]
fn empty_profile_bins_are_named() {
    let dir = tempfile::tempdir().unwrap();
    for (name, sets) in [
        ("ordinary", &["scene.nx=20"][..]),
        (
            "emptied",
            &[
                "scene.nx=20",
                "scene.reynolds=1e6",
                "scene.background_pressure=0",
                "scene.density_diffusion=0",
            ],
        ),
    ] {
        let out = dir.path().join(name);
        let mut c = bin();
        c.arg("run")
            .arg(common::repo().join("ensembles/channel-mixing-length.toml"));
        for s in sets.iter().chain(&[
            "time.end=0.1",
            "time.output_every=0.1",
            "output.average_from=0",
            "output.plot=false",
        ]) {
            c.args(["--set", s]);
        }
        let o = c.args(["--quiet", "--out"]).arg(&out).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let err = String::from_utf8(o.stderr).unwrap();
        let empty = read_summary(&out)["empty_profile_bins"].clone();
        let n = empty.as_array().unwrap().len();
        if name == "ordinary" {
            assert_eq!(n, 0, "{empty}");
            assert!(!err.contains("warning"), "{err}");
        } else {
            assert_eq!(n, 1, "{empty}");
            assert!(
                err.contains("profile bins without a fluid particle"),
                "{err}"
            );
        }
    }
}

#[test]
fn blow_up_stops_with_a_diagnostic_and_keeps_the_last_good_state() {
    // The turbulent channel without its stabilisation of the sliding particle layers (no
    // background pressure, no delta-SPH), on Heun at its largest accepted step (cfl
    // 0.8): at 20 x 20 a fluid particle is thrown through the lower wall within one step
    // at step 215, t = 0.087 s, past the reflection plane that puts back the particles
    // of a merely disordered flow (on kick-drift-kick at cfl 0.8 or Heun at 0.5 the same
    // case runs to 1 s with 293 and 782 reflections). Every step limit is kept, so only
    // the run itself can find this.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = bin()
        .arg("run")
        .arg(common::repo().join("ensembles/channel-mixing-length.toml"))
        .args([
            "--set",
            "scene.nx=20",
            "--set",
            "scene.background_pressure=0",
        ])
        .args(["--set", "scene.density_diffusion=0", "--set", "time.end=1"])
        .args([
            "--set",
            "integrator.scheme=\"weak2\"",
            "--set",
            "integrator.cfl=0.8",
        ])
        .args([
            "--set",
            "time.output_every=0.1",
            "--set",
            "output.average_from=0",
        ])
        .args(["--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8(o.stderr).unwrap();
    assert!(
        err.contains("run stopped at step")
            && err.contains("particle")
            && err.contains("left the domain through the wall"),
        "{err}"
    );
    let s = read_summary(&out);
    assert_eq!(s["status"], "failed");
    // No error figure for a run that did not reach the end, and exit 3.
    for key in ["error_vs_1d", "log_law_slope", "max_rel_l2"] {
        assert!(s[key].is_null(), "{key} = {}", s[key]);
    }
    assert_eq!(o.status.code(), Some(3));
    let f = hdf5::File::open(out.join("run.h5")).unwrap();
    let v = f
        .dataset("last_good/velocity")
        .unwrap()
        .read_raw::<f64>()
        .unwrap();
    assert!(v.iter().all(|x| x.is_finite()));
    // No temporary file is left behind.
    for e in std::fs::read_dir(&out).unwrap() {
        assert!(!e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .starts_with(".partial"));
    }
}

#[test]
fn output_contract() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = run_default(
        &[
            "scene.nx=10",
            "time.end=200",
            "time.output_times=[100, 200]",
        ],
        &["--threads", "1"],
        &out,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let f = hdf5::File::open(out.join("run.h5")).unwrap();
    let kind = f
        .dataset("particles/kind")
        .unwrap()
        .read_raw::<u8>()
        .unwrap();
    let n = kind.len();
    assert_eq!(kind.iter().filter(|k| **k == 0).count(), 100);
    assert_eq!(
        f.dataset("members/0/time")
            .unwrap()
            .read_raw::<f64>()
            .unwrap(),
        vec![100.0, 200.0]
    );
    assert_eq!(
        f.dataset("members/0/position").unwrap().shape(),
        vec![2, n, 2]
    );
    assert_eq!(
        f.dataset("members/0/velocity").unwrap().shape(),
        vec![2, n, 2]
    );
    let cfg: hdf5::types::VarLenUnicode = f.attr("config").unwrap().read_scalar().unwrap();
    assert!(cfg.as_str().contains("kind = \"poiseuille\""));
    assert_eq!(f.attr("seed").unwrap().read_scalar::<u64>().unwrap(), 0);
    let s = read_summary(&out);
    for key in [
        "particles",
        "steps",
        "wall_seconds",
        "particle_steps_per_second",
        "error_vs_morris_series",
    ] {
        assert!(!s[key].is_null(), "summary lacks {key}");
    }
    assert!(out.join("profiles.png").exists());
}

#[test]
fn sweep_writes_a_csv_and_plots_and_records_refused_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let o = common::command("sweep", "frozen-ou.toml", &["time.end=10"])
        .args(["--schemes", "exponential,euler-maruyama"])
        .args(["--dt", "4,0.5", "--particles", "300", "--members", "4,8"])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert!(lines[0].starts_with("scheme,dt,omega_dt"));
    assert_eq!(lines.len(), 1 + 2 * 2 * 2, "{csv}");
    let status = |scheme: &str, dt: &str| -> Vec<&str> {
        lines[1..]
            .iter()
            .filter(|l| l.starts_with(&format!("{scheme},{dt},")))
            .map(|l| l.split(',').nth(6).unwrap())
            .collect()
    };
    // Euler–Maruyama at omega dt = 4 is refused before it runs; every other run is ok.
    assert_eq!(status("euler-maruyama", "4"), ["refused", "refused"]);
    assert_eq!(status("euler-maruyama", "0.5"), ["ok", "ok"]);
    assert_eq!(status("exponential", "4"), ["ok", "ok"]);
    // The steps are a dyadic ladder (4 = 0.5 x 2^3): every ok row has its strong error
    // against the reference on the same path, and it falls with the step.
    let strong = |scheme: &str, dt: &str| -> Vec<f64> {
        lines[1..]
            .iter()
            .filter(|l| l.starts_with(&format!("{scheme},{dt},")))
            .map(|l| l.split(',').nth(13).unwrap().parse().unwrap())
            .collect()
    };
    let (coarse, fine) = (strong("exponential", "4"), strong("exponential", "0.5"));
    for (c, f) in coarse.iter().zip(&fine) {
        assert!(
            c.is_finite() && f.is_finite() && *f < 0.5 * c,
            "{coarse:?} {fine:?}"
        );
    }
    assert!(strong("euler-maruyama", "0.5")
        .iter()
        .all(|e| e.is_finite()));
    for png in [
        "sweep-relative-error.png",
        "sweep-standard-errors.png",
        "sweep-strong-error.png",
    ] {
        assert!(std::fs::metadata(out.join(png)).unwrap().len() > 1000);
    }
    // The rows go to stdout as they complete, so `> file` keeps them.
    let stdout = String::from_utf8(o.stdout).unwrap();
    assert_eq!(stdout.lines().count(), lines.len(), "{stdout}");
}

#[test]
fn channel_sweep_runs_each_scheme_at_fractions_of_its_own_stable_step() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let sets = ["time.end=100", "time.output_times=[100]"];
    let o = common::command("sweep", "poiseuille-laminar.toml", &sets)
        .args([
            "--schemes",
            "kick-drift-kick,weak2,exponential",
            "--nx",
            "10",
        ])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert!(lines[0].starts_with("scheme,dt,cfl,nx,status"), "{csv}");
    assert_eq!(lines.len(), 1 + 3 * 3, "{csv}");
    let rows = |scheme: &str| -> Vec<Vec<&str>> {
        lines[1..]
            .iter()
            .filter(|l| l.starts_with(&format!("{scheme},")))
            .map(|l| l.split(',').collect())
            .collect()
    };
    // cfl 1, 1/2, 1/4 of each scheme's own stable step (the column is that fraction): all run; the
    // error is mostly the spatial one (the same to 1 %), and its time part is second order:
    // the change per halving of dt falls by about 4 (2 would be first order).
    let cfl = |r: &Vec<&str>| r[2].parse::<f64>().unwrap();
    let err = |r: &Vec<&str>| r[9].parse::<f64>().unwrap();
    let (kdk, heun) = (rows("kick-drift-kick"), rows("weak2"));
    assert_eq!(kdk.iter().map(cfl).collect::<Vec<_>>(), [1.0, 0.5, 0.25]);
    assert_eq!(heun.iter().map(cfl).collect::<Vec<_>>(), [1.0, 0.5, 0.25]);
    let e0 = err(&kdk[2]);
    for rows in [&kdk, &heun] {
        for r in rows.iter() {
            assert_eq!(r[4], "ok", "{r:?}");
            assert!((err(r) / e0 - 1.0).abs() < 1e-2, "{r:?} against {e0}");
        }
        let ratio = (err(&rows[0]) - err(&rows[1])) / (err(&rows[1]) - err(&rows[2]));
        assert!((3.0..6.0).contains(&ratio), "{rows:?}: ratio {ratio}");
    }
    // Exponential cannot serve an SPH channel: refused rows that say why.
    for r in rows("exponential") {
        assert_eq!(r[4], "refused");
        assert!(r.join(",").contains("no linear part"), "{r:?}");
    }
    assert!(
        std::fs::metadata(out.join("sweep-error.png"))
            .unwrap()
            .len()
            > 1000
    );
    // Homogeneous axes on a channel: a clear error, no output.
    let out2 = dir.path().join("none");
    let o = bin()
        .arg("sweep")
        .arg(ensemble())
        .args(["--particles", "100", "--out"])
        .arg(&out2)
        .output()
        .unwrap();
    assert!(!o.status.success() && !out2.exists());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--nx"));
}

#[test]
fn homogeneous_output_contract() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = bin()
        .arg("run")
        .arg(common::repo().join("ensembles/homogeneous-shear.toml"))
        .args(["--set", "ensemble.members=3", "--set", "scene.particles=50"])
        .args(["--set", "time.end=2", "--set", "time.output_every=0.5"])
        .args([
            "--set",
            "ensemble.first_member=5",
            "--set",
            "ensemble.store_members=6",
        ])
        .args(["--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let f = hdf5::File::open(out.join("run.h5")).unwrap();
    let shape = |name: &str| f.dataset(name).unwrap().shape();
    let t = f.dataset("stats/time").unwrap().read_raw::<f64>().unwrap();
    assert_eq!(t, vec![0.5, 1.0, 1.5, 2.0]);
    for name in [
        "stats/reynolds_stress",
        "stats/reynolds_stress_stderr",
        "stats/anisotropy",
        "reference/reynolds_stress",
        "reference/lrr_ip_reynolds_stress",
        "reference/anisotropy",
    ] {
        assert_eq!(shape(name), vec![4, 3, 3], "{name}");
    }
    for name in [
        "stats/k",
        "stats/k_stderr",
        "stats/epsilon",
        "stats/epsilon_stderr",
        "stats/production",
        "stats/c0",
        "stats/effective_c_mu",
        "reference/epsilon",
    ] {
        assert_eq!(shape(name), vec![4], "{name}");
    }
    // Members 0..store_members of the whole ensemble keep their particles, named by their
    // global index: of 5..8, member 5.
    assert_eq!(shape("members/5/velocity"), vec![4, 50, 3]);
    assert!(f.dataset("members/6/velocity").is_err());
    // Every member's record, for merging shards.
    assert_eq!(shape("per_member/state"), vec![3, 4, 13]);
    let idx = f
        .dataset("per_member/index")
        .unwrap()
        .read_raw::<u64>()
        .unwrap();
    assert_eq!(idx, vec![5, 6, 7]);
    assert_eq!(shape("particles/kind"), vec![50]);
    let s = read_summary(&out);
    for key in [
        "max_deviation_from_reference_in_se",
        "max_deviation_from_lrr_ip_in_se",
        "relative_error_at_end",
        "wall_seconds",
        "particle_steps_per_second",
    ] {
        assert!(s[key].is_number(), "{key}: {}", s[key]);
    }
    for key in ["anisotropy", "minus_uv", "nu_t_S", "effective_c_mu"] {
        assert!(!s["final"][key].is_null(), "final.{key}");
    }
    // Nothing half-written is left behind.
    let partial = std::fs::read_dir(&out)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .starts_with(".partial-")
        })
        .count();
    assert_eq!(partial, 0);
}

#[test]
fn homogeneous_blow_up_names_member_step_and_c0() {
    // weak2's Euler predictor at S dt = 10 overshoots to P/eps < -(C1 - 1)/C2.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = common::run_cli(
        "homogeneous-shear.toml",
        &common::HOMOGENEOUS_BLOW_UP,
        &[],
        &out,
    );
    // Exit 3: the run stopped (2 is for input refused before computing).
    assert_eq!(o.status.code(), Some(3));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("step 1") && err.contains("member 0") && err.contains("C0 = -"),
        "{err}"
    );
    let s = read_summary(&out);
    assert_eq!(s["status"], "failed");
    assert!(s["failure"].as_str().unwrap().contains("P/eps"));
}

/// The turbulent channel: a case the wall function cannot serve, a step beyond the
/// stable one and a scheme that cannot serve an SPH system are refused before the run,
/// each naming the key and what is allowed, with no output and in far less than the run.
#[test]
fn turbulent_channel_refuses_what_it_cannot_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let channel = common::repo().join("ensembles/channel-mixing-length.toml");
    let channel = channel.to_str().unwrap();
    let cases: &[(&[&str], &[&str])] = &[
        (
            &["scene.reynolds=5000"],
            &[
                "scene.nx",
                "y+ = 7",
                "delta = 50 nu/u* = 8.",
                "scene.nx <= ",
            ],
        ),
        (
            // Too slow for any wall function: the 1-D reference has no log layer.
            &["scene.reynolds=3"],
            &["scene.reynolds", "Re_tau = 2.4", "Re_tau >= 120"],
        ),
        (&["integrator.dt=2.5e-3"], &["integrator.dt", "stable step"]),
        (
            &["integrator.scheme=\"exponential\""],
            &["integrator.scheme", "no linear part"],
        ),
        (
            &["scene.reynolds=64000", "scene.body_force=0.06"],
            &["scene.reynolds", "not both"],
        ),
    ];
    for (sets, needles) in cases {
        let mut args = vec!["run", channel];
        for s in *sets {
            args.extend(["--set", s]);
        }
        let start = std::time::Instant::now();
        let err = fails(&args, &out);
        assert!(
            start.elapsed().as_secs_f64() < 2.0,
            "{sets:?} took too long"
        );
        one_line_error(&err, &format!("{sets:?}"), needles);
    }
}

/// A laminar spec without `integrator.scheme` gets the scene's stable default
/// (kick-drift-kick),
/// and `check` prints the scheme, dt and the integer step count the run will take.
#[test]
fn check_prints_the_scheme_dt_and_steps_that_will_be_used() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(ensemble())
        .unwrap()
        .replace("scheme = \"kick-drift-kick\"", "")
        .replace(
            "../models/",
            &format!("{}/models/", common::repo().display()),
        );
    let file = dir.path().join("no-scheme.toml");
    std::fs::write(&file, text).unwrap();
    let o = bin().arg("check").arg(&file).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8(o.stdout).unwrap();
    let json = stdout.split("# derived").nth(1).expect("a derived section");
    let v: serde_json::Value = serde_json::from_str(json).unwrap();
    let d = &v;
    assert_eq!(d["scheme"], "kick-drift-kick", "{v}");
    assert!(d["steps"].is_u64(), "{v}");
    // 2000 s at dt = 0.8 x 1.25 s: 2000 steps.
    assert_eq!(d["steps"].as_u64(), Some(2000), "{v}");
}

/// The messages of issue 9, each one line naming the file and key, in the TOML's words.
#[test]
fn configuration_errors_are_in_the_users_words() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let shear = common::repo().join("ensembles/homogeneous-shear.toml");
    let shear = shear.to_str().unwrap();
    let cases: &[(&str, &[&str])] = &[
        (
            "model.c0=\"consistant\"",
            &[
                "model.c0",
                "\"consistant\"",
                "a number >= 0 or \"consistent\"",
            ],
        ),
        (
            "scene.particles=\"forty\"",
            &["scene.particles", "expected a whole number >= 0"],
        ),
        ("time.end=\"x\"", &["time.end", "expected a number"]),
        (
            "time.output_every=3",
            &[
                "time.output_every",
                "a divisor of time.end",
                "e.g. 2.5 or 4",
            ],
        ),
    ];
    for (set, needles) in cases {
        let err = fails(&["run", shear, "--set", set], &out);
        one_line_error(&err, set, needles);
        for bad in ["usize", "f64", "C0Spec", "untagged", " in `"] {
            assert!(!err.contains(bad), "{set}: `{err}` shows `{bad}`");
        }
    }
    // An ensemble copied elsewhere: the card path is named, with what it is relative to.
    let copy = dir.path().join("copy.toml");
    std::fs::copy(
        common::repo().join("ensembles/poiseuille-laminar.toml"),
        &copy,
    )
    .unwrap();
    let err = fails(&["run", copy.to_str().unwrap()], &out);
    one_line_error(
        &err,
        "moved ensemble",
        &[
            "model.card",
            "../models/laminar.toml",
            "relative to the ensemble file",
        ],
    );
    assert_eq!(err.matches("No such file").count(), 1, "{err}");
    assert!(!err.contains("os error"), "{err}");
    // An empty file, and a missing table.
    let empty = dir.path().join("empty.toml");
    std::fs::write(&empty, "# nothing yet\n").unwrap();
    one_line_error(
        &fails(&["run", empty.to_str().unwrap()], &out),
        "empty",
        &["empty"],
    );
    let partial = dir.path().join("partial.toml");
    std::fs::write(&partial, "[scene]\nkind = \"frozen-ou\"\n").unwrap();
    one_line_error(
        &fails(&["run", partial.to_str().unwrap()], &out),
        "no [model]",
        &["`model`", "[model] table"],
    );
}

#[test]
fn check_counts_integer_steps_and_summaries_use_the_tomls_names() {
    let o = bin()
        .args(["check"])
        .arg(common::repo().join("ensembles/homogeneous-shear.toml"))
        .output()
        .unwrap();
    let stdout = String::from_utf8(o.stdout).unwrap();
    let d: serde_json::Value =
        serde_json::from_str(stdout.split("# derived").nth(1).unwrap()).unwrap();
    assert!(d["steps"].is_u64(), "{d}");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = common::run_cli(
        "frozen-ou.toml",
        &["time.end=10", "scene.particles=200"],
        &[],
        &out,
    );
    assert!(o.status.success());
    assert_eq!(read_summary(&out)["variant"], "lrr-ip");
}

/// `check spec | head -0`: the closed pipe ends `check` quietly (SIGPIPE, as any
/// command-line tool), not with a panic in `println!`.
#[test]
fn check_into_a_closed_pipe_ends_quietly() {
    use std::os::unix::process::ExitStatusExt;
    let mut child = bin()
        .arg("check")
        .arg(ensemble())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Closed before check has loaded the spec: its first line meets a closed pipe.
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        out.status.success() || out.status.signal() == Some(13),
        "{:?}: {err}",
        out.status
    );
}

/// `check` runs `run`'s own validation (`run::preflight`): Euler–Maruyama beyond its
/// stable step on frozen-ou is refused by both, each with the file named (before, `check`
/// passed it and `run`'s refusal lacked the file); where the scheme is stable but its
/// stationary variance is biased by more than 1 %, both warn and go on.
#[test]
fn check_refuses_and_warns_as_run_does() {
    let dir = tempfile::tempdir().unwrap();
    let frozen = common::repo().join("ensembles/frozen-ou.toml");
    let frozen = frozen.to_str().unwrap();
    let em = "integrator.scheme=\"euler-maruyama\"";
    let check = bin().args(["check", frozen, "--set", em]).output().unwrap();
    assert_eq!(check.status.code(), Some(2));
    let out = dir.path().join("out");
    let run = fails(&["run", frozen, "--set", em], &out);
    let check = String::from_utf8(check.stderr).unwrap();
    assert_eq!(check, run);
    one_line_error(
        &run,
        "Euler-Maruyama beyond its step",
        &[
            "frozen-ou.toml: integrator.dt = 5",
            "diverges",
            "allowed dt <",
        ],
    );
    let small = ["--set", em, "--set", "integrator.dt=0.1"];
    let check = bin().arg("check").arg(frozen).args(small).output().unwrap();
    assert!(check.status.success());
    let err = String::from_utf8(check.stderr).unwrap();
    assert!(
        err.contains("frozen-ou.toml: warning: Euler–Maruyama at integrator.dt = 0.1")
            && err.contains("biases the stationary variance"),
        "{err}"
    );
}

/// Without a terminal a run says up front how long it will take (an estimate from a
/// measured cost per particle-step) and prints plain progress lines (step, percentage,
/// elapsed, time left; every minute, here every call through
/// `LANGEVIN_SPH_PROGRESS_SECONDS=0`); `--quiet` silences both. Before, stderr stayed
/// silent until the end.
#[test]
fn long_work_is_visible_without_a_terminal() {
    let dir = tempfile::tempdir().unwrap();
    for quiet in [false, true] {
        let out = dir.path().join(format!("out-{quiet}"));
        let mut c = bin();
        c.arg("run")
            .arg(common::repo().join("ensembles/frozen-ou.toml"))
            .arg("--out")
            .arg(&out)
            .env("LANGEVIN_SPH_PROGRESS_SECONDS", "0");
        if quiet {
            c.arg("--quiet");
        }
        let o = c.output().unwrap();
        assert!(o.status.success());
        let err = String::from_utf8(o.stderr).unwrap();
        let first = err.lines().next().unwrap_or("");
        let progress = err
            .lines()
            .filter(|l| l.starts_with("progress: member-step"))
            .count();
        if quiet {
            assert!(!err.contains("estimated") && progress == 0, "{err}");
        } else {
            assert!(
                first.starts_with("run: ")
                    && first.contains("steps")
                    && first.contains("estimated"),
                "{err}"
            );
            assert!(progress > 0, "{err}");
            assert!(
                err.contains("estimated time left") && err.contains(" %)"),
                "{err}"
            );
        }
    }
}

/// A `--set` mistake names `--set KEY=VALUE` (the file is fine), with the allowed range;
/// a `--set` of one of two alternative keys replaces the file's other, and `check` says so
/// (before, `--set scene.body_force` on a file with `scene.reynolds` was refused as "not
/// both", and every `--set` mistake blamed the file).
#[test]
fn the_command_line_wins_and_is_named() {
    let ml = common::repo().join("ensembles/channel-mixing-length.toml");
    let ml = ml.to_str().unwrap();
    let err = |set: &str| {
        let o = bin().args(["check", ml, "--set", set]).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{set}");
        String::from_utf8(o.stderr).unwrap()
    };
    let e = err("scene.nx=twenty");
    one_line_error(
        &e,
        "a word for nx",
        &[
            "--set scene.nx=twenty:",
            "whole number",
            "allowed 4 to 4000",
        ],
    );
    assert!(!e.contains(".toml"), "{e}");
    let e = err("scene.nx=2");
    one_line_error(
        &e,
        "nx below range",
        &["--set scene.nx=2: allowed 4 to 4000"],
    );
    let o = bin()
        .args(["check", ml, "--set", "scene.body_force=0.0637"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let e = String::from_utf8(o.stderr).unwrap();
    assert!(
        e.contains("note: --set scene.body_force replaces the file's scene.reynolds"),
        "{e}"
    );
    let resolved = String::from_utf8(o.stdout).unwrap();
    assert!(resolved.contains("body_force = 0.0637") && !resolved.contains("reynolds = 64000"));
}

/// `integrator.cfl` is a fraction of each scheme's own stable step, so the shipped files
/// run at any resolution their scene allows (before: `--set scene.nx=80` on the laminar
/// file was refused at its own cfl, "allowed <= 0.61875", and nx = 160 at 0.309): `check`
/// accepts them, and the step it will take is the file's cfl times the scheme's limit.
#[test]
fn resolution_changes_just_work_at_the_files_cfl() {
    // The turbulent channels allow nx <= 94 at Re = 64,000 (first layer at y+ >= 30).
    for (file, cfl, nxs) in [
        ("poiseuille-laminar.toml", 0.8, &[20, 80, 160][..]),
        ("channel-mixing-length.toml", 0.8, &[20, 80]),
        ("channel-glm.toml", 0.5, &[20, 80]),
    ] {
        for &nx in nxs {
            for scheme in ["kick-drift-kick", "weak2", "euler-maruyama"] {
                let nx_set = format!("scene.nx={nx}");
                let sch = format!("integrator.scheme=\"{scheme}\"");
                let o = common::command("check", file, &[&nx_set, &sch])
                    .output()
                    .unwrap();
                let out = String::from_utf8_lossy(&o.stdout);
                assert!(
                    o.status.success(),
                    "{file} nx = {nx} {scheme}: {}",
                    String::from_utf8_lossy(&o.stderr)
                );
                let d = common::derived(&out);
                let (dt, limit) = (d["dt"].as_f64().unwrap(), d["dt_limit"].as_f64().unwrap());
                assert!(
                    (dt / limit - cfl).abs() < 1e-12,
                    "{file} nx = {nx} {scheme}: dt {dt} against the limit {limit}"
                );
            }
        }
    }
}

/// A bad value that a model card gave names the card, not the ensemble file that points
/// to it; the same key given on the command line names the `--set` argument.
#[test]
fn a_model_cards_mistake_names_the_card() {
    let dir = tempfile::tempdir().unwrap();
    let card = dir.path().join("bad-card.toml");
    std::fs::write(
        &card,
        "name = \"bad\"\nvariant = \"lrr-ip\"\nc1 = 1.8\nc2 = 5.0\n",
    )
    .unwrap();
    let set = format!("model.card=\"{}\"", card.display());
    let o = common::command("check", "homogeneous-shear.toml", &[&set])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("bad-card.toml") && err.contains("model.c2"),
        "{err}"
    );
    assert!(!err.contains("homogeneous-shear.toml"), "{err}");
    let o = common::command("check", "homogeneous-shear.toml", &[&set, "model.c2=7"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--set model.c2=7"), "{err}");
}

/// The GLM channel's estimator keys are refused by a homogeneous scene (and by the
/// eddy-viscosity channel), not silently ignored.
#[test]
fn glm_only_keys_are_refused_elsewhere() {
    for (file, set) in [
        ("homogeneous-shear.toml", "model.conserve_momentum=true"),
        ("homogeneous-shear.toml", "model.leave_one_out=true"),
        ("homogeneous-shear.toml", "model.wall_mean=log-law"),
        ("channel-mixing-length.toml", "model.conserve_momentum=true"),
    ] {
        let o = common::command("check", file, &[set]).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{file} {set}: {err}");
        assert!(err.contains("only used by the GLM"), "{file} {set}: {err}");
    }
}
