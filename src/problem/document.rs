//! A problem's document and dotted paths into it (docs/problem-file.md):
//! `payload.mass_ratio`, `links.2.length_m` (list indices 1-based),
//! `torques.*.profile` (every entry at once). A sweep's or study's variant
//! is a copy of the parsed document with its keys set, validated exactly
//! like a file of its own, so a variant can never be something a file
//! could not.

use std::path::Path;

use toml::de::{DeString, DeTable, DeValue};
use toml::{Spanned, Table, Value};

use super::Problem;
use super::error::InputError;

/// The segments of a dotted path to a key of the problem; it may not start
/// with one of `reserved` (the study sections themselves).
pub fn parse_path<'a>(path: &'a str, reserved: &[&str]) -> Result<Vec<&'a str>, String> {
    let segments: Vec<&str> = path.split('.').collect();
    let first = segments.first().copied().unwrap_or("");
    if segments.iter().any(|s| s.is_empty()) || reserved.contains(&first) {
        return Err(format!(
            "must be a dotted path to a key of the problem, got {path:?}"
        ));
    }
    Ok(segments)
}

/// A problem's document parsed, borrowing every key and value from its text.
type Parsed<'a> = DeTable<'a>;

self_cell::self_cell!(
    /// TOML text and its parse, kept together.
    struct ParsedText {
        owner: String,
        #[covariant]
        dependent: Parsed,
    }
);

/// A problem without its study sections, as TOML text and its parse: the
/// base of every variant. A variant is a copy of the parse with its keys
/// set, validated as a file of its own would be, without writing and
/// re-reading any text.
#[derive(Clone)]
pub struct Document {
    parsed: std::sync::Arc<ParsedText>,
}

impl std::fmt::Debug for Document {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Document").field("text", &self.text()).finish()
    }
}

impl PartialEq for Document {
    fn eq(&self, other: &Self) -> bool {
        self.text() == other.text()
    }
}

impl Document {
    /// `document` as the base of variants.
    pub fn new(document: &Table) -> Result<Self, String> {
        let text = toml::to_string(document).map_err(|e| format!("does not write as TOML: {e}"))?;
        let parsed = ParsedText::try_new(text, |t| DeTable::parse(t).map(Spanned::into_inner))
            .map_err(|e| format!("does not parse back: {}", e.message()))?;
        Ok(Self {
            parsed: std::sync::Arc::new(parsed),
        })
    }

    fn text(&self) -> &str {
        self.parsed.borrow_owner()
    }

    /// The problem with each `(path, value)` set, validated; `file` names
    /// it in errors.
    pub fn variant(&self, file: &Path, values: &[(&[&str], &Value)]) -> Result<Problem, VariantError> {
        let literals: Vec<String> = values.iter().map(|(_, v)| v.to_string()).collect();
        let table = self.set(values, &literals)?;
        let again = || self.set(values, &literals).ok();
        Problem::from_document(file, self.text(), table, again).map_err(VariantError::Invalid)
    }

    /// The text of the problem with each `(path, value)` set.
    pub fn variant_text(&self, values: &[(&[&str], &Value)]) -> Result<String, String> {
        let literals: Vec<String> = values.iter().map(|(_, v)| v.to_string()).collect();
        let table = self.set(values, &literals).map_err(|e| e.to_string())?;
        let len = self.text().len();
        let de = toml::de::Deserializer::from(Spanned::new(0..len, table));
        let doc = <Table as serde::Deserialize>::deserialize(de).map_err(|e| e.to_string())?;
        toml::to_string(&doc).map_err(|e| format!("the variant does not write as TOML: {e}"))
    }

    /// The parsed text with each value, given as its TOML literal, set.
    fn set<'a>(
        &'a self,
        values: &[(&'a [&'a str], &Value)],
        literals: &'a [String],
    ) -> Result<DeTable<'a>, VariantError> {
        let unparsed =
            |e: toml::de::Error| VariantError::Path(format!("does not parse back: {}", e.message()));
        let mut table = self.parsed.borrow_dependent().clone();
        for ((path, _), literal) in values.iter().zip(literals) {
            let value = DeValue::parse(literal).map_err(unparsed)?.into_inner();
            set(&mut table, path, value).map_err(VariantError::Path)?;
        }
        Ok(table)
    }
}

/// Why a variant is not a problem.
#[derive(Debug, thiserror::Error)]
pub enum VariantError {
    /// A path that does not fit the document (a list index out of range).
    #[error("{0}")]
    Path(String),
    #[error("{}: {}", .0.key, .0.message)]
    Invalid(InputError),
}

/// Sets the value at `path` in `doc`, creating missing tables; `*` stands
/// for every entry of a list.
fn set<'a>(doc: &mut DeTable<'a>, path: &[&'a str], value: DeValue<'a>) -> Result<(), String> {
    let Some((head, rest)) = path.split_first() else {
        return Err("the path is empty".into());
    };
    let key = Spanned::new(0..0, DeString::Borrowed(*head));
    if rest.is_empty() {
        // Keep the span of the value it replaces: errors point at the key.
        let span = doc.get(*head).map_or(0..0, |v| v.span());
        doc.insert(key, Spanned::new(span, value));
        return Ok(());
    }
    let entry = doc
        .entry(key)
        .or_insert_with(|| Spanned::new(0..0, DeValue::Table(DeTable::new())));
    set_in(entry.get_mut(), head, rest, value)
}

fn set_in<'a>(
    node: &mut DeValue<'a>,
    name: &str,
    path: &[&'a str],
    value: DeValue<'a>,
) -> Result<(), String> {
    match node {
        DeValue::Table(t) => set(t, path, value),
        DeValue::Array(items) => {
            let Some((index, rest)) = path.split_first() else {
                return Err(format!("{name} is a list: the path ends before its index"));
            };
            let targets: Vec<usize> = if *index == "*" {
                (0..items.len()).collect()
            } else {
                match index.parse::<usize>() {
                    Ok(k) if (1..=items.len()).contains(&k) => vec![k - 1],
                    _ => {
                        return Err(format!(
                            "{name} has {} entries (1-based), got index {index:?}",
                            items.len()
                        ));
                    }
                }
            };
            for k in targets {
                let item = &mut (**items)[k];
                match (item.get_ref().is_table(), rest.is_empty()) {
                    // A list of values (e.g. pose_rad.2): the entry itself.
                    (true, true) => {
                        return Err(format!("{name}.{index} names a list entry, not a key in it"));
                    }
                    (false, true) => *item = Spanned::new(item.span(), value.clone()),
                    (_, false) => set_in(item.get_mut(), name, rest, value.clone())?,
                }
            }
            Ok(())
        }
        _ => Err(format!(
            "{name} is a value, not a table or list: cannot set {}",
            path.join(".")
        )),
    }
}

/// Checks that `segments` name a key of the problem file's schema: a
/// typo is an input error before any run, not a failed row per variant.
pub fn names_a_key(schema: &serde_json::Value, segments: &[&str]) -> Result<(), String> {
    walk(schema, segments).map(|_| ())
}

/// Whether `segments` name a list of tables (`[[links]]`).
pub fn names_a_list_of_tables(schema: &serde_json::Value, segments: &[&str]) -> bool {
    let entry: Vec<&str> = segments.iter().copied().chain(["1"]).collect();
    walk(schema, &entry).is_ok_and(|nodes| {
        nodes
            .iter()
            .flat_map(|n| alternatives(&schema["$defs"], n))
            .any(|n| n.get("properties").is_some())
    })
}

/// The schema nodes that `segments` lead to, or why they name no key.
fn walk<'a>(schema: &'a serde_json::Value, segments: &[&str]) -> Result<Vec<&'a serde_json::Value>, String> {
    let defs = &schema["$defs"];
    let mut nodes = vec![schema];
    let mut walked = String::new();
    for seg in segments {
        let is_index = *seg == "*" || seg.parse::<usize>().is_ok();
        let next: Vec<&serde_json::Value> = nodes
            .iter()
            .flat_map(|n| alternatives(defs, n))
            .filter_map(|n| {
                if is_index {
                    n.get("items")
                } else {
                    n.get("properties").and_then(|p| p.get(*seg))
                }
            })
            .collect();
        if next.is_empty() {
            let here = if walked.is_empty() {
                "the problem file".to_string()
            } else {
                walked.clone()
            };
            let known: Vec<&String> = nodes
                .iter()
                .flat_map(|n| alternatives(defs, n))
                .filter_map(|n| n.get("properties").and_then(|p| p.as_object()))
                .flat_map(|o| o.keys())
                .collect();
            return Err(if is_index {
                format!("{here} is not a list: cannot take entry {seg:?}")
            } else if known.is_empty() {
                format!("{here} is a value, not a table: it has no key {seg:?}")
            } else {
                let known: Vec<&str> = known.iter().map(|k| k.as_str()).collect();
                format!("{here} has no key {seg:?} (it has: {})", known.join(", "))
            });
        }
        if !walked.is_empty() {
            walked.push('.');
        }
        walked.push_str(seg);
        nodes = next;
    }
    Ok(nodes)
}

/// What a schema node may be: itself with `$ref`s followed, or each of its
/// `anyOf` alternatives (a keyword or a table, a value or null).
fn alternatives<'a>(defs: &'a serde_json::Value, node: &'a serde_json::Value) -> Vec<&'a serde_json::Value> {
    if let Some(r) = node.get("$ref").and_then(|r| r.as_str()) {
        return alternatives(defs, &defs[r.trim_start_matches("#/$defs/")]);
    }
    match node.get("anyOf").and_then(|a| a.as_array()) {
        Some(alts) => alts.iter().flat_map(|a| alternatives(defs, a)).collect(),
        None => vec![node],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::raw::RawProblem;

    /// Keys behind a keyword-or-table choice are found; a typo lists the
    /// keys that exist.
    #[test]
    fn paths_are_checked_against_the_schema() {
        let schema = serde_json::to_value(schemars::schema_for!(RawProblem)).unwrap();
        for ok in [
            "links.1.section.tube_wall_m",
            "optimization.parametrization.bspline",
            "torques.*.profile",
            "pose_rad.2",
            "simulation.newmark.beta",
        ] {
            let segments: Vec<&str> = ok.split('.').collect();
            assert_eq!(names_a_key(&schema, &segments), Ok(()), "{ok}");
        }
        let e = names_a_key(&schema, &["payload", "mas_ratio"]).unwrap_err();
        assert!(
            e.contains("payload has no key \"mas_ratio\"") && e.contains("mass_ratio"),
            "{e}"
        );
        let e = names_a_key(&schema, &["links", "1", "length_m", "x"]).unwrap_err();
        assert!(e.contains("is a value"), "{e}");
    }
}
