//! `[sweep]` (docs/problem-file.md): one full problem per value. Each variant is the
//! problem file's own TOML with the swept key set, validated exactly like a
//! file of its own, so a variant can never be something a file could not.
//!
//! Paths are dotted, list indices 1-based: `payload.mass_ratio`,
//! `links.2.length_m`, `torques.*.profile` (every actuator at once).

use std::path::Path;

use toml::de::{DeString, DeTable, DeValue};
use toml::{Spanned, Table, Value};

use super::Problem;
use super::check::Checker;
use super::error::InputError;
use super::raw::RawSweep;

/// One swept value as written.
#[derive(Debug, Clone, PartialEq)]
pub enum SweepValue {
    Number(f64),
    Text(String),
}

impl serde::Serialize for SweepValue {
    /// A number as a JSON number, text as a string.
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::Number(x) => s.serialize_f64(*x),
            Self::Text(t) => s.serialize_str(t),
        }
    }
}

/// Longest folder name of a sweep run, in bytes (most file systems take 255).
const FOLDER_MAX_BYTES: usize = 255;

/// The folder of run `i` (0-based): its 1-based index and value, safe
/// characters only.
pub fn sweep_folder(i: usize, value: &SweepValue) -> String {
    let v: String = value
        .to_string()
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("{:02}-{v}", i + 1)
}

impl std::fmt::Display for SweepValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Number(x) => write!(f, "{x}"),
            Self::Text(s) => write!(f, "{s}"),
        }
    }
}

/// What each run of a sweep does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweepRun {
    /// Modes and the response (the default).
    Simulate,
    /// The `[optimization]`, then the optimized design's response.
    Optimize,
}

/// A validated sweep: the parameter, its values and one problem per value.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    pub run: SweepRun,
    pub parameter: String,
    pub values: Vec<SweepValue>,
    pub variants: Vec<Problem>,
}

impl Sweep {
    /// Whether every value is a number (a metrics-vs-value plot makes sense).
    pub fn is_numeric(&self) -> bool {
        self.values.iter().all(|v| matches!(v, SweepValue::Number(_)))
    }
}

/// Builds and validates every variant of `raw` over the file's `text`;
/// `optimizes` is whether the file has an `[optimization]`.
pub fn sweep(
    c: &Checker,
    path: &Path,
    text: &str,
    raw: &Spanned<RawSweep>,
    optimizes: bool,
) -> Result<Sweep, InputError> {
    let r = raw.get_ref();
    let run = match r.run.as_ref() {
        None => SweepRun::Simulate,
        Some(s) => match s.get_ref().as_str() {
            "simulate" => SweepRun::Simulate,
            "optimize" if optimizes => SweepRun::Optimize,
            "optimize" => {
                let msg = "is \"optimize\", which needs an [optimization] section";
                return Err(c.error(s.span(), "sweep.run", msg));
            }
            other => {
                let msg = format!("must be \"simulate\" or \"optimize\", got {other:?}");
                return Err(c.error(s.span(), "sweep.run", msg));
            }
        },
    };
    let parameter = r.parameter.get_ref().clone();
    let mut document: Table = text
        .parse()
        .map_err(|_| c.error(raw.span(), "sweep", "the file does not parse as a table"))?;
    document.remove("sweep");
    let base = Document::new(&document).map_err(|msg| c.error(raw.span(), "sweep", msg))?;
    if r.values.get_ref().is_empty() {
        return Err(c.error(
            r.values.span(),
            "sweep.values",
            "needs at least one value, got none",
        ));
    }
    let segments = parse_path(&parameter, &["sweep"])
        .map_err(|msg| c.error(r.parameter.span(), "sweep.parameter", msg))?;
    let mut values = Vec::new();
    let mut variants = Vec::new();
    for (i, v) in r.values.get_ref().iter().enumerate() {
        let key = format!("sweep.values[{}]", i + 1);
        let value = match v.get_ref() {
            Value::Float(x) => SweepValue::Number(*x),
            Value::Integer(n) => SweepValue::Number(*n as f64),
            Value::String(s) => SweepValue::Text(s.clone()),
            other => {
                let msg = format!("must be a number or a string, got {}", other.type_str());
                return Err(c.error(v.span(), &key, msg));
            }
        };
        let folder = sweep_folder(i, &value);
        if folder.len() > FOLDER_MAX_BYTES {
            let msg = format!(
                "gives the run folder name {}…, {} bytes long; at most {FOLDER_MAX_BYTES} allowed",
                &folder[..32],
                folder.len()
            );
            return Err(c.error(v.span(), &key, msg));
        }
        let variant = base
            .variant(path, &[(&segments, v.get_ref())])
            .map_err(|e| match e {
                VariantError::Path(msg) => c.error(r.parameter.span(), "sweep.parameter", msg),
                VariantError::Invalid(e) => {
                    let msg = format!(
                        "{parameter} = {value} gives an invalid problem: {}: {}",
                        e.key, e.message
                    );
                    c.error(v.span(), &key, msg)
                }
            })?;
        values.push(value);
        variants.push(variant);
    }
    Ok(Sweep {
        run,
        parameter,
        values,
        variants,
    })
}

/// The segments of a dotted path to a key of the problem; it may not start
/// with one of `reserved` (the study sections themselves).
pub(super) fn parse_path<'a>(path: &'a str, reserved: &[&str]) -> Result<Vec<&'a str>, String> {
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
    let (head, rest) = path.split_first().expect("a path has a segment");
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
            let (index, rest) = path.split_first().expect("a path has a segment");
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
