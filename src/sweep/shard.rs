//! Shard files: `OUT/shard-K-of-N.jsonl`, a header line and then one line per run in index
//! order, written as the runs finish and read back a line at a time, so that neither a sweep
//! nor a merge holds its runs in memory.

use super::{Header, RunRecord, Shard, Tally};
use std::collections::HashSet;
use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

/// The shard file's name.
pub fn shard_file_name(h: &Header) -> String {
    format!("shard-{}-of-{}.jsonl", h.shard, h.shards)
}

/// A shard file being written: the lines go to `shard-K-of-N.jsonl.part`, which takes the
/// final name only in [`ShardWriter::finish`], so an interrupted sweep never leaves a file that
/// `mm sweep merge` would take for a whole slice.
pub struct ShardWriter {
    part: PathBuf,
    path: PathBuf,
    file: BufWriter<File>,
}

impl ShardWriter {
    /// Creates the directory and the partial file and writes the header line.
    pub fn create(out: &Path, header: &Header) -> crate::Result<ShardWriter> {
        std::fs::create_dir_all(out).map_err(crate::Error::io(out, "cannot create directory"))?;
        let path = out.join(shard_file_name(header));
        let part = out.join(format!("{}.part", shard_file_name(header)));
        let file = File::create(&part).map_err(crate::Error::io(&part, "cannot write file"))?;
        let mut w = ShardWriter {
            part,
            path,
            file: BufWriter::new(file),
        };
        w.line(&serde_json::to_string(header).map_err(|e| e.to_string())?)?;
        Ok(w)
    }

    fn line(&mut self, text: &str) -> crate::Result<()> {
        writeln!(self.file, "{text}").map_err(crate::Error::io(&self.part, "cannot write file"))
    }

    /// Appends one run's line.
    pub fn write(&mut self, r: &RunRecord) -> crate::Result<()> {
        self.line(&serde_json::to_string(r).map_err(|e| e.to_string())?)
    }

    /// Flushes the file and gives it its final name; returns that path.
    pub fn finish(mut self) -> crate::Result<PathBuf> {
        self.file
            .flush()
            .map_err(crate::Error::io(&self.part, "cannot write file"))?;
        std::fs::rename(&self.part, &self.path).map_err(|e| {
            format!(
                "{}: cannot rename to {}: {e}",
                self.part.display(),
                self.path.display()
            )
        })?;
        Ok(self.path)
    }
}

/// A shard file read a line at a time: [`ShardReader::open`] reads the header line, and the
/// reader then yields each run's record in file order.
pub struct ShardReader {
    path: PathBuf,
    header: Header,
    lines: Lines,
}

/// A shard file's lines, numbered from 0.
type Lines = std::iter::Enumerate<std::io::Lines<BufReader<File>>>;

/// The next line of `lines` that is not blank, with its 1-based number.
fn next_line(lines: &mut Lines, path: &Path) -> Option<crate::Result<(usize, String)>> {
    for (n, line) in lines {
        match line {
            Err(e) => {
                let m = format!("{}: line {}: cannot read: {e}", path.display(), n + 1);
                return Some(Err(m.into()));
            }
            Ok(l) if l.trim().is_empty() => {}
            Ok(l) => return Some(Ok((n + 1, l))),
        }
    }
    None
}

impl ShardReader {
    /// Opens the file and reads its header line.
    pub fn open(path: &Path) -> crate::Result<ShardReader> {
        let here = |m: String| crate::Error::Invalid(format!("{}: {m}", path.display()));
        let file = File::open(path).map_err(crate::Error::io(path, "cannot read file"))?;
        let mut lines = BufReader::new(file).lines().enumerate();
        let (n, line) = next_line(&mut lines, path)
            .ok_or_else(|| here("empty file, expected a sweep header line".into()))??;
        let header: Header = serde_json::from_str(&line)
            .map_err(|e| here(format!("line {n}: not a sweep header: {e}")))?;
        if header.kind != "header" {
            return Err(here(format!("line {n}: not a sweep header")));
        }
        let h = &header;
        if !(h.runs >= 1 && h.shards >= 1 && (1..=h.shards).contains(&h.shard)) {
            return Err(here(format!(
                "line {n}: not a sweep header: shard {}/{} of {} runs (need 1 <= K <= N and at least one run)",
                h.shard, h.shards, h.runs
            )));
        }
        Ok(ShardReader {
            path: path.to_path_buf(),
            header,
            lines,
        })
    }

    /// The file's header.
    pub fn header(&self) -> &Header {
        &self.header
    }
}

impl Iterator for ShardReader {
    type Item = crate::Result<RunRecord>;

    fn next(&mut self) -> Option<Self::Item> {
        let path = &self.path;
        Some(next_line(&mut self.lines, path)?.and_then(|(n, line)| {
            serde_json::from_str(&line)
                .map_err(|e| format!("{}: line {n}: {e}", path.display()).into())
        }))
    }
}

/// The shard files among `paths`, directories expanded to their `shard-*.jsonl`, sorted.
fn shard_files(paths: &[PathBuf]) -> Result<Vec<PathBuf>, String> {
    let mut files = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(crate::Error::io(p, "cannot read directory"))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| {
                    f.file_name()
                        .and_then(|n| n.to_str())
                        .is_some_and(|n| n.starts_with("shard-") && n.ends_with(".jsonl"))
                })
                .collect();
            if found.is_empty() {
                return Err(format!("{}: no shard-*.jsonl files", p.display()));
            }
            found.sort();
            files.extend(found);
        } else {
            files.push(p.clone());
        }
    }
    if files.is_empty() {
        return Err("merge: no shard files given".into());
    }
    Ok(files)
}

/// Combines shard files (or directories holding `shard-*.jsonl`): checks they come from one
/// sweep, that every slice is there once and every run index exactly once, and tallies the
/// runs as they are read. Returns the header, the tally and the first file's directory.
pub fn merge(paths: &[PathBuf]) -> crate::Result<(Header, Tally, PathBuf)> {
    let files = shard_files(paths)?;
    let mut header: Option<Header> = None;
    let mut seen_shards = Vec::new();
    let mut seen = HashSet::new();
    let mut tally = Tally::default();
    for f in &files {
        let reader = ShardReader::open(f)?;
        let h = reader.header().clone();
        if let Some(h0) = &header {
            if !h0.same_sweep(&h) {
                return Err(format!(
                    "{}: from another sweep (scenario hash {}, {} runs in {} shards, seed {}) than {} (scenario hash {}, {} runs in {} shards, seed {})",
                    f.display(), h.scenario_hash, h.runs, h.shards, h.seed,
                    files[0].display(), h0.scenario_hash, h0.runs, h0.shards, h0.seed
                ).into());
            }
        }
        if seen_shards.contains(&h.shard) {
            return Err(format!(
                "{}: shard {}/{} given twice",
                f.display(),
                h.shard,
                h.shards
            )
            .into());
        }
        seen_shards.push(h.shard);
        let shard = Shard {
            k: h.shard,
            n: h.shards,
        };
        for r in reader {
            let r = r?;
            if r.index >= h.runs || !shard.contains(r.index) {
                return Err(format!(
                    "{}: run {} does not belong to shard {}/{} of {} runs",
                    f.display(),
                    r.index,
                    h.shard,
                    h.shards,
                    h.runs
                )
                .into());
            }
            if !seen.insert(r.index) {
                return Err(format!("merge: run {} appears more than once", r.index).into());
            }
            tally.add(&r);
        }
        header.get_or_insert(h);
    }
    let header = header.expect("at least one file");
    if seen.len() != header.runs {
        let missing: Vec<String> = (0..header.runs)
            .filter(|i| !seen.contains(i))
            .take(10)
            .map(|i| i.to_string())
            .collect();
        let shards: Vec<String> = (1..=header.shards)
            .filter(|k| !seen_shards.contains(k))
            .take(10)
            .map(|k| format!("{k}/{}", header.shards))
            .collect();
        return Err(format!(
            "merge: {} of {} runs missing (runs {}{}; shards not given: {})",
            header.runs - seen.len(),
            header.runs,
            missing.join(", "),
            if header.runs - seen.len() > missing.len() {
                ", ..."
            } else {
                ""
            },
            if shards.is_empty() {
                "none".into()
            } else {
                shards.join(", ")
            }
        )
        .into());
    }
    let dir = files[0]
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    Ok((header, tally, dir))
}
