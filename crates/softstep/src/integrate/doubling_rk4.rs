//! `doubling-rk4`: classical RK4 with step doubling ([`super::doubling`]).
//!
//! - Order 5 (RK4's 4, plus one from Richardson extrapolation).
//! - Stability: adaptive; the controller keeps h inside RK4's region (h·|λ| ≲ 2.785 real axis).
//! - Force evaluations per trial: 11 (full step 4 and two half steps 4 + 4, sharing `f0` twice).

use super::doubling::doubling_method;
use super::rk4::Rk4;
use super::Method;

doubling_method!(
    /// Step-doubled RK4.
    DoublingRk4,
    Rk4,
    Method::DoublingRk4,
    4
);
