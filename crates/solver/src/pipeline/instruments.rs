//! [`Stage::Instruments`](crate::stage::Stage::Instruments): the probes and the loads read the
//! step's state, right after the neighbour pass (the pressures and positions it used).

use glam::{DVec3, Vec3};

use crate::instruments::probe::{carrier_of, Carrier, Probe, ProbeFrame};

impl crate::world::World {
    /// Whether the scene declares an instrument (a probe, a named solid): the step then has
    /// [`crate::stage::Stage::Instruments`].
    pub(crate) fn has_instruments(&self) -> bool {
        !self.probes.is_empty() || !self.loads.is_empty()
    }

    /// [`crate::stage::Stage::Instruments`]: every probe and load reads this step's state.
    pub(crate) fn read_instruments(&mut self) {
        let frame = ProbeFrame {
            kernel: &self.kernel,
            grid: &self.grid,
            rho0: self.tait.rho0,
            gravity: self.effects.gravity.map_or(Vec3::ZERO, |g| g.g),
            mac: self.mac.as_ref().map(|m| &m.grid),
        };
        let (time, dt) = (self.time, self.dt as f64);
        for probe in &mut self.probes {
            let carrier = match (self.mode, &self.coupling) {
                (crate::scene::Mode::Sph, _) => Carrier::Particles,
                (crate::scene::Mode::Mac, _) => Carrier::Grid,
                (crate::scene::Mode::Mixed, Some(c)) => carrier_of(c.band.class_of(probe.at)),
                (crate::scene::Mode::Mixed, None) => Carrier::Particles,
            };
            probe.read(&self.particles, &frame, carrier, time, dt);
        }
        let load_frame = crate::instruments::load::LoadFrame {
            kernel: &self.kernel,
            grid: &self.grid,
            boundary: &self.boundary,
            rho0: self.tait.rho0,
            gravity: frame.gravity,
            press_floor: if self.tait.clamp_negative {
                0.0
            } else {
                f32::NEG_INFINITY
            },
            mirror: self.scene.spec.particles.wall_pressure,
            mac: frame.mac,
        };
        let (mode, coupling) = (self.mode, self.coupling.as_ref());
        let by_grid = |c: DVec3| match (mode, coupling) {
            (crate::scene::Mode::Mac, _) => true,
            (crate::scene::Mode::Mixed, Some(cp)) => {
                carrier_of(cp.band.class_of(c.as_vec3())) == Carrier::Grid
            }
            _ => false,
        };
        for load in &mut self.loads {
            load.read(&self.particles, &load_frame, by_grid);
        }
    }

    /// The loads on the scene's named solids.
    pub fn loads(&self) -> &[crate::instruments::load::Load] {
        &self.loads
    }

    /// The pressure probes.
    pub fn probes(&self) -> &[Probe] {
        &self.probes
    }
}
