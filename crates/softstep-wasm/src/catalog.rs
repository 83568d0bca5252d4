//! What the menus offer: the integration methods (with the facts of the engine's one table of
//! methods) and the presets. The page builds its menus from these, never from a list of its own,
//! so a method or preset added to the engine appears by itself.

use softstep::presets::{FILE_PRESETS, PRESETS};
use softstep::Method;
use wasm_bindgen::prelude::*;

/// Presets offered in the sandbox's menu: the file presets plus a few sizes of the sized ones.
pub const MENU_EXTRA: &[&str] = &["jello-10", "cloth-32", "rope-50"];

/// Names of every integration method, in the engine's order ([`Method::ALL`]).
#[wasm_bindgen(js_name = methods)]
pub fn methods() -> Vec<String> {
    Method::ALL.iter().map(|m| m.name().to_string()).collect()
}

/// Every method with its facts from the engine's one table, as JSON
/// `[{"name": "rk4", "order": 4, "evaluations": 4, "stability": "real axis 2.785, …",
/// "summary": "…", "adaptive": false, "implicit": false, "multistep": false,
/// "substeps_inside": false, "position_based": false, "projective": false}, …]` (`projective`: the
/// local–global iterations, `projective_iterations`, apply).
#[wasm_bindgen(js_name = methodsJson)]
pub fn methods_json() -> String {
    let list: Vec<serde_json::Value> = Method::ALL
        .iter()
        .map(|m| {
            serde_json::json!({
                "name": m.name(),
                "order": m.order(),
                "evaluations": m.evaluations_per_step(),
                "stability": m.stability(),
                "summary": m.summary(),
                "adaptive": m.is_adaptive(),
                "implicit": m.is_implicit(),
                "multistep": m.is_multistep(),
                "substeps_inside": m.substeps_inside(),
                "position_based": m.is_position_based(),
                "projective": m == &Method::ProjectiveDynamics,
            })
        })
        .collect();
    serde_json::Value::Array(list).to_string()
}

/// The presets offered in the sandbox's menu.
#[wasm_bindgen(js_name = presetMenu)]
pub fn preset_menu() -> Vec<String> {
    FILE_PRESETS.iter().chain(MENU_EXTRA).map(|s| s.to_string()).collect()
}

/// Every preset family with its description, as JSON `[{"name": "jello-N", "description": …}]`.
#[wasm_bindgen(js_name = presetsJson)]
pub fn presets_json() -> String {
    let list: Vec<serde_json::Value> =
        PRESETS.iter().map(|(n, d)| serde_json::json!({"name": n, "description": d})).collect();
    serde_json::Value::Array(list).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_method_is_listed_with_its_facts() {
        let list: Vec<serde_json::Value> = serde_json::from_str(&methods_json()).unwrap();
        assert_eq!(list.len(), Method::ALL.len());
        assert_eq!(methods().len(), Method::ALL.len());
        for (entry, m) in list.iter().zip(Method::ALL) {
            assert_eq!(entry["name"], m.name());
            assert_eq!(entry["stability"], m.stability());
            assert_eq!(entry["summary"], m.summary());
        }
    }

    #[test]
    fn every_menu_preset_loads() {
        for name in preset_menu() {
            assert!(softstep::presets::preset(&name).is_some(), "{name}");
        }
    }
}
