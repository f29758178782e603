//! The neighbour pass monomorphised for the pair terms a scene declares: one compiled loop per
//! combination of viscosity model, surface tension, density diffusion and wall friction, so that
//! nothing undeclared is in the loop ([`neighbour_pass`]).

use crate::effects::{
    ArtificialViscosity, Declared, DensityDiffusion, DensityTerm, NoDensityTerm, NoPairTerm,
    PairTerm, SurfaceTension, Xsph,
};
use crate::sph::{neighbour_pass, Neighbourhood, Share, SphScratch, Terms};

/// The pair effects a scene declared, copied out of the world for one neighbour pass.
#[derive(Clone, Copy)]
pub struct PassTerms<'a> {
    pub viscosity: Option<ArtificialViscosity>,
    pub xsph: Option<Xsph>,
    pub tension: Option<SurfaceTension<'a>>,
    pub diffusion: Option<DensityDiffusion>,
    pub friction: Option<ArtificialViscosity>,
}

/// What one share of the neighbour pass reads and writes.
pub struct Pass<'a> {
    pub hood: Neighbourhood<'a>,
    pub scratch: &'a mut SphScratch,
    pub share: Share<'a>,
}

impl<'a> PassTerms<'a> {
    /// The declared pair effects as the neighbour pass takes them; surface tension reads
    /// `normals`.
    pub fn declared(fx: &Declared, normals: &'a [glam::Vec3A], rho0: f32, support: f32) -> Self {
        PassTerms {
            viscosity: fx.viscosity,
            xsph: fx.xsph,
            tension: fx
                .surface_tension
                .map(|gamma| SurfaceTension::new(gamma, rho0, support, normals)),
            diffusion: fx.diffusion,
            friction: fx.wall_friction,
        }
    }
}

impl PassTerms<'_> {
    /// Runs the pass monomorphised for the declared terms. Viscosity models exclude each other
    /// (one `effects.viscosity`).
    pub fn run(self, pass: Pass) {
        let (diffusion, friction) = (self.diffusion, self.friction);
        match (self.viscosity, self.xsph, self.tension) {
            (Some(v), _, Some(t)) => pass.with_walls((v, t), diffusion, friction),
            (Some(v), _, None) => pass.with_walls(v, diffusion, friction),
            (None, Some(x), Some(t)) => pass.with_walls((x, t), diffusion, friction),
            (None, Some(x), None) => pass.with_walls(x, diffusion, friction),
            (None, None, Some(t)) => pass.with_walls(t, diffusion, friction),
            (None, None, None) => pass.with_walls(NoPairTerm, diffusion, friction),
        }
    }
}

impl Pass<'_> {
    /// Choose the density term and the wall term, then run [`neighbour_pass`].
    fn with_walls<T: PairTerm>(
        self,
        term: T,
        diffusion: Option<DensityDiffusion>,
        friction: Option<ArtificialViscosity>,
    ) {
        match (diffusion, friction) {
            (Some(d), Some(f)) => self.run(term, d, f),
            (Some(d), None) => self.run(term, d, NoPairTerm),
            (None, Some(f)) => self.run(term, NoDensityTerm, f),
            (None, None) => self.run(term, NoDensityTerm, NoPairTerm),
        }
    }

    fn run<T: PairTerm, D: DensityTerm, F: PairTerm>(self, pair: T, density: D, wall: F) {
        let terms = Terms {
            pair,
            density,
            wall,
        };
        neighbour_pass(&self.hood, terms, self.scratch, self.share);
    }
}
