//! Particle classes by height (figure 3), re-assigned every step.
//!
//! A class change keeps the particle's position, velocity and mass; what it carries changes:
//! - a marker (MAC) rising into the SPH sums takes pressure and density from the grid (`ρ0·p/ρ`
//!   and the inverse of eq. 6), so its new SPH neighbours see it in the state they are in; one
//!   that enters the SPH-treated classes at once (its column released, or a two-band jump) is
//!   first moved by the grid through the steps since its last move ([`markers::MARKER_CADENCE`])
//!   and takes the grid's velocity there, or it would enter SPH up to seven steps behind the
//!   liquid around it, at a velocity as old;
//! - an SPH-treated particle sinking into MIXB keeps its own pressure and density for this
//!   step's SPH sums (they are the old values the paper asks for); the grid's replace them after
//!   the SPH step;
//! - a MIXB particle rising into MIXA starts the SPH equations from the grid's data, and its
//!   velocity is still almost the grid's (`β ≈ 1` at the bottom of MIXA);
//! - a MIXA particle sinking into MIXB had `β ≈ 1`, so the grid's velocity hardly changes it.

use rayon::prelude::*;

use glam::Vec3;

use super::sampler::Sampler;
use super::{markers, Coupling};
use crate::mac::MacGrid;
use crate::particles::{DisjointWrites, ParticleClass, Particles};
use crate::sph::Tait;

/// SPH pressure (Pa) for the grid's kinematic pressure at `x`: `ρ0·p/ρ`, clamped like eq. 6 is.
#[inline]
pub(crate) fn grid_pressure(grid: &MacGrid, tait: &Tait, x: glam::Vec3) -> f32 {
    let p = (tait.rho0 as f64 * grid.pressure_at(x.as_dvec3())) as f32;
    if tait.clamp_negative {
        p.max(0.0)
    } else {
        p
    }
}

/// Re-classify every particle by its height; build this step's class lists and the neighbour
/// grid's mask. Returns the number of particles that changed class.
pub fn classify(c: &mut Coupling, p: &mut Particles, grid: &MacGrid, tait: &Tait) -> usize {
    let band = &c.band;
    let n = p.len();
    c.in_sums.resize(n, true);
    let t = *tait;
    let sampler = Sampler::new(grid);
    let changed: usize =
        p.x.par_iter_mut()
            .zip(p.class.par_iter_mut())
            .zip(p.p.par_iter_mut().zip(p.rho.par_iter_mut()))
            .zip(p.drho.par_iter_mut().zip(c.in_sums.par_iter_mut()))
            .zip(p.lag.par_iter_mut())
            .zip(p.v.par_iter_mut().zip(p.v_half.par_iter_mut()))
            .zip(p.a.par_iter_mut())
            .with_min_len(4096)
            .map(
                |((((((x, class), (pr, rho)), (drho, inc)), lag), (v, vh)), a)| {
                    let new = band.class_of(*x);
                    *inc = new.in_sph_sums();
                    let old = *class;
                    if new == old {
                        return 0;
                    }
                    if old == ParticleClass::Mac {
                        if new != ParticleClass::MixB {
                            // Straight into the SPH-treated classes (a two-band jump, or its column
                            // released): the grid first moves it by the steps it has not been
                            // moved yet, and it starts from the grid's velocity there.
                            if *lag > 0.0 {
                                let vel = markers::midpoint(&sampler, *x, *lag);
                                *x = markers::travel(grid, *x, vel, *lag).0;
                            }
                            *lag = 0.0;
                            let u = sampler.velocity(x.as_dvec3()).as_vec3();
                            (*v, *vh, *a) = (u, u, Vec3::ZERO);
                        }
                        let pg = grid_pressure(grid, &t, *x);
                        *pr = pg;
                        *rho = t.density(pg);
                        *drho = 0.0;
                    }
                    *class = new;
                    1
                },
            )
            .sum();
    build_lists(&p.class, &mut c.mix, &mut c.markers, &mut c.list_starts);
    c.transitions = changed;
    changed
}

/// Particles per chunk of the parallel list build.
const LIST_CHUNK: usize = 8192;

/// This step's class lists, in index order: `mix` (MIXA and MIXB) and `markers` (MIXB and MAC).
/// Two parallel passes: count per chunk (into `starts`, reused), then each chunk fills its own
/// range of the lists.
fn build_lists(
    class: &[ParticleClass],
    mix: &mut Vec<u32>,
    markers: &mut Vec<u32>,
    starts: &mut Vec<[usize; 2]>,
) {
    let is_mix = |k: &ParticleClass| matches!(k, ParticleClass::MixA | ParticleClass::MixB);
    let is_marker = |k: &ParticleClass| matches!(k, ParticleClass::MixB | ParticleClass::Mac);
    starts.clear();
    starts.par_extend(class.par_chunks(LIST_CHUNK).map(|chunk| {
        let mix = chunk.iter().filter(|k| is_mix(k)).count();
        let markers = chunk.iter().filter(|k| is_marker(k)).count();
        [mix, markers]
    }));
    // Counts to starting offsets.
    let mut total = [0usize; 2];
    for s in starts.iter_mut() {
        let count = *s;
        *s = total;
        total = [total[0] + count[0], total[1] + count[1]];
    }
    mix.resize(total[0], 0);
    markers.resize(total[1], 0);
    let mix = DisjointWrites::new(mix);
    let markers = DisjointWrites::new(markers);
    class
        .par_chunks(LIST_CHUNK)
        .zip(starts.par_iter())
        .enumerate()
        .for_each(|(b, (chunk, &[mut m, mut k]))| {
            for (j, cl) in chunk.iter().enumerate() {
                let i = (b * LIST_CHUNK + j) as u32;
                // SAFETY: chunk `b` writes only its own ranges of the lists, from its starting
                // offsets up to the next chunk's (the last chunk's up to the totals the lists
                // were sized to): in bounds and disjoint.
                if is_mix(cl) {
                    unsafe { *mix.at(m) = i };
                    m += 1;
                }
                if is_marker(cl) {
                    unsafe { *markers.at(k) = i };
                    k += 1;
                }
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The parallel build gives the lists a plain filter gives, in index order, across chunk
    /// boundaries and for a partly filled last chunk.
    #[test]
    fn parallel_class_lists_match_a_serial_filter() {
        let kinds = [
            ParticleClass::Sph,
            ParticleClass::MixA,
            ParticleClass::MixB,
            ParticleClass::Mac,
        ];
        // A deterministic scramble of the classes, 3.5 chunks long.
        let n = LIST_CHUNK * 7 / 2;
        let class: Vec<ParticleClass> = (0..n)
            .map(|i| kinds[(i.wrapping_mul(2654435761) >> 7) % 4])
            .collect();
        let (mut mix, mut markers, mut starts) = (vec![7; 3], Vec::new(), Vec::new());
        for _ in 0..2 {
            // The second round reuses the buffers, as a run does from step to step.
            build_lists(&class, &mut mix, &mut markers, &mut starts);
            let want = |f: fn(&ParticleClass) -> bool| -> Vec<u32> {
                (0..n as u32).filter(|&i| f(&class[i as usize])).collect()
            };
            assert_eq!(
                mix,
                want(|k| matches!(k, ParticleClass::MixA | ParticleClass::MixB))
            );
            assert_eq!(
                markers,
                want(|k| matches!(k, ParticleClass::MixB | ParticleClass::Mac))
            );
        }
    }
}
