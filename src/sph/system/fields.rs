//! The field store: every per-particle field a pass of the drift writes, as a struct of
//! arrays, each array allocated only when the system's pass list declares a pass that
//! writes it ([`super::Pass::io`]): a laminar system holds the pressure alone, the
//! eddy-viscosity channel adds the wall fields, the gradient and `nu_T`, the GLM the mean
//! fields and its coefficients. The state (`x`, `u`, `rho`, `w'`) is the integrator's
//! vector; the neighbour pairs are the cell list's.

use crate::closure::M3;
use crate::sph::langevin::Coefficients;

/// A field a pass reads or writes: the state's, the pairs, the store's, or the rates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    /// Positions (state).
    X,
    /// Velocities (state).
    U,
    /// Densities (state).
    Rho,
    /// The out-of-plane fluctuation `w'` of a 2-D GLM (state).
    WPrime,
    /// The neighbour pairs of this build (the cell list).
    Pairs,
    /// The pressure (eq. 4); under the GLM's kernel mean, `<p>` once the mean fields ran.
    P,
    /// Each fluid particle's nearer wall and its distance.
    Wall,
    /// The friction velocity of near-wall fluid particles (NaN elsewhere).
    UStar,
    /// The unit vector along a near-wall particle's tangential (mean) velocity.
    Tangent,
    /// The velocity gradient of eq. 7.
    GradU,
    /// The eddy viscosity (eq. 6).
    NuT,
    /// `d<u_x>/dy` the eddy viscosity used.
    DuDy,
    /// The mean velocity `<u>` (eq. 16 or the slab).
    MeanU,
    /// `grad <u>` (eq. 7 of `<u>`; the log law's near a wall once the coefficients ran).
    GradMeanU,
    /// The Reynolds stress the mean operator gives.
    R,
    /// The carried turbulent frequency's mean `<omega>` at each particle (the slab's;
    /// `model.epsilon = "frequency"`).
    MeanOmega,
    /// The closure's k, eps, C0 and G (one record per particle, [`Coefficients`]).
    K,
    Eps,
    C0,
    G,
    /// The rates the pair pass returns to the integrator.
    DuDt,
    DrhoDt,
}

impl Field {
    /// The name `check` prints.
    pub fn name(self) -> &'static str {
        match self {
            Field::X => "x",
            Field::U => "u",
            Field::Rho => "rho",
            Field::WPrime => "w'",
            Field::Pairs => "pairs",
            Field::P => "p",
            Field::Wall => "wall",
            Field::UStar => "u*",
            Field::Tangent => "tangent",
            Field::GradU => "grad u",
            Field::NuT => "nu_T",
            Field::DuDy => "dU/dy",
            Field::MeanU => "<u>",
            Field::GradMeanU => "grad <u>",
            Field::R => "R",
            Field::MeanOmega => "<omega>",
            Field::K => "k",
            Field::Eps => "eps",
            Field::C0 => "C0",
            Field::G => "G",
            Field::DuDt => "du/dt",
            Field::DrhoDt => "drho/dt",
        }
    }

    /// The state's fields: what no pass needs to write.
    pub const STATE: [Field; 4] = [Field::X, Field::U, Field::Rho, Field::WPrime];
}

/// The per-particle fields of the passes (empty arrays: no pass of this system writes
/// them).
#[derive(Clone, Debug, Default)]
pub struct Fields<const D: usize> {
    pub p: Vec<f64>,
    pub wall: Vec<(u8, f64)>,
    pub u_star: Vec<f64>,
    pub tangent: Vec<[f64; D]>,
    pub grad_u: Vec<[[f64; D]; D]>,
    pub nu_t: Vec<f64>,
    pub dudy: Vec<f64>,
    pub mean_u: Vec<[f64; 3]>,
    pub grad_mean_u: Vec<M3>,
    pub stress: Vec<M3>,
    /// k, eps, C0 and G.
    pub coef: Vec<Coefficients>,
    /// The slab's `<omega>` at each particle (a carried frequency; empty otherwise, sized
    /// when the slab first sets it).
    pub mean_omega: Vec<f64>,
}

impl<const D: usize> Fields<D> {
    /// The store of `n` particles for passes that write `written`: each array a pass
    /// writes, at its initial value (no wall within reach, no `u*`, zeros).
    pub fn for_writes(n: usize, written: &[Field]) -> Self {
        let has = |f: Field| written.contains(&f);
        let alloc = |f: Field, len: usize| if has(f) { len } else { 0 };
        Self {
            p: vec![0.0; alloc(Field::P, n)],
            wall: vec![(0, f64::INFINITY); alloc(Field::Wall, n)],
            u_star: vec![f64::NAN; alloc(Field::UStar, n)],
            tangent: vec![[0.0; D]; alloc(Field::Tangent, n)],
            grad_u: vec![[[0.0; D]; D]; alloc(Field::GradU, n)],
            nu_t: vec![0.0; alloc(Field::NuT, n)],
            dudy: vec![0.0; alloc(Field::DuDy, n)],
            mean_u: vec![[0.0; 3]; alloc(Field::MeanU, n)],
            grad_mean_u: vec![[[0.0; 3]; 3]; alloc(Field::GradMeanU, n)],
            stress: vec![[[0.0; 3]; 3]; alloc(Field::R, n)],
            coef: vec![Coefficients::default(); alloc(Field::K, n)],
            mean_omega: Vec::new(),
        }
    }

    /// Bytes the store holds per particle (the arrays' lengths over `n`).
    pub fn bytes_per_particle(&self, n: usize) -> usize {
        use std::mem::size_of_val;
        let total = size_of_val(&self.p[..])
            + size_of_val(&self.wall[..])
            + size_of_val(&self.u_star[..])
            + size_of_val(&self.tangent[..])
            + size_of_val(&self.grad_u[..])
            + size_of_val(&self.nu_t[..])
            + size_of_val(&self.dudy[..])
            + size_of_val(&self.mean_u[..])
            + size_of_val(&self.grad_mean_u[..])
            + size_of_val(&self.stress[..])
            + size_of_val(&self.coef[..])
            + size_of_val(&self.mean_omega[..]);
        total / n.max(1)
    }
}

impl serde::Serialize for Field {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}
