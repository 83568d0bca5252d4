//! The wasm SIMD spring loop: four springs at a time as two pairs of `f64x2` lanes.

use core::arch::wasm32::*;

use glam::DVec3;

use super::{ForceTotals, SpringInput, SpringPass, COINCIDENT_LEN2};
use crate::model::{Material, PackedSpring as Spring};

/// Adds every spring's force to `f`: the wasm counterpart of the AVX loop (`avx.rs`), with the
/// same operations in the same order as [`super::spring_forces_scalar`], so the same bits.
///
/// wasm SIMD has two f64 lanes, so a quad of springs is two pairs, written out straight (no inner
/// loop: V8 puts an interrupt check and spills on every loop back edge). For each pair:
/// - the separations are taken as (x, y) pairs and a z, and shuffled into lanes `dx, dy, dz`;
/// - the constants come from the two springs' rows of the material table, an (L, ks) pair and a
///   kd each;
/// - one `f64x2.sqrt` and one `f64x2.div` serve two springs (IEEE 754 rounds them exactly, as
///   the scalar instructions; wasm has no fused multiply–add, so nothing else rounds apart); the
///   division is `1/|d|²`, beside the square root rather than after it, as in the scalar loop;
/// - the forces are shuffled back into (x, y) pairs and scattered in spring order, the force on
///   the first particle summed in registers over its run ([`super::Scatter`]'s rule); a quad's
///   two force laws come before its four scatters, which gives the processor independent work
///   while the square roots and divisions are under way (tuned for Chromium's V8, the target).
///
/// The measurements go to four lanes (spring `s` of the pass in lane `s mod 4`): the quad's
/// first pair in lanes 0–1, its second in lanes 2–3, as the scalar loop does.
///
/// # Safety
/// `f` must be as [`super::serial_spring_forces`] needs it.
#[inline(always)]
pub(super) unsafe fn spring_forces<const MEASURE: bool>(
    input: SpringInput<'_>,
    f: *mut DVec3,
    totals: &mut ForceTotals,
) {
    let SpringInput { springs, materials, x, v, .. } = input;
    let Some(mut pass) = SpringPass::<MEASURE>::new(input, f) else { return };
    let ptrs = Ptrs {
        x: x.as_ptr() as *const f64,
        v: v.as_ptr() as *const f64,
        f: pass.scatter.f as *mut f64,
        m: materials.as_ptr(),
    };
    let mut quads = springs.chunks_exact(4);
    let mut run = Run { a: pass.scatter.run_a, xy: f64x2_splat(0.0), z: 0.0 };
    let mut lanes = [PairLanes::new(), PairLanes::new()];
    for (i, q) in quads.by_ref().enumerate() {
        // SAFETY: `Model` guarantees every spring's ends are in range (`check_spring`), and `x`,
        // `v` and `f` have `model.len()` entries (asserted by `accelerations`).
        unsafe {
            // Both pairs' force laws first, then the four scatters in spring order: more
            // independent work between the long-latency square roots and divisions.
            let f01 = pair::<MEASURE>(&ptrs, &q[0], &q[1], 4 * i, &mut lanes[0]);
            let f23 = pair::<MEASURE>(&ptrs, &q[2], &q[3], 4 * i + 2, &mut lanes[1]);
            scatter_pair(&ptrs, &q[0], &q[1], f01, &mut run);
            scatter_pair(&ptrs, &q[2], &q[3], f23, &mut run);
        }
    }
    // Hand the registers back to the scalar pass for the last springs.
    pass.scatter.run_a = run.a;
    pass.scatter.run_force =
        DVec3::new(f64x2_extract_lane::<0>(run.xy), f64x2_extract_lane::<1>(run.xy), run.z);
    if MEASURE {
        let m = &mut pass.measure;
        for (h, l) in lanes.iter().enumerate() {
            m.energy[2 * h..2 * h + 2].copy_from_slice(&l.energy.lanes());
            m.damping_power[2 * h..2 * h + 2].copy_from_slice(&l.damping.lanes());
            m.max_stretch[2 * h..2 * h + 2].copy_from_slice(&l.max_stretch.lanes());
            let [s0, s1] = l.max_spring.lanes();
            m.max_spring[2 * h] = s0 as usize;
            m.max_spring[2 * h + 1] = s1 as usize;
        }
    }
    let done = springs.len() - quads.remainder().len();
    pass.finish_from(done, input, totals);
}

/// Positions, velocities and forces as flat f64 arrays: particle `i` at `[3i..3i + 3]`.
struct Ptrs {
    x: *const f64,
    v: *const f64,
    f: *mut f64,
    /// The material table (every spring's row in range).
    m: *const Material,
}

/// The run sum of the scatter in registers: the first particle and the force on it not yet stored.
struct Run {
    a: usize,
    xy: v128,
    z: f64,
}

/// Two of the four measurement lanes.
struct PairLanes {
    energy: V,
    damping: V,
    max_stretch: V,
    /// Pass indices of the lanes' worst springs (as f64, exact below 2⁵³): touched only for a
    /// new maximum, so nothing else about the pair's position stays live in the loop.
    max_spring: V,
}

#[derive(Clone, Copy)]
struct V(v128);

impl V {
    fn lanes(self) -> [f64; 2] {
        [f64x2_extract_lane::<0>(self.0), f64x2_extract_lane::<1>(self.0)]
    }
}

impl PairLanes {
    fn new() -> Self {
        let zero = V(f64x2_splat(0.0));
        PairLanes { energy: zero, damping: zero, max_stretch: zero, max_spring: zero }
    }
}

/// Springs `s0` and `s1` (pass indices `s` and `s + 1`): the force law in two lanes and the
/// measurement; returns the forces on `s0.b` and `s1.b` in lanes `fx, fy, fz`.
///
/// # Safety
/// The springs' ends must be in range for the arrays behind `p`.
#[inline(always)]
unsafe fn pair<const MEASURE: bool>(
    p: &Ptrs,
    s0: &Spring,
    s1: &Spring,
    s: usize,
    lanes: &mut PairLanes,
) -> [v128; 3] {
    let zero = f64x2_splat(0.0);
    let load = |q: *const f64| v128_load(q as *const v128);
    let (a0, b0) = (3 * s0.a as usize, 3 * s0.b as usize);
    let (a1, b1) = (3 * s1.a as usize, 3 * s1.b as usize);
    // Written in the order the values are needed (V8 keeps the order and spills what lives long).
    let shared = s0.a == s1.a; // usual: a particle's springs come together
    let (dx, dy, dz) = separation(p.x, shared, a0, b0, a1, b1);
    // The force law (the scalar loop's `SpringPass::add`, lane by lane).
    let len2 = f64x2_add(f64x2_add(f64x2_mul(dx, dx), f64x2_mul(dy, dy)), f64x2_mul(dz, dz));
    let len = f64x2_sqrt(len2);
    let coincident = f64x2_lt(len2, f64x2_splat(COINCIDENT_LEN2));
    let inv2 = v128_andnot(f64x2_div(f64x2_splat(1.0), len2), coincident);
    let inv = f64x2_mul(len, inv2);
    let (dvx, dvy, dvz) = separation(p.v, shared, a0, b0, a1, b1);
    let dot = f64x2_add(f64x2_add(f64x2_mul(dvx, dx), f64x2_mul(dvy, dy)), f64x2_mul(dvz, dz));
    // The constants: each spring's row of the material table (`repr(C)`: L, ks, kd), read as an
    // (L, ks) pair and a kd.
    let row = |sp: &Spring| p.m.add(sp.material as usize) as *const f64;
    let (c0, c1) = (row(s0), row(s1));
    let (p0, p1) = (load(c0), load(c1));
    let rest = i64x2_shuffle::<0, 2>(p0, p1);
    let stretch = f64x2_sub(len, rest);
    let (ks, kd) = (i64x2_shuffle::<1, 3>(p0, p1), f64x2(*c0.add(2), *c1.add(2)));
    let m = f64x2_add(f64x2_mul(f64x2_mul(ks, stretch), inv), f64x2_mul(f64x2_mul(kd, dot), inv2));
    let (fx, fy, fz) = (f64x2_mul(dx, m), f64x2_mul(dy, m), f64x2_mul(dz, m));
    if MEASURE {
        let e = f64x2_mul(f64x2_mul(ks, stretch), stretch);
        lanes.energy = V(f64x2_add(lanes.energy.0, e));
        let rate = f64x2_mul(dot, inv);
        lanes.damping = V(f64x2_add(lanes.damping.0, f64x2_mul(f64x2_mul(kd, rate), rate)));
        let longer = v128_and(f64x2_gt(rest, zero), f64x2_gt(len, f64x2_mul(lanes.max_stretch.0, rest)));
        // Divide only for a new maximum (rare once the pass is under way: the divider is busy).
        if v128_any_true(longer) {
            lanes.max_stretch = V(v128_bitselect(f64x2_div(len, rest), lanes.max_stretch.0, longer));
            let index = f64x2(s as f64, (s + 1) as f64);
            lanes.max_spring = V(v128_bitselect(index, lanes.max_spring.0, longer));
        }
    }
    [fx, fy, fz]
}

/// The forces of a pair (lanes `fx, fy, fz` on `s0.b` and `s1.b`) back to springs, scattered in
/// spring order.
///
/// # Safety
/// The springs' ends must be in range for `p.f`.
#[inline(always)]
unsafe fn scatter_pair(p: &Ptrs, s0: &Spring, s1: &Spring, [fx, fy, fz]: [v128; 3], run: &mut Run) {
    scatter(p, s0, i64x2_shuffle::<0, 2>(fx, fy), f64x2_extract_lane::<0>(fz), run);
    scatter(p, s1, i64x2_shuffle::<1, 3>(fx, fy), f64x2_extract_lane::<1>(fz), run);
}

/// `q_a − q_b` of two springs in lanes (x, y, z), for `q` positions or velocities (flat, particle
/// `i` at `[3i..3i + 3]`; `a0`… are those offsets). When both springs start at the same particle
/// its coordinates are loaded once, as splats: the same subtractions, so the same bits.
///
/// # Safety
/// The offsets must be in range for `q`.
#[inline(always)]
unsafe fn separation(
    q: *const f64,
    shared: bool,
    a0: usize,
    b0: usize,
    a1: usize,
    b1: usize,
) -> (v128, v128, v128) {
    // Pointers to the particles first: the z loads then take their +16 as the load's `offset=`
    // immediate (Chromium's V8 spends a register and an instruction on each address otherwise).
    let (pa0, pb0, pa1, pb1) = (q.add(a0), q.add(b0), q.add(a1), q.add(b1));
    let load = |p: *const f64| v128_load(p as *const v128);
    if shared {
        let (b0xy, b1xy) = (load(pb0), load(pb1));
        let dx = f64x2_sub(v128_load64_splat(pa0 as *const u64), i64x2_shuffle::<0, 2>(b0xy, b1xy));
        let dy = f64x2_sub(v128_load64_splat(pa0.add(1) as *const u64), i64x2_shuffle::<1, 3>(b0xy, b1xy));
        let dz = f64x2_sub(f64x2_splat(*pa0.add(2)), f64x2(*pb0.add(2), *pb1.add(2)));
        (dx, dy, dz)
    } else {
        let d0 = f64x2_sub(load(pa0), load(pb0));
        let d1 = f64x2_sub(load(pa1), load(pb1));
        let dz = f64x2(*pa0.add(2) - *pb0.add(2), *pa1.add(2) - *pb1.add(2));
        (i64x2_shuffle::<0, 2>(d0, d1), i64x2_shuffle::<1, 3>(d0, d1), dz)
    }
}

/// [`super::Scatter::add`] with the run sum in registers: `force` to `sp.b`, `−force` to `sp.a`.
///
/// # Safety
/// The spring's ends must be in range for `p.f`.
#[inline(always)]
unsafe fn scatter(p: &Ptrs, sp: &Spring, fxy: v128, fz: f64, run: &mut Run) {
    let a = sp.a as usize;
    if a != run.a {
        let q = p.f.wrapping_add(3 * run.a);
        v128_store(q as *mut v128, f64x2_add(v128_load(q as *const v128), run.xy));
        *q.add(2) += run.z;
        run.xy = f64x2_splat(0.0);
        run.z = 0.0;
        run.a = a;
    }
    run.xy = f64x2_sub(run.xy, fxy);
    run.z -= fz;
    // `b != a`, so this store never aliases the pending run sum.
    let q = p.f.wrapping_add(3 * sp.b as usize);
    v128_store(q as *mut v128, f64x2_add(v128_load(q as *const v128), fxy));
    *q.add(2) += fz;
}
