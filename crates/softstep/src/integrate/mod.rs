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

pub mod euler;
pub mod heun;
pub mod midpoint;
pub mod rk4;
pub mod symplectic_euler;
pub mod verlet;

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
