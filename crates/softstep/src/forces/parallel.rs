//! The spring pass in blocks ([`crate::model::SpringBlocks`]), on the calling thread or split
//! over a thread pool (feature `parallel`), with the same bits for every number of threads.
//!
//! A pass is one fork–join in phases: the forces cleared by chunks of particles, then the blocks
//! colour by colour (a colour's blocks touch disjoint particles, so each sums its springs' forces
//! straight into the forces), then the particles, cut into the same fixed chunks, add the drag
//! (and, without applied forces, become accelerations). Each phase's items are taken one at a
//! time from a shared counter by whichever worker is free, the calling thread included, and a
//! worker goes on to the next phase once every item of this one is done: a helper that the
//! operating system has not yet scheduled costs nothing but the items it does not take, and
//! the pool is entered once per pass instead of once per phase. Which thread computes a block
//! or a chunk never changes what is added to what, or in which order.

use std::sync::atomic::{AtomicUsize, Ordering};

use glam::DVec3;

use super::{serial_spring_forces, ForceTotals, SpringInput};
use crate::model::{Model, SpringBlock, MAX_BLOCKS, MAX_COLOURS};

/// Particles per chunk of the second phase.
const CHUNK_PARTICLES: usize = 4096;

/// The spring pass's scratch — the blocks' measurements — and its workers: the calling thread
/// alone, or a pool of helpers beside it (feature `parallel`).
pub struct ParallelForces {
    #[cfg(feature = "parallel")]
    pool: Option<rayon::ThreadPool>,
    workers: usize,
    /// Each block's measurements.
    sums: [ForceTotals; MAX_BLOCKS],
}

impl ParallelForces {
    /// The calling thread alone: no pool.
    pub fn single() -> Self {
        ParallelForces {
            #[cfg(feature = "parallel")]
            pool: None,
            workers: 1,
            sums: [ForceTotals::default(); MAX_BLOCKS],
        }
    }

    /// The calling thread and `workers − 1` helpers (1 ≤ workers ≤ 64).
    #[cfg(feature = "parallel")]
    pub fn new(workers: usize) -> Result<Self, String> {
        if !(1..=64).contains(&workers) {
            return Err(format!("{workers} workers: between 1 and 64 are supported"));
        }
        let pool = if workers == 1 {
            None
        } else {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(workers - 1)
                    .build()
                    .map_err(|e| format!("cannot start {workers} threads: {e}"))?,
            )
        };
        Ok(ParallelForces { pool, workers, ..ParallelForces::single() })
    }

    /// One worker, or an error: this build has no thread pool.
    #[cfg(not(feature = "parallel"))]
    pub fn new(workers: usize) -> Result<Self, String> {
        if workers == 1 {
            return Ok(ParallelForces::single());
        }
        Err(format!("{workers} workers asked for, but softstep was built without the `parallel` feature"))
    }

    /// Number of workers (the calling thread included).
    pub fn workers(&self) -> usize {
        self.workers
    }

    /// Every spring's force and the drag into `a` (whose old contents are ignored), and with
    /// `MEASURE` the springs' measurements into `totals`. With `accelerations` (when no applied
    /// force comes between) the forces are turned into accelerations in the same pass over the
    /// particles, `a = F/m + g` (0 for a pinned particle), [`super::to_accelerations`]'s
    /// arithmetic.
    pub(super) fn spring_and_drag_forces<const MEASURE: bool>(
        &mut self,
        model: &Model,
        x: &[DVec3],
        v: &[DVec3],
        a: &mut [DVec3],
        accelerations: bool,
        totals: &mut ForceTotals,
    ) {
        let sb = model.spring_blocks();
        let blocks = &sb.blocks;
        let springs = model.springs();
        let drag = model.env().drag;
        let finish = accelerations.then(|| (model.inv_mass(), model.env().gravity));
        let n = a.len();
        let shared = Shared { a: a.as_mut_ptr(), sums: self.sums.as_mut_ptr() };
        let chunks = n.div_ceil(CHUNK_PARTICLES);
        let chunk = |c: usize| c * CHUNK_PARTICLES..((c + 1) * CHUNK_PARTICLES).min(n);
        let colours = sb.colours.len() - 1;
        // The pass's phases: the forces cleared by chunks, then the colours' blocks, then the
        // chunks' drag and accelerations.
        let phase_len = |p: usize| match p {
            0 => chunks,
            p if p <= colours => sb.colours[p] - sb.colours[p - 1],
            _ => chunks,
        };
        let phases = colours + 2;
        let claimed: [AtomicUsize; MAX_COLOURS + 2] = std::array::from_fn(|_| AtomicUsize::new(0));
        let done: [AtomicUsize; MAX_COLOURS + 2] = std::array::from_fn(|_| AtomicUsize::new(0));
        // One fork–join for the whole pass: each worker takes the items of a phase from its
        // counter, then waits until every item of the phase is done (not until every worker
        // has arrived: a helper the operating system has not yet scheduled joins at whichever
        // phase is under way, or finds them all done).
        // SAFETY (every item): each block index and each chunk index is taken by exactly one
        // thread (the counters); the blocks of one colour touch disjoint particles of `a`
        // (`SpringBlocks::of`) and block k writes its own `sums[k]`; a phase starts after every
        // item of the one before is done (the `done` counters, with release and acquire).
        let pass = || {
            for p in 0..phases {
                let total = phase_len(p);
                loop {
                    let i = claimed[p].fetch_add(1, Ordering::Relaxed);
                    if i >= total {
                        break;
                    }
                    match p {
                        0 => unsafe { shared.clear(chunk(i)) },
                        p if p <= colours => {
                            let k = sb.by_colour[sb.colours[p - 1] + i];
                            unsafe { shared.block::<MEASURE>(k, &blocks[k], springs, x, v) }
                        }
                        _ => unsafe { shared.finish(chunk(i), v, drag, finish) },
                    }
                    done[p].fetch_add(1, Ordering::Release);
                }
                while done[p].load(Ordering::Acquire) < total {
                    std::hint::spin_loop();
                }
            }
        };
        // A pass with nothing to share (one block a colour, one chunk) stays on this thread.
        if (0..phases).any(|p| phase_len(p) > 1) {
            self.run(&pass);
        } else {
            pass();
        }
        if MEASURE {
            for t in &self.sums[..blocks.len()] {
                totals.spring_energy += t.spring_energy;
                totals.damping_power += t.damping_power;
                if t.max_stretch > totals.max_stretch {
                    totals.max_stretch = t.max_stretch;
                    totals.max_stretch_spring = t.max_stretch_spring;
                }
            }
        }
    }

    /// Runs `work` over `0..len` cut into chunks of `chunk` (the last shorter), each chunk taken
    /// by one worker from a shared counter, and returns when all are done; on the calling thread
    /// alone when there is one worker or one chunk. For element-wise vector updates: an element
    /// is computed the same way whichever thread takes it, so every thread count gives the same
    /// bits.
    pub(crate) fn for_chunks(
        &self,
        len: usize,
        chunk: usize,
        work: &(dyn Fn(std::ops::Range<usize>) + Sync),
    ) {
        let chunk = chunk.max(1);
        if self.workers == 1 || len <= chunk {
            work(0..len);
            return;
        }
        let next = AtomicUsize::new(0);
        let chunks = len.div_ceil(chunk);
        self.run(&|| loop {
            let c = next.fetch_add(1, Ordering::Relaxed);
            if c >= chunks {
                break;
            }
            work(c * chunk..((c + 1) * chunk).min(len));
        });
    }

    /// Runs `work` on the calling thread and on every helper, and returns when all are done.
    fn run(&self, work: &(dyn Fn() + Sync)) {
        #[cfg(feature = "parallel")]
        if let Some(pool) = &self.pool {
            pool.in_place_scope(|s| {
                for _ in 1..self.workers {
                    s.spawn(|_| work());
                }
                work();
            });
            return;
        }
        work();
    }
}

/// The buffers the workers share, as pointers ([`ParallelForces::spring_and_drag_forces`] says
/// who writes what).
#[derive(Clone, Copy)]
struct Shared {
    a: *mut DVec3,
    sums: *mut ForceTotals,
}

// SAFETY: the workers write disjoint parts (see `spring_and_drag_forces`).
unsafe impl Sync for Shared {}
unsafe impl Send for Shared {}

impl Shared {
    /// Block `k`'s springs into `a` and its measurements into `sums[k]`.
    ///
    /// # Safety
    /// Only one thread runs block `k`, and no other thread touches particles `lo..=hi` of `a`
    /// meanwhile.
    unsafe fn block<const MEASURE: bool>(
        self,
        k: usize,
        block: &SpringBlock,
        springs: crate::model::Springs<'_>,
        x: &[DVec3],
        v: &[DVec3],
    ) {
        let sum = &mut *self.sums.add(k);
        *sum = ForceTotals::default();
        let input = SpringInput {
            springs: &springs.packed()[block.start..block.end],
            materials: springs.materials(),
            first_index: block.start,
            x,
            v,
        };
        // SAFETY: every spring of the block has its ends in `lo..=hi` (`SpringBlocks::of`),
        // which only this thread writes now.
        serial_spring_forces::<MEASURE>(input, self.a, sum);
    }

    /// Particles `range` of `a` set to 0.
    ///
    /// # Safety
    /// Only this thread touches `range` of `a`.
    unsafe fn clear(self, range: std::ops::Range<usize>) {
        std::slice::from_raw_parts_mut(self.a.add(range.start), range.len()).fill(DVec3::ZERO);
    }

    /// Particles `range` of `a`: the drag, `a = −drag·v + Σ springs`, and with `finish`
    /// (inverse masses, gravity) the acceleration `a·w + g` (0 where w = 0).
    ///
    /// # Safety
    /// Every block is done, and only this thread writes `range` of `a`.
    unsafe fn finish(
        self,
        range: std::ops::Range<usize>,
        v: &[DVec3],
        drag: f64,
        finish: Option<(&[f64], DVec3)>,
    ) {
        let a = std::slice::from_raw_parts_mut(self.a.add(range.start), range.len());
        match finish {
            None => {
                for (ai, vi) in a.iter_mut().zip(&v[range]) {
                    *ai = -drag * *vi + *ai;
                }
            }
            Some((inv_mass, gravity)) => {
                for ((ai, vi), &w) in a.iter_mut().zip(&v[range.clone()]).zip(&inv_mass[range]) {
                    let f = -drag * *vi + *ai;
                    *ai = if w > 0.0 { f * w + gravity } else { DVec3::ZERO };
                }
            }
        }
    }
}
