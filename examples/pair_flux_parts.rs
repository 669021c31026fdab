//! The streamwise momentum flux the pair forces carry across planes, split into its
//! pressure and viscous parts, on a channel run's last stored frame (issue 20: which
//! part of the pair forces carries the excess over the force balance `u*^2 (1 - y/e)` once
//! the particles are disordered). The frame's densities are not stored, so each particle
//! is given `rho_0`: the pressure part is then the background pressure's alone. The
//! same on the initial lattice for comparison.
//!
//! Averaged over the stored frames from `--from T` (default: the last frame alone).
//!
//! `cargo run --release --example pair_flux_parts -- ENSEMBLE.toml RUN_DIR [--from T]
//! [--set K=V ...]` (the run's own `--set`s, so that the system is the run's).

use langevin_sph::io::h5::read_all;
use std::path::Path;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [spec, run, rest @ ..] = &args[..] else {
        anyhow::bail!("usage: pair_flux_parts ENSEMBLE.toml RUN_DIR [--from T] [--set K=V ...]");
    };
    // `--from T` and `--set K=V` pairs, in any order.
    let (mut from, mut sets) = (None, Vec::new());
    for pair in rest.chunks(2) {
        match pair {
            [flag, v] if flag == "--from" => from = Some(v.parse::<f64>()?),
            [flag, v] if flag == "--set" => sets.push(v.clone()),
            _ => anyhow::bail!("{pair:?}: expected --from T or --set K=V"),
        }
    }
    let loaded = langevin_sph::run::load(Path::new(spec), &sets)?;
    let p = loaded.resolved.channel().clone();
    let (mut sys, lattice) = p.build::<2>();
    let n = sys.n();
    let path = Path::new(run).join("run.h5");
    let shown = path.display().to_string();
    let file = hdf5::File::open(&path).map_err(|e| anyhow::anyhow!("{shown}: {e}"))?;
    let time: Vec<f64> = read_all(&file, "/members/0/time", &shown)?;
    let x: Vec<f64> = read_all(&file, "/members/0/position", &shown)?;
    let u: Vec<f64> = read_all(&file, "/members/0/velocity", &shown)?;
    let e = 0.5 * p.width;
    let u_star2 = p.body_force * e;
    let planes: Vec<f64> = (1..p.nx).map(|k| k as f64 * p.dx).collect();
    let parts = |sys: &mut langevin_sph::sph::SphSystem<2>, y: &[f64]| {
        sys.field_passes(y);
        let total = sys.pair_shear_flux(y, &planes);
        sys.fields.p.iter_mut().for_each(|q| *q = 0.0);
        let viscous = sys.pair_shear_flux(y, &planes);
        (total, viscous)
    };
    let (lt, lv) = parts(&mut sys, &lattice);
    let last = time.len() - 1;
    let frames: Vec<usize> = (0..time.len())
        .filter(|&t| from.map_or(t == last, |f| time[t] >= f - 1e-9))
        .collect();
    let (mut ft, mut fv) = (vec![0.0; planes.len()], vec![0.0; planes.len()]);
    for &t in &frames {
        let mut y = lattice.clone();
        y[..2 * n].copy_from_slice(&x[t * 2 * n..(t + 1) * 2 * n]);
        y[2 * n..4 * n].copy_from_slice(&u[t * 2 * n..(t + 1) * 2 * n]);
        y[4 * n..5 * n].fill(p.density);
        let (tt, tv) = parts(&mut sys, &y);
        for k in 0..planes.len() {
            ft[k] += tt[k] / frames.len() as f64;
            fv[k] += tv[k] / frames.len() as f64;
        }
    }
    println!(
        "{} frame(s) of {run}, t = {} to {} s; fluxes in u*^2 = F e; pressure = total - viscous",
        frames.len(),
        time[frames[0]],
        time[last]
    );
    println!("  y/e   1-y/e | lattice: total  pressure | frame: total  pressure  viscous");
    for k in (0..planes.len()).filter(|&k| planes[k] <= e) {
        println!(
            "{:6.3} {:6.3} |        {:7.3} {:8.4} |      {:7.3} {:8.4} {:8.3}",
            planes[k] / e,
            1.0 - planes[k] / e,
            lt[k] / u_star2,
            (lt[k] - lv[k]) / u_star2,
            ft[k] / u_star2,
            (ft[k] - fv[k]) / u_star2,
            fv[k] / u_star2
        );
    }
    Ok(())
}
