//! Numbers in messages and on the console. Rust's `{}` never uses an
//! exponent, so `1e300` would print as 301 characters: [`Num`] shows a
//! number as the user would type it (the shortest digits that read back to
//! the same f64), [`plain`] a computed one to a few significant digits;
//! both switch to scientific notation where plain notation would be a wall
//! of digits or of zeros.

use std::fmt;

/// `x` shown with the shortest round-trip digits: plain for
/// 1e-5 ≤ |x| < 1e16 (and 0), scientific (`1e300`, `-2.5e-7`) beyond.
#[derive(Debug, Clone, Copy)]
pub struct Num(pub f64);

/// Decimal exponents shown in plain notation.
const TYPED_PLAIN_EXPONENTS: std::ops::Range<i32> = -5..16;

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if !x.is_finite() || x == 0.0 || TYPED_PLAIN_EXPONENTS.contains(&(x.abs().log10().floor() as i32)) {
            write!(f, "{x}")
        } else {
            write!(f, "{x:e}")
        }
    }
}

/// `x` with `significant` digits in plain decimal notation.
pub fn plain(x: f64, significant: usize) -> String {
    if !x.is_finite() {
        return x.to_string();
    }
    if x == 0.0 {
        return "0".into();
    }
    let magnitude = x.abs().log10().floor() as i64;
    // Beyond these a plain number is a wall of digits or of zeros.
    if !(PLAIN_MIN_EXPONENT..=PLAIN_MAX_EXPONENT).contains(&magnitude) {
        return format!("{:.*e}", significant.saturating_sub(1), x);
    }
    let decimals = (significant as i64 - 1 - magnitude).clamp(0, 12) as usize;
    format!("{x:.decimals$}")
}

/// [`plain`] without trailing zeros: a computed time or length shown as a
/// person would write it (`0.00325`, not `0.0032500000000000003` or
/// `0.003250`).
pub fn trimmed(x: f64, significant: usize) -> String {
    let text = plain(x, significant);
    if text.contains('.') && !text.contains('e') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

/// Decimal exponents printed in plain notation; scientific outside.
const PLAIN_MIN_EXPONENT: i64 = -12;
const PLAIN_MAX_EXPONENT: i64 = 15;

#[cfg(test)]
mod tests {
    use super::Num;

    #[test]
    fn trimmed_drops_the_zeros_a_person_would_not_write() {
        assert_eq!(super::trimmed(0.0032500000000000003, 7), "0.00325");
        assert_eq!(super::trimmed(0.003, 7), "0.003");
        assert_eq!(super::trimmed(120.0, 7), "120");
        assert_eq!(super::trimmed(1.5e-20, 3), "1.50e-20");
    }

    #[test]
    fn shortest_digits_plain_in_range_and_scientific_beyond() {
        let shown = |x: f64| Num(x).to_string();
        assert_eq!(shown(0.01), "0.01");
        assert_eq!(shown(69e9), "69000000000");
        assert_eq!(shown(-1e300), "-1e300");
        assert_eq!(shown(1e-300), "1e-300");
        assert_eq!(shown(2.5e-7), "2.5e-7");
        assert_eq!(shown(1e16), "1e16");
        assert_eq!(shown(9.5e15), "9500000000000000");
        assert_eq!(shown(0.0), "0");
        assert_eq!(shown(f64::NAN), "NaN");
        assert_eq!(shown(f64::NEG_INFINITY), "-inf");
        // Shortest round trip: the digits read back to the same number.
        for x in [0.1 + 0.2, 1.0 / 3.0, 6.02214076e23, -4.9e-324, f64::MAX] {
            assert_eq!(shown(x).parse::<f64>().ok(), Some(x));
        }
    }
}
