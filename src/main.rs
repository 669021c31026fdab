//! The `langevin-sph` command line.

use clap::{Parser, Subcommand};
use langevin_sph::config;
use langevin_sph::run::{self, RunOptions};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "langevin-sph",
    version,
    about = "Stochastic-particle turbulence modelling in SPH"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Args, Clone)]
struct SpecArgs {
    /// The ensemble spec (TOML).
    ensemble: PathBuf,
    /// Override a key of the spec, e.g. `--set time.end=500` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

/// What every running command shares.
#[derive(clap::Args, Clone)]
struct RunArgs {
    /// Output directory (default: out/<ensemble name>; c0-check and sweep add the
    /// extension .c0-check or .sweep).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// No progress bar (sweep: no rows on stdout).
    #[arg(long)]
    quiet: bool,
    /// Replace an existing output directory (whole, once the run has completed).
    #[arg(long)]
    force: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Print the configuration reference (every key: meaning, unit, default, allowed
    /// values, scenes) as Markdown; docs/configuration.md is its output.
    Keys,
    /// Run an ensemble and write run.h5, summary.json and plots.
    Run {
        #[command(flatten)]
        spec: SpecArgs,
        #[command(flatten)]
        common: RunArgs,
    },
    /// Run a homogeneous ensemble with the consistent C0 (eq. 14) and with a fixed C0, and
    /// show the energy-budget residual of each.
    C0Check {
        #[command(flatten)]
        spec: SpecArgs,
        /// The fixed C0 to compare with.
        #[arg(long, default_value_t = 2.1)]
        fixed_c0: f64,
        #[command(flatten)]
        common: RunArgs,
    },
    /// Speed against error: every scheme x dt x particles x members (homogeneous) or
    /// scheme x dt x nx (channels) against the scene's reference; the rows on stdout,
    /// sweep.csv and plots of the error against wall time.
    Sweep {
        #[command(flatten)]
        spec: SpecArgs,
        /// Schemes, comma-separated (default: exponential, weak2, euler-maruyama;
        /// channels: kick-drift-kick, weak2, euler-maruyama).
        #[arg(long, value_delimiter = ',')]
        schemes: Vec<langevin_sph::sde::Scheme>,
        /// Time steps, comma-separated (default: 8, 4, 2, 1, 1/2 x the file's dt;
        /// channels: 1, 1/2, 1/4 of each scheme's stable step).
        #[arg(long = "dt", value_delimiter = ',')]
        dts: Vec<f64>,
        /// Particles per member, comma-separated (default: N/4, N).
        #[arg(long, value_delimiter = ',')]
        particles: Vec<usize>,
        /// Members, comma-separated (default: M/4, M).
        #[arg(long, value_delimiter = ',')]
        members: Vec<usize>,
        /// Channels: fluid particles across, comma-separated (default: nx/2, nx).
        #[arg(long, value_delimiter = ',')]
        nx: Vec<usize>,
        #[command(flatten)]
        common: RunArgs,
    },
    /// Merge the shards of one ensemble (homogeneous, or a GLM channel with the kernel
    /// mean; run with ensemble.first_member and ensemble.members splitting it) into the
    /// result of one run of all its members.
    Merge {
        /// The shards' output directories.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        /// Output directory of the merged result.
        #[arg(long)]
        out: PathBuf,
        /// Replace an existing output directory (whole).
        #[arg(long)]
        force: bool,
    },
    /// Write (and with --submit, submit) a Slurm job array of an ensemble's shards
    /// (homogeneous, or a GLM channel with the kernel mean) and a dependent merge job: scripts in <out>.slurm/, shards in <out>.shards/.
    Slurm {
        #[command(flatten)]
        spec: SpecArgs,
        /// Number of shards (array tasks), 1 to ensemble.members.
        #[arg(long)]
        shards: usize,
        /// Output directory of the merged result (default: out/<ensemble name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// An extra `#SBATCH` line for both jobs, e.g. `--sbatch-arg=--time=02:00:00`
        /// (repeatable).
        #[arg(long = "sbatch-arg", allow_hyphen_values = true)]
        sbatch_args: Vec<String>,
        /// Submit with sbatch after writing the scripts.
        #[arg(long)]
        submit: bool,
    },
    /// Continue a stopped run from its checkpoint (<out>.checkpoint.h5), or extend a
    /// finished one kept with output.checkpoint_every (<out>/checkpoint.h5) with
    /// `--set time.end=...`: the same bits as one uninterrupted run.
    Resume {
        /// The run's output directory (its --out).
        out: PathBuf,
        /// Change a time.* key (extend the run); the rest of the ensemble is the
        /// checkpoint's (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Worker threads (default: all cores). Results do not depend on it.
        #[arg(long)]
        threads: Option<usize>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Validate a spec and print the resolved configuration.
    Check {
        #[command(flatten)]
        spec: SpecArgs,
    },
}

/// Exit codes: 0 done; 2 refused before computing (bad input, bad `--out`); 3 the run
/// stopped (blow-up: diagnostics and the last good state are written); 128 + the signal
/// when interrupted (130 SIGINT, 143 SIGTERM: `--out` unchanged, the checkpoint beside it).
fn main() -> ExitCode {
    let cli = Cli::parse();
    // `check` computes nothing worth stopping cleanly for: signals keep their default.
    let stepping = !matches!(cli.command, Command::Check { .. } | Command::Keys);
    if stepping {
        if let Err(e) = run::interrupt::install() {
            eprintln!("error: cannot install the SIGINT/SIGTERM handler: {e}");
            return ExitCode::from(2);
        }
    } else if let Err(e) = run::interrupt::quiet_broken_pipe() {
        eprintln!("error: cannot install the SIGPIPE handler: {e}");
        return ExitCode::from(2);
    }
    // The work runs on a worker of the global pool, not on this thread: each parallel
    // pass is then forked from inside the pool, where a call from outside it would hand
    // every pass to the pool and wait (measurable at a few thousand particles a step).
    let threads = match &cli.command {
        Command::Run { common, .. }
        | Command::C0Check { common, .. }
        | Command::Sweep { common, .. } => common.threads,
        Command::Resume { threads, .. } => *threads,
        _ => None,
    };
    if let Some(n) = threads {
        let pool = match n {
            0 => Err("--threads 0: allowed 1 or more".to_string()),
            n => rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build_global()
                .map_err(|e| format!("--threads {n}: {e}")),
        };
        if let Err(e) = pool {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    }
    match rayon::scope(|_| real_main(cli)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            if let Some(i) = e.downcast_ref::<Interrupted>() {
                // Asked for, not a failure: said as what happened.
                eprintln!("stopped: {e:#}");
                return ExitCode::from((128 + i.signal) as u8);
            }
            eprintln!("error: {e:#}");
            if e.downcast_ref::<Stopped>().is_some() {
                ExitCode::from(3)
            } else {
                ExitCode::from(2)
            }
        }
    }
}

/// Say what the command line replaced and what `run::preflight` warns of, or refuse: the
/// same for `check` and `run`.
fn preflight(loaded: &run::Loaded) -> anyhow::Result<()> {
    for n in &loaded.notes {
        eprintln!("note: {n}");
    }
    for w in run::preflight(loaded)? {
        eprintln!("{w}");
    }
    Ok(())
}

/// A run interrupted by a signal: nothing was written.
#[derive(Debug, thiserror::Error)]
#[error("{what}; nothing was written and {target} is unchanged")]
struct Interrupted {
    signal: i32,
    what: String,
    target: String,
}

/// A run that stopped (blow-up) and where its diagnostics went.
#[derive(Debug, thiserror::Error)]
#[error("{failure} (diagnostics and the last good state in {kept})")]
struct Stopped {
    failure: String,
    kept: String,
}

/// Run `work` into a staging directory for `target`, checked before anything is
/// computed, then move the result into place; discard it when interrupted.
fn staged<T>(
    target: &Path,
    force: bool,
    work: impl FnOnce(&Path) -> anyhow::Result<T>,
) -> anyhow::Result<T> {
    let staging = langevin_sph::io::outdir::Staging::prepare(target, force)?;
    let result = work(staging.path());
    // Test hook: hold the written result before it is moved into place, so that a test
    // can interrupt the run there.
    if let Some(secs) = std::env::var_os("LANGEVIN_SPH_TEST_PAUSE_BEFORE_COMMIT") {
        let secs: f64 = secs.to_string_lossy().parse().unwrap_or(0.0);
        std::thread::sleep(std::time::Duration::from_secs_f64(secs));
    }
    if let Some(signal) = run::interrupt::requested() {
        drop(staging);
        let what = match &result {
            // The stop's own message carries the clock: name the step, not the time twice.
            Err(e) => match e.downcast_ref::<langevin_sph::error::RunFailure>() {
                Some(f) => format!("run stopped at step {}: {}", f.step, f.message),
                None => format!("{e:#}"),
            },
            Ok(_) => format!(
                "interrupted by {} while writing the output",
                run::interrupt::name(signal)
            ),
        };
        return Err(Interrupted {
            signal,
            what,
            target: target.display().to_string(),
        }
        .into());
    }
    match result {
        Ok(v) => {
            staging.commit()?;
            Ok(v)
        }
        Err(e)
            if e.downcast_ref::<langevin_sph::error::RunFailure>()
                .is_some() =>
        {
            let failure = format!("{e:#}");
            match staging.commit_failed()? {
                Some(kept) => Err(Stopped {
                    failure,
                    kept: kept.display().to_string(),
                }
                .into()),
                None => Err(e),
            }
        }
        Err(e) => Err(e),
    }
}

/// Remove a stopped run's checkpoint once its run has completed.
fn remove_stale(checkpoint: &Path) -> anyhow::Result<()> {
    match std::fs::remove_file(checkpoint) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(anyhow::anyhow!(
            "the run completed, but its old checkpoint {} could not be removed: {e}",
            checkpoint.display()
        )),
        _ => Ok(()),
    }
}

/// `out/<ensemble name>`, with `suffix` as its extension (c0-check, sweep).
fn default_out(ensemble: &Path, suffix: Option<&str>) -> PathBuf {
    let stem = ensemble
        .file_stem()
        .map_or("run".into(), |s| s.to_string_lossy().into_owned());
    let dir = PathBuf::from("out").join(stem);
    suffix.map_or(dir.clone(), |x| dir.with_extension(x))
}

impl RunArgs {
    /// Resolve the output directory: `--out`, or
    /// `out/<ensemble name>` with `suffix` as its extension.
    fn options(&self, ensemble: &Path, suffix: Option<&str>) -> anyhow::Result<RunOptions> {
        // `--threads` set up the pool in `main`.
        let out = self
            .out
            .clone()
            .unwrap_or_else(|| default_out(ensemble, suffix));
        Ok(RunOptions {
            out,
            progress: !self.quiet,
            checkpoint: None,
        })
    }
}

fn real_main(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Keys => {
            print!("{}", config::reference::markdown());
            Ok(())
        }
        Command::Check { spec } => {
            let loaded = run::load(&spec.ensemble, &spec.set)?;
            preflight(&loaded)?;
            println!("# resolved configuration of {}", spec.ensemble.display());
            println!("{}", loaded.toml);
            println!("# derived");
            println!("{}", serde_json::to_string_pretty(&run::describe(&loaded))?);
            Ok(())
        }
        Command::C0Check {
            spec,
            fixed_c0,
            common,
        } => {
            run::load(&spec.ensemble, &spec.set)?;
            let opts = common.options(&spec.ensemble, Some("c0-check"))?;
            staged(&opts.out.clone(), common.force, |dir| {
                run::c0check::run(&spec.ensemble, &spec.set, fixed_c0, &opts.at(dir))
            })?;
            eprintln!("wrote {}", opts.out.display());
            Ok(())
        }
        Command::Sweep {
            spec,
            schemes,
            dts,
            particles,
            members,
            nx,
            common,
        } => {
            if let Some(dt) = dts.iter().find(|d| !(d.is_finite() && **d > 0.0)) {
                anyhow::bail!("--dt {dt}: allowed > 0");
            }
            if let Some(n) = particles.iter().chain(&nx).find(|n| **n == 0) {
                anyhow::bail!("--particles/--nx {n}: allowed 1 or more");
            }
            run::load(&spec.ensemble, &spec.set)?;
            let opts = common.options(&spec.ensemble, Some("sweep"))?;
            let axes = run::sweep::Axes {
                schemes,
                dts,
                particles,
                members,
                nx,
            };
            staged(&opts.out.clone(), common.force, |dir| {
                run::sweep::run(&spec.ensemble, &spec.set, &axes, &opts.at(dir))
            })?;
            eprintln!("wrote {}", opts.out.display());
            Ok(())
        }
        Command::Slurm {
            spec,
            shards,
            out,
            sbatch_args,
            submit,
        } => {
            let loaded = run::load(&spec.ensemble, &spec.set)?;
            let out = out.unwrap_or_else(|| default_out(&spec.ensemble, None));
            let dir = run::slurm::write(&run::slurm::Plan {
                loaded: &loaded,
                ensemble: &spec.ensemble,
                sets: &spec.set,
                shards,
                out: &out,
                sbatch_args: &sbatch_args,
            })?;
            eprintln!(
                "wrote {}/shard.sbatch, merge.sbatch and submit.sh",
                dir.display()
            );
            if submit {
                let status = std::process::Command::new("bash")
                    .arg(dir.join("submit.sh"))
                    .status()
                    .map_err(|e| anyhow::anyhow!("running {}/submit.sh: {e}", dir.display()))?;
                if !status.success() {
                    anyhow::bail!(
                        "{}/submit.sh failed (is sbatch on PATH?); the scripts are there to submit by hand",
                        dir.display()
                    );
                }
            }
            Ok(())
        }
        Command::Merge { shards, out, force } => {
            let opts = RunOptions {
                out: out.clone(),
                progress: false,
                checkpoint: None,
            };
            let summary = staged(&out, force, |dir| run::merge::run(&shards, &opts.at(dir)))?;
            eprintln!("wrote {}", out.display());
            println!("{}", serde_json::to_string_pretty(&summary)?);
            Ok(())
        }
        Command::Run { spec, common } => {
            let loaded = run::load(&spec.ensemble, &spec.set)?;
            // After the thread pool is set up (`options`): the preflight's solves use it.
            let mut opts = common.options(&spec.ensemble, None)?;
            preflight(&loaded)?;
            if !common.quiet {
                if let Some(e) = run::estimate(&loaded) {
                    eprintln!(
                        "run: {} steps, {:.3e} particle-steps, estimated {} on one thread ({}, measured on this project's 2-core machine)",
                        e.steps,
                        e.particle_steps,
                        run::progress::duration(e.seconds),
                        e.basis
                    );
                }
            }
            let checkpoint = langevin_sph::io::outdir::checkpoint_path(&opts.out);
            if checkpoint.exists() && !common.force {
                anyhow::bail!(
                    "--out {}: a stopped run's checkpoint {} is beside it; continue it with `langevin-sph resume {}`, or add --force to start over",
                    opts.out.display(),
                    checkpoint.display(),
                    opts.out.display()
                );
            }
            opts.checkpoint = Some(checkpoint.clone());
            let summary = staged(&opts.out.clone(), common.force, |dir| {
                run::run(&loaded, &opts.at(dir))
            })?;
            remove_stale(&checkpoint)?;
            eprintln!("wrote {}", opts.out.display());
            println!("{}", serde_json::to_string_pretty(&summary)?);
            Ok(())
        }
        Command::Resume {
            out,
            set,
            threads,
            quiet,
        } => {
            let common = RunArgs {
                out: Some(out.clone()),
                threads,
                quiet,
                force: false,
            };
            let stopped = langevin_sph::io::outdir::checkpoint_path(&out);
            let finished = out.join("checkpoint.h5");
            let (path, extend) = if stopped.exists() {
                (stopped.clone(), false)
            } else if finished.exists() {
                (finished, true)
            } else {
                anyhow::bail!(
                    "resume {}: no checkpoint: neither {} (a run stopped by SIGINT/SIGTERM, or one with output.checkpoint_every) nor {} (a finished run with output.checkpoint_every)",
                    out.display(),
                    stopped.display(),
                    finished.display()
                );
            };
            let (loaded, state) = run::resumable(&path, &set, extend)?;
            let mut opts = common.options(&out, None)?;
            opts.checkpoint = Some(stopped.clone());
            // The result replaces what is in `out` whole once it completes: the finished
            // run it extends, or the previous result a `run --force` was replacing when it
            // was stopped (a run without --force never starts into a result).
            let summary = staged(&out, true, |dir| run::resume(&loaded, state, &opts.at(dir)))?;
            remove_stale(&stopped)?;
            eprintln!("wrote {}", out.display());
            println!("{}", serde_json::to_string_pretty(&summary)?);
            Ok(())
        }
    }
}
