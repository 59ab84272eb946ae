//! `[sweep]` (docs/problem-file.md): one full problem per value, each a
//! variant of the problem's document (`document.rs`) with the swept key set.

use std::path::Path;

use toml::{Spanned, Table, Value};

use super::Problem;
use super::check::Checker;
use super::document::{Document, VariantError, parse_path};
use super::error::InputError;
use super::raw::RawSweep;
use crate::number::Num;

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
            Self::Number(x) => write!(f, "{}", Num(*x)),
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
