//! What the commands print for a person: aligned tables, numbers in plain
//! notation (20.022 Hz, 2.10 µm); exponent notation only for magnitudes
//! that would otherwise be a wall of digits or of zeros.

pub use crate::number::plain;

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

/// `x` in `unit` scaled by an SI prefix so that 1 ≤ |mantissa| < 1000,
/// with `significant` digits: `si(2.1e-6, "m", 3)` is `2.10 µm`.
pub fn si(x: f64, unit: &str, significant: usize) -> String {
    if !x.is_finite() || x == 0.0 {
        return format!("{} {unit}", plain(x, significant));
    }
    let exponent = ((x.abs().log10().floor() as i32).div_euclid(3) * 3).clamp(-12, 6);
    let mantissa = x / 10f64.powi(exponent);
    // Far beyond the prefixes: plain notation.
    if !(1e-3..1e6).contains(&mantissa.abs()) {
        return format!("{} {unit}", plain(x, significant));
    }
    let prefix = crate::report::SI_PREFIXES
        .iter()
        .find(|p| p.0 == exponent)
        .map_or("", |p| p.1);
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
        // Beyond the prefixes: plain, then scientific notation.
        assert_eq!(si(-5.07e300, "rad", 4), "-5.070e300 rad");
        assert_eq!(si(2.5e9, "Pa", 3), "2500 MPa");
        assert_eq!(si(3e-20, "m", 2), "3.0e-20 m");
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
