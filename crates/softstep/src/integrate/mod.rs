//! The built-in integrators: one file per method behind the ODE layer's [`Integrator`] trait
//! ([`crate::ode`]), and one enum ([`Method`]) naming them at every boundary (CLI, scene files,
//! wasm, page).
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
//! The facts of every method (order, evaluations per step, stability, file, summary) live in
//! one table, the `methods!` invocation below: [`Method`]'s accessors, [`markdown_table`]
//! (docs/integrators.md), [`help_table`] (the CLI's `--help`) and the page's method info read it.
//! Each method's file documents its formula and references.
//!
//! Adaptive methods take the caller's `h` as the largest step they may take and report the step
//! they did take ([`StepReport::h`]); they keep their own proposal for the next step between calls
//! and forget it on [`Integrator::restart`]. Their accuracy is set by [`StepControl`], passed to
//! every step by the driver that owns it ([`crate::ode::Solver`], or the world).

/// The `name` and `capabilities` of a built-in method's [`Integrator`] impl: its row of the
/// methods table.
macro_rules! built_in {
    ($method:expr) => {
        fn name(&self) -> &'static str {
            $method.name()
        }
        fn capabilities(&self) -> $crate::integrate::Capabilities {
            $method.capabilities()
        }
    };
}
pub(crate) use built_in;

pub mod adams_bashforth_moulton;
pub mod bogacki_shampine;
pub mod bulirsch_stoer;
pub mod dop853;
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
pub mod pbd;
pub(crate) mod position_based;
pub mod projective_dynamics;
pub mod radau5;
pub mod rk4;
pub mod soft_step;
pub mod symplectic_euler;
pub mod verlet;
pub mod xpbd;

pub use crate::ode::{
    Capabilities, ConstraintSolver, DistanceConstraints, ForceJacobian, Integrator, JacobianMode, Ode,
    SecondOrder, Start, StepControl, StepError, StepReport, StepResult, Workspace,
};

use std::fmt;
use std::str::FromStr;

/// `out[i] = y[i] + c · k[i]`.
#[inline]
pub(crate) fn axpy_into(out: &mut [f64], y: &[f64], c: f64, k: &[f64]) {
    for ((o, &yi), &ki) in out.iter_mut().zip(y).zip(k) {
        *o = yi + c * ki;
    }
}

/// A vector that the workers of [`SecondOrder::for_chunks`] (or
/// [`crate::ode::DistanceConstraints::for_spring_chunks`]) write, each only its own chunk.
#[derive(Clone, Copy)]
pub(crate) struct Chunked<'a, T = f64> {
    ptr: *mut T,
    len: usize,
    _vector: std::marker::PhantomData<&'a mut [T]>,
}

// SAFETY: workers write disjoint chunks (`Chunked::chunk`'s contract).
unsafe impl<T: Send> Send for Chunked<'_, T> {}
unsafe impl<T: Send + Sync> Sync for Chunked<'_, T> {}

impl<'a, T> Chunked<'a, T> {
    pub(crate) fn new(v: &'a mut [T]) -> Self {
        Chunked { ptr: v.as_mut_ptr(), len: v.len(), _vector: std::marker::PhantomData }
    }

    /// The vector's length.
    pub(crate) fn len(&self) -> usize {
        self.len
    }

    /// Elements `r` of the vector.
    ///
    /// # Safety
    /// No other thread touches `r` while the slice lives (`for_chunks` gives each range once).
    #[allow(clippy::mut_from_ref)]
    pub(crate) unsafe fn chunk(&self, r: std::ops::Range<usize>) -> &mut [T] {
        assert!(r.start <= r.end && r.end <= self.len, "chunk out of range");
        std::slice::from_raw_parts_mut(self.ptr.add(r.start), r.len())
    }

    /// Elements `r` of the vector, to read.
    ///
    /// # Safety
    /// Nobody writes `r` while the slice lives.
    pub(crate) unsafe fn shared(&self, r: std::ops::Range<usize>) -> &[T] {
        assert!(r.start <= r.end && r.end <= self.len, "chunk out of range");
        std::slice::from_raw_parts(self.ptr.add(r.start), r.len())
    }
}

macro_rules! methods {
    ($( $variant:ident = $name:literal, order $order:literal, evals $evals:literal,
        stability $stability:literal, $module:ident :: $ty:ident, $summary:literal; )*) => {
        /// The integration methods, by the names used everywhere: CLI, scene files, wasm, UI.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
        pub enum Method {
            $( #[doc = concat!("`", $name, "`: ", $summary, " Order ", $order, ", ", $evals,
                               " force evaluation(s) per step; stability: ", $stability, ".")]
               #[serde(rename = $name)] $variant, )*
        }

        impl Method {
            /// Every method, in the order of the table.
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

            /// Where the method is stable, in words (h·λ on the negative real axis, h·ω on the
            /// undamped oscillator; "adaptive" for methods that choose their step).
            pub fn stability(self) -> &'static str {
                match self { $( Method::$variant => $stability, )* }
            }

            /// What the method is, in one sentence.
            pub fn summary(self) -> &'static str {
                match self { $( Method::$variant => $summary, )* }
            }

            /// The file under `crates/softstep/src/integrate/` that holds the method.
            pub fn file(self) -> &'static str {
                match self { $( Method::$variant => concat!(stringify!($module), ".rs"), )* }
            }

            /// What the method needs and offers (the ODE layer's view of it).
            pub fn capabilities(self) -> Capabilities {
                Capabilities {
                    order: self.order(),
                    adaptive: self.is_adaptive(),
                    second_order: self.needs_second_order(),
                    jacobian: self.needs_force_jacobian(),
                    fsal: matches!(self, Method::BogackiShampine | Method::DormandPrince | Method::Dop853),
                    multistep: self.is_multistep(),
                    dense_output: matches!(self, Method::DormandPrince | Method::Dop853 | Method::Radau5),
                }
            }

            /// A fresh integrator for this method.
            pub fn integrator(self) -> Box<dyn Integrator> {
                match self { $( Method::$variant => Box::new($module::$ty::default()), )* }
            }
        }
    };
}

// The one table of the methods' facts: the CLI's --help, the page's method info and
// docs/integrators.md (kept equal by a test) all come from here.
methods! {
    Euler = "euler", order 1, evals 1, stability "real axis 2, undamped never",
        euler::Euler, "The column's explicit Euler.";
    SymplecticEuler = "symplectic-euler", order 1, evals 1, stability "undamped h·ω < 2",
        symplectic_euler::SymplecticEuler, "Semi-implicit Euler: velocity first, bounded energy error.";
    Verlet = "verlet", order 2, evals 2, stability "undamped h·ω < 2",
        verlet::Verlet, "Velocity Verlet, symplectic.";
    Midpoint = "midpoint", order 2, evals 2, stability "real axis 2, undamped never",
        midpoint::Midpoint, "The column's explicit midpoint (RK2).";
    Heun = "heun", order 2, evals 2, stability "real axis 2, undamped never",
        heun::Heun, "Trapezoidal predictor–corrector (RK2).";
    Rk4 = "rk4", order 4, evals 4, stability "real axis 2.785, undamped 2.828",
        rk4::Rk4, "The column's classical fourth-order Runge–Kutta.";
    DoublingEuler = "doubling-euler", order 2, evals 2, stability "adaptive",
        doubling_euler::DoublingEuler, "Euler with step doubling, Richardson-extrapolated.";
    DoublingMidpoint = "doubling-midpoint", order 3, evals 5, stability "adaptive",
        doubling_midpoint::DoublingMidpoint, "Midpoint with step doubling, Richardson-extrapolated.";
    DoublingRk4 = "doubling-rk4", order 5, evals 11, stability "adaptive",
        doubling_rk4::DoublingRk4, "RK4 with step doubling, Richardson-extrapolated.";
    BogackiShampine = "bogacki-shampine", order 3, evals 3, stability "adaptive (formula: real axis 2.51)",
        bogacki_shampine::BogackiShampine, "Embedded 3(2) pair, FSAL, PI controller.";
    DormandPrince = "dormand-prince", order 5, evals 6, stability "adaptive (formula: real axis 3.31)",
        dormand_prince::DormandPrince, "Embedded 5(4) pair (ode45, RK45), FSAL, PI controller, dense output.";
    Dop853 = "dop853", order 8, evals 12, stability "adaptive (formula: real axis 6.1)",
        dop853::Dop853, "Hairer's DOP853: 8(5,3) pair, FSAL, order-7 dense output, for tight tolerances.";
    ImplicitEuler = "implicit-euler", order 1, evals 1, stability "A- and L-stable",
        implicit_euler::ImplicitEuler, "Baraff–Witkin linearised backward Euler, conjugate gradients.";
    ImplicitMidpoint = "implicit-midpoint", order 2, evals 1, stability "A-stable, |R(iω)| = 1",
        implicit_midpoint::ImplicitMidpoint, "Symplectic implicit midpoint, Newton and conjugate gradients.";
    AdamsBashforthMoulton = "adams-bashforth-moulton", order 4, evals 2, stability "real axis 1.29, undamped 0.49",
        adams_bashforth_moulton::AdamsBashforthMoulton, "Fourth-order multistep PECE with an RK4 start.";
    BulirschStoer = "bulirsch-stoer", order 12, evals 37, stability "adaptive",
        bulirsch_stoer::BulirschStoer, "Gragg midpoint with polynomial extrapolation, adaptive order and step.";
    Radau5 = "radau5", order 5, evals 7, stability "adaptive (formula: A- and L-stable)",
        radau5::Radau5, "Hairer–Wanner RADAU5: 3-stage Radau IIA, simplified Newton; sparse LU of velocity-sized systems on particle worlds, dense LU otherwise; for stiff systems.";
    Xpbd = "xpbd", order 1, evals 1, stability "unconditional for springs (damps like implicit Euler)",
        xpbd::Xpbd, "Macklin–Müller XPBD: springs as compliant constraints, substeps × constraint sweeps (Gauss–Seidel, Jacobi or by colour).";
    Pbd = "pbd", order 0, evals 1, stability "unconditional for springs (stiffness set by k, substeps, iterations)",
        pbd::Pbd, "Müller et al. PBD: springs projected with one stiffness k ∈ [0, 1], substeps × sweeps.";
    SoftStep = "soft-step", order 1, evals 1, stability "unconditional per spring (its implicit-Euler soft constraint)",
        soft_step::SoftStep, "Catto's soft step (Box2D v3): springs as soft velocity constraints from ks, kd, substeps, relax pass.";
    ProjectiveDynamics = "projective-dynamics", order 1, evals 1, stability "unconditional for springs (damps like implicit Euler)",
        projective_dynamics::ProjectiveDynamics, "Liu et al. 2013 fast mass–spring: implicit Euler by local projections and one prefactored sparse Cholesky.";
}

/// The methods' table as Markdown (name, order, evaluations per step, stability, file, summary):
/// the table in docs/integrators.md, kept equal to this by a test.
pub fn markdown_table() -> String {
    let mut out = String::from(
        "| name | order | f evaluations / step | stability (h·λ, h·ω) | file | what |\n|---|---|---|---|---|---|\n",
    );
    for m in Method::ALL {
        out.push_str(&format!(
            "| `{}` | {} | {} | {} | `{}` | {} |\n",
            m.name(),
            m.order(),
            m.evaluations_per_step(),
            m.stability().replace('|', "\\|"),
            m.file(),
            m.summary()
        ));
    }
    out
}

/// The methods' table as plain text, one method a line, for the CLI's `--help`.
pub fn help_table() -> String {
    Method::ALL
        .iter()
        .map(|m| {
            format!(
                "  {:<24} order {:>2}, {:>2} f/step, {}: {}",
                m.name(),
                m.order(),
                m.evaluations_per_step(),
                m.stability(),
                m.summary()
            )
        })
        .collect::<Vec<_>>()
        .join("\n")
}

impl Method {
    /// True for the methods that choose their own step size (their [`Method::order`] and
    /// [`Method::evaluations_per_step`] are those of one fixed step, [`StepControl::error_control`]
    /// off; [`StepReport::h`] may be less than the step asked for).
    pub fn is_adaptive(self) -> bool {
        matches!(
            self,
            Method::DoublingEuler
                | Method::DoublingMidpoint
                | Method::DoublingRk4
                | Method::BogackiShampine
                | Method::DormandPrince
                | Method::Dop853
                | Method::BulirschStoer
                | Method::Radau5
        )
    }

    /// True for the implicit methods (they solve equations in the new state each step).
    pub fn is_implicit(self) -> bool {
        self.needs_force_jacobian() || self == Method::Radau5
    }

    /// True for the methods that need the force Jacobians ([`SecondOrder::jacobian`]); radau5 uses
    /// them when a system has them but runs on any [`Ode`].
    pub fn needs_force_jacobian(self) -> bool {
        matches!(self, Method::ImplicitEuler | Method::ImplicitMidpoint)
    }

    /// True for methods that keep a history of past steps (multistep methods).
    pub fn is_multistep(self) -> bool {
        matches!(self, Method::AdamsBashforthMoulton)
    }

    /// True for the methods that carry memory from one step to the next — an adaptive
    /// controller's next step and error history, the multistep history, the implicit methods'
    /// last Δv (their linear solve's initial guess) — which a scene file does not record: a run
    /// continued from a saved scene restarts it (as after a wall contact or an edit). Costs: an
    /// adaptive method re-estimates its first step (one force evaluation) and its error memory;
    /// adams-bashforth-moulton takes its RK4 starter steps again; an implicit method's first
    /// solve starts from zero (a few more conjugate-gradient iterations). Its bits after the save
    /// point then differ from the uninterrupted run's within the method's tolerance; every other
    /// method continues bit for bit (`tests/resume.rs`).
    pub fn keeps_memory(self) -> bool {
        self.is_adaptive() || self.is_multistep() || self.is_implicit()
    }

    /// True for the methods that need the second-order view `y = [x, v]`.
    pub fn needs_second_order(self) -> bool {
        matches!(self, Method::SymplecticEuler | Method::Verlet)
            || self.needs_force_jacobian()
            || self.is_position_based()
    }

    /// True for the position-based solvers (and the velocity-level soft step, their game-engine
    /// sibling, and projective dynamics' local projections): they work on the springs themselves
    /// ([`crate::ode::DistanceConstraints`]) instead of integrating the forces of a
    /// `y' = f(t, y)`, so no linear test problem speaks for them.
    pub fn is_position_based(self) -> bool {
        matches!(self, Method::Xpbd | Method::Pbd | Method::SoftStep | Method::ProjectiveDynamics)
    }

    /// True for the solvers that split each step into substeps of their own
    /// ([`StepControl::substeps`]) and meet the walls inside them (xpbd, pbd, soft-step):
    /// the world leaves them its time-of-contact search, and "n substeps" means theirs.
    pub fn substeps_inside(self) -> bool {
        matches!(self, Method::Xpbd | Method::Pbd | Method::SoftStep)
    }

    /// True for the solvers that meet the walls inside their own step, as game engines do: the
    /// substepping ones ([`Method::substeps_inside`]) once a substep, and projective dynamics
    /// once a step, after its iterations. The world then neither cuts their step at a predicted
    /// contact nor searches for the time of contact — a cut step would change `h`, and with it
    /// projective dynamics' factorised matrix.
    pub fn walls_inside(self) -> bool {
        self.substeps_inside() || self == Method::ProjectiveDynamics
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
