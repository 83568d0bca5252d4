//! The model: everything a step reads but does not change — masses, springs and the environment.
//!
//! Units are SI throughout: metres, kilograms, seconds, newtons. The engine never changes the model
//! inside a step; the sandbox edits it between steps (new springs, new stiffness, pins).

use std::sync::OnceLock;

use glam::DVec3;

/// A damped spring between particles `a` and `b`.
///
/// With `d = x_a − x_b` and `dv = v_a − v_b`, the force on `a` is
/// `F = −(ks (|d| − L) + kd (dv·d)/|d|) d/|d|` and `b` receives `−F` (Hooke's law plus a dashpot along
/// the spring; Witkin & Baraff, "Physically Based Modeling", SIGGRAPH course notes, 1997, §C.2).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct Spring {
    /// Index of the first particle.
    pub a: u32,
    /// Index of the second particle (never equal to `a`).
    pub b: u32,
    /// Rest length L, m. Default in scene files: the initial distance of its particles.
    pub rest_length: f64,
    /// Stiffness ks, N/m. No default: scene files must give it.
    pub stiffness: f64,
    /// Damping kd, N·s/m (force per unit rate of stretch). No default.
    pub damping: f64,
}

/// A spring as the model stores it and the force kernel streams it, 12 bytes: its ends and the
/// index of its constants in the model's [`Material`] table. The constants of a lattice or a
/// preset take a handful of rows, so a spring streams 12 bytes instead of 32; springs that share
/// nothing (an import's rest lengths) cost a 24-byte row each, 36 bytes in all.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(C)]
pub(crate) struct PackedSpring {
    /// Index of the first particle.
    pub a: u32,
    /// Index of the second particle (never equal to `a`).
    pub b: u32,
    /// Row of its constants in the model's material table (always in range).
    pub material: u32,
}

/// A spring's constants, a row of the model's material table shared by every spring with the
/// same bits (rest length, stiffness, damping: see [`Spring`] for units).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub(crate) struct Material {
    /// Rest length L, m.
    pub rest_length: f64,
    /// Stiffness ks, N/m.
    pub stiffness: f64,
    /// Damping kd, N·s/m.
    pub damping: f64,
}

impl Material {
    fn of(s: &Spring) -> Material {
        Material { rest_length: s.rest_length, stiffness: s.stiffness, damping: s.damping }
    }

    /// Its bits (the table deduplicates by bits: −0 and 0 stay apart, as a scene file wrote them).
    fn bits(&self) -> [u64; 3] {
        [self.rest_length.to_bits(), self.stiffness.to_bits(), self.damping.to_bits()]
    }

    fn spring(&self, a: u32, b: u32) -> Spring {
        Spring { a, b, rest_length: self.rest_length, stiffness: self.stiffness, damping: self.damping }
    }
}

/// The model's springs as [`Spring`] values, in the model's order: what scenes, edits and the
/// integrators read ([`Model::springs`]). The model stores them compactly ([`PackedSpring`] and
/// a table of constants), so a spring is made on the fly when asked for.
#[derive(Clone, Copy, Debug)]
pub struct Springs<'a> {
    packed: &'a [PackedSpring],
    materials: &'a [Material],
}

impl<'a> Springs<'a> {
    /// Number of springs.
    pub fn len(&self) -> usize {
        self.packed.len()
    }

    /// True when there are no springs.
    pub fn is_empty(&self) -> bool {
        self.packed.is_empty()
    }

    /// Spring `s`. Panics when `s ≥ len()`, like slice indexing.
    #[inline]
    pub fn get(&self, s: usize) -> Spring {
        self.unpack(&self.packed[s])
    }

    /// The first spring, if any.
    pub fn first(&self) -> Option<Spring> {
        self.packed.first().map(|p| self.unpack(p))
    }

    /// The last spring, if any.
    pub fn last(&self) -> Option<Spring> {
        self.packed.last().map(|p| self.unpack(p))
    }

    /// Every spring in order.
    pub fn iter(&self) -> SpringsIter<'a> {
        SpringsIter { packed: self.packed.iter(), materials: self.materials }
    }

    /// Every spring, copied out.
    pub fn to_vec(&self) -> Vec<Spring> {
        self.iter().collect()
    }

    /// The stored form the kernel streams.
    pub(crate) fn packed(&self) -> &'a [PackedSpring] {
        self.packed
    }

    /// The table of constants the packed springs index.
    pub(crate) fn materials(&self) -> &'a [Material] {
        self.materials
    }

    #[inline]
    fn unpack(&self, p: &PackedSpring) -> Spring {
        self.materials[p.material as usize].spring(p.a, p.b)
    }
}

impl<'a> IntoIterator for Springs<'a> {
    type Item = Spring;
    type IntoIter = SpringsIter<'a>;

    fn into_iter(self) -> SpringsIter<'a> {
        self.iter()
    }
}

/// The springs of a [`Springs`] view, one [`Spring`] value at a time, in order.
#[derive(Clone, Debug)]
pub struct SpringsIter<'a> {
    packed: std::slice::Iter<'a, PackedSpring>,
    materials: &'a [Material],
}

impl Iterator for SpringsIter<'_> {
    type Item = Spring;

    #[inline]
    fn next(&mut self) -> Option<Spring> {
        self.packed.next().map(|p| self.materials[p.material as usize].spring(p.a, p.b))
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        self.packed.size_hint()
    }

    fn nth(&mut self, n: usize) -> Option<Spring> {
        self.packed.nth(n).map(|p| self.materials[p.material as usize].spring(p.a, p.b))
    }
}

impl DoubleEndedIterator for SpringsIter<'_> {
    fn next_back(&mut self) -> Option<Spring> {
        self.packed.next_back().map(|p| self.materials[p.material as usize].spring(p.a, p.b))
    }
}

impl ExactSizeIterator for SpringsIter<'_> {}

impl PartialEq for Springs<'_> {
    /// The same springs in the same order (whatever rows of the table they use).
    fn eq(&self, other: &Self) -> bool {
        self.len() == other.len() && self.iter().eq(other.iter())
    }
}

/// Rows of the material table's look-up cache ([`Model`]'s `recent`): a direct-mapped cache of
/// recently used rows, which finds every row of a scene with up to a few dozen distinct constants
/// and costs nothing when they are all distinct (no map of every row).
const RECENT: usize = 64;
/// Slots of the cache a look-up tries.
const PROBES: usize = 8;

/// The world's constants: gravity, drag, walls.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Environment {
    /// Gravitational acceleration, m/s². Default (the classic demo's): (0, −0.2, 0).
    pub gravity: DVec3,
    /// Viscous drag coefficient, N·s/m: every particle feels −drag·v. Default 0.04.
    pub drag: f64,
    /// Coefficient of restitution at the walls, in [0, 1]: the normal velocity after a bounce is
    /// −restitution times the one before. Default 0.8.
    pub restitution: f64,
    /// Coulomb friction coefficient at the walls, ≥ 0: the tangential impulse is at most friction
    /// times the normal impulse. Default 0.
    pub friction: f64,
    /// Full size (x, y, z) of the world box centred at the origin, m, or `None` for no walls.
    /// Default (15, 15, 15).
    pub world_box: Option<DVec3>,
}

impl Default for Environment {
    /// The environment of the column's sample application.
    fn default() -> Self {
        Environment {
            gravity: DVec3::new(0.0, -0.2, 0.0),
            drag: 0.04,
            restitution: 0.8,
            friction: 0.0,
            world_box: Some(DVec3::splat(15.0)),
        }
    }
}

impl Environment {
    /// Checks every constant (the engine's one check, used by scene files, the CLI and the page);
    /// the error's path is the field's name (`drag`, `box[1]`, …).
    pub fn validate(&self) -> Result<(), ModelError> {
        for (k, g) in self.gravity.to_array().into_iter().enumerate() {
            if !g.is_finite() {
                return Err(ModelError::new(format!("gravity[{k}]"), format!("must be finite, got {g}")));
            }
        }
        non_negative("drag", self.drag)?;
        non_negative("friction", self.friction)?;
        if !(0.0..=1.0).contains(&self.restitution) {
            return Err(ModelError::new(
                "restitution",
                format!("must be in [0, 1], got {}", self.restitution),
            ));
        }
        if let Some(b) = self.world_box {
            for (k, size) in b.to_array().into_iter().enumerate() {
                if !size.is_finite() || size <= 0.0 {
                    return Err(ModelError::new(
                        format!("box[{k}]"),
                        format!("must be a finite positive size in metres, got {size}"),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// Why a model could not be built or edited. Field paths match the scene format.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{path}: {problem}")]
pub struct ModelError {
    /// Path of the offending field, as in a scene file: `springs[12].b`.
    pub path: String,
    /// What is wrong with it.
    pub problem: String,
}

impl ModelError {
    pub(crate) fn new(path: impl Into<String>, problem: impl Into<String>) -> Self {
        ModelError { path: path.into(), problem: problem.into() }
    }
}

/// Masses, springs and environment. Particles are structure-of-arrays: one `Vec` per attribute.
///
/// Invariants (kept by every constructor and editor, relied on by the force kernel):
/// every spring's ends are distinct, in range particle indices; masses are finite and positive;
/// a pinned particle has inverse mass 0.
#[derive(Clone, Debug)]
pub struct Model {
    mass: Vec<f64>,
    inv_mass: Vec<f64>,
    /// The springs, in the user's order, compact ([`PackedSpring`]).
    springs: Vec<PackedSpring>,
    /// Their constants, a row per distinct (rest length, stiffness, damping) as far as the
    /// look-up cache finds them; rows no spring uses any more are dropped when they outnumber the
    /// springs ([`Model::compact_materials`]).
    materials: Vec<Material>,
    /// Direct-mapped cache, by the constants' bits, of table rows (`u32::MAX`: empty).
    recent: [u32; RECENT],
    /// The environment, checked on the way in ([`Model::new`], [`Model::set_env`]).
    env: Environment,
    /// The spring pass's blocks ([`SpringBlocks`]), a function of the springs: made on first use
    /// (the world asks for them when it is built and after every edit, outside the step) and
    /// dropped by every change of the springs or the particles.
    blocks: OnceLock<SpringBlocks>,
    /// The springs in colours for the position-based sweeps ([`SpringColours`]), made on first
    /// use and dropped, like the blocks, by every change of the springs or the particles (and by
    /// a renumbering of the constants' rows, which it copies).
    colours: OnceLock<SpringColours>,
}

impl PartialEq for Model {
    /// Equal masses, pins, springs and environment (the block cache is derived from them).
    fn eq(&self, other: &Self) -> bool {
        self.mass == other.mass
            && self.inv_mass == other.inv_mass
            && self.springs() == other.springs()
            && self.env == other.env
    }
}

/// Springs per block of the spring pass, at least ([`SpringBlocks`]).
pub(crate) const BLOCK_SPRINGS: usize = 8192;
/// The most blocks a model is cut into: larger models get larger blocks.
pub(crate) const MAX_BLOCKS: usize = 64;
/// The most colours ([`SpringBlocks`]): springs in an order that needs more stay one block.
pub(crate) const MAX_COLOURS: usize = 8;

/// The springs cut into consecutive blocks, the unit of work of the spring pass, and the blocks
/// sorted into colours: blocks of one colour touch disjoint particles (`lo..=hi`), so the
/// workers sum a colour's blocks straight into the forces at the same time, and the colours
/// follow one another. A particle's force is then summed colour by colour, in each colour by
/// the one block that touches it, in spring order: the cut and the colours depend on the springs
/// alone, never on the number of threads, so every thread count adds every force in the same
/// order — the same bits — with no per-block buffers to clear and add up.
///
/// Springs emitted particle by particle (every preset, a lattice, an import) give narrow blocks
/// and two or three colours (a lattice's bend springs, emitted after the rest, two more); when
/// the blocks would need more than [`MAX_COLOURS`], or the springs restart from lower particles
/// too often (springs in no useful order), they stay one block, the serial pass.
#[derive(Clone, Debug, Default)]
pub(crate) struct SpringBlocks {
    /// The blocks, in spring order (one at least, perhaps empty).
    pub blocks: Vec<SpringBlock>,
    /// The blocks by colour: `by_colour[colours[c]..colours[c + 1]]` are colour `c`'s, in
    /// spring order.
    pub by_colour: Vec<usize>,
    /// Where each colour starts in `by_colour`, and its end last.
    pub colours: Vec<usize>,
}

/// One block of springs and the particles they touch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct SpringBlock {
    /// Its springs: `start..end` of the model's.
    pub start: usize,
    pub end: usize,
    /// The particles its springs touch lie in `lo..=hi`.
    pub lo: usize,
    pub hi: usize,
}

/// The springs grouped into colours of which no two springs share a particle, for the
/// position-based sweeps ([`crate::ode::ConstraintSolver`]): greedy first-fit colouring in the
/// model's order (each spring takes the lowest colour neither of its ends has yet; at most
/// `2 d − 1` colours for a largest degree d), then the springs copied colour by colour, each
/// colour in the model's order. A colour's projections touch disjoint particles, so they may run
/// in any order or on any thread with the same bits; how many springs touch each particle (the
/// Jacobi sweep's mass split) comes with them. A function of the springs alone.
#[derive(Clone, Debug, Default)]
pub struct SpringColours {
    /// Every spring, colour by colour: its ends, its row of constants and its index in the model.
    springs: Vec<ColouredSpring>,
    /// Where each colour starts in `springs`, and its end last.
    starts: Vec<usize>,
    /// Per particle, the number of springs that touch it.
    degree: Vec<u32>,
    /// Per particle and colour word, the colours its springs took (scratch of the colouring).
    taken: Vec<u64>,
}

/// A spring as [`SpringColours`] stores it: its ends, its row of constants, its model index.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(C)]
pub(crate) struct ColouredSpring {
    pub a: u32,
    pub b: u32,
    pub material: u32,
    pub index: u32,
}

impl SpringColours {
    /// Colours `springs` among `particles` particles (replacing what this value held).
    pub fn rebuild(&mut self, springs: Springs<'_>, particles: usize) {
        let packed = springs.packed();
        self.degree.clear();
        self.degree.resize(particles, 0);
        for p in packed {
            self.degree[p.a as usize] += 1;
            self.degree[p.b as usize] += 1;
        }
        let most = self.degree.iter().copied().max().unwrap_or(0) as usize;
        let words = (2 * most).div_ceil(64).max(1);
        self.taken.clear();
        self.taken.resize(particles * words, 0);
        // Each spring's colour, then the springs sorted by colour (counting sort: stable).
        let mut counts = std::mem::take(&mut self.starts);
        counts.clear();
        self.springs.clear();
        self.springs.reserve(packed.len());
        for p in packed {
            let (ta, tb) = (p.a as usize * words, p.b as usize * words);
            let colour = (0..words)
                .find_map(|w| {
                    let free = !(self.taken[ta + w] | self.taken[tb + w]);
                    (free != 0).then(|| 64 * w + free.trailing_zeros() as usize)
                })
                .expect("2d - 1 colours suffice");
            self.taken[ta + colour / 64] |= 1 << (colour % 64);
            self.taken[tb + colour / 64] |= 1 << (colour % 64);
            if counts.len() <= colour {
                counts.resize(colour + 1, 0);
            }
            counts[colour] += 1;
            // The colour rides in `index` until the sort below.
            self.springs.push(ColouredSpring { a: p.a, b: p.b, material: p.material, index: colour as u32 });
        }
        // counts → starts (exclusive prefix sums), then each spring to its place.
        let mut at = 0;
        for c in counts.iter_mut() {
            let n = *c;
            *c = at;
            at += n;
        }
        let mut next = counts.clone();
        counts.push(at);
        let unsorted = std::mem::take(&mut self.springs);
        self.springs.resize(unsorted.len(), ColouredSpring { a: 0, b: 0, material: 0, index: 0 });
        for (index, s) in unsorted.iter().enumerate() {
            let slot = &mut next[s.index as usize];
            self.springs[*slot] = ColouredSpring { index: index as u32, ..*s };
            *slot += 1;
        }
        self.starts = counts;
        self.taken = Vec::new();
    }

    fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        self.springs.capacity() * size_of::<ColouredSpring>()
            + self.starts.capacity() * size_of::<usize>()
            + self.degree.capacity() * size_of::<u32>()
            + self.taken.capacity() * size_of::<u64>()
    }

    /// Number of springs.
    pub fn len(&self) -> usize {
        self.springs.len()
    }

    /// True when there are no springs.
    pub fn is_empty(&self) -> bool {
        self.springs.is_empty()
    }

    /// Number of colours.
    pub fn colours(&self) -> usize {
        self.starts.len().saturating_sub(1)
    }

    /// Colour `c`'s springs.
    pub(crate) fn colour(&self, c: usize) -> &[ColouredSpring] {
        &self.springs[self.starts[c]..self.starts[c + 1]]
    }

    /// How many springs touch each particle.
    pub fn degree(&self) -> &[u32] {
        &self.degree
    }

    /// The model index of every spring, colour by colour, in the order they are swept.
    pub fn in_order(&self) -> impl Iterator<Item = usize> + '_ {
        self.springs.iter().map(|s| s.index as usize)
    }
}

impl SpringBlocks {
    /// The blocks of `springs` among `particles` particles.
    fn of(springs: &[PackedSpring], particles: usize) -> SpringBlocks {
        let size = BLOCK_SPRINGS.max(springs.len().div_ceil(MAX_BLOCKS - 4));
        let range = |run: &[PackedSpring]| {
            run.iter().fold((usize::MAX, 0), |(lo, hi), s| {
                let (a, b) = (s.a as usize, s.b as usize);
                (lo.min(a).min(b), hi.max(a).max(b))
            })
        };
        // Cut every `size` springs, and where the first particles start again from lower down
        // (a lattice emits its bend springs after the others) once a block has a quarter of its
        // least size: a block across that seam would touch both runs' particles and overlap
        // every other block.
        let mut blocks = Vec::with_capacity(springs.len().div_ceil(size) + 4);
        let mut start = 0;
        for s in 1..=springs.len() {
            let seam = s < springs.len() && springs[s].a < springs[s - 1].a && s - start >= BLOCK_SPRINGS / 4;
            if s == springs.len() || s - start == size || seam {
                let (lo, hi) = range(&springs[start..s]);
                blocks.push(SpringBlock { start, end: s, lo, hi });
                start = s;
            }
        }
        // Greedy colouring: each block takes the first colour none of whose blocks it overlaps.
        let mut colour_of: Vec<Vec<usize>> = Vec::new();
        for (k, b) in blocks.iter().enumerate() {
            let free =
                colour_of.iter().position(|c| c.iter().all(|&j| blocks[j].hi < b.lo || b.hi < blocks[j].lo));
            match free {
                Some(c) => colour_of[c].push(k),
                None => colour_of.push(vec![k]),
            }
        }
        if colour_of.len() > MAX_COLOURS || blocks.len() <= 1 || blocks.len() > MAX_BLOCKS {
            // One block: the serial pass (it also clears the forces, springs or none).
            let block = SpringBlock { start: 0, end: springs.len(), lo: 0, hi: particles.saturating_sub(1) };
            return SpringBlocks { blocks: vec![block], by_colour: vec![0], colours: vec![0, 1] };
        }
        let mut colours = vec![0];
        let mut by_colour = Vec::with_capacity(blocks.len());
        for c in colour_of {
            by_colour.extend(c);
            colours.push(by_colour.len());
        }
        SpringBlocks { blocks, by_colour, colours }
    }
}

impl Model {
    /// An empty model in the given environment (checked: [`Environment::validate`]).
    pub fn new(env: Environment) -> Result<Self, ModelError> {
        env.validate()?;
        Ok(Model {
            mass: Vec::new(),
            inv_mass: Vec::new(),
            springs: Vec::new(),
            materials: Vec::new(),
            recent: [u32::MAX; RECENT],
            env,
            blocks: OnceLock::new(),
            colours: OnceLock::new(),
        })
    }

    /// The environment.
    pub fn env(&self) -> &Environment {
        &self.env
    }

    /// Replaces the environment (checked; on error nothing changes).
    pub fn set_env(&mut self, env: Environment) -> Result<(), ModelError> {
        env.validate()?;
        self.env = env;
        Ok(())
    }

    /// Room for `particles` more particles and `springs` more springs, exactly (a scene's model
    /// is built at its size, without the doubling growth's spare room or its copies).
    pub fn reserve(&mut self, particles: usize, springs: usize) {
        self.mass.reserve_exact(particles);
        self.inv_mass.reserve_exact(particles);
        self.springs.reserve_exact(springs);
    }

    /// Drops the spare room of the particles, springs and constants (after building a model of
    /// unknown size).
    pub fn shrink_to_fit(&mut self) {
        self.mass.shrink_to_fit();
        self.inv_mass.shrink_to_fit();
        self.springs.shrink_to_fit();
        self.materials.shrink_to_fit();
    }

    /// Adds a particle of `mass` kg (pinned: infinite mass, never moves) and returns its index.
    pub fn add_particle(&mut self, mass: f64, pinned: bool) -> Result<u32, ModelError> {
        let i = self.mass.len();
        check_mass(i, mass)?;
        if i >= u32::MAX as usize {
            return Err(ModelError::new("particles", "too many particles"));
        }
        self.blocks = OnceLock::new();
        self.colours = OnceLock::new();
        self.mass.push(mass);
        self.inv_mass.push(if pinned { 0.0 } else { 1.0 / mass });
        Ok(i as u32)
    }

    /// Adds a spring and returns its index. Checks the indices and constants.
    pub fn add_spring(&mut self, spring: Spring) -> Result<u32, ModelError> {
        let s = self.springs.len();
        self.check_spring(s, &spring)?;
        self.blocks = OnceLock::new();
        self.colours = OnceLock::new();
        let material = self.material(&spring);
        self.springs.push(PackedSpring { a: spring.a, b: spring.b, material });
        Ok(s as u32)
    }

    /// The table row of `spring`'s constants: a row the cache remembers with the same bits, or a
    /// new one.
    fn material(&mut self, spring: &Spring) -> u32 {
        let m = Material::of(spring);
        let bits = m.bits();
        // A cheap mix of the three constants' bits (the slot only needs to spread them).
        let h = bits.iter().fold(0u64, |h, &b| (h ^ b).wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let home = (h >> 58) as usize % RECENT;
        // Linear probing over a few slots: every row of a scene with a few dozen distinct
        // constants is found; beyond that a row may be written twice, never lost.
        let mut empty = None;
        for probe in 0..PROBES {
            let slot = (home + probe) % RECENT;
            let row = self.recent[slot];
            match self.materials.get(row as usize) {
                Some(found) if found.bits() == bits => return row,
                None if empty.is_none() => empty = Some(slot),
                _ => {}
            }
        }
        let row = self.materials.len() as u32;
        self.materials.push(m);
        self.recent[empty.unwrap_or(home)] = row;
        row
    }

    /// Rebuilds the material table from the springs' constants when it holds more rows than
    /// springs (edits leave rows behind), or always with `force`.
    fn compact_materials(&mut self, force: bool) {
        if !force && self.materials.len() <= self.springs.len() + RECENT {
            return;
        }
        let old = std::mem::take(&mut self.materials);
        self.recent = [u32::MAX; RECENT];
        let mut springs = std::mem::take(&mut self.springs);
        for p in &mut springs {
            p.material = self.material(&old[p.material as usize].spring(p.a, p.b));
        }
        self.springs = springs;
        self.colours = OnceLock::new();
        self.materials.shrink_to_fit();
    }

    fn check_spring(&self, s: usize, sp: &Spring) -> Result<(), ModelError> {
        let n = self.mass.len() as u32;
        let at = |f: &str| format!("springs[{s}].{f}"); // formatted only for an error
        if sp.a >= n {
            return Err(ModelError::new(
                at("a"),
                format!("particle {} does not exist (there are {n})", sp.a),
            ));
        }
        if sp.b >= n {
            return Err(ModelError::new(
                at("b"),
                format!("particle {} does not exist (there are {n})", sp.b),
            ));
        }
        if sp.a == sp.b {
            return Err(ModelError::new(
                at("b"),
                format!("a spring needs two different particles (a = b = {})", sp.a),
            ));
        }
        non_negative(format_args!("springs[{s}].stiffness"), sp.stiffness)?;
        non_negative(format_args!("springs[{s}].damping"), sp.damping)?;
        non_negative(format_args!("springs[{s}].rest_length"), sp.rest_length)?;
        Ok(())
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.mass.len()
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.mass.is_empty()
    }

    /// Masses, kg (a pinned particle keeps the mass it was given, for the scene file).
    pub fn mass(&self) -> &[f64] {
        &self.mass
    }

    /// Inverse masses, 1/kg; 0 for a pinned particle.
    pub fn inv_mass(&self) -> &[f64] {
        &self.inv_mass
    }

    /// Whether particle `i` is pinned (infinite mass).
    pub fn is_pinned(&self, i: usize) -> bool {
        self.inv_mass[i] == 0.0
    }

    /// Pins or unpins particle `i`.
    pub fn set_pinned(&mut self, i: usize, pinned: bool) {
        self.inv_mass[i] = if pinned { 0.0 } else { 1.0 / self.mass[i] };
    }

    /// Sets the mass of particle `i`, kg (keeps it pinned if it was).
    pub fn set_mass(&mut self, i: usize, mass: f64) -> Result<(), ModelError> {
        check_mass(i, mass)?;
        let pinned = self.is_pinned(i);
        self.mass[i] = mass;
        self.set_pinned(i, pinned);
        Ok(())
    }

    /// Replaces spring `s` (checked like [`Model::add_spring`]; on error nothing changes).
    pub fn set_spring(&mut self, s: usize, spring: Spring) -> Result<(), ModelError> {
        if s >= self.springs.len() {
            let n = self.springs.len();
            return Err(ModelError::new(
                format!("springs[{s}]"),
                format!("spring {s} does not exist (there are {n})"),
            ));
        }
        self.check_spring(s, &spring)?;
        self.blocks = OnceLock::new();
        self.colours = OnceLock::new();
        let material = self.material(&spring);
        self.springs[s] = PackedSpring { a: spring.a, b: spring.b, material };
        self.compact_materials(false);
        Ok(())
    }

    /// Removes spring `s` and returns it; the springs after it move down one index.
    pub fn remove_spring(&mut self, s: usize) -> Result<Spring, ModelError> {
        if s >= self.springs.len() {
            let n = self.springs.len();
            return Err(ModelError::new(
                format!("springs[{s}]"),
                format!("spring {s} does not exist (there are {n})"),
            ));
        }
        self.blocks = OnceLock::new();
        self.colours = OnceLock::new();
        let p = self.springs.remove(s);
        let spring = self.materials[p.material as usize].spring(p.a, p.b);
        self.compact_materials(false);
        Ok(spring)
    }

    /// Removes the particles in `remove` (any order; a repeated index counts once) and every
    /// spring that touches one of them; the others keep their order and move down. Returns each
    /// old index's new one (`None`: removed). Checked first: on error nothing changes.
    pub fn remove_particles(&mut self, remove: &[usize]) -> Result<Vec<Option<u32>>, ModelError> {
        let n = self.len();
        if let Some(&i) = remove.iter().find(|&&i| i >= n) {
            return Err(ModelError::new(
                format!("particles[{i}]"),
                format!("particle {i} does not exist (there are {n})"),
            ));
        }
        let mut gone = vec![false; n];
        for &i in remove {
            gone[i] = true;
        }
        if gone.iter().all(|&g| g) {
            return Err(ModelError::new(
                "particles",
                "a world needs at least one particle: not every particle can go",
            ));
        }
        let mut map = Vec::with_capacity(n);
        let mut next = 0u32;
        for &g in &gone {
            map.push((!g).then(|| {
                next += 1;
                next - 1
            }));
        }
        let keep = |v: &mut Vec<f64>| {
            let mut k = 0;
            v.retain(|_| {
                k += 1;
                !gone[k - 1]
            });
        };
        keep(&mut self.mass);
        keep(&mut self.inv_mass);
        self.springs.retain(|s| !gone[s.a as usize] && !gone[s.b as usize]);
        self.blocks = OnceLock::new();
        self.colours = OnceLock::new();
        for s in &mut self.springs {
            s.a = map[s.a as usize].expect("kept");
            s.b = map[s.b as usize].expect("kept");
        }
        self.compact_materials(false);
        Ok(map)
    }

    /// The spring joining particles `a` and `b` (either way round), if there is one.
    pub fn spring_between(&self, a: u32, b: u32) -> Option<usize> {
        self.springs.iter().position(|s| (s.a == a && s.b == b) || (s.a == b && s.b == a))
    }

    /// The springs, as [`Spring`] values in the model's order.
    pub fn springs(&self) -> Springs<'_> {
        Springs { packed: &self.springs, materials: &self.materials }
    }

    /// Bytes the model holds on the heap, by structure (capacity, not length: what it asked the
    /// allocator for): for the memory breakdown of `softstep bench`.
    pub fn heap_bytes(&self) -> Vec<(&'static str, usize)> {
        use std::mem::size_of;
        let blocks = self.blocks.get().map_or(0, |b| {
            b.blocks.capacity() * size_of::<SpringBlock>()
                + (b.by_colour.capacity() + b.colours.capacity()) * size_of::<usize>()
        });
        vec![
            ("masses", (self.mass.capacity() + self.inv_mass.capacity()) * size_of::<f64>()),
            ("springs", self.springs.capacity() * size_of::<PackedSpring>()),
            ("spring constants", self.materials.capacity() * size_of::<Material>()),
            ("spring blocks", blocks),
            ("spring colours", self.colours.get().map_or(0, SpringColours::heap_bytes)),
        ]
    }

    /// Rows of the spring-constant table (distinct constants, as far as the table found them).
    pub fn spring_constant_rows(&self) -> usize {
        self.materials.len()
    }

    /// The spring pass's blocks, made now if the springs changed since they were last asked for.
    pub(crate) fn spring_blocks(&self) -> &SpringBlocks {
        self.blocks.get_or_init(|| SpringBlocks::of(&self.springs, self.mass.len()))
    }

    /// The springs in colours ([`SpringColours`]), made now if the springs changed since they
    /// were last asked for.
    pub fn spring_colours(&self) -> &SpringColours {
        self.colours.get_or_init(|| {
            let mut c = SpringColours::default();
            c.rebuild(self.springs(), self.mass.len());
            c
        })
    }

    /// Sets stiffness (N/m) and damping (N·s/m) of every spring, as the classic demo's dialog did.
    pub fn set_all_springs(&mut self, stiffness: f64, damping: f64) -> Result<(), ModelError> {
        non_negative("springs[*].stiffness", stiffness)?;
        non_negative("springs[*].damping", damping)?;
        for m in &mut self.materials {
            m.stiffness = stiffness;
            m.damping = damping;
        }
        // Rows that differed only in these constants are one now.
        self.compact_materials(true);
        Ok(())
    }
}

fn check_mass(i: usize, mass: f64) -> Result<(), ModelError> {
    if !mass.is_finite() || mass <= 0.0 {
        return Err(ModelError::new(
            format!("particles[{i}].mass"),
            format!("must be a finite positive number of kilograms, got {mass}"),
        ));
    }
    Ok(())
}

fn non_negative(path: impl std::fmt::Display, x: f64) -> Result<(), ModelError> {
    if !x.is_finite() || x < 0.0 {
        return Err(ModelError::new(path.to_string(), format!("must be a finite number ≥ 0, got {x}")));
    }
    Ok(())
}

/// The spring pass's blocks: consecutive runs covering every spring once, and colours whose
/// blocks never share a particle (what lets the workers sum a colour's blocks into the same
/// forces at once); the spring table keeps each spring's constants.
#[cfg(test)]
mod tests {
    use super::*;

    fn lattice_model(name: &str) -> Model {
        crate::presets::preset(name).unwrap().build(name).unwrap().0
    }

    #[test]
    fn spring_colours_cover_every_spring_once_and_a_colour_never_shares_a_particle() {
        let mut m = lattice_model("jello-6");
        for edited in [false, true] {
            if edited {
                // An edit drops the colours; the next ask colours the new springs.
                m.add_spring(Spring { a: 0, b: 7, rest_length: 0.3, stiffness: 1.0, damping: 0.0 }).unwrap();
            }
            let c = m.spring_colours().clone();
            assert_eq!(c.len(), m.springs.len());
            let mut seen = vec![false; m.springs.len()];
            let mut degree = vec![0u32; m.len()];
            for k in 0..c.colours() {
                let mut touched = vec![false; m.len()];
                let mut last = None;
                for s in c.colour(k) {
                    let p = m.springs[s.index as usize];
                    assert_eq!(
                        (s.a, s.b, s.material),
                        (p.a, p.b, p.material),
                        "a copy of spring {}",
                        s.index
                    );
                    assert!(
                        !std::mem::replace(&mut seen[s.index as usize], true),
                        "spring {} twice",
                        s.index
                    );
                    for end in [s.a, s.b] {
                        assert!(
                            !std::mem::replace(&mut touched[end as usize], true),
                            "colour {k} shares {end}"
                        );
                        degree[end as usize] += 1;
                    }
                    assert!(last < Some(s.index), "colour {k} in the model's order");
                    last = Some(s.index);
                }
            }
            assert!(seen.iter().all(|&s| s), "every spring coloured");
            assert_eq!(c.degree(), &degree[..]);
            let most = *degree.iter().max().unwrap() as usize;
            assert!(c.colours() < 2 * most, "{} colours for degree {most}", c.colours());
        }
    }

    #[test]
    fn blocks_cover_the_springs_in_order_and_a_colour_never_shares_a_particle() {
        for name in ["lattice-12", "lattice-20", "cloth-64"] {
            let m = lattice_model(name);
            let sb = m.spring_blocks();
            let mut next = 0;
            for b in &sb.blocks {
                assert_eq!(b.start, next, "{name}: blocks must follow one another");
                next = b.end;
                for s in &m.springs[b.start..b.end] {
                    assert!(
                        (b.lo..=b.hi).contains(&(s.a as usize)) && (b.lo..=b.hi).contains(&(s.b as usize))
                    );
                }
            }
            assert_eq!(next, m.springs.len(), "{name}: every spring in a block");
            let mut seen = vec![false; sb.blocks.len()];
            for c in sb.colours.windows(2) {
                let these = &sb.by_colour[c[0]..c[1]];
                for (i, &j) in these.iter().enumerate() {
                    assert!(!std::mem::replace(&mut seen[j], true), "{name}: block {j} in two colours");
                    for &k in &these[i + 1..] {
                        let (p, q) = (&sb.blocks[j], &sb.blocks[k]);
                        assert!(p.hi < q.lo || q.hi < p.lo, "{name}: blocks {j} and {k} share particles");
                    }
                }
            }
            assert!(seen.iter().all(|&s| s), "{name}: every block has a colour");
        }
        // lattice-20 is cut in parallel work: more blocks than colours.
        let sb = lattice_model("lattice-20").spring_blocks().clone();
        assert!(sb.blocks.len() >= 2 * (sb.colours.len() - 1), "{sb:?}");
    }

    #[test]
    fn shared_constants_take_one_row_and_every_spring_reads_back_its_own() {
        let m = lattice_model("lattice-6");
        // Four rest lengths (0.1, √2·0.1, √3·0.1, 0.2) under one ks and kd.
        assert_eq!(m.spring_constant_rows(), 4);
        let scene = crate::presets::preset("lattice-6").unwrap();
        for (s, d) in m.springs().iter().zip(&scene.springs) {
            assert_eq!(
                (s.a, s.b, s.stiffness, s.damping, Some(s.rest_length)),
                (d.a, d.b, d.stiffness, d.damping, d.rest_length)
            );
        }
        let mut edited = m.clone();
        edited.set_spring(3, Spring { rest_length: 0.7, ..m.springs().get(3) }).unwrap();
        assert_eq!(edited.springs().get(3).rest_length, 0.7);
        assert_eq!(edited.springs().get(4), m.springs().get(4));
        edited.set_all_springs(9.0, 1.0).unwrap();
        assert_eq!(edited.spring_constant_rows(), 5, "rows differing only in ks, kd merge; 0.7 stays apart");
        assert!(edited.springs().iter().all(|s| s.stiffness == 9.0 && s.damping == 1.0));
    }
}
