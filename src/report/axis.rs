//! Axis ticks: round positions covering a range, and their labels in a
//! unit scaled by an SI prefix.

use super::plot::Axis;

/// Round tick positions covering `range` (at least two).
pub(super) fn ticks((lo, hi): (f64, f64)) -> Vec<f64> {
    let (lo, hi) = if !lo.is_finite() || !hi.is_finite() {
        (0.0, 1.0)
    } else if hi - lo <= 1e-12 * lo.abs().max(hi.abs()) || hi - lo < f64::MIN_POSITIVE {
        let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        (lo - pad, hi + pad)
    } else {
        (lo, hi)
    };
    let raw = (hi - lo) / 5.0;
    // A span beyond f64's range (e.g. ±1e308) gets the widest ticks there are.
    if !raw.is_finite() {
        return vec![-f64::MAX, 0.0, f64::MAX];
    }
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|&st| st >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).floor();
    let last = (hi / step).ceil();
    let count = ((last - first) as usize).clamp(1, 20);
    (0..=count).map(|i| (first + i as f64) * step).collect()
}

/// Tick labels in a unit scaled by an SI prefix (or a power of ten for
/// unitless quantities), with as many decimals as the step needs.
pub(super) struct Scale {
    factor: f64,
    unit: String,
    decimals: usize,
}

/// SI prefixes by power of ten.
pub const SI_PREFIXES: [(i32, &str); 9] = [
    (-15, "f"),
    (-12, "p"),
    (-9, "n"),
    (-6, "µ"),
    (-3, "m"),
    (0, ""),
    (3, "k"),
    (6, "M"),
    (9, "G"),
];

impl Scale {
    pub(super) fn of(ticks: &[f64], unit: &str) -> Self {
        let big = ticks.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        // The prefix that puts the largest tick in [0.1, 100): 0.3 rad stays
        // rad, 4e-5 m becomes 40 µm, 0.02 m becomes 20 mm.
        let exponent = if big > 0.0 && big.is_finite() {
            ((big.log10() + 1.0) / 3.0).floor() as i32 * 3
        } else {
            0
        };
        let (exponent, unit) = match (unit, SI_PREFIXES.iter().find(|p| p.0 == exponent)) {
            // Units whose prefixed forms read badly stay as they are within 1e±3.
            ("-", _) | ("", _) | (_, None) if exponent == 0 => (0, unit.to_string()),
            ("-", _) | ("", _) => (exponent, format!("×1e{exponent}")),
            (u, None) => (exponent, format!("×1e{exponent} {u}")),
            (u, Some((_, p))) => (exponent, format!("{p}{u}")),
        };
        let factor = 10f64.powi(-exponent);
        let step = (ticks[1] - ticks[0]).abs() * factor;
        let decimals = if step.is_finite() && step > 0.0 {
            ((-step.log10()).ceil().max(0.0) as usize).min(6)
        } else {
            0
        };
        Self {
            factor,
            unit,
            decimals,
        }
    }

    pub(super) fn label(&self, t: f64) -> String {
        let v = t * self.factor;
        if v.abs() < 1e-9 * (10f64).powi(-(self.decimals as i32)) {
            return "0".into();
        }
        if !v.is_finite() || v.abs() >= 1e6 {
            return format!("{t:.1e}");
        }
        format!("{v:.*}", self.decimals)
    }

    pub(super) fn axis_label(&self, axis: &Axis) -> String {
        if self.unit.is_empty() || self.unit == "-" {
            axis.name.clone()
        } else {
            format!("{} ({})", axis.name, self.unit)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        let t = ticks((-0.013, 0.047));
        assert!(t[0] <= -0.013 && *t.last().unwrap() >= 0.047);
        assert!(t.len() >= 3 && t.len() <= 12);
        let step = t[1] - t[0];
        // A span of 0.06 in about five steps: 0.012 rounds up to 0.02.
        assert!((step - 0.02).abs() < 1e-15, "step {step}");
    }

    #[test]
    fn constant_empty_and_huge_series_still_get_a_range() {
        assert!(ticks((2.0, 2.0)).len() >= 2);
        assert!(ticks((f64::INFINITY, f64::NEG_INFINITY)).len() >= 2);
        assert!(ticks((-1e308, 1e308)).iter().all(|t| t.is_finite()));
        assert!(ticks((0.0, 5e-324)).len() >= 2);
    }

    #[test]
    fn ticks_of_micrometres_are_labelled_in_micrometres() {
        let t = ticks((-4e-5, 4e-5));
        let s = Scale::of(&t, "m");
        assert_eq!(s.unit, "µm");
        assert_eq!(s.label(t[t.len() - 1]), "40");
        assert_eq!(Scale::of(&ticks((0.0, 0.3)), "rad").unit, "rad");
        assert_eq!(Scale::of(&ticks((0.0, 3e-5)), "-").unit, "×1e-6");
    }
}
