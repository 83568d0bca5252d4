//! Integrators: one file per method, one small trait inside, one enum ([`Method`]) at the boundary.
//!
//! Every method advances a first-order system `y' = f(t, y)` ([`Ode`]), whose right-hand side
//! writes into a caller's buffer. Methods that exploit second-order structure (`y = [x, v]`,
//! `x' = v`, `v' = a(t, x, v)`) ask for it through [`Ode::second_order`]. Stage storage comes from
//! a [`Workspace`] the caller owns, so a step allocates nothing and switching methods is free.
//!
//! The caller passes `f0 = f(t, y)`: the first stage of every method here. The world computes it
//! once per step (with the energy terms of the same state) and reuses it when a contact makes it
//! re-integrate the same step from the same start.
//!
//! | method | order | force evaluations / step | real-axis stability limit h·λ | notes |
//! |---|---|---|---|---|
//! | [`euler`] | 1 | 1 | 2 | the article's explicit Euler |
//! | [`symplectic_euler`] | 1 | 1 | h·ω < 2 (undamped) | bounded energy error |
//! | [`verlet`] | 2 | 2 | h·ω < 2 (undamped) | velocity Verlet |
//! | [`midpoint`] | 2 | 2 | 2 | the article's midpoint |
//! | [`heun`] | 2 | 2 | 2 | trapezoidal predictor–corrector |
//! | [`rk4`] | 4 | 4 | 2.785 (imaginary axis 2.828) | the article's RK4 |
//! | [`doubling_euler`] | 2 | 2 | adaptive | step doubling, Richardson-extrapolated |
//! | [`doubling_midpoint`] | 3 | 5 | adaptive | step doubling, Richardson-extrapolated |
//! | [`doubling_rk4`] | 5 | 11 | adaptive | step doubling, Richardson-extrapolated |
//! | [`bogacki_shampine`] | 3 | 3 (FSAL) | adaptive | embedded 3(2), PI controller |
//! | [`dormand_prince`] | 5 | 6 (FSAL) | adaptive | embedded 5(4), PI controller, dense output |
//! | [`implicit_euler`] | 1 | 1 + CG | A-stable (L-stable) | Baraff–Witkin linearised backward Euler |
//! | [`implicit_midpoint`] | 2 | 1 + Newton/CG | A-stable, \|R(iω)\| = 1 | symplectic, no artificial damping |
//! | [`adams_bashforth_moulton`] | 4 | 2 | ≈ 1.29 (PECE, measured) | multistep, RK4 start |
//! | [`bulirsch_stoer`] | 2k (k columns; 12 at fixed step) | varies (37 at fixed step) | adaptive | Gragg midpoint + extrapolation |
//!
//! Adaptive methods take the caller's `h` as the largest step they may take and report the step
//! they did take ([`StepReport::h`]); they keep their own proposal for the next step between calls
//! and forget it on [`Integrator::restart`]. Their accuracy is set by [`Tolerances`].

pub mod adams_bashforth_moulton;
pub mod bogacki_shampine;
pub mod bulirsch_stoer;
pub mod control;
pub mod dormand_prince;
pub mod doubling;
pub mod doubling_euler;
pub mod doubling_midpoint;
pub mod doubling_rk4;
pub mod embedded;
pub mod euler;
pub mod heun;
pub mod implicit;
pub mod implicit_euler;
pub mod implicit_midpoint;
pub mod midpoint;
pub mod rk4;
pub mod symplectic_euler;
pub mod verlet;

pub use control::Tolerances;

use std::fmt;
use std::str::FromStr;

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
}

/// A second-order system `x'' = a(t, x, v)`.
pub trait SecondOrder {
    /// Writes `a(t, x, v)` into `a`.
    fn accel(&mut self, t: f64, x: &[f64], v: &[f64], a: &mut [f64]);
    /// The force Jacobians, for the implicit methods. `None` (the default): not available.
    fn jacobian(&mut self) -> Option<&mut dyn ForceJacobian> {
        None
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
}

impl StepReport {
    /// The report of a fixed step of size `h`.
    pub fn fixed(h: f64) -> Self {
        StepReport { h, next_h: h, rejected: 0, solver_iterations: 0 }
    }
}

/// Why a method could not step.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IntegrateError {
    /// The method needs `y = [x, v]` structure and the system does not offer it.
    #[error("the {0} method needs a second-order system (y = [x, v], x' = v)")]
    NeedsSecondOrder(Method),
    /// The method needs force Jacobians and the system does not offer them.
    #[error("the {0} method needs the force Jacobians of a second-order system")]
    NeedsJacobian(Method),
}

/// One integration method. Implementations keep only the memory the method itself has (none
/// for the one-step methods here); stage buffers come from the [`Workspace`].
pub trait Integrator: Send {
    /// Which method this is.
    fn method(&self) -> Method;
    /// Advances `y` from `t` by (at most) `h`, where `f0 = f(t, y)`.
    fn step(
        &mut self,
        sys: &mut dyn Ode,
        t: f64,
        y: &mut [f64],
        f0: &[f64],
        h: f64,
        ws: &mut Workspace,
    ) -> Result<StepReport, IntegrateError>;
    /// Forgets any history (multistep methods, step-size controllers): called after a contact,
    /// an edit of the model or a change of step.
    fn restart(&mut self) {}
    /// Sets the accuracy of adaptive methods and the inner solvers of implicit ones (the
    /// fixed-step explicit methods ignore it).
    fn set_tolerances(&mut self, _tol: Tolerances) {}
    /// The tolerances in use.
    fn tolerances(&self) -> Tolerances {
        Tolerances::default()
    }
    /// After a step: `f(t + h, y₁)` when the method computed it as its last stage (FSAL, "first
    /// same as last"), so a driver can pass it as the next step's `f0` without evaluating again.
    fn fsal(&self) -> Option<&[f64]> {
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

/// `out[i] = y[i] + c · k[i]`.
#[inline]
pub(crate) fn axpy_into(out: &mut [f64], y: &[f64], c: f64, k: &[f64]) {
    for ((o, &yi), &ki) in out.iter_mut().zip(y).zip(k) {
        *o = yi + c * ki;
    }
}

macro_rules! methods {
    ($( $variant:ident = $name:literal, order $order:literal, evals $evals:literal, $module:ident :: $ty:ident; )*) => {
        /// The integration methods, by the names used everywhere: CLI, scene files, wasm, UI.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
        pub enum Method {
            $( #[doc = concat!("`", $name, "`: order ", $order, ", ", $evals, " force evaluation(s) per step.")]
               #[serde(rename = $name)] $variant, )*
        }

        impl Method {
            /// Every method, in the order of the table above.
            pub const ALL: &'static [Method] = &[ $( Method::$variant, )* ];

            /// The name used in files and on the command line.
            pub fn name(self) -> &'static str {
                match self { $( Method::$variant => $name, )* }
            }

            /// Order of accuracy.
            pub fn order(self) -> u32 {
                match self { $( Method::$variant => $order, )* }
            }

            /// Force (right-hand-side) evaluations per step, counting the shared first stage `f0`.
            pub fn evaluations_per_step(self) -> u32 {
                match self { $( Method::$variant => $evals, )* }
            }

            /// A fresh integrator for this method.
            pub fn integrator(self) -> Box<dyn Integrator> {
                match self { $( Method::$variant => Box::new($module::$ty::default()), )* }
            }
        }
    };
}

methods! {
    Euler = "euler", order 1, evals 1, euler::Euler;
    SymplecticEuler = "symplectic-euler", order 1, evals 1, symplectic_euler::SymplecticEuler;
    Verlet = "verlet", order 2, evals 2, verlet::Verlet;
    Midpoint = "midpoint", order 2, evals 2, midpoint::Midpoint;
    Heun = "heun", order 2, evals 2, heun::Heun;
    Rk4 = "rk4", order 4, evals 4, rk4::Rk4;
    DoublingEuler = "doubling-euler", order 2, evals 2, doubling_euler::DoublingEuler;
    DoublingMidpoint = "doubling-midpoint", order 3, evals 5, doubling_midpoint::DoublingMidpoint;
    DoublingRk4 = "doubling-rk4", order 5, evals 11, doubling_rk4::DoublingRk4;
    BogackiShampine = "bogacki-shampine", order 3, evals 3, bogacki_shampine::BogackiShampine;
    DormandPrince = "dormand-prince", order 5, evals 6, dormand_prince::DormandPrince;
    ImplicitEuler = "implicit-euler", order 1, evals 1, implicit_euler::ImplicitEuler;
    ImplicitMidpoint = "implicit-midpoint", order 2, evals 1, implicit_midpoint::ImplicitMidpoint;
    AdamsBashforthMoulton = "adams-bashforth-moulton", order 4, evals 2, adams_bashforth_moulton::AdamsBashforthMoulton;
    BulirschStoer = "bulirsch-stoer", order 12, evals 37, bulirsch_stoer::BulirschStoer;
}

impl Method {
    /// True for the methods that choose their own step size (their [`Method::order`] and
    /// [`Method::evaluations_per_step`] are those of one fixed step, [`Tolerances::fixed`]) ([`StepReport::h`] may be less than
    /// the step asked for).
    pub fn is_adaptive(self) -> bool {
        matches!(
            self,
            Method::DoublingEuler
                | Method::DoublingMidpoint
                | Method::DoublingRk4
                | Method::BogackiShampine
                | Method::DormandPrince
                | Method::BulirschStoer
        )
    }

    /// True for the implicit methods (they need [`SecondOrder::jacobian`]).
    pub fn is_implicit(self) -> bool {
        matches!(self, Method::ImplicitEuler | Method::ImplicitMidpoint)
    }

    /// True for methods that keep a history of past steps (multistep methods).
    pub fn is_multistep(self) -> bool {
        matches!(self, Method::AdamsBashforthMoulton)
    }

    /// True for the methods that need the second-order view `y = [x, v]`.
    pub fn needs_second_order(self) -> bool {
        matches!(self, Method::SymplecticEuler | Method::Verlet) || self.is_implicit()
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An integrator name that is not one of [`Method::ALL`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown integrator `{0}` (known: {known})", known = Method::ALL.iter().map(|m| m.name()).collect::<Vec<_>>().join(", "))]
pub struct UnknownMethod(pub String);

impl FromStr for Method {
    type Err = UnknownMethod;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Method::ALL.iter().copied().find(|m| m.name() == s).ok_or_else(|| UnknownMethod(s.to_string()))
    }
}
