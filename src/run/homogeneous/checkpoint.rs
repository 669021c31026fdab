//! The checkpoint of a homogeneous Langevin ensemble: one HDF5 file, written atomically,
//! holding the resolved configuration, every member's state in the one format of
//! [`crate::run::members::checkpoint`] (clock, step count, `u'`, its Wiener process, the
//! eps it carries), and the records at the outputs reached (`/homogeneous`;
//! docs/output.md).

use super::member::Records;
use super::STATE_LEN;
use crate::run::members::{self, Snapshot};
use crate::scene::homogeneous::MemberState;
use anyhow::{anyhow, bail, Result};

pub use crate::run::members::checkpoint::KIND;

/// A homogeneous ensemble between two steps.
pub type HomogeneousState = Snapshot<Records>;

/// The members of the checkpoint `file` (opened, its kind and configuration checked by
/// [`crate::run::resumable`]); `shown` names it in errors.
pub fn read(f: &hdf5::File, shown: &str) -> Result<HomogeneousState> {
    let members = members::checkpoint::read(f, shown, true)?;
    let m = members.len();
    let d = f
        .dataset("homogeneous/state")
        .map_err(|e| anyhow!("{shown}: homogeneous/state: {e}"))?;
    let shape = d.shape();
    if shape.len() != 3 || shape[0] != m || shape[2] != STATE_LEN {
        bail!("{shown}: homogeneous/state has shape {shape:?}, expected [{m}, T, {STATE_LEN}]");
    }
    let v = d
        .read_raw::<f64>()
        .map_err(|e| anyhow!("{shown}: homogeneous/state: {e}"))?;
    let nt = shape[1];
    let outputs = crate::io::h5::read_all::<u64>(f, "homogeneous/outputs", shown)?;
    if outputs.len() != m || outputs.iter().any(|&o| o as usize > nt) {
        bail!("{shown}: homogeneous/outputs does not fit homogeneous/state {shape:?}");
    }
    let states = (0..m)
        .map(|i| {
            (0..outputs[i] as usize)
                .map(|k| MemberState::unpack(&v[(i * nt + k) * STATE_LEN..]))
                .collect()
        })
        .collect();
    let velocities = members
        .iter()
        .map(|s| {
            let p = format!("homogeneous/stored/{}/velocity", s.index);
            f.dataset(&p)
                .is_ok()
                .then(|| crate::io::h5::read_all::<f64>(f, &p, shown))
                .transpose()
        })
        .collect::<Result<_>>()?;
    Ok(Snapshot {
        members,
        record: Records { states, velocities },
    })
}
