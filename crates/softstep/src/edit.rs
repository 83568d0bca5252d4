//! Edits: what a user may change while a world runs, as values — the page's controls, the CLI's
//! `--edit` schedule. Each is applied through [`World::edit_model`] (or [`World::edit`]), so the
//! energy it changes is booked as edit work and never mistaken for the integrator's injection.

use glam::DVec3;

use crate::model::ModelError;
use crate::world::World;

/// One change of a running world.
#[derive(Clone, Debug, PartialEq)]
pub enum Edit {
    /// Gravity, m/s².
    Gravity(DVec3),
    /// Viscous drag, N·s/m.
    Drag(f64),
    /// Restitution at the walls, in [0, 1].
    Restitution(f64),
    /// Coulomb friction at the walls.
    Friction(f64),
    /// The world box's full size, m, or no walls.
    WorldBox(Option<DVec3>),
    /// Every spring's stiffness, N/m.
    Stiffness(f64),
    /// Every spring's damping, N·s/m.
    Damping(f64),
    /// One particle's mass, kg.
    Mass {
        /// The particle.
        particle: usize,
        /// Its new mass, kg.
        mass: f64,
    },
    /// Pins a particle (it stops and never moves).
    Pin(usize),
    /// Frees a pinned particle.
    Unpin(usize),
    /// Removes these springs (indices into the model's springs; the others keep their order).
    RemoveSprings(Vec<usize>),
    /// Removes these particles and every spring that touches them ([`Model::remove_particles`]);
    /// the others keep their order and move down, and the user and mouse forces keep acting on
    /// the particles they held that remain.
    ///
    /// [`Model::remove_particles`]: crate::Model::remove_particles
    RemoveParticles(Vec<usize>),
}

impl Edit {
    /// Applies the edit (checked by the engine: on error nothing changes and the message names
    /// the field).
    pub fn apply(&self, world: &mut World) -> Result<(), ModelError> {
        let n = world.model().len();
        let particle = |i: usize| {
            if i < n {
                Ok(i)
            } else {
                Err(ModelError::new(
                    format!("particles[{i}]"),
                    format!("particle {i} does not exist (there are {n})"),
                ))
            }
        };
        let mut env = *world.model().env();
        match *self {
            Edit::RemoveSprings(ref springs) => {
                let m = world.model().springs().len();
                if let Some(&s) = springs.iter().find(|&&s| s >= m) {
                    return Err(ModelError::new(
                        format!("springs[{s}]"),
                        format!("spring {s} does not exist (there are {m})"),
                    ));
                }
                let mut order = springs.clone();
                order.sort_unstable();
                order.dedup();
                return world.edit_model(|model| {
                    // From the last, so the indices still to remove stay put.
                    for &s in order.iter().rev() {
                        model.remove_spring(s)?;
                    }
                    Ok(())
                });
            }
            Edit::RemoveParticles(ref particles) => return world.remove_particles(particles).map(drop),
            Edit::Gravity(g) => env.gravity = g,
            Edit::Drag(d) => env.drag = d,
            Edit::Restitution(r) => env.restitution = r,
            Edit::Friction(f) => env.friction = f,
            Edit::WorldBox(b) => env.world_box = b,
            Edit::Stiffness(ks) => return world.edit_model(|m| set_all(m, Some(ks), None)),
            Edit::Damping(kd) => return world.edit_model(|m| set_all(m, None, Some(kd))),
            Edit::Mass { particle: i, mass } => {
                let i = particle(i)?;
                return world.edit_model(|m| m.set_mass(i, mass));
            }
            Edit::Pin(i) => {
                let i = particle(i)?;
                world.edit(|m, s| {
                    m.set_pinned(i, true);
                    s.xv_mut().1[i] = DVec3::ZERO;
                });
                return Ok(());
            }
            Edit::Unpin(i) => {
                let i = particle(i)?;
                world.edit_model(|m| m.set_pinned(i, false));
                return Ok(());
            }
        }
        world.edit_model(|m| m.set_env(env))
    }
}

/// Every spring's stiffness and/or damping (each spring keeps the constant not given).
fn set_all(m: &mut crate::Model, ks: Option<f64>, kd: Option<f64>) -> Result<(), ModelError> {
    for s in 0..m.springs().len() {
        let old = m.springs().get(s);
        let spring = crate::Spring {
            stiffness: ks.unwrap_or(old.stiffness),
            damping: kd.unwrap_or(old.damping),
            ..old
        };
        m.set_spring(s, spring)?;
    }
    Ok(())
}
