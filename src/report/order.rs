//! Order statistics of a column too long to hold: radix selection on the
//! numbers' order-preserving bit patterns, 16 bits per pass over the data,
//! every wanted rank at once. A group of candidates is sorted in memory as
//! soon as it fits a fixed budget, so a column of any length takes a few
//! passes and memory that does not grow with it; a column within the
//! budget takes the one pass that also counts it.

/// Numbers held in memory at once, in all groups together (8 MB).
pub const BUDGET: usize = 1 << 20;
/// Bits of the key a pass resolves: a histogram of 2¹⁶ counts (512 kB).
const BITS: u32 = 16;

/// The key of a number: unsigned integers in the order of
/// [`f64::total_cmp`] (−0 before +0).
fn key(x: f64) -> u64 {
    let b = x.to_bits();
    if b >> 63 == 1 { !b } else { b | 1 << 63 }
}

fn from_key(k: u64) -> f64 {
    f64::from_bits(if k >> 63 == 1 { k & !(1 << 63) } else { !k })
}

/// The candidates for some of the wanted ranks: the numbers whose key
/// starts with `prefix` (its top `bits` bits), `count` of them.
struct Group {
    prefix: u64,
    bits: u32,
    count: usize,
    /// Into the wanted ranks, with each rank's place within the group.
    targets: Vec<(usize, usize)>,
    histogram: Vec<usize>,
    values: Vec<f64>,
}

impl Group {
    fn holds(&self, k: u64) -> bool {
        self.bits == 0 || k >> (64 - self.bits) == self.prefix
    }
}

/// The numbers of ranks `ranks` (0-based, ascending by
/// [`f64::total_cmp`]) among the `count` numbers that `pass` yields; each
/// call of `pass` must yield the same numbers (in any order). `first`
/// holds them all when `count` ≤ `budget`, else nothing: what the caller's
/// counting pass collected. Returns the values in the order of `ranks`.
pub fn order_statistics<E>(
    mut pass: impl FnMut(&mut dyn FnMut(f64)) -> Result<(), E>,
    count: usize,
    mut first: Vec<f64>,
    ranks: &[usize],
    budget: usize,
) -> Result<Vec<f64>, E> {
    let mut found = vec![f64::NAN; ranks.len()];
    if count <= budget && first.len() == count {
        first.sort_by(f64::total_cmp);
        for (f, &r) in found.iter_mut().zip(ranks) {
            *f = first[r];
        }
        return Ok(found);
    }
    drop(first);
    let mut groups = vec![Group {
        prefix: 0,
        bits: 0,
        count,
        targets: ranks.iter().copied().enumerate().collect(),
        histogram: Vec::new(),
        values: Vec::new(),
    }];
    while !groups.is_empty() {
        let share = budget / groups.len();
        for g in &mut groups {
            if g.count > share {
                g.histogram = vec![0; 1 << BITS];
            }
        }
        pass(&mut |x| {
            let k = key(x);
            for g in groups.iter_mut().filter(|g| g.holds(k)) {
                if g.histogram.is_empty() {
                    g.values.push(x);
                } else {
                    g.histogram[((k << g.bits) >> (64 - BITS)) as usize] += 1;
                }
            }
        })?;
        let mut next: Vec<Group> = Vec::new();
        for mut g in groups {
            if g.histogram.is_empty() {
                g.values.sort_by(f64::total_cmp);
                for &(t, r) in &g.targets {
                    found[t] = g.values[r];
                }
                continue;
            }
            for &(t, r) in &g.targets {
                // The bucket holding the group's r-th number.
                let (mut bucket, mut below) = (0, 0);
                while below + g.histogram[bucket] <= r {
                    below += g.histogram[bucket];
                    bucket += 1;
                }
                let (prefix, bits) = ((g.prefix << BITS) | bucket as u64, g.bits + BITS);
                if bits == 64 {
                    // Every number of the bucket has this key.
                    found[t] = from_key(prefix);
                } else if let Some(n) = next.iter_mut().find(|n| n.prefix == prefix && n.bits == bits) {
                    n.targets.push((t, r - below));
                } else {
                    next.push(Group {
                        prefix,
                        bits,
                        count: g.histogram[bucket],
                        targets: vec![(t, r - below)],
                        histogram: Vec::new(),
                        values: Vec::new(),
                    });
                }
            }
        }
        groups = next;
    }
    Ok(found)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every rank of columns that force each path (one pass in the
    /// budget; several passes down to 16 bits; equal numbers, which end
    /// at the full 64-bit key; ±0, negative, subnormal and huge numbers)
    /// equals the sorted column's, and the passes stay within the budget.
    #[test]
    fn ranks_equal_the_sorted_columns() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut uniform = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let narrow: Vec<f64> = (0..5000).map(|_| 20.0 + 1e-9 * uniform()).collect();
        let wide: Vec<f64> = (0..3000)
            .map(|_| (uniform() - 0.5) * 10f64.powf(600.0 * uniform() - 300.0))
            .collect();
        let mut mixed = vec![0.0, -0.0, 5e-324, -5e-324, f64::MAX, f64::MIN, 1.0, 1.0, -1.0];
        mixed.extend((0..700).map(|_| (uniform() * 4.0).floor() - 2.0));
        let equal = vec![3.25; 1000];
        for column in [narrow, wide, mixed, equal] {
            let mut sorted = column.clone();
            sorted.sort_by(f64::total_cmp);
            let ranks: Vec<usize> = (0..column.len()).step_by(7).chain([column.len() - 1]).collect();
            for budget in [column.len(), 64, 1] {
                let first = if budget >= column.len() {
                    column.clone()
                } else {
                    Vec::new()
                };
                let mut passes = 0;
                let found = order_statistics(
                    |f| {
                        passes += 1;
                        column.iter().rev().for_each(|&x| f(x));
                        Ok::<(), ()>(())
                    },
                    column.len(),
                    first,
                    &ranks,
                    budget,
                )
                .unwrap();
                for (&r, v) in ranks.iter().zip(&found) {
                    assert_eq!(v.to_bits(), sorted[r].to_bits(), "rank {r}, budget {budget}");
                }
                assert!(passes <= 4, "{passes} passes");
                assert_eq!(passes == 0, budget >= column.len());
            }
        }
    }

    #[test]
    fn keys_order_numbers_as_total_cmp() {
        let xs = [f64::MIN, -1.0, -5e-324, -0.0, 0.0, 5e-324, 1.0, f64::MAX];
        for w in xs.windows(2) {
            assert!(key(w[0]) < key(w[1]));
            assert_eq!(from_key(key(w[0])).to_bits(), w[0].to_bits());
        }
    }
}
