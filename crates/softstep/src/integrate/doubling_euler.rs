//! `doubling-euler`: explicit Euler with step doubling ([`super::doubling`]), the column's
//! adaptive step size in its simplest form.
//!
//! - Order 2 (Euler's order 1, plus one from Richardson extrapolation of the two half steps).
//! - Stability: adaptive; the controller keeps h inside Euler's region (h·|λ| ≲ 2 on the real axis).
//! - Force evaluations per trial: 2 (the caller's `f0` serves the full step and the first half
//!   step; one more at the midpoint).

use super::doubling::doubling_method;
use super::euler::Euler;
use super::Method;

doubling_method!(
    /// Step-doubled explicit Euler.
    DoublingEuler,
    Euler,
    Method::DoublingEuler,
    1
);
