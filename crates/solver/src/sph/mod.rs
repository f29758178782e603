//! Weakly compressible SPH as in the paper: kernel (eq. 7), Tait equation (eq. 6), density
//! by the continuity equation, the symmetric pressure force, leap-frog (eq. 8).
//!
//! Why one file of some 720 lines (and its unit tests): the gather, the fused neighbour pass and
//! the scatter share one private layout of the gathered particles, and split apart each would
//! expose it. The kernels, pair terms, integration and checks have files of their own.

pub mod boundary;
pub mod check;
pub mod grid;
pub mod integrate;
pub mod terms;

use glam::{Mat3A, Vec3, Vec3A, Vec4};
use rayon::prelude::*;

use crate::effects::{DensityTerm, Pair, PairTerm};
use crate::kernel::Kernel;
use crate::particles::{DisjointWrites, ParticleClass, Particles};
use boundary::Boundary;
use grid::NeighbourGrid;

/// The Tait equation of state (eq. 6): `p = P0·((ρ/ρ0)^7 − 1)`.
#[derive(Clone, Copy, Debug)]
pub struct Tait {
    /// Rest density `ρ0`, kg/m³.
    pub rho0: f32,
    /// `P0`, Pa.
    pub p0: f32,
    /// Clamp negative pressures to zero.
    pub clamp_negative: bool,
}

impl Tait {
    /// Elastic energy per unit mass stored in compressing the liquid from `ρ0` to `rho`, J/kg:
    /// `e(ρ) = ∫_{ρ0}^{ρ} p/ρ'² dρ'` for eq. 6, in closed form
    /// `P0·[(ρ⁶ − ρ0⁶)/(6ρ0⁷) + 1/ρ − 1/ρ0]`; 0 at or below `ρ0` when tension is clamped.
    pub fn elastic_energy(&self, rho: f32) -> f64 {
        let (rho0, p0) = (self.rho0 as f64, self.p0 as f64);
        let r = if self.clamp_negative {
            (rho as f64).max(rho0)
        } else {
            rho as f64
        };
        p0 * ((r.powi(6) - rho0.powi(6)) / (6.0 * rho0.powi(7)) + 1.0 / r - 1.0 / rho0)
    }

    #[inline(always)]
    pub fn pressure(&self, rho: f32) -> f32 {
        let r = rho / self.rho0;
        let r2 = r * r;
        let r7 = r2 * r2 * r2 * r;
        let p = self.p0 * (r7 - 1.0);
        if self.clamp_negative {
            p.max(0.0)
        } else {
            p
        }
    }
    /// Density for a pressure (the inverse of eq. 6), kg/m³.
    pub fn density(&self, p: f32) -> f32 {
        self.rho0 * (p / self.p0 + 1.0).max(0.0).powf(1.0 / 7.0)
    }
}

/// Per-step scratch of the SPH pass, reused so a step allocates nothing.
#[derive(Default, Debug)]
pub struct SphScratch {
    /// `(x, y, z, p/ρ²)` of each gridded particle, in grid order.
    pos: Vec<Vec4>,
    /// `(vx, vy, vz, m)` in grid order.
    vel: Vec<Vec4>,
    /// `ρ` in grid order.
    rho: Vec<f32>,
    /// Whether the particle is SPH-treated, in grid order.
    treated: Vec<bool>,
    /// Results in grid order: `(ax, ay, az, dρ/dt)`.
    out: Vec<Vec4>,
    /// The walls' kernel gradient `Σ_b ψ ∇W_ib` in grid order.
    wall_grad: Vec<Vec3>,
    /// XSPH velocity corrections in grid order; empty unless a pair term smooths velocities.
    smooth: Vec<Vec3A>,
}

/// The gridded particles' state as the last [`gather`] left it, in grid order.
#[derive(Clone, Copy)]
pub struct Gathered<'a> {
    /// `(x, y, z, p/ρ²)`.
    pub pos: &'a [Vec4],
    /// `(vx, vy, vz, m)`.
    pub vel: &'a [Vec4],
    pub rho: &'a [f32],
    pub treated: &'a [bool],
}

impl SphScratch {
    /// The state of the last [`gather`].
    pub fn gathered(&self) -> Gathered<'_> {
        Gathered {
            pos: &self.pos,
            vel: &self.vel,
            rho: &self.rho,
            treated: &self.treated,
        }
    }

    /// The velocity corrections of the last pass, in grid order (empty without XSPH).
    pub fn smoothing(&self) -> &[Vec3A] {
        &self.smooth
    }

    /// Bytes held for effects (not for the solver itself).
    pub fn effect_bytes(&self) -> usize {
        self.smooth.capacity() * std::mem::size_of::<Vec3A>()
    }
}

/// Which particles the SPH grid holds and which it computes.
#[derive(Clone, Copy, Debug)]
pub struct SphRoles<'a> {
    /// `class[i]` of every particle.
    pub class: &'a [ParticleClass],
}

/// Sort the particles that take part in SPH sums into the neighbour grid.
pub fn build_grid(grid: &mut NeighbourGrid, particles: &Particles, in_sums: Option<&[bool]>) {
    grid.build(&particles.x, in_sums);
}

/// Gather the gridded particles' state in grid order for a neighbour pass.
pub fn gather(grid: &NeighbourGrid, p: &Particles, s: &mut SphScratch) {
    let n = grid.len();
    s.pos.resize(n, Vec4::ZERO);
    s.vel.resize(n, Vec4::ZERO);
    s.rho.resize(n, 0.0);
    s.treated.resize(n, false);
    s.out.resize(n, Vec4::ZERO);
    s.wall_grad.resize(n, Vec3::ZERO);
    s.pos
        .par_iter_mut()
        .zip(s.vel.par_iter_mut())
        .zip(s.rho.par_iter_mut().zip(s.treated.par_iter_mut()))
        .zip(grid.sorted.par_iter())
        .with_min_len(2048)
        .for_each(|(((pos, vel), (rho, treated)), &i)| {
            let i = i as usize;
            let r = p.rho[i];
            *pos = p.x[i].extend(p.p[i] / (r * r));
            *vel = p.v[i].extend(p.mass[i]);
            *rho = r;
            *treated = p.class[i].is_sph_treated();
        });
}

/// Gather again the velocities of the gridded particles of class `of` (their state otherwise
/// unchanged since [`gather`]).
pub fn regather_velocities(
    grid: &NeighbourGrid,
    p: &Particles,
    of: ParticleClass,
    s: &mut SphScratch,
) {
    s.vel
        .par_iter_mut()
        .zip(grid.sorted.par_iter())
        .with_min_len(4096)
        .for_each(|(vel, &i)| {
            let i = i as usize;
            if p.class[i] == of {
                *vel = p.v[i].extend(p.mass[i]);
            }
        });
}

/// What the neighbour pass reads besides the particles: kernel, grids, walls.
#[derive(Clone, Copy)]
pub struct Neighbourhood<'a> {
    pub kernel: &'a Kernel,
    pub grid: &'a NeighbourGrid,
    pub boundary: &'a Boundary,
    pub walls: WallPressure,
}

/// The terms of the neighbour pass besides pressure and continuity, chosen by the scene: the
/// pair effects `pair`, the density term `density`, and `wall`, acting between a particle and
/// the (resting) wall particles (wall friction, or nothing).
#[derive(Clone, Copy)]
pub struct Terms<T, D, F> {
    pub pair: T,
    pub density: D,
    pub wall: F,
}

/// Which gridded particles a call of [`neighbour_pass`] computes.
#[derive(Clone, Copy)]
pub enum Share<'a> {
    /// All of them.
    All,
    /// Those in the cells [`CellSplit`] left unflagged.
    Unflagged(&'a CellSplit),
    /// Those in the flagged cells.
    Flagged(&'a CellSplit),
}

/// The gridded particles (their grid-order positions) split in two by a flag per neighbour
/// cell: each is in exactly one of the two lists, each list in grid order.
#[derive(Debug, Default)]
pub struct CellSplit {
    /// Per neighbour cell: it or one of the cells within the reach around it holds a particle of
    /// the class asked.
    flags: Vec<bool>,
    /// Per neighbour cell: it or one of the cells within the reach along x holds one (scratch).
    widen: Vec<bool>,
    unflagged: Vec<u32>,
    flagged: Vec<u32>,
    /// Per block of cells: its first slot in each list.
    starts: Vec<[u32; 2]>,
    /// Gridded particles when the lists were made.
    len: usize,
}

/// Cells per block of the parallel list build.
const SPLIT_BLOCK: usize = 256;

impl CellSplit {
    /// Flags the cells of `grid` that have a particle of class `of` within the reach around
    /// them (so that only their particles may have such a neighbour), and lists the particles
    /// of either kind of cell.
    pub fn near_class(&mut self, grid: &NeighbourGrid, class: &[ParticleClass], of: ParticleClass) {
        let n = grid.layout.n_cells();
        let d = grid.layout.dims;
        let (dx, dy, dz) = (d.x as usize, d.y as usize, d.z as usize);
        self.widen.resize(n, false);
        self.flags.resize(n, false);
        let (start, sorted) = (&grid.cell_start, &grid.sorted);
        let holds = |c: usize| {
            sorted[start[c] as usize..start[c + 1] as usize]
                .iter()
                .any(|&i| class[i as usize] == of)
        };
        let r = grid.layout.reach.max(1) as usize;
        // Per row of cells along x (row `y + dy·z`): the cells holding one, widened by the
        // reach along x; then each row ORs the rows within the reach in y and z.
        self.widen
            .par_chunks_mut(dx)
            .enumerate()
            .with_min_len(8)
            .for_each(|(row, out)| {
                let base = row * dx;
                for (x, o) in out.iter_mut().enumerate() {
                    *o = holds(base + x);
                }
                for _ in 0..r {
                    let mut before = false;
                    for x in 0..dx {
                        let here = out[x];
                        out[x] = before | here | (x + 1 < dx && out[x + 1]);
                        before = here;
                    }
                }
            });
        let along_x = &self.widen;
        self.flags
            .par_chunks_mut(dx)
            .enumerate()
            .with_min_len(8)
            .for_each(|(row, out)| {
                let (y, z) = (row % dy, row / dy);
                out.fill(false);
                for zz in z.saturating_sub(r)..=(z + r).min(dz - 1) {
                    for yy in y.saturating_sub(r)..=(y + r).min(dy - 1) {
                        let from = &along_x[(yy + dy * zz) * dx..][..dx];
                        for (o, &f) in out.iter_mut().zip(from) {
                            *o |= f;
                        }
                    }
                }
            });
        self.list(grid);
    }

    /// The two lists from the flags: count per block of cells, offsets, fill.
    fn list(&mut self, grid: &NeighbourGrid) {
        let (flags, start) = (&self.flags, &grid.cell_start);
        let span = |c: usize| start[c + 1] - start[c];
        self.starts.clear();
        self.starts
            .par_extend(flags.par_chunks(SPLIT_BLOCK).enumerate().map(|(b, f)| {
                let c0 = b * SPLIT_BLOCK;
                let mut count = [0u32; 2];
                for (k, &flag) in f.iter().enumerate() {
                    count[flag as usize] += span(c0 + k);
                }
                count
            }));
        let mut total = [0u32; 2];
        for s in self.starts.iter_mut() {
            let count = *s;
            *s = total;
            total = [total[0] + count[0], total[1] + count[1]];
        }
        self.unflagged.resize(total[0] as usize, 0);
        self.flagged.resize(total[1] as usize, 0);
        let lists = [
            DisjointWrites::new(&mut self.unflagged),
            DisjointWrites::new(&mut self.flagged),
        ];
        flags
            .par_chunks(SPLIT_BLOCK)
            .zip(self.starts.par_iter())
            .enumerate()
            .for_each(|(b, (f, &first))| {
                let mut at = first;
                for (k, &flag) in f.iter().enumerate() {
                    let c = b * SPLIT_BLOCK + k;
                    let side = flag as usize;
                    for ki in start[c]..start[c + 1] {
                        // SAFETY: block `b` writes only its own range of each list, from its
                        // offsets up to the next block's (the last block's up to the totals the
                        // lists were sized to): in bounds and disjoint.
                        unsafe { *lists[side].at(at[side] as usize) = ki };
                        at[side] += 1;
                    }
                }
            });
        self.len = grid.len();
    }

    /// Particles in the flagged cells.
    pub fn flagged(&self) -> usize {
        self.flagged.len()
    }
}

/// One share of the neighbour pass: for every SPH-treated particle of `share`, the pressure
/// acceleration `−Σ m_j (p_i/ρ_i² + p_j/ρ_j²) ∇W_ij` (walls mirrored), the pair effects, and
/// the continuity rate `dρ_i/dt = Σ m_j (v_i − v_j)·∇W_ij` plus the density term, into the
/// scratch in grid order, from the state [`gather`] put there. When the pair term smooths
/// velocities (XSPH), its corrections are left in the scratch too.
pub fn neighbour_pass<T: PairTerm, D: DensityTerm, F: PairTerm>(
    hood: &Neighbourhood,
    terms: Terms<T, D, F>,
    scratch: &mut SphScratch,
    share: Share,
) {
    let (grid, boundary) = (hood.grid, hood.boundary);
    let Terms {
        pair: term,
        density: diffusion,
        wall: wall_term,
    } = terms;
    let k = *hood.kernel;
    let gravity = Vec3A::from(hood.walls.gravity);
    let mirror = hood.walls.mirror;
    let press_floor = if hood.walls.clamp_negative {
        0.0
    } else {
        f32::NEG_INFINITY
    };
    let SphScratch {
        pos,
        vel,
        rho,
        treated,
        out,
        wall_grad,
        smooth,
    } = scratch;
    let (pos, vel, rho, treated) = (&*pos, &*vel, &*rho, &*treated);
    let sorted = &grid.sorted;
    let n = out.len();
    assert!(sorted.len() == n && wall_grad.len() == n && pos.len() == n && treated.len() == n);
    if T::SMOOTHS {
        smooth.resize(n, Vec3A::ZERO);
    }
    // Without a smoothing term the pass writes no correction (`smooth` stays empty).
    let smooth_out = DisjointWrites::new(smooth);
    let (out, wall_grad) = (DisjointWrites::new(out), DisjointWrites::new(wall_grad));
    // SAFETY (every `at` below): `ki < n`, the length of `out`, `wall_grad` and
    // (when written) `smooth`, and each call of `body` has its own `ki`.
    let body = |ki: usize| {
        let pi4 = pos[ki];
        let xi = Vec3A::from_vec4(pi4);
        if !treated[ki] {
            if T::SMOOTHS {
                unsafe { *smooth_out.at(ki) = Vec3A::ZERO };
            }
            return;
        }
        let cell = grid.layout.coords(Vec3::from(xi));
        let press_i = pi4.w;
        let vi4 = vel[ki];
        let vi = Vec3A::from_vec4(vi4);
        let rho_i = rho[ki];
        // The pressure part of the acceleration (fluid and walls), apart from the pair terms.
        let mut acc_p = Vec3A::ZERO;
        let mut acc = Vec3A::ZERO;
        let mut drho = 0.0f32;
        let mut dv = Vec3A::ZERO;
        grid.runs_around(cell, |run| {
            for j in run {
                let pj4 = pos[j];
                let d = xi - Vec3A::from_vec4(pj4);
                let r2 = d.length_squared();
                if r2 >= k.support2 || r2 <= 1e-12 {
                    continue;
                }
                let r = r2.sqrt();
                let grad = d * k.grad_factor(r);
                let vj4 = vel[j];
                let m_j = vj4.w;
                let v = vi - Vec3A::from_vec4(vj4);
                acc_p -= grad * (m_j * (press_i + pj4.w));
                let rho_j = rho[j];
                drho += m_j * v.dot(grad) + diffusion.rate(d, r2, grad, rho_i, rho_j, m_j);
                let pair = Pair {
                    d,
                    r2,
                    r,
                    v,
                    rho_i,
                    rho_j,
                    m_j,
                    grad,
                    ki,
                    kj: j,
                };
                acc += term.accel(&pair);
                if T::SMOOTHS {
                    dv += term.smoothing(&pair);
                }
            }
        });
        if T::SMOOTHS {
            unsafe { *smooth_out.at(ki) = dv };
        }
        // Walls: the particle's mirror image (its pressure extrapolated to the wall particle,
        // mirrored normal velocity), first along `g`; the gradient mirror then adds the
        // departure along the wall (see [`WallPressure`]). The continuity term
        // `Σ_b ψ (2 v_i)·∇W_ib` is left to the integrator as `2 v·Σ_b ψ ∇W_ib`.
        let mut wg = Vec3A::ZERO;
        // `K = −Σ_b ψ_b (∇W_ib ⊗ x_ib)/ρ_i` (positive semi-definite): a departure `δ` of the
        // slope from `g` changes the pressure acceleration by `−K·δ`.
        let mut kmat = Mat3A::ZERO;
        let gradient = mirror == WallMirror::Gradient;
        boundary
            .grid
            .runs_around(boundary.grid.layout.coords(Vec3::from(xi)), |run| {
                let rough = &boundary.rough[run.clone()];
                for (b, &rough) in boundary.packed[run].iter().zip(rough) {
                    let d = xi - Vec3A::from_vec4(*b);
                    let r2 = d.length_squared();
                    if r2 >= k.support2 || r2 <= 1e-12 {
                        continue;
                    }
                    let r = r2.sqrt();
                    let gf = k.grad_factor(r);
                    let grad = d * gf;
                    // p_b/ρ_i² with p_b = p_i + ρ_i·g·(x_b − x_i), floored as the fluid's is.
                    let unfloored = press_i - gravity.dot(d) / rho_i;
                    acc_p -= grad * (b.w * (press_i + unfloored.max(press_floor)));
                    // A floored wall particle's pressure does not follow the slope (and the
                    // departure may take an unfloored one below the floor: see WallPressure).
                    if gradient && unfloored > press_floor {
                        let w = -b.w * gf / rho_i;
                        kmat += Mat3A::from_cols(d * (d.x * w), d * (d.y * w), d * (d.z * w));
                    }
                    wg += grad * b.w;
                    if rough {
                        acc += wall_term.accel(&Pair {
                            d,
                            r2,
                            r,
                            v: vi,
                            rho_i,
                            rho_j: rho_i,
                            m_j: b.w,
                            grad,
                            ki,
                            kj: ki,
                        });
                    }
                }
            });
        if gradient {
            acc_p -= kmat * WallPressure::departure(gravity, acc_p, kmat, wg);
        }
        unsafe {
            *out.at(ki) = Vec3::from(acc + acc_p).extend(drho);
            *wall_grad.at(ki) = Vec3::from(wg);
        }
    };
    let list = match share {
        Share::All => {
            (0..n).into_par_iter().with_min_len(256).for_each(body);
            return;
        }
        Share::Unflagged(split) => (split, &split.unflagged),
        Share::Flagged(split) => (split, &split.flagged),
    };
    // The lists of a split partition `0..split.len` (each position once, in one list).
    assert_eq!(list.0.len, n, "the split was made for another grid");
    list.1
        .par_iter()
        .with_min_len(256)
        .for_each(|&ki| body(ki as usize));
}

/// The results of the neighbour pass back to particle order: `a` (overwritten), `drho` and
/// `wall_grad` (the walls' `Σ_b ψ ∇W_ib`, whose continuity term the integrator takes with the
/// drifting velocity) of SPH-treated particles; other particles are left as they are.
pub fn scatter(grid: &NeighbourGrid, scratch: &SphScratch, particles: &mut Particles) {
    let (sorted, out, class) = (&grid.sorted, &scratch.out, &particles.class);
    scatter_to_sph_treated(sorted, out, class, &mut particles.a, |a, o| {
        *a = o.truncate()
    });
    scatter_to_sph_treated(sorted, out, class, &mut particles.drho, |d, o| *d = o.w);
    scatter_to_sph_treated(
        sorted,
        &scratch.wall_grad,
        class,
        &mut particles.wall_grad,
        |g, w| *g = *w,
    );
}

/// How a wall particle takes its pressure from the fluid particle it acts on: extrapolated
/// along `e_i = ∇p/ρ`, `p_b = p_i + ρ_i·e_i·(x_b − x_i)`. [`WallMirror::Hydrostatic`]: `e = g`.
/// [`WallMirror::Gradient`]: `e = g + δ`, across the wall gravity's component (a resting
/// free-slip wall has no normal acceleration), along it the departure `δ` that makes `e` the
/// particle's own `−a_p` in the same pass. `a_p` is linear in `δ`, `a_p(g + δ) = a_p(g) − K·δ`
/// with `K = −Σ_b ψ_b (∇W_ib ⊗ x_ib)/ρ_i`, so `δ` solves `(I − P K P)·δ = P·(−a_p(g) − g)`,
/// `P` the projection on the wall's tangent plane (normal: the walls' kernel gradient
/// `Σ_b ψ ∇W_ib`). Why: with `e = g` a wall carries no gradient along itself, so its share of a
/// kernel sum weakens a wave's horizontal pressure force (a quasi-2D tank four particles thick
/// rang 6.5 % slow); solved in the pass rather than carried over from the last one, `δ` has no
/// lag, and a lagged `δ` fed the tank at rest a growing current along its walls.
#[derive(Clone, Copy, Debug)]
pub struct WallPressure {
    /// Gravity, m/s² (zero without gravity).
    pub gravity: Vec3,
    /// Floor wall pressures at zero (no tension).
    pub clamp_negative: bool,
    /// Which gradient `e_i` is.
    pub mirror: WallMirror,
}

/// The gradient along which the walls extrapolate a particle's pressure (`particles.wall_pressure`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WallMirror {
    /// `e = g` everywhere: no gradient along a wall; a quasi-2D tank's standing wave rings
    /// slow (6.5 % four particles thick).
    Hydrostatic,
    /// `e` follows the liquid's gradient along the wall (see [`WallPressure`]).
    #[default]
    Gradient,
}

impl WallPressure {
    /// The largest gain of the walls' tangential share, as the Frobenius norm of `P K P` (which
    /// bounds its largest eigenvalue from above): a particle in the first layer beside a flat
    /// wall has eigenvalues of about 0.2–0.25, and only corners, where little liquid is left in
    /// the kernel, reach the cap, so their own estimate is not amplified without bound.
    pub const GAIN_MAX: f32 = 0.75;

    /// The largest departure from the hydrostatic gradient along a wall, as a multiple of
    /// `|g|` (so none without gravity): a sloshing wave's is a few hundredths to tenths of it;
    /// a column released against a wall has steeper ones, where the walls' share does work the
    /// continuity equation does not account for (its wall term mirrors the normal velocity
    /// only). The departure is added linearly, after the no-tension floor: a wall particle it
    /// takes below zero pressure is not floored again.
    pub const ALONG_MAX: f32 = 0.5;

    /// The departure `δ` along the wall of `e_i` from `g`, from this pass's pressure
    /// acceleration with `e = g` (`acc_p`), `K` and the walls' kernel gradient `wall_grad` (zero
    /// without wall neighbours, then `δ = 0`).
    #[inline(always)]
    pub(crate) fn departure(gravity: Vec3A, acc_p: Vec3A, kmat: Mat3A, wall_grad: Vec3A) -> Vec3A {
        let n2 = wall_grad.length_squared();
        if n2 <= 0.0 {
            return Vec3A::ZERO;
        }
        let n = wall_grad * n2.sqrt().recip();
        let proj = Mat3A::IDENTITY - Mat3A::from_cols(n * n.x, n * n.y, n * n.z);
        let mut pkp = proj * kmat * proj;
        // The Frobenius norm bounds the largest eigenvalue.
        let norm = (pkp.x_axis.length_squared()
            + pkp.y_axis.length_squared()
            + pkp.z_axis.length_squared())
        .sqrt();
        if norm > Self::GAIN_MAX {
            pkp *= Self::GAIN_MAX / norm;
        }
        // `I − P K P` has eigenvalues in [1 − GAIN_MAX, 1]: invertible.
        let delta = proj * ((Mat3A::IDENTITY - pkp).inverse() * (proj * (-acc_p - gravity)));
        delta.clamp_length_max(Self::ALONG_MAX * gravity.length())
    }
}

/// Bring results computed in grid order back to particle order: for every SPH-treated particle
/// `i = grid_order[k]`, `write(&mut target[i], &values[k])`. Other particles are left alone.
fn scatter_to_sph_treated<T: Send, V: Sync>(
    grid_order: &[u32],
    values: &[V],
    class: &[ParticleClass],
    target: &mut [T],
    write: impl Fn(&mut T, &V) + Sync + Send,
) {
    assert!(class.len() == target.len() && grid_order.len() <= values.len());
    let out = DisjointWrites::new(target);
    grid_order
        .par_iter()
        .zip(values.par_iter())
        .with_min_len(4096)
        .for_each(|(&i, v)| {
            let i = i as usize;
            if class[i].is_sph_treated() {
                // SAFETY: `i < class.len() == target.len()` (indexing `class` checked it), and the
                // grid holds each particle index at most once, so writes are disjoint.
                unsafe { write(out.at(i), v) };
            }
        });
}

/// Add per-particle velocity corrections computed in grid order (the XSPH smoothing of the
/// last pass) to the half-step velocities of SPH-treated particles.
pub fn add_smoothing(grid: &NeighbourGrid, smoothing: &[Vec3A], particles: &mut Particles) {
    scatter_to_sph_treated(
        &grid.sorted,
        smoothing,
        &particles.class,
        &mut particles.v_half,
        |v, dv| *v += Vec3::from(*dv),
    );
}

/// Shepard re-initialisation of density, `ρ_i = Σ_j m_j W_ij / Σ_j (m_j/ρ_j) W_ij` over the
/// gridded particles (self included): a kernel-weighted average of the neighbours' densities
/// that removes the drift of the continuity equation while keeping pressure gradients.
pub fn shepard(
    kernel: &Kernel,
    grid: &NeighbourGrid,
    particles: &mut Particles,
    scratch: &mut SphScratch,
) {
    gather(grid, particles, scratch);
    let k = *kernel;
    let SphScratch {
        pos, vel, rho, out, ..
    } = scratch;
    let (pos, vel, rho) = (&*pos, &*vel, &*rho);
    let class = &particles.class;
    let sorted = &grid.sorted;
    out.par_iter_mut()
        .enumerate()
        .with_min_len(256)
        .for_each(|(ki, o)| {
            if !class[sorted[ki] as usize].is_sph_treated() {
                return;
            }
            let xi = Vec3A::from_vec4(pos[ki]);
            let (mut num, mut den) = (0.0f32, 0.0f32);
            grid.runs_around(grid.layout.coords(Vec3::from(xi)), |run| {
                for j in run {
                    let r2 = (xi - Vec3A::from_vec4(pos[j])).length_squared();
                    if r2 < k.support2 {
                        let w = k.w(r2.sqrt());
                        let m = vel[j].w;
                        num += m * w;
                        den += m / rho[j] * w;
                    }
                }
            });
            o.w = if den > 0.0 { num / den } else { rho[ki] };
        });
    scatter_to_sph_treated(sorted, out, &particles.class, &mut particles.rho, |r, o| {
        *r = o.w
    });
}

/// Surface normals for surface tension (Akinci et al. 2013): `n_i = c Σ_j (m_j/ρ_j) ∇W_ij`
/// with `c = 2h` the kernel's support, for every gridded particle, written in grid order into
/// `normals` (resized to the grid). Walls are not in the sum. In the bulk `n ≈ 0`; at the free
/// surface `|n|` is of order one.
pub fn normals(
    kernel: &Kernel,
    grid: &NeighbourGrid,
    particles: &Particles,
    scratch: &mut SphScratch,
    normals: &mut Vec<Vec3A>,
) {
    gather(grid, particles, scratch);
    let k = *kernel;
    let (pos, vel, rho) = (&scratch.pos, &scratch.vel, &scratch.rho);
    normals.resize(grid.len(), Vec3A::ZERO);
    normals
        .par_iter_mut()
        .enumerate()
        .with_min_len(256)
        .for_each(|(ki, n)| {
            let xi = Vec3A::from_vec4(pos[ki]);
            let mut sum = Vec3A::ZERO;
            grid.runs_around(grid.layout.coords(Vec3::from(xi)), |run| {
                for j in run {
                    let d = xi - Vec3A::from_vec4(pos[j]);
                    let r2 = d.length_squared();
                    if r2 >= k.support2 || r2 <= 1e-12 {
                        continue;
                    }
                    sum += d * (k.grad_factor(r2.sqrt()) * vel[j].w / rho[j]);
                }
            });
            *n = sum * k.support;
        });
}

/// Pressures of all SPH-treated particles from their densities.
pub fn equation_of_state(tait: &Tait, particles: &mut Particles) {
    let t = *tait;
    particles
        .p
        .par_iter_mut()
        .zip(particles.rho.par_iter())
        .zip(particles.class.par_iter())
        .with_min_len(4096)
        .for_each(|((p, &rho), c)| {
            if c.is_sph_treated() {
                *p = t.pressure(rho);
            }
        });
}

#[cfg(test)]
mod tests {
    use glam::IVec3;

    use super::*;
    use crate::geometry::Aabb;
    use grid::CellLayout;

    /// One particle at the centre of every cell of a 6 × 5 × 4 grid; MIXB in `mixb` cells.
    fn split(mixb: &[[i32; 3]]) -> (CellSplit, NeighbourGrid) {
        let layout = CellLayout::covering(Aabb::new(Vec3::ZERO, Vec3::new(5.5, 4.5, 3.5)), 1.0);
        assert_eq!(layout.dims, IVec3::new(6, 5, 4));
        let mut x = Vec::new();
        let mut class = Vec::new();
        for z in 0..4 {
            for y in 0..5 {
                for xx in 0..6 {
                    x.push(Vec3::new(xx as f32, y as f32, z as f32) + Vec3::splat(0.5));
                    let b = mixb.contains(&[xx, y, z]);
                    class.push(if b {
                        ParticleClass::MixB
                    } else {
                        ParticleClass::Sph
                    });
                }
            }
        }
        let mut grid = NeighbourGrid::new(layout);
        grid.build(&x, None);
        let mut s = CellSplit::default();
        s.near_class(&grid, &class, ParticleClass::MixB);
        (s, grid)
    }

    #[test]
    fn the_split_flags_exactly_the_cells_a_mixb_particle_can_reach() {
        let marked = [[0, 0, 0], [3, 2, 2], [5, 4, 3]];
        let (s, grid) = split(&marked);
        let near = |c: IVec3| {
            marked
                .iter()
                .any(|m| (IVec3::from_array(*m) - c).abs().max_element() <= 1)
        };
        let d = grid.layout.dims;
        let mut want = [Vec::new(), Vec::new()];
        for z in 0..d.z {
            for y in 0..d.y {
                for x in 0..d.x {
                    let c = IVec3::new(x, y, z);
                    let run = grid.cell_start[grid.layout.linear(c)]
                        ..grid.cell_start[grid.layout.linear(c) + 1];
                    want[near(c) as usize].extend(run);
                }
            }
        }
        assert_eq!(s.unflagged, want[0]);
        assert_eq!(s.flagged, want[1]);
        // 8 around a corner, 27 inside, 8 around the far corner, of which the inside one's
        // block shares cells (4, 3, 2) and (4, 3, 3).
        assert_eq!(s.flagged(), 8 + 27 + 8 - 2);
        assert_eq!(s.len, grid.len());
    }

    #[test]
    fn no_mixb_flags_nothing() {
        let (s, grid) = split(&[]);
        assert_eq!(s.flagged(), 0);
        assert_eq!(s.unflagged.len(), grid.len());
    }

    /// The floor's kernel gradient points into the liquid (`+y`); its second moment has no
    /// share across the wall in these cases, `K = diag(k, 0, k)`.
    fn floor(k: f32) -> (Vec3A, Mat3A) {
        (
            Vec3A::new(0.0, 3.0, 0.0),
            Mat3A::from_diagonal(glam::Vec3::new(k, 0.0, k)),
        )
    }

    const G: Vec3A = Vec3A::new(0.0, -9.81, 0.0);

    #[test]
    fn without_walls_the_departure_is_zero() {
        let a = Vec3A::new(-2.0, 9.81, 0.0);
        let d = WallPressure::departure(G, a, Mat3A::IDENTITY, Vec3A::ZERO);
        assert_eq!(d, Vec3A::ZERO);
    }

    #[test]
    fn the_departure_solves_the_walls_share_along_the_wall_only() {
        // A horizontal pressure acceleration of −1 m/s² beside the floor, its vertical part
        // balancing gravity: `(1 − k)·δ_x = 1`, nothing across the wall.
        let (n, kmat) = floor(0.2);
        let a = Vec3A::new(-1.0, 9.81, 0.5);
        let d = WallPressure::departure(G, a, kmat, n);
        assert!((d.x - 1.0 / 0.8).abs() < 1e-5, "{d}");
        assert!((d.z + 0.5 / 0.8).abs() < 1e-5, "{d}");
        assert_eq!(d.y, 0.0, "{d}");
    }

    #[test]
    fn a_wall_share_above_the_gain_cap_is_scaled_down_to_it() {
        // `P K P = diag(5, 0, 5)` has norm √50; scaled to 0.75, each eigenvalue is 0.75/√2.
        let (n, kmat) = floor(5.0);
        let a = Vec3A::new(-0.1, 9.81, 0.0);
        let d = WallPressure::departure(G, a, kmat, n);
        let gain = 1.0 / (1.0 - WallPressure::GAIN_MAX / 2f32.sqrt());
        assert!((d.x - 0.1 * gain).abs() < 1e-5, "{d}");
    }

    #[test]
    fn the_departure_is_capped_at_half_of_gravity() {
        let (n, kmat) = floor(0.2);
        let a = Vec3A::new(-40.0, 9.81, 0.0);
        let d = WallPressure::departure(G, a, kmat, n);
        assert!(
            (d.length() - WallPressure::ALONG_MAX * 9.81).abs() < 1e-4,
            "{d}"
        );
        assert!(d.x > 0.0, "{d}");
    }
}
