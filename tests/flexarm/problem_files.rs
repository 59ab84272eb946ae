//! Problem files written by flexarm read back to the same problem.

use std::path::Path;

use flexarm::problem::{Problem, to_toml};

/// Every study in problems/ survives a write and a read unchanged (apart
/// from the optimization and sweep studies, which a written file does not carry).
#[test]
fn written_problem_files_read_back_identically() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems");
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let p = Problem::load(&path).unwrap();
        let text = to_toml(&p);
        let back = Problem::parse(Path::new("back.toml"), &text).unwrap();
        let expected = Problem {
            optimization: None,
            pareto: None,
            sweep: None,
            study: None,
            ..p
        };
        assert_eq!(back, expected, "{}:\n{text}", path.display());
    }
}

/// `flexarm schema` is a JSON Schema that every shipped problem file
/// satisfies, and that rejects an unknown key and a wrong type.
#[test]
fn every_problem_file_validates_against_the_schema() {
    let schema: serde_json::Value = serde_json::from_str(&flexarm::problem::json_schema()).unwrap();
    let validator = jsonschema::validator_for(&schema).unwrap();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems");
    let mut checked = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let value: toml::Value = toml::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let json = serde_json::to_value(value).unwrap();
        let errors: Vec<String> = validator.iter_errors(&json).map(|e| e.to_string()).collect();
        assert!(errors.is_empty(), "{}: {errors:?}", path.display());
        checked += 1;
    }
    assert!(checked >= 9);
    let bad: serde_json::Value = serde_json::json!({"links": [{"length_m": 1.0, "elements": 2,
        "youngs_modulus_pa": 1.0, "density_kg_m3": 1.0, "diameter_m": 0.01, "colour": "red"}]});
    assert!(!validator.is_valid(&bad), "unknown keys are rejected");
    let bad = serde_json::json!({"links": [{"length_m": "long", "elements": 2,
        "youngs_modulus_pa": 1.0, "density_kg_m3": 1.0}]});
    assert!(!validator.is_valid(&bad), "wrong types are rejected");
    let bad = serde_json::json!({"links": [], "torques": [{"profile": "square"}]});
    assert!(!validator.is_valid(&bad), "unknown profiles are rejected");
}
