//! Which part of a study this process runs (docs/studies.md): `--shard K/N`
//! or a Slurm job array, whose tasks need not be numbered from 0 or 1.

use super::CommandError;

/// Shard `index` (0-based) of `count`: the variants i with i ≡ index (mod count).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Shard {
    /// 1-based, as on the command line.
    #[serde(rename = "index")]
    pub k: u64,
    pub count: u64,
}

impl Shard {
    /// The whole study.
    pub const WHOLE: Shard = Shard { k: 1, count: 1 };

    /// `--shard K/N` with 1 ≤ K ≤ N.
    pub fn parse(text: &str) -> Result<Self, CommandError> {
        let bad = || {
            CommandError::Usage(format!(
                "--shard must be K/N with whole numbers 1 ≤ K ≤ N (e.g. 2/8), got {text:?}"
            ))
        };
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (k, count): (u64, u64) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if k == 0 || k > count {
            return Err(bad());
        }
        Ok(Self { k, count })
    }

    /// The shard of `--shard`, else of a Slurm job array read through
    /// `var` (the process environment in the binary), else the whole study.
    pub fn resolve(flag: Option<&str>, var: impl Fn(&str) -> Option<String>) -> Result<Self, CommandError> {
        if let Some(text) = flag {
            return Self::parse(text);
        }
        let Some(id) = var("SLURM_ARRAY_TASK_ID") else {
            return Ok(Self::WHOLE);
        };
        let number = |name: &str, value: Option<String>| -> Result<u64, CommandError> {
            let value = value.ok_or_else(|| {
                CommandError::Usage(format!(
                    "SLURM_ARRAY_TASK_ID is set but {name} is not; pass --shard K/N"
                ))
            })?;
            value.trim().parse().map_err(|_| {
                CommandError::Usage(format!(
                    "{name} must be a whole number, got {value:?}; pass --shard K/N"
                ))
            })
        };
        let id = number("SLURM_ARRAY_TASK_ID", Some(id))?;
        let min = number("SLURM_ARRAY_TASK_MIN", var("SLURM_ARRAY_TASK_MIN"))?;
        let count = number("SLURM_ARRAY_TASK_COUNT", var("SLURM_ARRAY_TASK_COUNT"))?;
        match id.checked_sub(min) {
            Some(k0) if k0 < count => Ok(Self { k: k0 + 1, count }),
            _ => Err(CommandError::Usage(format!(
                "the Slurm array is not contiguous (task {id}, first {min}, {count} tasks): give each task --shard K/N"
            ))),
        }
    }

    /// This shard's variants of a study of `variants`, in order.
    pub fn variants(&self, variants: u64) -> impl Iterator<Item = u64> + use<> {
        (self.k - 1..variants).step_by(self.count as usize)
    }

    /// How many variants of a study of `variants` this shard runs.
    pub fn len(&self, variants: u64) -> u64 {
        variants.saturating_sub(self.k - 1).div_ceil(self.count)
    }

    /// The `p`-th variant (0-based) of this shard.
    pub fn variant(&self, p: u64) -> u64 {
        self.k - 1 + p * self.count
    }

    /// Where variant `i` is among this shard's (the inverse of
    /// [`Self::variant`]); `None` when it is another shard's.
    pub fn position(&self, i: u64) -> Option<u64> {
        let offset = i.checked_sub(self.k - 1)?;
        (offset % self.count == 0).then_some(offset / self.count)
    }

    pub fn is_whole(&self) -> bool {
        self.count == 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(pairs: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k| pairs.iter().find(|(n, _)| *n == k).map(|(_, v)| v.to_string())
    }

    /// An array 4-6 (IDs 4, 5, 6; MIN 4; COUNT 3) is shards 1/3 … 3/3.
    #[test]
    fn slurm_arrays_need_not_start_at_zero() {
        for (id, k) in [("4", 1), ("5", 2), ("6", 3)] {
            let vars = [
                ("SLURM_ARRAY_TASK_ID", id),
                ("SLURM_ARRAY_TASK_MIN", "4"),
                ("SLURM_ARRAY_TASK_COUNT", "3"),
            ];
            assert_eq!(
                Shard::resolve(None, env(&vars)).unwrap(),
                Shard::parse(&format!("{k}/3")).unwrap()
            );
        }
        // --array=1,3,5: task 5 is number 4 of 3: not contiguous.
        let vars = [
            ("SLURM_ARRAY_TASK_ID", "5"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ];
        let e = Shard::resolve(None, env(&vars)).unwrap_err();
        assert!(e.to_string().contains("--shard"), "{e}");
        assert_eq!(e.exit_code(), 2);
        // The flag wins over the environment; no array is the whole study.
        assert_eq!(
            Shard::resolve(Some("2/2"), env(&vars)).unwrap(),
            Shard { k: 2, count: 2 }
        );
        assert_eq!(Shard::resolve(None, env(&[])).unwrap(), Shard::WHOLE);
    }

    #[test]
    fn bad_shards_are_usage_errors() {
        for bad in ["0/3", "4/3", "1", "a/b", "1/0", "-1/2"] {
            assert_eq!(Shard::parse(bad).unwrap_err().exit_code(), 2, "{bad}");
        }
    }

    /// The shards of any layout partition the variants; each shard's
    /// count and p-th variant are those of its list.
    #[test]
    fn shards_partition_the_variants() {
        for variants in [0, 1, 2, 16, 17, 18] {
            for count in 1..6 {
                let mut all = Vec::new();
                for k in 1..=count {
                    let shard = Shard { k, count };
                    let list: Vec<u64> = shard.variants(variants).collect();
                    assert_eq!(
                        shard.len(variants),
                        list.len() as u64,
                        "{k}/{count} of {variants}"
                    );
                    for (p, &i) in list.iter().enumerate() {
                        assert_eq!(shard.variant(p as u64), i);
                    }
                    for i in 0..variants {
                        let p = shard.position(i);
                        assert_eq!(p.map(|p| list[p as usize]), list.contains(&i).then_some(i));
                    }
                    all.extend(list);
                }
                all.sort();
                assert_eq!(all, (0..variants).collect::<Vec<_>>());
            }
        }
    }
}
