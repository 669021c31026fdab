//! `langevin-sph slurm`: the scripts it writes, run as Slurm would run them (each array
//! task with its `SLURM_ARRAY_TASK_ID`, then the merge), give the bits of one run of the
//! whole ensemble; and the scripts say what a user would check before submitting.
//! The first two play the scheduler's part; the last runs a real one-node Slurm.

mod common;

/// `bash <scripts>/<name>` as Slurm would start it: array task `task` (if any).
fn script(scripts: &std::path::Path, name: &str, task: Option<usize>) -> std::process::Command {
    let mut c = std::process::Command::new("bash");
    c.arg(scripts.join(name));
    if let Some(i) = task {
        c.env("SLURM_ARRAY_TASK_ID", i.to_string())
            .env("SLURM_CPUS_PER_TASK", "1");
    }
    c
}

/// One uninterrupted run of the homogeneous-shear ensemble with `sets` into `dir/one`,
/// the bits the shards must give.
fn reference(dir: &std::path::Path, sets: &[&str]) -> std::path::PathBuf {
    let one = dir.join("one");
    assert!(common::run_cli("homogeneous-shear.toml", sets, &[], &one)
        .status
        .success());
    one
}

/// `langevin-sph slurm ensembles/homogeneous-shear.toml` with `sets` and `args`, writing
/// for `--out out`.
fn slurm(sets: &[&str], out: &std::path::Path, args: &[&str]) -> std::process::Output {
    slurm_of("homogeneous-shear.toml", sets, out, args)
}

fn slurm_of(
    file: &str,
    sets: &[&str],
    out: &std::path::Path,
    args: &[&str],
) -> std::process::Output {
    common::command("slurm", file, sets)
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

/// Run it to success; its stdout.
fn script_ok(scripts: &std::path::Path, name: &str, task: Option<usize>) -> String {
    let o = script(scripts, name, task).output().unwrap();
    assert!(
        o.status.success(),
        "{name} {task:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn the_array_tasks_and_the_merge_give_the_bits_of_one_run() {
    let dir = tempfile::tempdir().unwrap();
    let sets = [
        "scene.particles=400",
        "time.end=4",
        "ensemble.members=7",
        "ensemble.store_members=2",
    ];
    let one = reference(dir.path(), &sets);
    let out = dir.path().join("merged");
    let o = slurm(
        &sets,
        &out,
        &["--shards", "3", "--sbatch-arg=--time=00:10:00"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let scripts = dir.path().join("merged.slurm");
    let shard = std::fs::read_to_string(scripts.join("shard.sbatch")).unwrap();
    assert!(shard.contains("#SBATCH --array=0-2"), "{shard}");
    assert!(shard.contains("#SBATCH --time=00:10:00"), "{shard}");
    assert!(shard.contains("SLURM_CPUS_PER_TASK"), "{shard}");
    let submit = std::fs::read_to_string(scripts.join("submit.sh")).unwrap();
    assert!(submit.contains("--dependency=afterok:"), "{submit}");
    // The scheduler's part: every array task (7 members in shards of 2, 2 and 3), then the
    // merge.
    for i in 0..3 {
        script_ok(&scripts, "shard.sbatch", Some(i));
    }
    script_ok(&scripts, "merge.sbatch", None);
    common::same_result(&one, &out);
    // A second `slurm` for the same result is refused before writing anything.
    let o = slurm(&[], &out, &["--shards", "3"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("holds a previous result"));
}

/// The same against a real Slurm: a one-node cluster (`.ci/slurm-up`, stopped again by its
/// pid files if this test started it), `langevin-sph slurm --submit`, then waiting for the
/// merged result. Needs the Debian packages `slurm-wlm` and `munge`, which `.ci/run`
/// installs (measured here: 35 s from a cold start, both cases); skipped without them
/// outside CI.
#[test]
fn a_real_slurm_runs_the_array_and_then_the_merge() {
    let have = std::process::Command::new("sh")
        .args([
            "-c",
            "command -v sbatch && command -v slurmctld && command -v munged",
        ])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !have && std::env::var_os("CI").is_none() {
        // A user's machine without Slurm (the README's set-up needs only HDF5); CI
        // installs it (.ci/run), and there its absence fails the test.
        eprintln!("skipped: Slurm is not installed (apt-get install -y slurm-wlm munge)");
        return;
    }
    assert!(
        have,
        "Slurm is not installed: apt-get install -y slurm-wlm munge"
    );
    let up = std::process::Command::new("bash")
        .arg(common::repo().join(".ci/slurm-up"))
        .output()
        .unwrap();
    assert!(
        up.status.success(),
        "{}",
        String::from_utf8_lossy(&up.stdout)
    );
    let started = String::from_utf8_lossy(&up.stdout).contains("started");
    let result = std::panic::catch_unwind(real_slurm_cases);
    if started {
        let _ = std::process::Command::new("bash")
            .arg(common::repo().join(".ci/slurm-down"))
            .status();
    }
    if let Err(p) = result {
        std::panic::resume_unwind(p);
    }
}

/// Submit `langevin-sph slurm --submit` for `sets` into `out`; returns the array's job id.
fn submit(sets: &[&str], shards: &str, out: &std::path::Path) -> String {
    submit_of("homogeneous-shear.toml", sets, shards, out)
}

fn submit_of(file: &str, sets: &[&str], shards: &str, out: &std::path::Path) -> String {
    let o = slurm_of(
        file,
        sets,
        out,
        &[
            "--shards",
            shards,
            "--sbatch-arg=--cpus-per-task=1",
            "--submit",
        ],
    );
    let said = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "{said}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(said.contains("merge:  job"), "{said}");
    said.split("shards: job ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .unwrap_or_else(|| panic!("no job id in: {said}"))
        .to_string()
}

fn wait_for(path: &std::path::Path, secs: u64) -> bool {
    let start = std::time::Instant::now();
    while !path.exists() && start.elapsed().as_secs() < secs {
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    path.exists()
}

fn scontrol(args: &[&str]) -> bool {
    std::process::Command::new("scontrol")
        .args(args)
        .output()
        .is_ok_and(|o| o.status.success())
}

/// The cases against the running Slurm: a 4-shard array and its merge, of a homogeneous
/// ensemble and of a short GLM channel ensemble; then a 2-shard
/// array whose task 0 is requeued while it runs (`scontrol requeue`: Slurm stops it with
/// SIGTERM, the run writes its checkpoint, and the task starts again and resumes it),
/// and the merge after it. Both: the bits of one run.
fn real_slurm_cases() {
    let dir = tempfile::tempdir().unwrap();
    let sets = ["scene.particles=300", "time.end=4", "ensemble.members=8"];
    let one = reference(dir.path(), &sets);
    let out = dir.path().join("merged");
    submit(&sets, "4", &out);
    assert!(
        wait_for(&out.join("summary.json"), 180),
        "no merged result after 180 s"
    );
    common::same_result(&one, &out);

    // A short GLM channel ensemble (kernel mean, members independent), 4 shards of 2.
    let sets = [
        "scene.nx=20",
        "time.end=0.01",
        "time.output_every=0.002",
        "output.average_from=0.004",
        "ensemble.members=8",
        "ensemble.store_members=3",
        "output.plot=false",
    ];
    let one = dir.path().join("one-glm");
    assert!(common::run_cli("channel-glm.toml", &sets, &[], &one)
        .status
        .success());
    let out = dir.path().join("merged-glm");
    submit_of("channel-glm.toml", &sets, "4", &out);
    assert!(
        wait_for(&out.join("summary.json"), 180),
        "no merged GLM result after 180 s"
    );
    common::same_result(&one, &out);

    // Requeued while running: about 8 s a shard here, its first checkpoint after 0.4 s.
    let sets = [
        "scene.particles=40000",
        "time.end=40",
        "ensemble.members=6",
        "output.checkpoint_every=2",
        "output.plot=false",
    ];
    let one = dir.path().join("one-requeue");
    assert!(common::run_cli("homogeneous-shear.toml", &sets, &[], &one)
        .status
        .success());
    let out = dir.path().join("requeued");
    let job = submit(&sets, "2", &out);
    let task = format!("{job}_0");
    let ck = dir.path().join("requeued.shards/shard-0.checkpoint.h5");
    assert!(wait_for(&ck, 120), "task 0 wrote no checkpoint");
    assert!(scontrol(&["requeue", &task]), "scontrol requeue {task}");
    // A requeued job waits for a begin time (about 2 minutes); start it now once it is
    // pending again.
    let start = std::time::Instant::now();
    while !out.join("summary.json").exists() && start.elapsed().as_secs() < 240 {
        scontrol(&["update", &format!("JobId={task}"), "StartTime=now"]);
        std::thread::sleep(std::time::Duration::from_secs(1));
    }
    let log =
        std::fs::read_to_string(dir.path().join("requeued.slurm/shard-0.log")).unwrap_or_default();
    assert!(
        out.join("summary.json").exists(),
        "no merged result 240 s after the requeue; task 0's log:\n{log}"
    );
    assert!(
        log.contains("interrupted by SIGTERM"),
        "task 0 was not stopped: {log}"
    );
    assert!(!ck.exists(), "the checkpoint goes once the shard completes");
    common::same_result(&one, &out);
}

/// A shard stopped by the scheduler (SIGTERM at its time limit) and requeued: the array
/// task's script resumes it from its checkpoint, and the merge has the bits of one run.
#[test]
fn a_stopped_and_requeued_shard_resumes_to_the_same_bits() {
    let dir = tempfile::tempdir().unwrap();
    let sets = [
        "scene.particles=4000",
        "time.end=40",
        "ensemble.members=6",
        "ensemble.store_members=1",
        "output.checkpoint_every=2",
        "output.plot=false",
    ];
    let one = reference(dir.path(), &sets);
    let out = dir.path().join("merged");
    let o = slurm(&sets, &out, &["--shards", "2"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let scripts = dir.path().join("merged.slurm");
    // Task 0 is stopped after its first checkpoint, as Slurm stops a job at its limit.
    let child = script(&scripts, "shard.sbatch", Some(0))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let ck = dir.path().join("merged.shards/shard-0.checkpoint.h5");
    assert!(wait_for(&ck, 60), "no checkpoint after 60 s");
    std::thread::sleep(std::time::Duration::from_millis(200));
    // The script `exec`s the binary: the task's pid is the run's.
    assert!(std::process::Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap()
        .success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(143),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // Requeued: task 0 resumes, task 1 runs, then task 1 again is skipped as complete.
    script_ok(&scripts, "shard.sbatch", Some(0));
    assert!(!ck.exists(), "the checkpoint goes once the shard completes");
    script_ok(&scripts, "shard.sbatch", Some(1));
    let again = script_ok(&scripts, "shard.sbatch", Some(1));
    assert!(again.contains("shard 1: already complete"), "{again}");
    script_ok(&scripts, "merge.sbatch", None);
    common::same_result(&one, &out);
    // Scripts for the same result again: the old shards would be reused, so refused.
    std::fs::remove_dir_all(&out).unwrap();
    let o = slurm(&sets, &out, &["--shards", "2"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("earlier submission"));
}
