//! `cargo bench`: one World::step on the presets the tests and the CLI use, for the classic
//! methods. Throughput is in spring evaluations (springs × force evaluations per step), the unit
//! of `softstep bench` and of the C reference.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use softstep::presets::preset;
use softstep::Method;

fn steps(c: &mut Criterion) {
    let cases: &[(&str, Method)] = &[
        ("box-good", Method::Euler),
        ("box-good", Method::Rk4),
        ("lattice-10", Method::Rk4),
        ("lattice-10", Method::Verlet),
        ("cloth-32", Method::Rk4),
        ("lattice-20", Method::Rk4),
    ];
    let mut group = c.benchmark_group("step");
    group.sample_size(20);
    for &(scene, method) in cases {
        let mut world = preset(scene).expect("preset").world(scene).expect("valid");
        world.set_method(method);
        let h = world.settings().max_step();
        let springs = world.model().springs().len() as u64;
        group.throughput(Throughput::Elements(springs * method.evaluations_per_step() as u64));
        group.bench_function(BenchmarkId::new(scene, method.name()), |b| {
            b.iter(|| {
                if world.step(black_box(h)).is_err() {
                    world.clear_explosion();
                }
            })
        });
    }
    group.finish();
}

criterion_group!(benches, steps);
criterion_main!(benches);
