//! `flexarm merge DIR… --out DIR`: the shards of one study joined into the
//! `study.csv` the unsharded run writes, byte for byte, whatever the order
//! of the folders (docs/studies.md). Each shard's table is in variant
//! order, so the join is a streaming k-way merge.

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use super::journal::{RECORD, TABLE, atomic_write, claim_folder, clear_folder, part_file};
use super::shard::Shard;
use super::study::{StudySummary, columns, totals, warn_variants};
use super::{CommandError, Options, stdout};
use crate::problem::Problem;
use crate::report::{read_record, row_variant};

/// One shard's folder: its shard and an open table.
struct Part {
    dir: PathBuf,
    shard: Shard,
}

fn read(path: &Path) -> Result<Vec<u8>, CommandError> {
    std::fs::read(path).map_err(|e| {
        CommandError::Usage(format!(
            "{}: not a finished study folder ({e}); merge the folders `flexarm study` wrote",
            path.display()
        ))
    })
}

/// The shard a study folder's `summary.json` records (the whole study
/// when it records none).
fn shard_of(dir: &Path) -> Result<Shard, CommandError> {
    let text = read(&dir.join("summary.json"))?;
    let v: serde_json::Value = serde_json::from_slice(&text)
        .map_err(|e| CommandError::Usage(format!("{}: {e}", dir.join("summary.json").display())))?;
    if v["command"] != "study" {
        return Err(CommandError::Usage(format!(
            "{}: is not a study's results",
            dir.display()
        )));
    }
    match (v["shard"]["index"].as_u64(), v["shard"]["count"].as_u64()) {
        (Some(k), Some(count)) => Ok(Shard { k, count }),
        _ => Ok(Shard::WHOLE),
    }
}

pub fn merge(dirs: &[PathBuf], opts: &Options) -> Result<String, CommandError> {
    let t0 = Instant::now();
    let out = opts
        .out
        .clone()
        .ok_or_else(|| CommandError::Usage("merge needs --out DIR: where the merged study goes".into()))?;
    let Some(first) = dirs.first() else {
        return Err(CommandError::Usage(
            "merge needs the study folders to join".into(),
        ));
    };
    let record = read(&first.join(RECORD))?;
    let mut parts = Vec::with_capacity(dirs.len());
    for dir in dirs {
        if read(&dir.join(RECORD))? != record {
            return Err(CommandError::Usage(format!(
                "{} and {} ran different problem files; only shards of one study merge",
                first.display(),
                dir.display()
            )));
        }
        parts.push(Part {
            dir: dir.clone(),
            shard: shard_of(dir)?,
        });
    }
    let count = parts[0].shard.count;
    let mut ks: Vec<u64> = parts.iter().map(|p| p.shard.k).collect();
    ks.sort_unstable();
    if parts.iter().any(|p| p.shard.count != count) || ks != (1..=count).collect::<Vec<_>>() {
        let have: Vec<String> = parts
            .iter()
            .map(|p| format!("{} ({}/{})", p.dir.display(), p.shard.k, p.shard.count))
            .collect();
        return Err(CommandError::Usage(format!(
            "the folders are not the shards 1/{count} … {count}/{count} of one study, each once: {}",
            have.join(", ")
        )));
    }
    let out_canonical = std::fs::canonicalize(&out).ok();
    if let Some(o) = &out_canonical
        && dirs
            .iter()
            .any(|d| std::fs::canonicalize(d).ok().as_ref() == Some(o))
    {
        return Err(CommandError::Usage(format!(
            "--out {} is one of the folders to merge; give a new folder",
            out.display()
        )));
    }
    let problem = Problem::parse(&first.join(RECORD), &String::from_utf8_lossy(&record))
        .map_err(crate::problem::ProblemError::from)?;
    let study = problem
        .study
        .clone()
        .ok_or_else(|| CommandError::Usage(format!("{}: has no [study]", first.join(RECORD).display())))?;
    let (header, metrics) = columns(&problem, &study);
    // Held until the merged folder is written. The folder keeps what it
    // held until the merged table is complete: a merge that fails leaves
    // earlier results as they were (and no folder it created).
    let (lock, claimed) = claim_folder(&out)?;
    let merged = merged_table(&parts, &header, &out, study.variants());
    let (rows, staged) = match merged {
        Ok(m) => m,
        Err(e) => {
            drop(lock);
            claimed.abandon(&out);
            return Err(e);
        }
    };
    let table = out.join(TABLE);
    let staged_name = staged
        .path()
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    clear_folder(&out, &[staged_name.as_os_str()])?;
    staged.persist(&table).map_err(|e| CommandError::Output {
        path: table.clone(),
        source: e.error,
    })?;
    atomic_write(&out, RECORD, &record)?;
    let totals = totals(&table, &metrics, &study)?;
    let failed = totals.failed;
    let mut summary = StudySummary::new(&problem, &study, Shard::WHOLE, totals);
    summary
        .timings_s
        .insert("merge".into(), t0.elapsed().as_secs_f64());
    let json = crate::report::to_json(&summary);
    atomic_write(&out, "summary.json", json.as_bytes())?;
    warn_variants(opts, &summary);
    if failed > 0 {
        return Err(CommandError::Variants(format!(
            "{failed} of {rows} variants failed (the `error` column of {})",
            table.display()
        )));
    }
    Ok(stdout(opts, json, || {
        format!(
            "{}: {} shards, {rows} variants merged\nresults in {}\n",
            problem.name,
            parts.len(),
            out.display()
        )
    }))
}

/// The shards' tables joined in variant order, written to a temporary
/// file in `out`, and its row count (which must be the study's).
fn merged_table(
    parts: &[Part],
    header: &[u8],
    out: &Path,
    variants: u64,
) -> Result<(u64, tempfile::NamedTempFile), CommandError> {
    let output = |source| CommandError::Output {
        path: out.join(TABLE),
        source,
    };
    let mut readers = Vec::with_capacity(parts.len());
    for p in parts {
        let path = p.dir.join(TABLE);
        let mut r =
            BufReader::new(std::fs::File::open(&path).map_err(|e| {
                CommandError::Usage(format!("{}: not a finished shard ({e})", path.display()))
            })?);
        let mut line = Vec::new();
        r.read_until(b'\n', &mut line).map_err(output)?;
        if line != header {
            return Err(CommandError::Usage(format!(
                "{}: its columns differ from the study's (written by another flexarm version?)",
                path.display()
            )));
        }
        readers.push(r);
    }
    // The smallest next variant of every shard; ties cannot happen (the
    // shards partition the variants).
    let mut heap = BinaryHeap::new();
    let next = |r: &mut BufReader<std::fs::File>| -> Result<Option<(u64, Vec<u8>)>, CommandError> {
        let mut line = Vec::new();
        if !read_record(r, &mut line).map_err(output)? {
            if line.is_empty() {
                return Ok(None);
            }
            return Err(CommandError::Usage(
                "a study.csv ends in the middle of a row: not a finished study's table".to_string(),
            ));
        }
        let v = row_variant(&line)
            .ok_or_else(|| CommandError::Usage("a study.csv row has no variant number".to_string()))?;
        Ok(Some((v, line)))
    };
    for (k, r) in readers.iter_mut().enumerate() {
        if let Some((v, line)) = next(r)? {
            heap.push(Reverse((v, k, line)));
        }
    }
    let staged = part_file(out).map_err(output)?;
    let mut w = BufWriter::new(staged.as_file());
    w.write_all(header).map_err(output)?;
    let mut rows = 0u64;
    while let Some(Reverse((_, k, line))) = heap.pop() {
        w.write_all(&line).map_err(output)?;
        rows += 1;
        if let Some((v, line)) = next(&mut readers[k])? {
            heap.push(Reverse((v, k, line)));
        }
    }
    if rows != variants {
        return Err(CommandError::Usage(format!(
            "the shards hold {rows} rows of a study of {variants} variants; finish every shard first (flexarm study --resume)"
        )));
    }
    w.into_inner().map_err(|e| output(e.into_error()))?;
    Ok((rows, staged))
}
