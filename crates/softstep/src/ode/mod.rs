//! The ODE layer: any first-order system `y' = f(t, y)`, the integrator trait, the step settings
//! and the one driver that steps. Nothing here knows about particles, springs or walls; the
//! particle world ([`crate::World`]) is one system among others.
//!
//! - [`Ode`] (and its optional views [`SecondOrder`], [`ForceJacobian`], [`DistanceConstraints`]):
//!   what a system offers.
//! - [`Integrator`]: one method. It declares what it needs and has ([`Capabilities`]) instead of
//!   naming a built-in method, so a user's own integrator plugs in like the built-in ones
//!   ([`crate::integrate`]).
//! - [`StepControl`]: every step setting (largest and smallest step, tolerances, error control,
//!   the smallest-step policy, the step budget, the inner solvers' limits), validated once.
//! - [`Solver`]: the driver. It owns the integrator, its workspace, the `f0`/FSAL bookkeeping and
//!   the step control; it runs the loop, writes output at requested times (dense output where the
//!   method has it) and ends with a typed [`SolveError`].
//!
//! ```
//! use softstep::ode::{Ode, Solver, StepControl};
//! use softstep::Method;
//!
//! /// y' = −y.
//! struct Decay;
//! impl Ode for Decay {
//!     fn dim(&self) -> usize { 1 }
//!     fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) { dydt[0] = -y[0]; }
//! }
//!
//! let control = StepControl { max_step: f64::INFINITY, ..StepControl::tolerances(1e-9, 1e-12) };
//! let mut solver = Solver::new(Method::DormandPrince.integrator(), control).unwrap();
//! let mut y = [1.0];
//! let mut t = 0.0;
//! solver.integrate(&mut Decay, &mut t, &mut y, 2.0).unwrap();
//! assert!((y[0] - (-2.0f64).exp()).abs() < 1e-8);
//! ```

pub mod control;
pub mod solver;

pub use control::{
    check_positive, check_positive_seconds, ConstraintSolver, ControlError, MinStepPolicy, StepControl,
    Stiffness, StiffnessMonitor,
};
pub use solver::{solve, Counters, SolveError, Solver};

/// A first-order system `y' = f(t, y)`.
pub trait Ode {
    /// Length of the state vector `y`.
    fn dim(&self) -> usize;
    /// Writes `f(t, y)` into `dydt` (same length as `y`).
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]);
    /// The second-order view, when `y = [x, v]` with `x' = v` (each half `dim / 2` long).
    fn second_order(&mut self) -> Option<&mut dyn SecondOrder> {
        None
    }
    /// The dense Jacobian view: writes `∂f/∂y` at `(t, y)` into `jac`, column-major
    /// (`jac[i + j·dim] = ∂fᵢ/∂yⱼ`, `dim²` long) and returns true; false (the default) when the
    /// system offers none, so a method that needs one differentiates numerically
    /// ([`crate::integrate::radau5`]).
    fn dense_jacobian(&mut self, _t: f64, _y: &[f64], _jac: &mut [f64]) -> bool {
        false
    }
}

/// A second-order system `x'' = a(t, x, v)`.
pub trait SecondOrder {
    /// Writes `a(t, x, v)` into `a`.
    fn accel(&mut self, t: f64, x: &[f64], v: &[f64], a: &mut [f64]);
    /// The force Jacobians, for the implicit methods. `None` (the default): not available.
    fn jacobian(&mut self) -> Option<&mut dyn ForceJacobian> {
        None
    }
    /// The distance-constraint view, for the position-based solvers. `None` (the default): not
    /// available.
    fn constraints(&mut self) -> Option<&mut dyn DistanceConstraints> {
        None
    }
    /// Runs `work` over `0..len` in chunks, each index in exactly one, on the system's worker
    /// threads where it has them (the force evaluation's), and returns when all are done: for
    /// an integrator's element-wise vector updates, which give the same bits on any number of
    /// threads. The default: all of it on the calling thread.
    fn for_chunks(&self, len: usize, work: &(dyn Fn(std::ops::Range<usize>) + Sync)) {
        work(0..len)
    }
}

/// A second-order system whose stiff forces are springs between points (three coordinates each
/// of `x`), for the position-based solvers: they enforce each spring as a compliant distance
/// constraint instead of integrating its force. A spring here is a plain record of two point
/// indices, a rest length (m), a stiffness (N/m: compliance α = 1/ks) and a damping (N·s/m).
pub trait DistanceConstraints {
    /// The inverse mass of every point, 1/kg (0: held, never moves).
    fn inverse_masses(&self) -> &[f64];
    /// The springs, in the order they are projected.
    fn springs(&self) -> crate::model::Springs<'_>;
    /// Writes the accelerations of everything but the springs (fields, drag, applied forces) at
    /// `(t, x, v)` into `a`, m/s² (0 for held points).
    fn external_accel(&mut self, t: f64, x: &[f64], v: &[f64], a: &mut [f64]);
    /// The springs grouped into colours that share no particle ([`crate::model::SpringColours`]),
    /// kept from one step to the next, for the Jacobi and coloured sweeps. Default `None`: a
    /// solver that needs them colours the springs itself at every step.
    fn spring_colours(&self) -> Option<&crate::model::SpringColours> {
        None
    }
    /// Runs `work` over `0..len` cut into ranges of at most `chunk`, on the system's workers
    /// (each range once, on any thread); the default runs `work(0..len)` on the calling thread.
    fn for_spring_chunks(&self, len: usize, _chunk: usize, work: &(dyn Fn(std::ops::Range<usize>) + Sync)) {
        work(0..len)
    }
    /// Resolves the contacts of one substep of `hs` (s) with the system's boundaries, if it has
    /// any: `x` the positions the solver reached (moved back onto a boundary they crossed), `v`
    /// the velocities it took from the motion (replaced at a contact by the bounce or the stop,
    /// with friction), `prev` the positions at the substep's start, `carried` the velocities
    /// that carried the points there; `control` holds the restitution threshold and the push-out
    /// speed. The default: no boundaries.
    fn contacts(
        &mut self,
        _x: &mut [f64],
        _v: &mut [f64],
        _prev: &[f64],
        _carried: &[f64],
        _hs: f64,
        _control: &StepControl,
    ) {
    }
}

/// Which linearisation of the forces [`ForceJacobian::apply`] uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JacobianMode {
    /// The exact ∂F/∂x and ∂F/∂v, including the position dependence of the dampers' direction
    /// (not symmetric).
    Exact,
    /// Exact elastic ∂F/∂x and exact ∂F/∂v, without the dampers' position term: symmetric, the
    /// matrix Baraff & Witkin (1998, §5) solve with conjugate gradients.
    Symmetric,
    /// `Symmetric` with the transverse stiffness of compressed springs (ks (1 − L/|d|) < 0) set to
    /// zero (Choi & Ko 2002): negative semidefinite, so `M − h ∂F/∂v − h² ∂F/∂x` is positive definite.
    Definite,
}

/// Jacobians of the force `F(t, x, v)` of a second-order system `M x'' = F` with a diagonal mass
/// matrix: `a = M⁻¹ F` (+ any acceleration field such as gravity, which has no Jacobian).
pub trait ForceJacobian {
    /// Writes the inverse mass of every coordinate of `x` (0: constrained, never moves).
    fn inverse_mass(&self, w: &mut [f64]);
    /// `out = α ∂F/∂x u + β ∂F/∂v u`, evaluated at `(t, x, v)`.
    #[allow(clippy::too_many_arguments)]
    fn apply(
        &mut self,
        t: f64,
        x: &[f64],
        v: &[f64],
        u: &[f64],
        alpha: f64,
        beta: f64,
        mode: JacobianMode,
        out: &mut [f64],
    );
    /// Caches the linearisation `α ∂F/∂x + β ∂F/∂v` at `(t, x, v)` in `cache` (grown on first use,
    /// then reused), for repeated [`ForceJacobian::apply_prepared`] calls inside one linear solve.
    /// Returns false when the system has no cached form (then [`ForceJacobian::apply`] is used).
    #[allow(clippy::too_many_arguments)]
    fn prepare(
        &mut self,
        _t: f64,
        _x: &[f64],
        _v: &[f64],
        _alpha: f64,
        _beta: f64,
        _mode: JacobianMode,
        _cache: &mut Vec<f64>,
    ) -> bool {
        false
    }
    /// `out = (α ∂F/∂x + β ∂F/∂v) u` from a cache filled by [`ForceJacobian::prepare`].
    fn apply_prepared(&mut self, _cache: &[f64], _u: &[f64], _out: &mut [f64]) {
        unreachable!("apply_prepared called on a system whose prepare returned false")
    }
    /// The exact ([`JacobianMode::Exact`]) ∂F/∂x and ∂F/∂v at `(t, x, v)` assembled as
    /// [`PairBlocks`] into `out` (its vectors resized to the system's pairs and coordinates, so
    /// nothing is allocated once they fit), for sparse direct solvers
    /// ([`crate::integrate::radau5`]); false (the default) when the forces are not pairwise
    /// between points.
    fn pair_blocks(&mut self, _t: f64, _x: &[f64], _v: &[f64], _out: &mut PairBlocks) -> bool {
        false
    }
    /// The diagonal of `α ∂F/∂x + β ∂F/∂v` at `(t, x, v)` into `out`.
    #[allow(clippy::too_many_arguments)]
    fn diagonal(
        &mut self,
        t: f64,
        x: &[f64],
        v: &[f64],
        alpha: f64,
        beta: f64,
        mode: JacobianMode,
        out: &mut [f64],
    );
}

/// The force Jacobians of forces between pairs of points (three coordinates of `x` each, point
/// `p` at `x[3p..3p + 3]`), as a sparse direct solver assembles them: with the pairs' 3×3 blocks
/// `Xₖ` (of ∂F/∂x) and `Vₖ` (of ∂F/∂v) for the pairs `k = (a, b)`,
/// `∂F/∂x = diag(diag_x) + Σₖ (eₐ − e_b)(eₐ − e_b)ᵀ ⊗ Xₖ` — so `∂Fₐ/∂xₐ` and `∂F_b/∂x_b` get
/// `+Xₖ`, `∂Fₐ/∂x_b` and `∂F_b/∂xₐ` get `−Xₖ` (a spring's force depends on `xₐ − x_b` only) —
/// and `∂F/∂v` likewise from `diag_v` and `Vₖ`. The pairs are the sparsity pattern: a solver
/// keeps its symbolic factorisation while they stay the same.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PairBlocks {
    /// The two points of each pair (distinct).
    pub pairs: Vec<[u32; 2]>,
    /// Each pair's block of ∂F/∂x, N/m, row-major (`[3 r + c]`: force component r, coordinate c).
    pub dx: Vec<[f64; 9]>,
    /// Each pair's block of ∂F/∂v, N·s/m, row-major.
    pub dv: Vec<[f64; 9]>,
    /// The rest of ∂F/∂x, diagonal, per coordinate, N/m (a mouse spring's −ks).
    pub diag_x: Vec<f64>,
    /// The rest of ∂F/∂v, diagonal, per coordinate, N·s/m (drag's −drag).
    pub diag_v: Vec<f64>,
}

/// What an integrator needs from a system and what it offers a driver.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Capabilities {
    /// Order of accuracy (adaptive methods: of one step at the formula's fixed step).
    pub order: u32,
    /// It chooses its own step size within [`StepControl`] (its report's `h` may be less than
    /// the step offered).
    pub adaptive: bool,
    /// It needs the second-order view `y = [x, v]` ([`Ode::second_order`]).
    pub second_order: bool,
    /// It needs the force Jacobians ([`SecondOrder::jacobian`]).
    pub jacobian: bool,
    /// Its last stage is `f(t + h, y₁)` ([`Integrator::fsal`]), so the next step's `f0` is free.
    pub fsal: bool,
    /// It keeps a history of past steps (multistep): it needs equal steps to use it.
    pub multistep: bool,
    /// It can evaluate the solution inside its last step ([`Integrator::dense_output`]).
    pub dense_output: bool,
}

/// What one call to [`Integrator::step`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    /// The step actually taken, s (fixed-step methods: the one asked for).
    pub h: f64,
    /// The step the method would take next, s (fixed-step methods: `h`).
    pub next_h: f64,
    /// Trial steps rejected before this one was accepted.
    pub rejected: u32,
    /// Iterations of an inner linear or nonlinear solver.
    pub solver_iterations: u32,
    /// Jacobians evaluated (analytic or by finite differences) during this call.
    pub jacobians: u32,
    /// Matrix factorisations (LU decompositions) during this call.
    pub factorizations: u32,
}

impl StepReport {
    /// The report of a fixed step of size `h`.
    pub fn fixed(h: f64) -> Self {
        StepReport::adaptive(h, h, 0)
    }

    /// The report of an explicit adaptive step of `h` after `rejected` trials, proposing `next_h`.
    pub fn adaptive(h: f64, next_h: f64, rejected: u32) -> Self {
        StepReport { h, next_h, rejected, solver_iterations: 0, jacobians: 0, factorizations: 0 }
    }
}

/// Where one step starts: what every method reads besides the system, the state and its scratch.
#[derive(Clone, Copy, Debug)]
pub struct Start<'a> {
    /// Time at the start, s.
    pub t: f64,
    /// `f(t, y)` at the start: the first stage of every method (the caller computes it once and
    /// reuses it, e.g. across the world's contact search, or takes it from the last FSAL stage).
    pub f0: &'a [f64],
    /// The step offered, s; adaptive methods may take less ([`StepReport::h`]).
    pub h: f64,
    /// Every step setting, owned by the driver.
    pub control: &'a StepControl,
}

/// What [`Integrator::step`] returns.
pub type StepResult = Result<StepReport, StepError>;

/// Why an integrator could not take a step.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepError {
    /// The method needs `y = [x, v]` structure and the system does not offer it.
    #[error("the {0} method needs a second-order system (y = [x, v], x' = v)")]
    NeedsSecondOrder(&'static str),
    /// The method needs force Jacobians and the system does not offer them.
    #[error("the {0} method needs the force Jacobians of a second-order system")]
    NeedsJacobian(&'static str),
    /// The method needs the distance-constraint view and the system does not offer it.
    #[error("the {0} method needs a system of springs between points (distance constraints)")]
    NeedsConstraints(&'static str),
    /// The error estimate stayed above the tolerance at the smallest step allowed
    /// ([`StepControl::min_step`], with [`MinStepPolicy::Fail`]).
    #[error("step-size underflow at t = {t:.6} s: the error estimate is {error:.3e} times the tolerance at the smallest step h = {h:e} s")]
    StepSizeUnderflow {
        /// Where the step started, s.
        t: f64,
        /// The smallest step tried, s.
        h: f64,
        /// Its scaled error norm (> 1).
        error: f64,
    },
    /// An inner linear solve did not reach its tolerance ([`StepControl::linear_tolerance`])
    /// within [`StepControl::linear_max_iterations`].
    #[error("the inner linear solve failed at t = {t:.6} s: relative residual {residual:.3e} after {iterations} iterations (tolerance {tolerance:e})")]
    SolverFailed {
        /// Where the step started, s.
        t: f64,
        /// Iterations spent.
        iterations: u32,
        /// The relative residual reached.
        residual: f64,
        /// The relative residual asked for.
        tolerance: f64,
    },
    /// The simplified Newton iteration of an implicit Runge–Kutta method did not converge even at
    /// the smallest step allowed ([`StepControl::min_step`]).
    #[error(
        "Newton's iteration failed at t = {t:.6} s: it did not converge at the smallest step h = {h:e} s"
    )]
    NewtonFailed {
        /// Where the step started, s.
        t: f64,
        /// The last step tried, s.
        h: f64,
    },
    /// The method solves dense linear systems and the system is larger than it allows.
    #[error("the {method} method solves dense linear systems of the state's size, at most {limit} (a world of {particles} particles); this system has {dim}: use implicit-euler or implicit-midpoint for larger worlds")]
    TooLarge {
        /// The method.
        method: &'static str,
        /// The system's dimension.
        dim: usize,
        /// The largest dimension it takes.
        limit: usize,
        /// The largest particle world it takes (`limit / 6`).
        particles: usize,
    },
    /// One world step needed more than [`crate::world::MAX_SUBSTEPS`] substeps of an adaptive
    /// method: the step is far larger than its error control allows (lower the max step).
    #[error("the step h = {h:e} s at t = {t:.6} s needs more than {substeps} substeps of the adaptive method (the last {last:e} s): lower the max step")]
    TooManySubsteps {
        /// Where it gave up (the start of the last substep), s.
        t: f64,
        /// The step asked for, s.
        h: f64,
        /// Substeps taken before giving up.
        substeps: u32,
        /// The last substep, s.
        last: f64,
    },
}

/// One integration method. Implementations keep only the memory the method itself has (none
/// for the one-step methods here); stage buffers come from the [`Workspace`], every setting from
/// the [`StepControl`] in each step's [`Start`] (so it is stored once, by the driver).
pub trait Integrator: Send {
    /// The method's name (the built-in ones: their [`crate::Method`] name).
    fn name(&self) -> &'static str;
    /// What it needs and offers.
    fn capabilities(&self) -> Capabilities;
    /// Advances `y` from `at.t` by (at most) `at.h`, where `at.f0 = f(t, y)`. Adaptive methods
    /// choose a step of at most `h` (the driver offers at most [`StepControl::max_step`]).
    fn step(&mut self, sys: &mut dyn Ode, y: &mut [f64], at: Start<'_>, ws: &mut Workspace) -> StepResult;
    /// Forgets any history (multistep methods, step-size controllers): called after a contact,
    /// an edit of the model or a change of the step settings.
    fn restart(&mut self) {}
    /// After a step: `f(t + h, y₁)` when the method computed it as its last stage (FSAL, "first
    /// same as last"), so a driver can pass it as the next step's `f0` without evaluating again.
    fn fsal(&self) -> Option<&[f64]> {
        None
    }
    /// Writes the continuous solution at `t` inside the last accepted step into `out`; false
    /// when the method has none (or no step was taken yet).
    fn dense_output(&self, _t: f64, _out: &mut [f64]) -> bool {
        false
    }
    /// Hairer's stiffness test on the last accepted step: `h·ρ` over the method's real-axis
    /// stability limit, where `ρ` estimates the stiffest eigenvalue from two stages at the same
    /// time (> 1: stability, not accuracy, is choosing the step). `None` (the default) for
    /// methods that do not test. A driver counts the verdicts ([`control::StiffnessMonitor`]).
    fn stiffness(&self) -> Option<f64> {
        None
    }
    /// Asks a method with [`Capabilities::dense_output`] to keep what its dense output needs
    /// (extra work per step, so off until a driver asks).
    fn set_dense_output(&mut self, _on: bool) {}
    /// After a step of a constraint solver: each spring's elastic tension in its last substep,
    /// N (positive when pulling its ends together), from the constraint's multiplier (−λ/hₛ² for
    /// XPBD, less its damping term) rather than from its stretch — what the solver itself
    /// applied. `None` for methods that evaluate spring forces.
    fn constraint_forces(&self) -> Option<&[f64]> {
        None
    }
}

/// Stage storage shared by all methods: a pool of `f64` buffers, grown on first use and reused.
#[derive(Clone, Debug, Default)]
pub struct Workspace {
    buffers: Vec<Vec<f64>>,
}

impl Workspace {
    /// An empty workspace.
    pub fn new() -> Self {
        Workspace::default()
    }

    /// Bytes its buffers hold (capacity).
    pub fn heap_bytes(&self) -> usize {
        self.buffers.iter().map(|b| b.capacity() * std::mem::size_of::<f64>()).sum()
    }

    /// `K` distinct buffers of length `dim` (contents unspecified). Allocates only when the pool
    /// is smaller than `K` or `dim` grew since the last call.
    pub fn buffers<const K: usize>(&mut self, dim: usize) -> [&mut [f64]; K] {
        if self.buffers.len() < K {
            self.buffers.resize_with(K, Vec::new);
        }
        for b in &mut self.buffers[..K] {
            if b.len() != dim {
                b.resize(dim, 0.0);
            }
        }
        let mut it = self.buffers.iter_mut();
        std::array::from_fn(|_| it.next().expect("pool holds K buffers").as_mut_slice())
    }
}
