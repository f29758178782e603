//! The parameters a running simulation lets an animator change (`set PARAM VALUE`), each with
//! its unit and valid range (the scene file's). A parameter of an effect the scene did not
//! declare cannot be set: declaring an effect changes the assembled step.
//!
//! The mixed model's interface limit is not among them: the coupling fixes it for the run
//! (every particle keeps its class band and mass, see [`crate::coupling`]).

use crate::effects::ArtificialViscosity;
use crate::scene::{Mode, ViscositySpec};
use crate::world::World;

/// A parameter that can change during a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Param {
    /// `effects.viscosity.alpha`: artificial viscosity `α`, dimensionless, in [0, 1] (the SPH
    /// particles'; a mixed run's grid keeps the liquid's own viscosity).
    Viscosity,
    /// `effects.wall_friction.alpha`: `α` against the walls, in [0, 1].
    WallFriction,
    /// `time.cfl`: Courant factor of the acoustic limit, in (0, 1].
    Cfl,
    /// `time.max_dt`: upper bound on the step, seconds, in (0, 0.1].
    MaxDt,
}

impl Param {
    pub const ALL: [Param; 4] = [
        Param::Viscosity,
        Param::WallFriction,
        Param::Cfl,
        Param::MaxDt,
    ];

    /// The name `set` takes.
    pub fn name(self) -> &'static str {
        match self {
            Param::Viscosity => "viscosity",
            Param::WallFriction => "wall_friction",
            Param::Cfl => "cfl",
            Param::MaxDt => "max_dt",
        }
    }

    /// The scene field it overrides.
    pub fn field(self) -> &'static str {
        match self {
            Param::Viscosity => "effects.viscosity.alpha",
            Param::WallFriction => "effects.wall_friction.alpha",
            Param::Cfl => "time.cfl",
            Param::MaxDt => "time.max_dt",
        }
    }

    /// Valid values: `(low, low_included, high)`, `high` included.
    pub fn range(self) -> (f32, bool, f32) {
        match self {
            Param::Viscosity | Param::WallFriction => (0.0, true, 1.0),
            Param::Cfl => (0.0, false, 1.0),
            Param::MaxDt => (0.0, false, 0.1),
        }
    }

    pub fn from_name(name: &str) -> Result<Param, String> {
        Param::ALL
            .into_iter()
            .find(|p| p.name() == name)
            .ok_or_else(|| {
                let names: Vec<&str> = Param::ALL.iter().map(|p| p.name()).collect();
                format!(
                    "unknown parameter `{name}` (parameters: {})",
                    names.join(", ")
                )
            })
    }

    /// `Ok(value)` when it lies in the range, else an error naming the range.
    pub fn check(self, value: f32) -> Result<f32, String> {
        let (lo, lo_in, hi) = self.range();
        let ok = value.is_finite() && value <= hi && (value > lo || (lo_in && value == lo));
        if ok {
            Ok(value)
        } else {
            let open = if lo_in { '[' } else { '(' };
            Err(format!(
                "{} = {value} is out of range: {} must lie in {open}{lo}, {hi}]",
                self.name(),
                self.field()
            ))
        }
    }
}

// The parameters as the animator's controller reads and changes them.
impl World {
    /// A changeable parameter's value, `None` when the scene does not declare its effect.
    pub fn parameter(&self, p: Param) -> Option<f32> {
        let spec = &self.scene.spec;
        // The grid alone has no SPH particles to tune; only its step bound applies.
        if self.mode == Mode::Mac && p != Param::MaxDt {
            return None;
        }
        match p {
            Param::Viscosity => match spec.effects.viscosity {
                Some(ViscositySpec::Artificial { alpha }) => Some(alpha),
                // XSPH's ε is another coefficient: the artificial α is not declared.
                Some(ViscositySpec::Xsph { .. }) | None => None,
            },
            Param::WallFriction => spec.effects.wall_friction.as_ref().map(|f| f.alpha),
            Param::Cfl => Some(self.params.cfl),
            Param::MaxDt => Some(self.params.max_dt),
        }
    }

    /// Change a parameter (checked by [`Param::check`], declared: [`World::parameter`]); the
    /// scene's field follows, so the plan's descriptions stay true.
    pub fn set_parameter(&mut self, p: Param, value: f32) {
        let (c0, h) = (self.params.c0, self.kernel.h);
        let spec = &mut self.scene.spec;
        match p {
            Param::Viscosity => {
                spec.effects.viscosity = Some(ViscositySpec::Artificial { alpha: value });
                self.effects.viscosity = Some(ArtificialViscosity::new(value, c0, h));
            }
            Param::WallFriction => {
                if let Some(f) = spec.effects.wall_friction.as_mut() {
                    f.alpha = value;
                }
                self.effects.wall_friction = Some(ArtificialViscosity::new(value, c0, h));
            }
            Param::Cfl => {
                spec.time.cfl = value;
                self.params.cfl = value;
            }
            Param::MaxDt => {
                spec.time.max_dt = value;
                self.params.max_dt = value;
            }
        }
    }
}
