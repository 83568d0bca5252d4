//! DETEST reliability, as JSON lines: for every adaptive method, DETEST problem and tolerance
//! rtol = atol = 1e-3 … 1e-12, how many tolerances its end state lies from the reference, and its
//! evaluations.
//!
//! Run with `cargo run --release -p softstep --example detest [METHOD ...]`.

use softstep::lab::detest::{detest_run, Detest};

fn main() {
    let names: Vec<String> = std::env::args().skip(1).collect();
    let methods = softstep::lab::work_precision::named_or_adaptive(&names).unwrap_or_else(|e| panic!("{e}"));
    for p in Detest::all() {
        let reference = p.reference().expect("the reference run");
        for &m in &methods {
            for k in [4, 7, 10] {
                let tol = 10f64.powi(-k);
                match detest_run(p, m, tol, &reference) {
                    Ok((err, evals)) => println!(
                        "{{\"problem\": \"{}\", \"method\": \"{m}\", \"tol\": {tol:e}, \"error_in_tolerances\": {err:e}, \"evaluations\": {evals}}}",
                        p.0
                    ),
                    Err(e) => println!("{{\"problem\": \"{}\", \"method\": \"{m}\", \"tol\": {tol:e}, \"failed\": \"{e}\"}}", p.0),
                }
            }
        }
    }
}
