//! The metrics log: one JSON object per line (`kind` = `train` or `eval`, with `step`),
//! appended and flushed as it goes; on resume, lines past the checkpoint are dropped.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;

/// An open `metrics.jsonl`.
#[derive(Debug)]
pub struct MetricsLog {
    path: PathBuf,
    file: File,
    /// The step of the last evaluation record kept when it was opened.
    eval_kept: Option<u64>,
}

impl MetricsLog {
    /// Open for appending, first dropping every record after `keep_through` (the step a
    /// resumed run continues from) and any torn last line.
    pub fn open(path: &Path, keep_through: u64) -> anyhow::Result<Self> {
        let mut eval_kept = None;
        if path.exists() {
            let records: Vec<_> = read(path)?
                .into_iter()
                .filter(|r| r["step"].as_u64().is_some_and(|s| s <= keep_through))
                .collect();
            eval_kept = records
                .iter()
                .filter(|r| r["kind"] == "eval")
                .filter_map(|r| r["step"].as_u64())
                .max();
            let kept: String = records.iter().map(|r| format!("{r}\n")).collect();
            murmur_language::files::replace_named(path, kept.as_bytes())?;
        }
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .with_context(|| format!("opening {}", path.display()))?;
        Ok(Self { path: path.to_path_buf(), file, eval_kept })
    }

    /// The step of the newest evaluation record kept from an earlier run, if any.
    pub fn eval_kept(&self) -> Option<u64> {
        self.eval_kept
    }

    /// Append one record.
    pub fn write(&mut self, record: &serde_json::Value) -> anyhow::Result<()> {
        self.file
            .write_all(format!("{record}\n").as_bytes())
            .with_context(|| format!("writing {}", self.path.display()))
    }
}

/// Every complete record of a metrics file (a torn last line is skipped).
pub fn read(path: &Path) -> anyhow::Result<Vec<serde_json::Value>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    Ok(text
        .split_inclusive('\n')
        .filter(|l| l.ends_with('\n'))
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect())
}
