//! Problem files (docs/problem-file.md): TOML → raw serde structs (`raw.rs`) → a
//! validated [`Problem`] whose every value is in range. Errors name the
//! file, line, column, key, allowed range and the value found.

mod check;
mod document;
mod drives;
mod duplicate;
mod error;
mod optimization;
mod raw;
mod sampling;
mod simulation;
mod study;
mod sweep;
mod torques;
mod validate;
mod write;

use std::path::Path;

pub use error::{InputError, ProblemError, SourceMap};
pub use raw::json_schema;
pub use study::{Design, Distribution, MAX_VARIANTS, Study, StudyParameter, StudyRun, display};
pub use sweep::{Sweep, SweepRun, SweepValue, sweep_folder};
pub use validate::{MAX_ELEMENTS, MAX_MODE_COUNT};
pub use write::to_toml;

use crate::analysis::{Actuation, Simulation, TorqueProfile};
use crate::model::Arm;
use crate::number::Num;
use crate::optimize::OptimizationSettings;

/// One validated study.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// Results go to `results/<name>/`. Defaults to the file stem.
    pub name: String,
    pub description: String,
    /// The arm, lumped masses resolved to kg from the ratios in the file.
    pub arm: Arm,
    /// How many natural frequencies to report (`[modes] count`, default 6).
    pub mode_count: usize,
    /// One profile per actuator: hub, then each joint.
    pub torques: Vec<TorqueProfile>,
    /// The servos' reference moves and feed-forward (drives are in `arm`).
    pub actuation: Actuation,
    /// `[metrics] settle_band_m`: the settle band of the tips, m.
    pub settle_band_m: f64,
    /// `[gravity] acceleration_m_s2` along −Y of the base frame (0: the
    /// seed's horizontal plane).
    pub gravity_m_s2: f64,
    pub simulation: Simulation,
    /// The `[optimization]` study, when the file has one.
    pub optimization: Option<OptimizationSettings>,
    /// `[optimization] pareto`: the mass levels of a Pareto front.
    pub pareto: Option<crate::optimize::ParetoLevels>,
    /// The `[sweep]` study, every variant validated, when the file has one.
    pub sweep: Option<Sweep>,
    /// The `[study]`, when the file has one; its variants are built on demand.
    pub study: Option<Study>,
}

/// Largest problem file read, in bytes: far above any real study (the
/// finest allowed mesh written out node by node is well under 1 MiB), far
/// below what would exhaust memory (`/dev/zero` is refused at once).
pub const MAX_FILE_BYTES: u64 = 16 * 1024 * 1024;

impl Problem {
    /// Reads and validates a problem file.
    pub fn load(path: &Path) -> Result<Self, ProblemError> {
        use std::io::Read;
        let io = |source| ProblemError::Io {
            path: path.to_path_buf(),
            source,
        };
        let file = std::fs::File::open(path).map_err(io)?;
        let mut bytes = Vec::new();
        file.take(MAX_FILE_BYTES + 1)
            .read_to_end(&mut bytes)
            .map_err(io)?;
        if bytes.len() as u64 > MAX_FILE_BYTES {
            return Err(ProblemError::TooLarge {
                path: path.to_path_buf(),
                limit_bytes: MAX_FILE_BYTES,
            });
        }
        let text = match String::from_utf8(bytes) {
            Ok(text) => text,
            Err(e) => {
                let valid = e.utf8_error().valid_up_to();
                let prefix = String::from_utf8_lossy(&e.as_bytes()[..valid]).into_owned();
                let map = SourceMap::new(path, &prefix);
                let error = map.error(
                    valid..valid,
                    "(encoding)",
                    "is not valid UTF-8 (a TOML file must be)",
                );
                return Err(error.into());
            }
        };
        Ok(Self::parse(path, &text)?)
    }

    /// Validates the text of a problem file; `path` names it in errors and
    /// gives the default name.
    pub fn parse(path: &Path, text: &str) -> Result<Self, InputError> {
        let map = SourceMap::new(path, text);
        let raw: raw::RawProblem = deserialize(&map, text)?;
        validated(map, raw, path, text)
    }

    /// Validates a parsed problem document whose spans point into `text`
    /// (a study's or sweep's variant: the base text with keys replaced).
    /// `again` builds the same document once more: serde's key tracking,
    /// which names the key of a type error, costs a third of the
    /// deserialization, so it runs only after a plain attempt failed.
    pub(crate) fn from_document<'a>(
        path: &Path,
        text: &str,
        document: toml::de::DeTable<'a>,
        again: impl FnOnce() -> Option<toml::de::DeTable<'a>>,
    ) -> Result<Self, InputError> {
        let map = SourceMap::new(path, text);
        let de = |d| toml::de::Deserializer::from(toml::Spanned::new(0..text.len(), d));
        let raw: raw::RawProblem = match serde::Deserialize::deserialize(de(document)) {
            Ok(raw) => raw,
            Err(e) => match again() {
                Some(document) => deserialize_from(&map, de(document))?,
                None => return Err(located(&map, &e, "(unknown)".into())),
            },
        };
        validated(map, raw, path, text)
    }

    /// When the excitation ends: the latest torque window or move.
    pub fn excitation_end_s(&self) -> f64 {
        crate::analysis::excitation_end_s(&self.torques).max(self.actuation.end_s())
    }

    /// Validates problem text that has no file: errors name it `<text>`
    /// and the default name is `problem`.
    pub fn parse_str(text: &str) -> Result<Self, InputError> {
        Self::parse(Path::new("<text>/problem.toml"), text).map_err(|mut e| {
            e.file = "<text>".into();
            e
        })
    }
}

/// serde with the path of the failing key, located by toml's span.
fn deserialize(map: &SourceMap, text: &str) -> Result<raw::RawProblem, InputError> {
    let de = toml::de::Deserializer::parse(text).map_err(|e| {
        let span = e.span().unwrap_or(0..0);
        if e.message() == "duplicate key"
            && let Some((key, first)) = duplicate::first_definition(text, span.start)
        {
            let (line, column) = map.position(first);
            return map.error(
                span,
                &key,
                format!("defined twice (first at line {line}, column {column})"),
            );
        }
        located(map, &e, "(syntax)".into())
    })?;
    deserialize_from(map, de)
}

/// The problem of a deserialized file, validated; its name defaults to the
/// file's stem.
fn validated(map: SourceMap, raw: raw::RawProblem, path: &Path, text: &str) -> Result<Problem, InputError> {
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("problem");
    validate::problem(&check::Checker { map }, raw, stem, path, text)
}

/// [`deserialize`] of a parsed document.
fn deserialize_from(map: &SourceMap, de: toml::de::Deserializer<'_>) -> Result<raw::RawProblem, InputError> {
    serde_path_to_error::deserialize(de).map_err(|e| {
        use serde_path_to_error::Segment;
        // The key as the file names it, and its names and indices (1-based)
        // for the schema.
        let (mut key, mut segments) = (String::new(), Vec::new());
        for seg in e.path().iter() {
            match seg {
                Segment::Seq { index } => {
                    if let Some(table) = wrong_kind(&segments, true) {
                        return map.error(e.inner().span().unwrap_or(0..0), &key, table);
                    }
                    key.push_str(&format!("[{}]", index + 1));
                    segments.push((index + 1).to_string());
                }
                // Spanned<T> wraps values in a private map key: not the user's key.
                Segment::Map { key: k } if k.starts_with("$__serde_spanned_private") => {}
                Segment::Map { key: k } => {
                    if !key.is_empty() {
                        key.push('.');
                    }
                    key.push_str(k);
                    segments.push(k.clone());
                }
                Segment::Enum { variant } => key.push_str(&format!("::{variant}")),
                Segment::Unknown => key.push_str(".?"),
            }
        }
        if e.inner()
            .message()
            .starts_with("invalid type: map, expected a sequence")
            && let Some(tables) = wrong_kind(&segments, false)
        {
            return map.error(e.inner().span().unwrap_or(0..0), &key, tables);
        }
        located(
            map,
            e.inner(),
            if key.is_empty() { "(top level)".into() } else { key },
        )
    })
}

/// Why the TOML value at the key `segments` is the wrong kind, when the
/// schema wants the other: an array (`given_array`) where a table belongs
/// (serde reads a table's fields from an array too, and would complain of
/// its first entry), or a table where an array of tables belongs. `[[hub]]`
/// written for `[hub]`, `[links]` for `[[links]]`.
fn wrong_kind(segments: &[String], given_array: bool) -> Option<String> {
    let schema = raw::schema();
    let names: Vec<&str> = segments.iter().map(String::as_str).collect();
    // How to write it, for a top-level key, whose header is its name.
    let top = match names.as_slice() {
        [name] => Some(*name),
        _ => None,
    };
    if given_array {
        let entry = [names.as_slice(), &["1"]].concat();
        let table = !names.is_empty() && document::names_a_key(&schema, &entry).is_err();
        table.then(|| {
            let hint = top.map_or(String::new(), |n| format!(" (write [{n}], not [[{n}]])"));
            format!("must be a table, got an array{hint}")
        })
    } else {
        document::names_a_list_of_tables(&schema, &names).then(|| {
            let hint = top.map_or(String::new(), |n| {
                format!(" (write [[{n}]] for each entry, not [{n}])")
            });
            format!("must be an array of tables, got a table{hint}")
        })
    }
}

fn located(map: &SourceMap, e: &toml::de::Error, key: String) -> InputError {
    let span = e.span().unwrap_or(0..0);
    let mut message = toml_words(&short_floats(e.message().trim()));
    // serde sees a TOML date-time as a table.
    if message.starts_with("invalid type: table")
        && map
            .slice(span.clone())
            .trim()
            .parse::<toml::value::Datetime>()
            .is_ok()
    {
        message = message.replacen("table", "date-time", 1);
    }
    map.error(span, &key, message)
}

/// serde's names for Rust's types ("expected i64", "invalid type:
/// sequence") and struct fields in the words of a TOML file.
fn toml_words(message: &str) -> String {
    const WORDS: [(&str, &str); 13] = [
        ("unknown field `", "unknown key `"),
        ("missing field `", "missing key `"),
        ("expected f64", "expected a number"),
        ("expected i64", "expected a whole number"),
        ("expected u64", "expected a whole number"),
        ("expected usize", "expected a whole number"),
        ("expected u32", "expected a whole number"),
        ("expected a sequence", "expected an array"),
        ("invalid type: sequence", "invalid type: array"),
        ("expected a map", "expected a table"),
        ("invalid type: map", "invalid type: table"),
        ("floating point `", "float `"),
        (
            "floating-point number overflowed",
            "is beyond the largest 64-bit float (1.8e308)",
        ),
    ];
    let mut m = message.to_string();
    for (rust, toml) in WORDS {
        m = m.replace(rust, toml);
    }
    // "expected struct RawHub": a table of the file.
    if let Some(i) = m.find("expected struct ") {
        let rest = &m[i + "expected struct ".len()..];
        if rest.chars().all(|c| c.is_alphanumeric() || c == '_') {
            m.replace_range(i.., "expected a table");
        }
    }
    m
}

/// serde's message with the float it quotes ("invalid type: floating point
/// `1e300`, expected i64") shown as [`Num`] shows it: serde prints plain
/// digits, hundreds of them for 1e300.
fn short_floats(message: &str) -> String {
    const QUOTE: &str = "floating point `";
    let Some(start) = message.find(QUOTE).map(|i| i + QUOTE.len()) else {
        return message.to_string();
    };
    let Some(len) = message[start..].find('`') else {
        return message.to_string();
    };
    match message[start..start + len].parse::<f64>() {
        Ok(x) => format!("{}{}{}", &message[..start], Num(x), &message[start + len..]),
        Err(_) => message.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rust's type names in serde's messages read as TOML's.
    #[test]
    fn type_errors_speak_toml() {
        for (serde, ours) in [
            (
                "invalid type: string \"x\", expected f64",
                "invalid type: string \"x\", expected a number",
            ),
            (
                "invalid type: floating point `0.5`, expected usize",
                "invalid type: float `0.5`, expected a whole number",
            ),
            (
                "invalid type: sequence, expected a map",
                "invalid type: array, expected a table",
            ),
            (
                "invalid type: integer `5`, expected struct RawHub",
                "invalid type: integer `5`, expected a table",
            ),
            (
                "unknown field `colour`, expected one of `length_m`",
                "unknown key `colour`, expected one of `length_m`",
            ),
            ("missing field `length_m`", "missing key `length_m`"),
            (
                "unknown variant `sin`, expected one of `sine`, `bang-bang`",
                "unknown variant `sin`, expected one of `sine`, `bang-bang`",
            ),
        ] {
            assert_eq!(toml_words(serde), ours);
        }
    }
}
