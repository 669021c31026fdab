//! The output directory's lifecycle and interrupts (docs/output.md): every `--out`
//! problem is found before any computation, with the path named; a run moves its result
//! into place whole; a previous result is replaced only with `--force` and never by a
//! failed or interrupted run; nothing temporary is left behind.

mod common;
use std::path::Path;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_langevin-sph"))
}

/// The default laminar channel (a few seconds of computing), with `args`.
fn laminar(args: &[&str]) -> Command {
    let mut c = bin();
    c.arg("run")
        .arg(common::repo().join("ensembles/poiseuille-laminar.toml"))
        .args(["--quiet", "--threads", "1"])
        .args(args);
    c
}

/// A short homogeneous run (well under a second) into `out`.
fn short(out: &Path, extra: &[&str]) -> Output {
    common::run_cli(
        "frozen-ou.toml",
        &["time.end=10", "scene.particles=500"],
        extra,
        out,
    )
}

/// Every entry of `dir` with its bytes: a result, to compare before and after.
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let name = e.file_name().to_string_lossy().into_owned();
            (name, std::fs::read(e.path()).unwrap_or_default())
        })
        .collect();
    v.sort();
    v
}

/// Nothing hidden (staging, old or partial) is left in `dir`.
fn no_leftovers(dir: &Path) {
    for e in std::fs::read_dir(dir).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.starts_with('.'), "left behind: {name}");
    }
}

#[test]
fn every_bad_out_is_refused_before_computing_with_the_path_named() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("afile");
    std::fs::write(&file, "x").unwrap();
    let previous = dir.path().join("previous");
    std::fs::create_dir(&previous).unwrap();
    std::fs::write(previous.join("summary.json"), "{}").unwrap();
    let below = file.join("sub");
    let cases: [(&Path, &[&str]); 4] = [
        (&file, &["afile", "a file is in the way"]),
        (&below, &["afile/sub", "is a file, not a directory"]),
        // Not creatable even by root.
        (
            Path::new("/proc/langevin-sph-test/out"),
            &["/proc/langevin-sph-test", "cannot create its parent"],
        ),
        (
            &previous,
            &["previous", "holds a previous result", "--force"],
        ),
    ];
    for (out, needles) in cases {
        let start = Instant::now();
        let o = laminar(&[]).arg("--out").arg(out).output().unwrap();
        // The run takes seconds; a refusal takes milliseconds.
        assert!(
            start.elapsed() < Duration::from_millis(1500),
            "{out:?} took {:?}",
            start.elapsed()
        );
        assert_eq!(o.status.code(), Some(2), "{out:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        for n in needles {
            assert!(err.contains(n), "{out:?}: `{err}` lacks `{n}`");
        }
    }
    // Nothing was created, and the previous result is as it was.
    assert_eq!(
        snapshot(&previous),
        [("summary.json".to_string(), b"{}".to_vec())]
    );
    no_leftovers(dir.path());
    // A refused configuration creates nothing, not even the parent.
    let nested = dir.path().join("a/b/out");
    let o = laminar(&["--set", "scene.nx=0"])
        .arg("--out")
        .arg(&nested)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(!dir.path().join("a").exists());
}

#[test]
fn force_replaces_a_result_whole_and_a_failed_rerun_leaves_it_whole() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    assert!(short(&out, &[]).status.success());
    // A stale file of an older run: a forced rerun must not leave it beside the new result.
    std::fs::write(out.join("stale.txt"), "old").unwrap();
    let o = short(&out, &["--force"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!out.join("stale.txt").exists());
    assert!(out.join("summary.json").exists() && out.join("run.h5").exists());
    let before = snapshot(&out);
    // A rerun that blows up (weak2 far beyond its step) keeps the previous result whole
    // and puts its diagnostics beside it.
    let o = common::run_cli(
        "homogeneous-shear.toml",
        &common::HOMOGENEOUS_BLOW_UP,
        &["--force"],
        &out,
    );
    assert_eq!(o.status.code(), Some(3));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("out.failed"), "{err}");
    assert_eq!(snapshot(&out), before);
    let failed: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("out.failed/summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(failed["status"], "failed");
    no_leftovers(dir.path());
}

/// `--force` replaces only a directory this program wrote (its marker file, or an older
/// result's files): a directory holding a user's notes is refused, with or without
/// `--force`, naming what is there, and nothing in it is touched (before, `--force` called
/// it "a previous result (1 entry)" and replaced it whole).
#[test]
fn force_never_deletes_a_directory_this_program_did_not_write() {
    let dir = tempfile::tempdir().unwrap();
    let notes = dir.path().join("notes");
    std::fs::create_dir(&notes).unwrap();
    std::fs::write(notes.join("notes.txt"), "my notes").unwrap();
    for force in [false, true] {
        let args: &[&str] = if force { &["--force"] } else { &[] };
        let o = short(&notes, args);
        assert_eq!(o.status.code(), Some(2), "force {force}");
        let err = String::from_utf8_lossy(&o.stderr);
        for n in ["notes", "notes.txt", "not a result of this program"] {
            assert!(err.contains(n), "`{err}` lacks `{n}`");
        }
        assert_eq!(
            snapshot(&notes),
            [("notes.txt".to_string(), b"my notes".to_vec())]
        );
    }
    // A result carries the marker, and --force replaces it.
    let out = dir.path().join("out");
    assert!(short(&out, &[]).status.success());
    assert!(out.join(langevin_sph::io::outdir::MARKER).is_file());
    assert!(short(&out, &["--force"]).status.success());
    no_leftovers(dir.path());
}

/// Start the laminar run into `out` (over a previous result, with --force), send `signal`
/// after `after`, and return its output.
fn interrupt(out: &Path, signal: &str, after: Duration, pause: Option<&str>) -> Output {
    let mut c = laminar(&["--force", "--out"]);
    c.arg(out);
    if let Some(p) = pause {
        c.env("LANGEVIN_SPH_TEST_PAUSE_BEFORE_COMMIT", p).args([
            "--set",
            "time.end=100",
            "--set",
            "time.output_times=[100]",
        ]);
    }
    let child = c
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(after);
    let k = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(k.success());
    child.wait_with_output().unwrap()
}

#[test]
fn an_interrupt_stops_cleanly_and_leaves_the_previous_result_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    assert!(short(&out, &[]).status.success());
    let before = snapshot(&out);
    // Midway through the stepping (the run takes seconds): SIGINT, then SIGTERM.
    for (signal, code, name) in [("-INT", 130, "SIGINT"), ("-TERM", 143, "SIGTERM")] {
        let o = interrupt(&out, signal, Duration::from_millis(600), None);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "{err}");
        assert!(err.contains(&format!("interrupted by {name}")), "{err}");
        assert!(
            err.contains("run stopped at step") && err.contains("unchanged"),
            "{err}"
        );
        // Asked for, not an error: said as what happened, with the time once.
        assert!(err.trim_start().starts_with("stopped: "), "{err}");
        assert_eq!(err.matches("t = ").count(), 1, "{err}");
        assert_eq!(snapshot(&out), before);
        no_leftovers(dir.path());
    }
    // After the result is written, before it is moved into place.
    let o = interrupt(&out, "-INT", Duration::from_millis(1500), Some("3"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("while writing the output"), "{err}");
    assert_eq!(snapshot(&out), before);
    no_leftovers(dir.path());
}

#[test]
fn a_result_written_meanwhile_by_another_run_is_not_replaced() {
    // Two runs into the same new --out: the first to finish takes it; the second keeps its
    // result beside it and says where.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let mut slow = laminar(&["--set", "time.end=500", "--set", "time.output_times=[500]"]);
    let slow = slow
        .arg("--out")
        .arg(&out)
        .env("LANGEVIN_SPH_TEST_PAUSE_BEFORE_COMMIT", "3")
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(300));
    assert!(short(&out, &[]).status.success());
    let before = snapshot(&out);
    let o = slow.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("another run wrote a result there"), "{err}");
    assert_eq!(snapshot(&out), before);
    let kept: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("out.") && !n.ends_with(".failed"))
        .collect();
    assert_eq!(kept.len(), 1, "{kept:?}");
    assert!(dir.path().join(&kept[0]).join("summary.json").exists());
}
