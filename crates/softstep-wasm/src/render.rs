//! What the renderer reads in place, without copies: the engine's own positions, two `f32`
//! buffers of spring segments and strain filled once a frame, the sizes of both, and a version
//! that changes whenever views of them must be remade.

use wasm_bindgen::prelude::*;

use crate::Sim;

#[wasm_bindgen]
impl Sim {
    /// Number of particles.
    #[wasm_bindgen(js_name = particleCount)]
    pub fn particle_count(&self) -> u32 {
        self.world.model().len() as u32
    }

    /// Number of springs.
    #[wasm_bindgen(js_name = springCount)]
    pub fn spring_count(&self) -> u32 {
        self.world.model().springs().len() as u32
    }

    /// Changes whenever the particle or spring count, or the pins, change (views must be remade).
    #[wasm_bindgen(js_name = topologyVersion)]
    pub fn topology_version(&self) -> u32 {
        self.topology_version
    }

    /// Address of the positions in wasm memory: `3 × particleCount()` `f64`s.
    #[wasm_bindgen(js_name = positionsPtr)]
    pub fn positions_ptr(&self) -> usize {
        self.world.state().y().as_ptr() as usize
    }

    /// Number of `f64`s at `positionsPtr()`.
    #[wasm_bindgen(js_name = positionsLen)]
    pub fn positions_len(&self) -> usize {
        self.world.state().y().len() / 2
    }

    /// Spring end points as pairs of particle indices `[a₀ b₀ a₁ b₁ …]`.
    #[wasm_bindgen(js_name = springEnds)]
    pub fn spring_ends(&self) -> Vec<u32> {
        self.world.model().springs().iter().flat_map(|s| [s.a, s.b]).collect()
    }

    /// Fills the render buffers: each spring's two end points (6 `f32`s) and its strain
    /// (|d| − L) / L, twice (one per end point; positive = tension, negative = compression).
    #[wasm_bindgen(js_name = updateSpringBuffers)]
    pub fn update_spring_buffers(&mut self) {
        let springs = self.world.model().springs();
        let x = self.world.state().x();
        self.segments.clear();
        self.strain.clear();
        self.segments.reserve(6 * springs.len());
        self.strain.reserve(2 * springs.len());
        self.particle_strain.clear();
        self.particle_strain.resize(x.len(), 0.0);
        // Springs per particle, counted in the same f32 buffer's twin below.
        let mut count = vec![0u16; x.len()];
        for s in springs {
            let (a, b) = (x[s.a as usize], x[s.b as usize]);
            self.segments.extend([a.x, a.y, a.z, b.x, b.y, b.z].map(|c| c as f32));
            let strain = if s.rest_length > 0.0 { (a.distance(b) / s.rest_length - 1.0) as f32 } else { 0.0 };
            self.strain.extend([strain, strain]);
            for i in [s.a as usize, s.b as usize] {
                self.particle_strain[i] += strain;
                count[i] = count[i].saturating_add(1);
            }
        }
        for (s, &c) in self.particle_strain.iter_mut().zip(&count) {
            if c > 0 {
                *s /= f32::from(c);
            }
        }
    }

    /// The `count` springs pulling or pushing hardest, by the size of their elastic force
    /// ks (|d| − L), N, at the present state: flat `[s₀, F₀, s₁, F₁, …]`, largest first, F > 0 in
    /// tension (the arrows of "Forces").
    #[wasm_bindgen(js_name = strongestSprings)]
    pub fn strongest_springs(&self, count: u32) -> Vec<f64> {
        let x = self.world.state().x();
        let mut forces: Vec<(usize, f64)> = self
            .world
            .model()
            .springs()
            .iter()
            .enumerate()
            .map(|(k, s)| (k, s.stiffness * (x[s.a as usize].distance(x[s.b as usize]) - s.rest_length)))
            .filter(|(_, f)| f.is_finite() && *f != 0.0)
            .collect();
        let n = (count as usize).min(forces.len());
        if n == 0 {
            return Vec::new();
        }
        forces.select_nth_unstable_by(n - 1, |a, b| b.1.abs().total_cmp(&a.1.abs()));
        forces.truncate(n);
        forces.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
        forces.into_iter().flat_map(|(k, f)| [k as f64, f]).collect()
    }

    /// The spring stretched or squashed the most, by |strain| (−1 when there are none): the one
    /// the page marks when the detector fires on an energy injection.
    #[wasm_bindgen(js_name = worstSpring)]
    pub fn worst_spring(&self) -> i32 {
        let x = self.world.state().x();
        let strain = |s: &softstep::Spring| {
            let d = x[s.a as usize].distance(x[s.b as usize]);
            if s.rest_length > 0.0 {
                (d / s.rest_length - 1.0).abs()
            } else {
                d
            }
        };
        let springs = self.world.model().springs();
        (0..springs.len())
            .filter(|&k| strain(&springs.get(k)).is_finite())
            .max_by(|&a, &b| strain(&springs.get(a)).total_cmp(&strain(&springs.get(b))))
            .map_or(-1, |k| k as i32)
    }

    /// Address of each particle's mean spring strain (`particleCount()` `f32`s) after
    /// `updateSpringBuffers`: the surface's strain colours.
    #[wasm_bindgen(js_name = particleStrainPtr)]
    pub fn particle_strain_ptr(&self) -> usize {
        self.particle_strain.as_ptr() as usize
    }

    /// The drawn surface as flat triangles of particle indices `[a₀ b₀ c₀ a₁ …]`
    /// ([`softstep::surface`]): the scene's faces, else its springs' triangles when they form a
    /// surface, else none. Changes with the topology version.
    #[wasm_bindgen(js_name = surfaceFaces)]
    pub fn surface_faces(&self) -> Vec<u32> {
        self.faces.clone()
    }

    /// Address of the segment buffer (`6 × springCount()` `f32`s) after `updateSpringBuffers`.
    #[wasm_bindgen(js_name = segmentsPtr)]
    pub fn segments_ptr(&self) -> usize {
        self.segments.as_ptr() as usize
    }

    /// Address of the strain buffer (`2 × springCount()` `f32`s) after `updateSpringBuffers`.
    #[wasm_bindgen(js_name = strainPtr)]
    pub fn strain_ptr(&self) -> usize {
        self.strain.as_ptr() as usize
    }
}

#[cfg(test)]
mod tests {
    use crate::Sim;

    #[test]
    fn the_spring_buffers_hold_each_springs_ends_and_strain() {
        let mut sim = Sim::from_preset("box-good").unwrap();
        sim.update_spring_buffers();
        let m = sim.spring_count() as usize;
        assert_eq!((sim.segments.len(), sim.strain.len()), (6 * m, 2 * m));
        assert!(sim.strain.iter().all(|s| s.abs() < 1e-6), "a preset starts at rest");
        let ends = sim.spring_ends();
        let x = sim.world().state().x();
        let a = x[ends[0] as usize];
        assert_eq!(&sim.segments[..3], &[a.x as f32, a.y as f32, a.z as f32]);
        assert_eq!(sim.positions_len(), 3 * sim.particle_count() as usize);
    }

    #[test]
    fn the_strongest_springs_come_first_and_the_worst_is_the_most_strained() {
        let mut sim = Sim::from_preset("box-good").unwrap();
        assert!(sim.strongest_springs(3).is_empty(), "at rest no spring pulls");
        assert!(sim.worst_spring() >= 0);
        sim.select(0, false).unwrap();
        sim.set_mouse_target(10.0, 0.0, 0.0);
        sim.run_steps(20, 0.01);
        let top = sim.strongest_springs(3);
        assert_eq!(top.len(), 6);
        assert!(top[1].abs() >= top[3].abs() && top[3].abs() >= top[5].abs());
        let ends = sim.spring_ends();
        let w = sim.worst_spring() as usize;
        assert!(ends[2 * w] == 0 || ends[2 * w + 1] == 0, "the most strained spring is at the pulled corner");
    }
}
