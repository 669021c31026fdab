//! Fuzzing the input: every example ensemble and model card, mutated (a key dropped or
//! misspelled, a value replaced by another type, a number out of range, NaN, infinities,
//! a huge array), is loaded and described as `check` does: never a panic, and every
//! refusal is one line naming the file. A sample also goes through the binary: exit 2.

mod common;
use langevin_sph::run;
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// Every key path of a table, `a.b.c`.
fn paths(t: &Table, prefix: &str, out: &mut Vec<String>) {
    for (k, v) in t {
        let p = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        if let Value::Table(sub) = v {
            paths(sub, &p, out);
        }
        out.push(p);
    }
}

fn parent_of<'t>(t: &'t mut Table, path: &str) -> Option<(&'t mut Table, String)> {
    let mut parts: Vec<&str> = path.split('.').collect();
    let last = parts.pop()?.to_string();
    let mut cur = t;
    for p in parts {
        cur = cur.get_mut(p)?.as_table_mut()?;
    }
    Some((cur, last))
}

fn replacement(i: usize) -> Value {
    match i % 12 {
        0 => Value::String("abc".into()),
        1 => Value::Boolean(true),
        2 => Value::Array(vec![Value::Integer(1), Value::Integer(2)]),
        3 => Value::Table(Table::new()),
        4 => Value::Integer(-1),
        5 => Value::Integer(0),
        6 => Value::Float(1e308),
        7 => Value::Float(f64::NAN),
        8 => Value::Float(f64::INFINITY),
        9 => Value::Float(-0.5),
        10 => Value::Array((0..20_000).map(|k| Value::Float(k as f64)).collect()),
        _ => Value::Integer(3),
    }
}

/// The example files, ensembles with their paths and the cards they point to.
fn examples() -> Vec<PathBuf> {
    let mut v = Vec::new();
    for dir in ["ensembles", "models"] {
        for e in std::fs::read_dir(common::repo().join(dir)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "toml") {
                v.push(p);
            }
        }
    }
    v.sort();
    v
}

/// A scratch tree `ensembles/`, `models/` holding copies of the examples, so that a
/// mutated file keeps its relative card paths.
fn scratch() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for sub in ["ensembles", "models"] {
        std::fs::create_dir(dir.path().join(sub)).unwrap();
        for e in std::fs::read_dir(common::repo().join(sub)).unwrap() {
            let p = e.unwrap().path();
            std::fs::copy(&p, dir.path().join(sub).join(p.file_name().unwrap())).unwrap();
        }
    }
    dir
}

/// Mutate `file` (an example) by `op` at key number `key`, write it into the scratch tree
/// (a card is mutated in place and loaded through the ensembles that use it).
fn mutate(root: &Path, file: &Path, op: usize, key: usize, value: usize) -> PathBuf {
    let text = std::fs::read_to_string(file).unwrap();
    let mut t: Table = text.parse().unwrap();
    let mut keys = Vec::new();
    paths(&t, "", &mut keys);
    let k = keys[key % keys.len()].clone();
    if let Some((parent, last)) = parent_of(&mut t, &k) {
        match op % 3 {
            0 => {
                parent.remove(&last);
            }
            1 => {
                let v = parent.remove(&last).unwrap();
                parent.insert(format!("{last}x"), v);
            }
            _ => {
                parent.insert(last, replacement(value));
            }
        }
    }
    let sub = file.parent().unwrap().file_name().unwrap();
    let target = root.join(sub).join(file.file_name().unwrap());
    std::fs::write(&target, toml::to_string(&t).unwrap()).unwrap();
    target
}

/// Load (and describe) every ensemble of the scratch tree: no panic, refusals on one line.
fn check_all(root: &Path) -> (usize, usize) {
    let (mut ok, mut refused) = (0, 0);
    for e in std::fs::read_dir(root.join("ensembles")).unwrap() {
        let p = e.unwrap().path();
        let r = std::panic::catch_unwind(|| match langevin_sph::run::load(&p, &[]) {
            Ok(l) => {
                let _ = run::describe(&l);
                Ok(())
            }
            Err(e) => Err(e.to_string()),
        });
        match r {
            Err(_) => panic!(
                "panic on {}:\n{}",
                p.display(),
                std::fs::read_to_string(&p).unwrap()
            ),
            Ok(Ok(())) => ok += 1,
            Ok(Err(msg)) => {
                assert_eq!(msg.trim().lines().count(), 1, "{msg}");
                assert!(msg.contains(".toml"), "no file named: {msg}");
                refused += 1;
            }
        }
    }
    (ok, refused)
}

/// [`check_all`] within `secs` seconds: a mutation that hangs (a bisection that cannot
/// converge, a step count walked one step at a time) fails the test instead of the CI run.
fn check_all_within(root: &Path, secs: u64, what: &str) -> (usize, usize) {
    let (tx, rx) = std::sync::mpsc::channel();
    let r = root.to_path_buf();
    std::thread::spawn(move || {
        let _ = tx.send(std::panic::catch_unwind(|| check_all(&r)));
    });
    match rx.recv_timeout(std::time::Duration::from_secs(secs)) {
        Ok(Ok(counts)) => counts,
        Ok(Err(p)) => std::panic::resume_unwind(p),
        Err(_) => panic!("{what}: loading and describing took more than {secs} s"),
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 100,
        // The same cases on every run (CI included); the scan of every mutation is the
        // ignored test `every_mutation_is_checked_quickly`.
        rng_seed: proptest::test_runner::RngSeed::Fixed(20261215),
        ..ProptestConfig::default()
    })]
    #[test]
    fn mutated_examples_never_panic_and_refuse_on_one_line(
        file in 0usize..64, op in 0usize..3, key in 0usize..64, value in 0usize..12
    ) {
        let files = examples();
        let root = scratch();
        let target = mutate(root.path(), &files[file % files.len()], op, key, value);
        let what = format!("{} (op {op}, key {key}, value {value})", target.display());
        let (ok, refused) = check_all_within(root.path(), 30, &what);
        prop_assert!(ok + refused > 0);
    }
}

#[test]
fn the_binary_exits_2_with_one_line_on_mutated_examples() {
    let files = examples();
    let mut refused = 0;
    for (i, f) in files.iter().enumerate() {
        for op in 0..3 {
            let root = scratch();
            let p = mutate(root.path(), f, op, 7 * i + op, i + op);
            // A mutated card is loaded through the ensemble that uses it.
            let ensembles: Vec<PathBuf> = if p.parent().unwrap().ends_with("models") {
                std::fs::read_dir(root.path().join("ensembles"))
                    .unwrap()
                    .map(|e| e.unwrap().path())
                    .collect()
            } else {
                vec![p]
            };
            for e in ensembles {
                let o = std::process::Command::new(env!("CARGO_BIN_EXE_langevin-sph"))
                    .arg("check")
                    .arg(&e)
                    .output()
                    .unwrap();
                let err = String::from_utf8_lossy(&o.stderr);
                match o.status.code() {
                    Some(0) => {}
                    Some(2) => {
                        assert_eq!(err.trim().lines().count(), 1, "{}: {err}", e.display());
                        refused += 1;
                    }
                    c => panic!("{}: exit {c:?}: {err}", e.display()),
                }
            }
        }
    }
    eprintln!("{} files x 3 mutations: {refused} refusals", files.len());
    assert!(
        refused > 10,
        "only {refused} refusals: the mutations do not bite"
    );
}

/// Every mutation of every example (about 4,000), each within 5 s: the exhaustive form of
/// the property test (18 minutes here with 10 examples, 2026-12-15).
#[test]
#[ignore = "long: every mutation of every example, about 18 minutes"]
fn every_mutation_is_checked_quickly() {
    for f in examples() {
        let t: Table = std::fs::read_to_string(&f).unwrap().parse().unwrap();
        let mut keys = Vec::new();
        paths(&t, "", &mut keys);
        for (key, name) in keys.iter().enumerate() {
            for op in 0..3 {
                for value in 0..if op == 2 { 12 } else { 1 } {
                    let root = scratch();
                    mutate(root.path(), &f, op, key, value);
                    let what = format!("{}: {name} (op {op}, value {value})", f.display());
                    check_all_within(root.path(), 5, &what);
                }
            }
        }
    }
}
