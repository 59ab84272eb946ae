//! What the commands print for a person: aligned tables, numbers in plain
//! notation (20.022 Hz, 2.10 µm), never exponent notation.

/// A table whose columns are padded to their widest cell: the first
/// column left-aligned, the others right-aligned.
#[derive(Debug, Clone, Default)]
pub struct TextTable {
    rows: Vec<Vec<String>>,
}

impl TextTable {
    pub fn new<S: ToString>(header: &[S]) -> Self {
        Self {
            rows: vec![header.iter().map(ToString::to_string).collect()],
        }
    }

    pub fn row(&mut self, cells: Vec<String>) {
        self.rows.push(cells);
    }

    /// The table, each line indented by two spaces.
    pub fn render(&self) -> String {
        let columns = self.rows.iter().map(Vec::len).max().unwrap_or(0);
        let width = |c: usize| {
            self.rows
                .iter()
                .filter_map(|r| r.get(c))
                .map(|s| s.chars().count())
                .max()
                .unwrap_or(0)
        };
        let widths: Vec<usize> = (0..columns).map(width).collect();
        let mut out = String::new();
        for r in &self.rows {
            out.push(' ');
            for (c, cell) in r.iter().enumerate() {
                let pad = widths[c] - cell.chars().count();
                out.push(' ');
                if c == 0 {
                    out.push_str(cell);
                    out.push_str(&" ".repeat(pad));
                } else {
                    out.push_str(&" ".repeat(pad + 1));
                    out.push_str(cell);
                }
            }
            out.truncate(out.trim_end().len());
            out.push('\n');
        }
        out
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

/// Decimal exponents printed in plain notation; scientific outside.
const PLAIN_MIN_EXPONENT: i64 = -12;
const PLAIN_MAX_EXPONENT: i64 = 15;

/// `x` in `unit` scaled by an SI prefix so that 1 ≤ |mantissa| < 1000,
/// with `significant` digits: `si(2.1e-6, "m", 3)` is `2.10 µm`.
pub fn si(x: f64, unit: &str, significant: usize) -> String {
    if !x.is_finite() || x == 0.0 {
        return format!("{} {unit}", plain(x, significant));
    }
    let exponent = ((x.abs().log10().floor() as i32).div_euclid(3) * 3).clamp(-12, 6);
    let prefix = crate::report::SI_PREFIXES
        .iter()
        .find(|p| p.0 == exponent)
        .map_or("", |p| p.1);
    let mantissa = x / 10f64.powi(exponent);
    let magnitude = mantissa.abs().log10().floor() as i64;
    let decimals = (significant as i64 - 1 - magnitude).clamp(0, 12) as usize;
    format!("{mantissa:.decimals$} {prefix}{unit}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_plainly() {
        assert_eq!(plain(20.022_18, 5), "20.022");
        assert_eq!(plain(-0.858_4, 3), "-0.858");
        // Extreme magnitudes stay readable.
        assert_eq!(plain(1.166_326e150, 8), "1.1663260e150");
        assert_eq!(plain(-2.5e-14, 3), "-2.50e-14");
        assert_eq!(plain(1234.6, 3), "1235");
        assert_eq!(si(2.1e-6, "m", 3), "2.10 µm");
        assert_eq!(si(-5.5e-5, "m", 2), "-55 µm");
        assert_eq!(si(0.0, "m", 3), "0 m");
        assert_eq!(si(0.317, "rad", 3), "317 mrad");
    }

    #[test]
    fn columns_align() {
        let mut t = TextTable::new(&["mode", "freq_hz"]);
        t.row(vec!["1".into(), "20.022".into()]);
        t.row(vec!["10".into(), "1234.5".into()]);
        let s = t.render();
        let lines: Vec<&str> = s.lines().collect();
        assert_eq!(lines[0], "  mode  freq_hz");
        assert_eq!(lines[1], "  1      20.022");
        assert_eq!(lines[2], "  10     1234.5");
    }
}
