//! Forces: springs, gravity, viscous drag, the user force and the mouse spring — and the particle
//! world as an ODE, `y = [x, v]`, `x' = v`, `v' = a(x, v) = F(x, v) / m + g`.
//!
//! One kernel computes every force. Its `MEASURE` variant also returns, at almost no cost, the
//! energy terms and powers of the state it evaluated (spring potential, damping and drag power,
//! external power, worst stretch): the world calls that variant once per step, at the start state,
//! and the energy audit reads it. The other evaluations (an integrator's later stages) skip it.
//!
//! The spring loop is chosen at run time on x86-64 (AVX when the CPU has it): [`Kernel`] tells
//! which one runs and [`set_kernel`] picks another. Every loop gives the same bits.
//!
//! [`jacobian`] has the force Jacobians ∂F/∂x, ∂F/∂v as matrix-free products, for the implicit
//! integrators (`ParticleSystem`'s `ForceJacobian`).

use glam::DVec3;

use crate::integrate::{DistanceConstraints, ForceJacobian, JacobianMode, Ode, SecondOrder, StepControl};
use crate::model::Model;

pub mod jacobian;
mod kernel;
mod parallel;
mod springs;

pub use kernel::{set_kernel, Kernel, UnsupportedKernel};
pub use parallel::ParallelForces;
pub(crate) use springs::COINCIDENT_LEN2;
use springs::{serial_spring_forces, SpringInput};

/// The mouse spring: pulls selected particles toward a target point.
#[derive(Clone, Debug, PartialEq)]
pub struct MouseSpring {
    /// Stiffness ks_mouse, N/m: the force on each attached particle is ks_mouse·(target − x).
    /// Default 2.0.
    pub stiffness: f64,
    /// Where the mouse is, m.
    pub target: DVec3,
    /// The attached particles.
    pub particles: Vec<u32>,
}

/// Forces the user applies from outside: a push and the mouse spring. They do work on the system,
/// which the energy audit books as external work.
#[derive(Clone, Debug, PartialEq)]
pub struct ExternalForces {
    /// The user force, N, applied to each of `user_particles` (the arrow keys of the classic demo).
    pub user_force: DVec3,
    /// Particles the user force acts on.
    pub user_particles: Vec<u32>,
    /// The mouse spring, when the mouse is dragging.
    pub mouse: Option<MouseSpring>,
}

impl Default for ExternalForces {
    fn default() -> Self {
        ExternalForces { user_force: DVec3::ZERO, user_particles: Vec::new(), mouse: None }
    }
}

/// What the measuring kernel learns about the state it evaluated.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ForceTotals {
    /// Σ ½ ks (|d| − L)², J.
    pub spring_energy: f64,
    /// Power taken out by spring dampers, Σ kd ((dv·d)/|d|)², W (≥ 0).
    pub damping_power: f64,
    /// Power taken out by drag, Σ drag |v|² over free particles, W (≥ 0).
    pub drag_power: f64,
    /// Power put in by the user force and the mouse spring, Σ F·v, W.
    pub external_power: f64,
    /// Largest |d| / L over springs with L > 0 (1 = at rest); 0 with no such spring.
    pub max_stretch: f64,
    /// The spring with that stretch.
    pub max_stretch_spring: u32,
}

impl ForceTotals {
    /// Every measurement's bits, for comparing two kernels or builds exactly.
    pub fn to_bits(&self) -> [u64; 6] {
        [
            self.spring_energy.to_bits(),
            self.damping_power.to_bits(),
            self.drag_power.to_bits(),
            self.external_power.to_bits(),
            self.max_stretch.to_bits(),
            self.max_stretch_spring as u64,
        ]
    }
}

/// Computes accelerations `a = F / m + g` (zero for pinned particles) at positions `x` and
/// velocities `v`. With `MEASURE`, also returns the state's [`ForceTotals`].
///
/// No allocation; one pass over particles, one over springs, one over external forces.
pub fn accelerations<const MEASURE: bool>(
    model: &Model,
    ext: &ExternalForces,
    x: &[DVec3],
    v: &[DVec3],
    a: &mut [DVec3],
) -> ForceTotals {
    accelerations_with::<MEASURE>(model, ext, x, v, a, None)
}

/// [`accelerations`], with the spring pass's scratch and workers `parallel` (without it, a
/// scratch of its own, which allocates for a model of more than one block of springs: the world
/// always passes its own). Every number of workers gives the same bits.
pub fn accelerations_with<const MEASURE: bool>(
    model: &Model,
    ext: &ExternalForces,
    x: &[DVec3],
    v: &[DVec3],
    a: &mut [DVec3],
    parallel: Option<&mut ParallelForces>,
) -> ForceTotals {
    let n = model.len();
    assert!(x.len() == n && v.len() == n && a.len() == n, "state and model sizes differ");
    let mut totals = ForceTotals::default();
    // Without applied forces (the usual case) the spring pass's last sweep over the particles
    // also makes the accelerations, on every worker; otherwise the applied forces come between.
    let applied = (!ext.user_particles.is_empty() && ext.user_force != DVec3::ZERO) || ext.mouse.is_some();
    match parallel {
        Some(p) => p.spring_and_drag_forces::<MEASURE>(model, x, v, a, !applied, &mut totals),
        None => {
            ParallelForces::single().spring_and_drag_forces::<MEASURE>(model, x, v, a, !applied, &mut totals)
        }
    }
    if MEASURE {
        totals.drag_power = drag_power(model, v);
    }
    if applied {
        applied_forces::<MEASURE>(model, ext, x, v, a, &mut totals);
        to_accelerations(model, a);
    }
    totals
}

/// The accelerations of everything but the springs — drag, the user force, the mouse spring,
/// gravity — into `a` (0 for pinned particles): what the position-based solvers integrate
/// before they project the springs as constraints.
pub fn external_accelerations(
    model: &Model,
    ext: &ExternalForces,
    x: &[DVec3],
    v: &[DVec3],
    a: &mut [DVec3],
) {
    let mut totals = ForceTotals::default();
    let drag = model.env().drag;
    for (ai, vi) in a.iter_mut().zip(v) {
        *ai = -drag * *vi;
    }
    applied_forces::<false>(model, ext, x, v, a, &mut totals);
    to_accelerations(model, a);
}

/// The power drag takes out, Σ drag |v|² over free particles, W.
fn drag_power(model: &Model, v: &[DVec3]) -> f64 {
    let (drag, inv_mass) = (model.env().drag, model.inv_mass());
    (0..v.len()).filter(|&i| inv_mass[i] > 0.0).map(|i| drag * v[i].length_squared()).sum()
}

/// The user force and the mouse spring, added to `a`.
fn applied_forces<const MEASURE: bool>(
    model: &Model,
    ext: &ExternalForces,
    x: &[DVec3],
    v: &[DVec3],
    a: &mut [DVec3],
    totals: &mut ForceTotals,
) {
    let n = model.len();
    let inv_mass = model.inv_mass();
    if !ext.user_particles.is_empty() && ext.user_force != DVec3::ZERO {
        for &i in &ext.user_particles {
            let i = i as usize;
            if i < n {
                a[i] += ext.user_force;
                if MEASURE && inv_mass[i] > 0.0 {
                    totals.external_power += ext.user_force.dot(v[i]);
                }
            }
        }
    }
    if let Some(mouse) = &ext.mouse {
        for &i in &mouse.particles {
            let i = i as usize;
            if i < n {
                let f = mouse.stiffness * (mouse.target - x[i]);
                a[i] += f;
                if MEASURE && inv_mass[i] > 0.0 {
                    totals.external_power += f.dot(v[i]);
                }
            }
        }
    }
}

/// Forces to accelerations; gravity is an acceleration. Pinned particles: inverse mass 0. (The
/// spring pass does the same per particle when no applied force comes between.)
fn to_accelerations(model: &Model, a: &mut [DVec3]) {
    let gravity = model.env().gravity;
    for (ai, &w) in a.iter_mut().zip(model.inv_mass()) {
        *ai = if w > 0.0 { *ai * w + gravity } else { DVec3::ZERO };
    }
}

/// The particle world seen as an ODE: the integrators' right-hand side. Counts its evaluations.
pub struct ParticleSystem<'a> {
    /// Masses, springs, constants.
    pub model: &'a Model,
    /// User and mouse forces.
    pub external: &'a ExternalForces,
    /// Right-hand-side (force) evaluations made through this system.
    pub evaluations: u64,
    /// Worker threads for the spring pass, if any.
    pub parallel: Option<&'a mut ParallelForces>,
    /// Wall contacts resolved inside the substeps of a position-based solver.
    pub contacts: u64,
    /// Kinetic energy those contacts took out, J.
    pub contact_loss: f64,
    /// (α, β) of the last [`ForceJacobian::prepare`].
    prepared: (f64, f64),
}

impl<'a> ParticleSystem<'a> {
    /// Wraps a model and its external forces.
    pub fn new(model: &'a Model, external: &'a ExternalForces) -> Self {
        ParticleSystem {
            model,
            external,
            evaluations: 0,
            parallel: None,
            contacts: 0,
            contact_loss: 0.0,
            prepared: (0.0, 0.0),
        }
    }
}

impl SecondOrder for ParticleSystem<'_> {
    fn accel(&mut self, _t: f64, x: &[f64], v: &[f64], a: &mut [f64]) {
        self.evaluations += 1;
        accelerations_with::<false>(
            self.model,
            self.external,
            bytemuck::cast_slice(x),
            bytemuck::cast_slice(v),
            bytemuck::cast_slice_mut(a),
            self.parallel.as_deref_mut(),
        );
    }

    fn jacobian(&mut self) -> Option<&mut dyn ForceJacobian> {
        Some(self)
    }

    fn constraints(&mut self) -> Option<&mut dyn DistanceConstraints> {
        Some(self)
    }

    fn for_chunks(&self, len: usize, work: &(dyn Fn(std::ops::Range<usize>) + Sync)) {
        match self.parallel.as_deref() {
            Some(p) => p.for_chunks(len, VECTOR_CHUNK, work),
            None => work(0..len),
        }
    }
}

/// Elements per chunk of an integrator's vector update on the workers ([`SecondOrder::for_chunks`]):
/// 128 KB of each vector, large enough that a chunk's work outweighs handing it over.
const VECTOR_CHUNK: usize = 16 * 1024;

impl DistanceConstraints for ParticleSystem<'_> {
    fn inverse_masses(&self) -> &[f64] {
        self.model.inv_mass()
    }

    fn springs(&self) -> crate::model::Springs<'_> {
        self.model.springs()
    }

    fn spring_colours(&self) -> Option<&crate::model::SpringColours> {
        Some(self.model.spring_colours())
    }

    fn for_spring_chunks(&self, len: usize, chunk: usize, work: &(dyn Fn(std::ops::Range<usize>) + Sync)) {
        match self.parallel.as_deref() {
            Some(p) => p.for_chunks(len, chunk, work),
            None => work(0..len),
        }
    }

    fn external_accel(&mut self, _t: f64, x: &[f64], v: &[f64], a: &mut [f64]) {
        external_accelerations(
            self.model,
            self.external,
            bytemuck::cast_slice(x),
            bytemuck::cast_slice(v),
            bytemuck::cast_slice_mut(a),
        );
    }

    fn contacts(
        &mut self,
        x: &mut [f64],
        v: &mut [f64],
        prev: &[f64],
        carried: &[f64],
        hs: f64,
        control: &StepControl,
    ) {
        let Some(half) = crate::collide::half_extent(self.model.env()) else { return };
        let (contacts, lost) = crate::collide::substep_contacts(
            self.model.env(),
            half,
            (control.restitution_threshold, control.contact_push_speed),
            hs,
            (bytemuck::cast_slice_mut(x), bytemuck::cast_slice_mut(v)),
            (bytemuck::cast_slice(prev), bytemuck::cast_slice(carried)),
            self.model.mass(),
            self.model.inv_mass(),
        );
        self.contacts += contacts as u64;
        self.contact_loss += lost;
    }
}

impl ForceJacobian for ParticleSystem<'_> {
    fn inverse_mass(&self, w: &mut [f64]) {
        for (wi, &m) in w.chunks_exact_mut(3).zip(self.model.inv_mass()) {
            wi.fill(m);
        }
    }

    fn apply(
        &mut self,
        _t: f64,
        x: &[f64],
        v: &[f64],
        u: &[f64],
        alpha: f64,
        beta: f64,
        mode: JacobianMode,
        out: &mut [f64],
    ) {
        jacobian::apply(
            self.model,
            self.external,
            bytemuck::cast_slice(x),
            bytemuck::cast_slice(v),
            bytemuck::cast_slice(u),
            alpha,
            beta,
            mode,
            bytemuck::cast_slice_mut(out),
        );
    }

    fn prepare(
        &mut self,
        _t: f64,
        x: &[f64],
        _v: &[f64],
        alpha: f64,
        beta: f64,
        mode: JacobianMode,
        cache: &mut Vec<f64>,
    ) -> bool {
        self.prepared = (alpha, beta);
        jacobian::prepare(self.model, bytemuck::cast_slice(x), alpha, beta, mode, cache)
    }

    fn apply_prepared(&mut self, cache: &[f64], u: &[f64], out: &mut [f64]) {
        let (alpha, beta) = self.prepared;
        jacobian::apply_prepared(
            self.model,
            self.external,
            alpha,
            beta,
            cache,
            bytemuck::cast_slice(u),
            bytemuck::cast_slice_mut(out),
        );
    }

    fn pair_blocks(&mut self, _t: f64, x: &[f64], v: &[f64], out: &mut crate::ode::PairBlocks) -> bool {
        jacobian::pair_blocks(
            self.model,
            self.external,
            bytemuck::cast_slice(x),
            bytemuck::cast_slice(v),
            out,
        );
        true
    }

    fn diagonal(
        &mut self,
        _t: f64,
        x: &[f64],
        v: &[f64],
        alpha: f64,
        beta: f64,
        mode: JacobianMode,
        out: &mut [f64],
    ) {
        jacobian::diagonal(
            self.model,
            self.external,
            bytemuck::cast_slice(x),
            bytemuck::cast_slice(v),
            alpha,
            beta,
            mode,
            bytemuck::cast_slice_mut(out),
        );
    }
}

impl Ode for ParticleSystem<'_> {
    fn dim(&self) -> usize {
        6 * self.model.len()
    }

    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) {
        let half = y.len() / 2;
        let (x, v) = y.split_at(half);
        let (dx, dv) = dydt.split_at_mut(half);
        dx.copy_from_slice(v);
        self.accel(t, x, v, dv);
    }

    fn second_order(&mut self) -> Option<&mut dyn SecondOrder> {
        Some(self)
    }
}
