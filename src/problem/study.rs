//! `[study]` (docs/studies.md): many variants of one problem, numbered from
//! 0 in design order. A variant is a copy of the problem's parsed document
//! with each parameter's key set (`document.rs`), validated exactly like a
//! file of its own; it is built on demand from its number, so a study of
//! millions of variants holds none of them in memory.

use std::path::{Path, PathBuf};

use toml::{Spanned, Table, Value};

use super::Problem;
use super::check::{Allowed, Checker};
use super::document::{Document, VariantError, names_a_key, parse_path};
use super::error::InputError;
use super::raw::{RawStudy, RawStudyParameter, schema};
use super::sampling::{normal_quantile, stratum, unit};
use crate::number::Num;

/// Most variants a study may have: far beyond what one cluster runs in a
/// day (10⁸ `modes` runs of the seed arm are ~3 CPU-days), small enough
/// that a typo such as `samples = 1e12` is refused before any run.
pub const MAX_VARIANTS: u64 = 100_000_000;

/// What each variant runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum StudyRun {
    Modes,
    Simulate,
    Static,
    Optimize,
}

impl StudyRun {
    /// The command each variant runs, as written in the file.
    pub fn name(self) -> &'static str {
        match self {
            Self::Modes => "modes",
            Self::Simulate => "simulate",
            Self::Static => "static",
            Self::Optimize => "optimize",
        }
    }
}

/// How the variants are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Design {
    /// All combinations of the listed values, the last parameter fastest.
    Grid,
    /// `samples` variants; each parameter's probability range cut into
    /// `samples` strata, each stratum drawn once.
    LatinHypercube,
    /// `samples` independent draws.
    MonteCarlo,
}

/// The values one parameter takes.
#[derive(Debug, Clone, PartialEq)]
pub enum Distribution {
    /// Grid values (a `range` is expanded to its values).
    Values(Vec<Value>),
    Uniform {
        low: f64,
        high: f64,
    },
    Normal {
        mean: f64,
        sd: f64,
    },
}

impl Distribution {
    /// The value at probability `u` in (0, 1) (sampled designs).
    fn quantile(&self, u: f64) -> f64 {
        match self {
            Self::Uniform { low, high } => low + (high - low) * u,
            Self::Normal { mean, sd } => mean + sd * normal_quantile(u),
            Self::Values(_) => unreachable!("grid values are not sampled"),
        }
    }
}

/// One varied key.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyParameter {
    /// The dotted path as written (`links.2.length_m`).
    pub path: String,
    pub distribution: Distribution,
}

/// A validated study; its variants are built from their numbers. The
/// design, its parameters and the variant count are read-only: validation
/// made them agree (a grid lists values, a sampled design has
/// distributions).
#[derive(Debug, Clone, PartialEq)]
pub struct Study {
    pub run: StudyRun,
    pub seed: u64,
    design: Design,
    parameters: Vec<StudyParameter>,
    /// How many variants: the grid's combinations or `samples`.
    variants: u64,
    /// The problem without `[study]` and `[sweep]`: every variant's base.
    document: Document,
    /// The problem file, named in a variant's errors.
    file: PathBuf,
}

impl Study {
    pub fn design(&self) -> Design {
        self.design
    }

    pub fn parameters(&self) -> &[StudyParameter] {
        &self.parameters
    }

    pub fn variants(&self) -> u64 {
        self.variants
    }

    /// The problem file, named in a variant's errors.
    pub fn file(&self) -> &Path {
        &self.file
    }

    /// The parameters' values of variant `i`, in parameter order.
    pub fn values(&self, i: u64) -> Vec<Value> {
        assert!(i < self.variants, "variant {i} of {}", self.variants);
        match self.design {
            Design::Grid => {
                let mut rest = i;
                let mut values = vec![Value::Boolean(false); self.parameters.len()];
                for (k, p) in self.parameters.iter().enumerate().rev() {
                    let Distribution::Values(list) = &p.distribution else {
                        unreachable!("a grid lists its values")
                    };
                    let n = list.len() as u64;
                    values[k] = list[(rest % n) as usize].clone();
                    rest /= n;
                }
                values
            }
            Design::MonteCarlo => (0..self.parameters.len())
                .map(|k| {
                    Value::Float(
                        self.parameters[k]
                            .distribution
                            .quantile(unit(self.seed, i, k as u64)),
                    )
                })
                .collect(),
            Design::LatinHypercube => (0..self.parameters.len())
                .map(|k| {
                    let s = stratum(self.seed, k as u64, i, self.variants);
                    let u = (s as f64 + unit(self.seed, i, k as u64)) / self.variants as f64;
                    Value::Float(self.parameters[k].distribution.quantile(u))
                })
                .collect(),
        }
    }

    /// The TOML text of variant `i` (runnable as a problem file of its own),
    /// renamed to `name` if given.
    pub fn variant_text(&self, i: u64, name: Option<&str>) -> Result<String, String> {
        let values = self.values(i);
        let paths = self.paths();
        let mut assignments = self.assignments(&paths, &values);
        let renamed = name.map(|n| Value::String(n.to_string()));
        if let Some(n) = &renamed {
            assignments.push((&["name"], n));
        }
        self.document.variant_text(&assignments)
    }

    /// Variant `i` validated, or why it is not a valid problem (one line:
    /// the values, the key and the reason).
    pub fn variant(&self, i: u64) -> Result<Problem, String> {
        let values = self.values(i);
        let paths = self.paths();
        self.document
            .variant(&self.file, &self.assignments(&paths, &values))
            .map_err(|e| match e {
                VariantError::Path(e) => e,
                VariantError::Invalid(e) => {
                    let values: Vec<String> = self
                        .parameters
                        .iter()
                        .zip(&values)
                        .map(|(p, v)| format!("{} = {}", p.path, display(v)))
                        .collect();
                    format!(
                        "{} gives an invalid problem: {}: {}",
                        values.join(", "),
                        e.key,
                        e.message
                    )
                }
            })
    }

    /// Each parameter's path as segments.
    fn paths(&self) -> Vec<Vec<&str>> {
        self.parameters
            .iter()
            .map(|p| p.path.split('.').collect())
            .collect()
    }

    fn assignments<'a>(
        &self,
        paths: &'a [Vec<&'a str>],
        values: &'a [Value],
    ) -> Vec<(&'a [&'a str], &'a Value)> {
        paths.iter().map(Vec::as_slice).zip(values).collect()
    }
}

/// A value as the study shows it: numbers in shortest round-trip form
/// ([`Num`]), strings unquoted.
pub fn display(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        Value::Float(x) => Num(*x).to_string(),
        other => other.to_string(),
    }
}

/// Validates `[study]` of the problem file `text`; `problem` is the rest
/// of the file, already validated.
pub fn study(
    c: &Checker,
    file: &Path,
    text: &str,
    raw: &Spanned<RawStudy>,
    problem: &Problem,
) -> Result<Study, InputError> {
    let r = raw.get_ref();
    let run = match r.run.as_ref() {
        None => StudyRun::Simulate,
        Some(s) => match s.get_ref().as_str() {
            "modes" => StudyRun::Modes,
            "simulate" => StudyRun::Simulate,
            "static" => StudyRun::Static,
            "optimize" => StudyRun::Optimize,
            other => {
                let msg = format!(
                    "must be one of \"modes\", \"simulate\", \"static\", \"optimize\", got {other:?}"
                );
                return Err(c.error(s.span(), "study.run", msg));
            }
        },
    };
    let run_span = r.run.as_ref().map_or(raw.span(), |s| s.span());
    if run == StudyRun::Static && problem.gravity_m_s2 == 0.0 {
        let msg = "is \"static\", which needs a load: give [gravity] acceleration_m_s2";
        return Err(c.error(run_span, "study.run", msg));
    }
    if run == StudyRun::Optimize && problem.optimization.is_none() {
        let msg = "is \"optimize\", which needs an [optimization] section";
        return Err(c.error(run_span, "study.run", msg));
    }
    let design = match r.design.as_ref() {
        None => Design::Grid,
        Some(s) => match s.get_ref().as_str() {
            "grid" => Design::Grid,
            "latin-hypercube" => Design::LatinHypercube,
            "monte-carlo" => Design::MonteCarlo,
            other => {
                let msg =
                    format!("must be one of \"grid\", \"latin-hypercube\", \"monte-carlo\", got {other:?}");
                return Err(c.error(s.span(), "study.design", msg));
            }
        },
    };
    let seed = match r.seed.as_ref() {
        None => 1,
        Some(s) => c.count(s, "study.seed", Allowed::Count(0, i64::MAX))? as u64,
    };
    let params = r.parameters.get_ref();
    if params.is_empty() {
        return Err(c.error(
            r.parameters.span(),
            "study.parameters",
            "needs at least one parameter, got none",
        ));
    }
    let schema = schema();
    let mut parameters = Vec::with_capacity(params.len());
    // A grid's variants: the product of its lists' lengths.
    let mut combinations: u64 = 1;
    for (k, p) in params.iter().enumerate() {
        let key = format!("study.parameters[{}]", k + 1);
        let path = p.get_ref().path.get_ref().clone();
        let path_key = format!("{key}.path");
        if let Err(msg) =
            parse_path(&path, &["study", "sweep"]).and_then(|segments| names_a_key(&schema, &segments))
        {
            return Err(c.error(p.get_ref().path.span(), &path_key, msg));
        }
        if parameters.iter().any(|q: &StudyParameter| q.path == path) {
            let msg = format!("{path:?} is varied twice");
            return Err(c.error(p.get_ref().path.span(), &path_key, msg));
        }
        let distribution = distribution(c, &key, p, design)?;
        if let Distribution::Values(list) = &distribution {
            combinations = combinations.saturating_mul(list.len() as u64);
        }
        parameters.push(StudyParameter { path, distribution });
    }
    let variants = match design {
        Design::Grid => {
            if let Some(s) = &r.samples {
                let msg =
                    "is for latin-hypercube and monte-carlo designs; a grid has one variant per combination";
                return Err(c.error(s.span(), "study.samples", msg));
            }
            if combinations > MAX_VARIANTS {
                let msg = format!("the grid has {combinations} combinations; at most {MAX_VARIANTS} allowed");
                return Err(c.error(r.parameters.span(), "study.parameters", msg));
            }
            combinations
        }
        Design::LatinHypercube | Design::MonteCarlo => match &r.samples {
            Some(s) => c.count(s, "study.samples", Allowed::Count(1, MAX_VARIANTS as i64))? as u64,
            None => {
                let msg = "a sampled design needs `samples` (how many variants)";
                return Err(c.error(raw.span(), "study.samples", msg));
            }
        },
    };
    let mut document: Table = text
        .parse()
        .map_err(|_| c.error(raw.span(), "study", "the file does not parse as a table"))?;
    document.remove("study");
    document.remove("sweep");
    let document = Document::new(&document).map_err(|msg| c.error(raw.span(), "study", msg))?;
    Ok(Study {
        run,
        design,
        seed,
        parameters,
        variants,
        document,
        file: file.to_path_buf(),
    })
}

/// Largest grid list: a `range` of more steps than this is a typo.
const MAX_STEPS: i64 = 1_000_000;

/// The values or the distribution of parameter `key`, as the design allows.
fn distribution(
    c: &Checker,
    key: &str,
    raw: &Spanned<RawStudyParameter>,
    design: Design,
) -> Result<Distribution, InputError> {
    let p = raw.get_ref();
    let given = [
        p.values.is_some(),
        p.range.is_some(),
        p.uniform.is_some(),
        p.normal.is_some(),
    ];
    let one_of = || {
        let msg = "needs exactly one of `values`, `range` (grid), `uniform`, `normal` (latin-hypercube, monte-carlo)";
        Err(c.error(raw.span(), key, msg))
    };
    if given.iter().filter(|g| **g).count() != 1 {
        return one_of();
    }
    let grid = design == Design::Grid;
    let wrong = |span: std::ops::Range<usize>, name: &str| {
        let msg = if grid {
            format!(
                "`{name}` is for latin-hypercube and monte-carlo designs; a grid takes `values` or `range`"
            )
        } else {
            format!(
                "`{name}` is for a grid; a sampled design takes `uniform = [low, high]` or `normal = [mean, sd]`"
            )
        };
        Err(c.error(span, format!("{key}.{name}"), msg))
    };
    if let Some(v) = &p.values {
        if !grid {
            return wrong(v.span(), "values");
        }
        let list = v.get_ref();
        if list.is_empty() {
            return Err(c.error(
                v.span(),
                format!("{key}.values"),
                "needs at least one value, got none",
            ));
        }
        for (i, x) in list.iter().enumerate() {
            let ok = match x.get_ref() {
                Value::Float(f) => f.is_finite(),
                Value::Integer(_) | Value::String(_) | Value::Boolean(_) => true,
                _ => false,
            };
            if !ok {
                let msg = format!(
                    "must be a finite number, a string or a boolean, got {}",
                    x.get_ref()
                );
                return Err(c.error(x.span(), format!("{key}.values[{}]", i + 1), msg));
            }
        }
        return Ok(Distribution::Values(
            list.iter().map(|x| x.get_ref().clone()).collect(),
        ));
    }
    if let Some(r) = &p.range {
        if !grid {
            return wrong(r.span(), "range");
        }
        let rk = format!("{key}.range");
        let g = r.get_ref();
        let number = |v: &Spanned<Value>, name: &str| match v.get_ref() {
            Value::Integer(n) => Ok((*n as f64, true)),
            Value::Float(x) if x.is_finite() => Ok((*x, false)),
            other => Err(c.error(
                v.span(),
                format!("{rk}.{name}"),
                format!("must be a finite number, got {other}"),
            )),
        };
        let (from, int_from) = number(&g.from, "from")?;
        let (to, int_to) = number(&g.to, "to")?;
        let steps = c.count(&g.steps, format!("{rk}.steps"), Allowed::Count(2, MAX_STEPS))?;
        let last = (steps - 1) as f64;
        // Integer ends with an integer spacing stay integers (element counts).
        let integers = int_from && int_to && ((to - from) / last).fract() == 0.0;
        let values = (0..steps)
            .map(|k| {
                let x = if k == steps - 1 {
                    to
                } else {
                    from + (to - from) * k as f64 / last
                };
                if integers {
                    Value::Integer(x.round() as i64)
                } else {
                    Value::Float(x)
                }
            })
            .collect();
        return Ok(Distribution::Values(values));
    }
    let (span, name, pair) = match (&p.uniform, &p.normal) {
        (Some(u), _) => (u.span(), "uniform", u),
        (_, Some(n)) => (n.span(), "normal", n),
        (None, None) => return one_of(),
    };
    if grid {
        return wrong(span, name);
    }
    let k = format!("{key}.{name}");
    let xs = c.reals(pair, &k, Allowed::Finite)?;
    let [a, b] = xs[..] else {
        let shape = if name == "uniform" {
            "[low, high]"
        } else {
            "[mean, sd]"
        };
        return Err(c.error(span, &k, format!("needs two numbers {shape}, got {}", xs.len())));
    };
    if name == "uniform" {
        if a >= b {
            return Err(c.error(
                span,
                &k,
                format!("needs low < high, got [{}, {}]", Num(a), Num(b)),
            ));
        }
        Ok(Distribution::Uniform { low: a, high: b })
    } else {
        if b <= 0.0 {
            return Err(c.error(
                pair.get_ref()[1].span(),
                format!("{k}[2]"),
                format!("the sd must be > 0, got {}", Num(b)),
            ));
        }
        Ok(Distribution::Normal { mean: a, sd: b })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A variant built in the parsed document is the problem its own file
    /// would give (or the same error): numbers, integers, strings with a
    /// comma, every list entry at once, a list value itself, a key whose
    /// table the file lacks, and values that validation refuses. Every
    /// variant against its written text, and one against its file written
    /// by hand (which the setter does not produce).
    #[test]
    fn variants_equal_their_own_files() {
        let link = "[[links]]\nlength_m = 1.0\nelements = 10\nyoungs_modulus_pa = 69.0e9\ndensity_kg_m3 = 2766.7\ndiameter_m = 0.01\n";
        let text = &format!(
            "description = \"base\"\npose_rad = [0.0, 0.3]\n{link}{link}{}",
            r#"[payload]
mass_ratio = 0.02
[[torques]]
profile = "sine"
amplitude_nm = 0.2
[[torques]]
profile = "sine"
amplitude_nm = 0.04
[study]
run = "modes"
[[study.parameters]]
path = "links.*.elements"
values = [8, 12]
[[study.parameters]]
path = "links.2.length_m"
values = [0.5, -1.0]
[[study.parameters]]
path = "description"
values = ["a, b", "c"]
[[study.parameters]]
path = "pose_rad.2"
values = [0.1, 0.7]
[[study.parameters]]
path = "metrics.settle_band_m"
values = [1e-3, 2e-3]
[[study.parameters]]
path = "torques.1.profile"
values = ["sine", "bang-bang"]
"#
        );
        let problem = Problem::parse_str(text).unwrap();
        let study = problem.study.unwrap();
        assert_eq!(study.variants(), 64);
        let (mut valid, mut invalid) = (0, 0);
        for i in 0..study.variants() {
            let own = study.variant_text(i, None).unwrap();
            let expected = Problem::parse(study.file(), &own);
            match (study.variant(i), expected) {
                (Ok(a), Ok(b)) => {
                    assert_eq!(a, b, "variant {i}");
                    valid += 1;
                }
                (Err(a), Err(b)) => {
                    assert!(
                        a.ends_with(&format!("{}: {}", b.key, b.message)),
                        "variant {i}: {a}"
                    );
                    invalid += 1;
                }
                (a, b) => panic!("variant {i}: {a:?} against {b:?}"),
            }
        }
        assert_eq!((valid, invalid), (32, 32), "a negative length is refused");
        // Variant 33 (indices 1, 0, 0, 0, 0, 1: the last parameter fastest)
        // against its file written by hand.
        let base = &text[..text.find("[study]").unwrap()];
        let second = base.rfind("length_m = 1.0").unwrap();
        let own = format!(
            "{}length_m = 0.5{}[metrics]\nsettle_band_m = 1e-3\n",
            &base[..second],
            &base[second + "length_m = 1.0".len()..]
        )
        .replace("elements = 10", "elements = 12")
        .replace("\"base\"", "\"a, b\"")
        .replace("[0.0, 0.3]", "[0.0, 0.1]")
        .replacen("\"sine\"", "\"bang-bang\"", 1);
        assert_eq!(
            study.variant(33).unwrap(),
            Problem::parse(study.file(), &own).unwrap()
        );
    }

    /// A value of the wrong type names its key, as in a file of its own
    /// (the deserialization is retried with key tracking).
    #[test]
    fn a_wrongly_typed_value_names_its_key() {
        let text = "[[links]]\nlength_m = 1.0\nelements = 10\nyoungs_modulus_pa = 69.0e9\ndensity_kg_m3 = 2766.7\ndiameter_m = 0.01\n[study]\nrun = \"modes\"\n[[study.parameters]]\npath = \"links.1.elements\"\nvalues = [\"ten\"]\n";
        let study = Problem::parse_str(text).unwrap().study.unwrap();
        let own = Problem::parse(study.file(), &study.variant_text(0, None).unwrap()).unwrap_err();
        assert_eq!(own.key, "links[1].elements");
        let e = study.variant(0).unwrap_err();
        assert!(e.ends_with(&format!("{}: {}", own.key, own.message)), "{e}");
    }
}
