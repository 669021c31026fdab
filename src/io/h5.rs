//! The HDF5 run file: named datasets under groups, and string/number attributes at the root.

use anyhow::{Context, Result};
use hdf5::types::VarLenUnicode;
use std::path::Path;

pub enum Data {
    F64(Vec<f64>),
    U8(Vec<u8>),
    U64(Vec<u64>),
}

/// One dataset: `path` like `/members/0/velocity`, C-order `shape`.
pub struct Dataset {
    pub path: String,
    pub shape: Vec<usize>,
    pub data: Data,
}

impl Dataset {
    pub fn f64(path: impl Into<String>, shape: Vec<usize>, data: Vec<f64>) -> Self {
        let d = Self {
            path: path.into(),
            shape,
            data: Data::F64(data),
        };
        d.check();
        d
    }
    pub fn u8(path: impl Into<String>, shape: Vec<usize>, data: Vec<u8>) -> Self {
        let d = Self {
            path: path.into(),
            shape,
            data: Data::U8(data),
        };
        d.check();
        d
    }
    pub fn u64(path: impl Into<String>, shape: Vec<usize>, data: Vec<u64>) -> Self {
        let d = Self {
            path: path.into(),
            shape,
            data: Data::U64(data),
        };
        d.check();
        d
    }
    fn check(&self) {
        let n: usize = self.shape.iter().product();
        let len = match &self.data {
            Data::F64(v) => v.len(),
            Data::U8(v) => v.len(),
            Data::U64(v) => v.len(),
        };
        assert_eq!(
            n, len,
            "dataset {} shape {:?} holds {} values",
            self.path, self.shape, len
        );
    }
}

/// One stored member's record for [`RunFile::push_member_frames`]: output times, then per
/// output every particle's position (empty for particles without one: the homogeneous
/// scenes' `u'`) and velocity (`dimension` components) and its per-particle `fields`.
pub struct MemberFrames<'a> {
    pub index: usize,
    pub particles: usize,
    pub dimension: usize,
    pub time: &'a [f64],
    pub position: &'a [f64],
    pub velocity: &'a [f64],
    pub fields: Vec<(&'static str, &'a [f64])>,
}

/// Everything `run.h5` holds.
#[derive(Default)]
pub struct RunFile {
    pub string_attrs: Vec<(String, String)>,
    pub u64_attrs: Vec<(String, u64)>,
    pub datasets: Vec<Dataset>,
}

impl RunFile {
    /// A run file with the root attributes of the output contract (docs/output.md).
    pub fn new(config: &str, scene: &str, seed: u64) -> Self {
        Self {
            string_attrs: vec![
                ("config".into(), config.into()),
                ("version".into(), env!("CARGO_PKG_VERSION").into()),
                ("scene".into(), scene.into()),
            ],
            u64_attrs: vec![("seed".into(), seed)],
            datasets: Vec::new(),
        }
    }

    pub fn push(&mut self, d: Dataset) {
        self.datasets.push(d);
    }

    /// `/particles/kind` of a particle run: 0 fluid, 1 wall (docs/output.md).
    pub fn push_particle_kinds(&mut self, kind: &[u8]) {
        self.push(Dataset::u8(
            "/particles/kind",
            vec![kind.len()],
            kind.to_vec(),
        ));
    }

    /// One stored member's particles at its outputs, `/members/<index>/{time, position,
    /// velocity}` and each per-particle field of `fields` (`nu_t`, `w_prime`: `[T, N]`):
    /// the one writer of every particle scene's members.
    pub fn push_member_frames(&mut self, m: &MemberFrames) {
        let (g, nt, n) = (format!("/members/{}", m.index), m.time.len(), m.particles);
        self.push(Dataset::f64(format!("{g}/time"), vec![nt], m.time.to_vec()));
        let shape = vec![nt, n, m.dimension];
        if !m.position.is_empty() {
            self.push(Dataset::f64(
                format!("{g}/position"),
                shape.clone(),
                m.position.to_vec(),
            ));
        }
        self.push(Dataset::f64(
            format!("{g}/velocity"),
            shape,
            m.velocity.to_vec(),
        ));
        for (name, v) in &m.fields {
            if !v.is_empty() {
                self.push(Dataset::f64(format!("{g}/{name}"), vec![nt, n], v.to_vec()));
            }
        }
    }

    /// `/last_good/{time, member, position, velocity}` of a particle run that stopped:
    /// the failing member's last good state (`state` starts with the `n x d` positions and
    /// velocities).
    pub fn push_last_good(&mut self, t: f64, member: usize, n: usize, d: usize, state: &[f64]) {
        self.push(Dataset::f64("/last_good/time", vec![1], vec![t]));
        self.push(Dataset::u64(
            "/last_good/member",
            vec![1],
            vec![member as u64],
        ));
        self.push(Dataset::f64(
            "/last_good/position",
            vec![n, d],
            state[..n * d].to_vec(),
        ));
        self.push(Dataset::f64(
            "/last_good/velocity",
            vec![n, d],
            state[n * d..2 * n * d].to_vec(),
        ));
    }

    /// [`Self::write`] for a checkpoint: an error names it as one.
    pub fn write_checkpoint(&self, target: &Path) -> Result<()> {
        self.write(target)
            .with_context(|| format!("writing the checkpoint {}", target.display()))
    }

    /// Write to `target` atomically, with its XDMF sidecar (`.xmf`, for ParaView) when it
    /// stores member particles.
    pub fn write(&self, target: &Path) -> Result<()> {
        super::atomic::write_atomic(target, |tmp| self.write_to(tmp))?;
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if let Some(text) = super::xdmf::xdmf(self, &name) {
            super::atomic::write_atomic(&target.with_extension("xmf"), |tmp| {
                std::fs::write(tmp, &text).with_context(|| format!("writing {}", tmp.display()))
            })?;
        }
        Ok(())
    }

    fn write_to(&self, path: &Path) -> Result<()> {
        let file =
            hdf5::File::create(path).with_context(|| format!("creating {}", path.display()))?;
        for (k, v) in &self.string_attrs {
            let s: VarLenUnicode = v
                .parse()
                .map_err(|e| anyhow::anyhow!("attribute {k}: {e:?}"))?;
            file.new_attr::<VarLenUnicode>()
                .create(k.as_str())?
                .write_scalar(&s)?;
        }
        for (k, v) in &self.u64_attrs {
            file.new_attr::<u64>().create(k.as_str())?.write_scalar(v)?;
        }
        for d in &self.datasets {
            let (groups, name) = d
                .path
                .trim_start_matches('/')
                .rsplit_once('/')
                .unwrap_or(("", &d.path));
            let mut g = file.group("/")?;
            for part in groups.split('/').filter(|p| !p.is_empty()) {
                g = if g.link_exists(part) {
                    g.group(part)?
                } else {
                    g.create_group(part)?
                };
            }
            match &d.data {
                Data::F64(v) => g
                    .new_dataset::<f64>()
                    .shape(d.shape.clone())
                    .create(name)?
                    .write_raw(v.as_slice())?,
                Data::U8(v) => g
                    .new_dataset::<u8>()
                    .shape(d.shape.clone())
                    .create(name)?
                    .write_raw(v.as_slice())?,
                Data::U64(v) => g
                    .new_dataset::<u64>()
                    .shape(d.shape.clone())
                    .create(name)?
                    .write_raw(v.as_slice())?,
            }
        }
        file.close()?;
        Ok(())
    }
}

/// Dataset `path` of `file`, whole; an error names the file as `shown` and the path.
pub fn read_all<T: hdf5::H5Type>(file: &hdf5::File, path: &str, shown: &str) -> Result<Vec<T>> {
    file.dataset(path)
        .and_then(|d| d.read_raw::<T>())
        .map_err(|e| anyhow::anyhow!("{shown}: {path}: {e}"))
}
