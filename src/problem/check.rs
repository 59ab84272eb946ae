//! Range checks on spanned values, each failing with a located error that
//! names the key, the allowed range and the value found.

use std::fmt::Display;

use toml::Spanned;

use super::error::{InputError, SourceMap};
use crate::number::Num;

/// "1 entry", "2 entries": how many a list needs.
pub fn entries(count: usize) -> String {
    match count {
        1 => "1 entry".into(),
        n => format!("{n} entries"),
    }
}

/// An allowed range for a number.
#[derive(Debug, Clone, Copy)]
pub enum Allowed {
    /// Any finite number.
    Finite,
    Positive,
    NonNegative,
    /// Closed interval [lo, hi].
    Within(f64, f64),
    /// Half-open interval (lo, hi].
    Above(f64, f64),
    /// Integer interval [lo, hi].
    Count(i64, i64),
}

impl std::fmt::Display for Allowed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Allowed::Finite => write!(f, "a finite number"),
            Allowed::Positive => write!(f, "> 0"),
            Allowed::NonNegative => write!(f, "≥ 0"),
            Allowed::Within(lo, hi) => write!(f, "in [{}, {}]", Num(*lo), Num(*hi)),
            Allowed::Above(lo, hi) => write!(f, "in ({}, {}]", Num(*lo), Num(*hi)),
            Allowed::Count(lo, hi) if *hi == i64::MAX => write!(f, "≥ {lo}"),
            Allowed::Count(lo, hi) => write!(f, "in {lo}..={hi}"),
        }
    }
}

/// The key `parent.name`, written out only when an error names it: the
/// checks of a valid file (every variant of a study) format no keys.
#[derive(Debug, Clone, Copy)]
pub struct Dotted<'a, P>(pub P, pub &'a str);

impl<P: Display> Display for Dotted<'_, P> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}.{}", self.0, self.1)
    }
}

/// The key `parent[index]` (1-based), written out only when an error names it.
#[derive(Debug, Clone, Copy)]
pub struct Indexed<P>(pub P, pub usize);

impl<P: Display> Display for Indexed<P> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}[{}]", self.0, self.1)
    }
}

/// The context of one file's checks.
pub struct Checker<'a> {
    pub map: SourceMap<'a>,
}

impl Checker<'_> {
    /// A finite number within `allowed`.
    pub fn real(&self, v: &Spanned<f64>, key: impl Display, allowed: Allowed) -> Result<f64, InputError> {
        let x = *v.get_ref();
        let ok = x.is_finite()
            && match allowed {
                Allowed::Finite => true,
                Allowed::Positive => x > 0.0,
                Allowed::NonNegative => x >= 0.0,
                Allowed::Within(lo, hi) => (lo..=hi).contains(&x),
                Allowed::Above(lo, hi) => x > lo && x <= hi,
                // Counts are integers: a real is never within one.
                Allowed::Count(..) => false,
            };
        if ok {
            Ok(x)
        } else {
            Err(self.map.error(
                v.span(),
                &key.to_string(),
                format!("must be {allowed}, got {}", Num(x)),
            ))
        }
    }

    /// An optional number, `default` when absent.
    pub fn real_or(
        &self,
        v: &Option<Spanned<f64>>,
        key: impl Display,
        allowed: Allowed,
        default: f64,
    ) -> Result<f64, InputError> {
        v.as_ref().map_or(Ok(default), |v| self.real(v, key, allowed))
    }

    /// An integer within `allowed` (a `Count`).
    pub fn count(&self, v: &Spanned<i64>, key: impl Display, allowed: Allowed) -> Result<usize, InputError> {
        let (lo, hi) = match allowed {
            Allowed::Count(lo, hi) => (lo, hi),
            _ => (i64::MIN, i64::MAX),
        };
        let x = *v.get_ref();
        if (lo..=hi).contains(&x) {
            Ok(x as usize)
        } else {
            Err(self
                .map
                .error(v.span(), &key.to_string(), format!("must be {allowed}, got {x}")))
        }
    }

    /// A list of finite numbers each within `allowed`.
    pub fn reals(
        &self,
        v: &Spanned<Vec<Spanned<f64>>>,
        key: impl Display,
        allowed: Allowed,
    ) -> Result<Vec<f64>, InputError> {
        v.get_ref()
            .iter()
            .enumerate()
            .map(|(i, x)| self.real(x, Indexed(&key, i + 1), allowed))
            .collect()
    }

    /// A list with one entry per actuator (hub, then each joint).
    pub fn per_actuator<T>(
        &self,
        v: &Spanned<Vec<T>>,
        key: &str,
        actuators: usize,
    ) -> Result<(), InputError> {
        let found = v.get_ref().len();
        if found == actuators {
            Ok(())
        } else {
            let msg = format!("needs {} (hub, then each joint), got {found}", entries(actuators));
            Err(self.map.error(v.span(), key, msg))
        }
    }

    /// An error at `span` about `key`.
    pub fn error(
        &self,
        span: std::ops::Range<usize>,
        key: impl Display,
        message: impl Into<String>,
    ) -> InputError {
        self.map.error(span, &key.to_string(), message)
    }
}
