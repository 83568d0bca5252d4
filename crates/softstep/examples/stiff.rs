//! Work against precision of radau5 on the stiff test problems, as JSON lines: for each problem
//! and each tolerance rtol = 1e-2 … 1e-10 (atol = rtol · the problem's scale), the error at the end
//! against the reference, and the work (evaluations, Jacobians, factorisations, steps).
//! `scripts/bench-stiff.py` compares it with SciPy's `Radau`.
//!
//! Run with `cargo run --release -p softstep --example stiff [PROBLEM ...]`; `-- --references`
//! prints the reference end states instead.

use softstep::lab::stiff::{stiff_point, StiffProblem};

fn main() {
    let names: Vec<String> = std::env::args().skip(1).collect();
    if names.iter().any(|n| n == "--references") {
        // The end states the errors are measured against, one JSON line per problem.
        for p in StiffProblem::ALL {
            let y = p.reference_state().expect("the reference run");
            println!("{}", serde_json::json!({"problem": p.name(), "y": y}));
        }
        return;
    }
    for p in StiffProblem::ALL {
        if !names.is_empty() && !names.iter().any(|n| n == p.name()) {
            continue;
        }
        for k in 2..=10 {
            let rtol = 10f64.powi(-k);
            match stiff_point(p, rtol) {
                Ok(r) => println!("{}", serde_json::to_string(&r).expect("plain numbers")),
                Err(e) => eprintln!("{} at rtol {rtol:e}: {e}", p.name()),
            }
        }
    }
}
