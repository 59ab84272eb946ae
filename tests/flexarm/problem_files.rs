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
            sweep: None,
            ..p
        };
        assert_eq!(back, expected, "{}:\n{text}", path.display());
    }
}
