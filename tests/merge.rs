//! `langevin-sph merge`: shards of one homogeneous ensemble merge into the same bits as
//! one run of all the members (every dataset and attribute of `run.h5`, and the summary
//! apart from its timings), in any order of the shard arguments; mismatched
//! configurations, gaps and overlaps are refused with the key or the ranges named.

mod common;
use std::path::Path;

fn bin() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_langevin-sph"))
}

const BASE: [&str; 2] = ["scene.particles=500", "time.end=4"];

fn shard(out: &Path, first: usize, members: usize, extra: &[&str]) {
    let (f, m) = (
        format!("ensemble.first_member={first}"),
        format!("ensemble.members={members}"),
    );
    let mut sets: Vec<&str> = BASE.to_vec();
    sets.extend([f.as_str(), m.as_str()]);
    sets.extend(extra);
    let o = common::run_cli("homogeneous-shear.toml", &sets, &["--threads", "1"], out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn merge(dirs: &[&Path], out: &Path) -> std::process::Output {
    bin()
        .arg("merge")
        .args(dirs)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

#[test]
fn shards_merge_into_the_bits_of_one_run() {
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| dir.path().join(n);
    let members = "ensemble.members=8";
    let mut sets: Vec<&str> = BASE.to_vec();
    sets.extend([members, "ensemble.store_members=3"]);
    let o = common::run_cli("homogeneous-shear.toml", &sets, &[], &d("one"));
    assert!(o.status.success());
    // Three shards of unequal size; the stored members (0..3) straddle the first two.
    shard(&d("s0"), 0, 2, &["ensemble.store_members=2"]);
    shard(&d("s1"), 2, 4, &["ensemble.store_members=3"]);
    shard(&d("s2"), 6, 2, &["ensemble.store_members=2"]);
    // The store_members keys differ between shards: refused, naming the key.
    let o = merge(&[&d("s0"), &d("s1"), &d("s2")], &d("bad"));
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("`ensemble.store_members` differs"), "{err}");
    assert!(!d("bad").exists());
    // Same keys: merged in any argument order, the same bits as one run.
    for (name, first, count) in [("t0", 0, 2), ("t1", 2, 4), ("t2", 6, 2)] {
        shard(&d(name), first, count, &["ensemble.store_members=3"]);
    }
    let o = merge(&[&d("t2"), &d("t0"), &d("t1")], &d("merged"));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    common::same_result(&d("one"), &d("merged"));
    // The merged summary names the threads the shards ran on (1), not the merge's own.
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d("merged").join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(s["threads"], 1, "{s}");
}

#[test]
fn gaps_overlaps_and_other_configurations_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| dir.path().join(n);
    shard(&d("a"), 0, 2, &[]);
    shard(&d("b"), 4, 2, &[]);
    shard(&d("c"), 1, 2, &[]);
    shard(&d("other"), 2, 2, &["scene.k=2"]);
    let cases: [(&[&str], &[&str]); 3] = [
        (&["a", "b"], &["members 2..4 are in no shard"]),
        (
            &["a", "c"],
            &["members 1..2 are in both", "(0..2)", "(1..3)"],
        ),
        (&["a", "other"], &["`scene.k` differs", "1.0 against 2"]),
    ];
    for (names, needles) in cases {
        let dirs: Vec<std::path::PathBuf> = names.iter().map(|n| d(n)).collect();
        let refs: Vec<&Path> = dirs.iter().map(|p| p.as_path()).collect();
        let o = merge(&refs, &d("out"));
        assert_eq!(o.status.code(), Some(2), "{names:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        for n in needles {
            assert!(err.contains(n), "{names:?}: `{err}` lacks `{n}`");
        }
        assert!(!d("out").exists());
    }
}

/// A GLM channel with the kernel mean (its members independent): shards merge into the
/// bits of one run, the stored members straddling two shards; with a coupled mean (the
/// slab) `merge` and `slurm` refuse, saying why.
#[test]
fn glm_channel_shards_merge_into_the_bits_of_one_run() {
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| dir.path().join(n);
    let base = [
        "scene.nx=20",
        "time.end=0.01",
        "time.output_every=0.002",
        "output.average_from=0.004",
        "output.plot=false",
        "ensemble.store_members=3",
    ];
    let run = |out: &Path, extra: &[&str]| {
        let mut sets: Vec<&str> = base.to_vec();
        sets.extend(extra);
        let o = common::run_cli("channel-glm.toml", &sets, &[], out);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    run(&d("one"), &["ensemble.members=5"]);
    run(&d("a"), &["ensemble.members=2"]);
    run(&d("b"), &["ensemble.members=3", "ensemble.first_member=2"]);
    let o = merge(&[&d("b"), &d("a")], &d("merged"));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    common::same_result(&d("one"), &d("merged"));

    let slab = ["model.mean=slab", "ensemble.members=2"];
    run(&d("s0"), &slab);
    run(&d("s1"), &[slab[0], slab[1], "ensemble.first_member=2"]);
    let o = merge(&[&d("s0"), &d("s1")], &d("bad"));
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("model.mean = \"slab\"") && err.contains("as one job"),
        "{err}"
    );
    assert!(!d("bad").exists());
    let o = common::command("slurm", "channel-glm.toml", &["model.mean=slab"])
        .args(["--shards", "2", "--out"])
        .arg(d("slurm-out"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("could not be merged"), "{err}");
}
