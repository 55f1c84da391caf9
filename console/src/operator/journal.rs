//! The session journal (`murmur console --journal FILE`): every typed line and every note,
//! one JSON object per line, appended and flushed as it happens, so what an operator
//! commanded and what the console answered survives the session (or its crash).

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::Path;
use std::time::{SystemTime, UNIX_EPOCH};

use anyhow::Context;
use serde::Serialize;

use super::session::Note;

/// An open journal.
#[derive(Debug)]
pub struct Journal {
    out: BufWriter<File>,
}

#[derive(Serialize)]
struct Entry<'a> {
    /// Wall clock, seconds since the Unix epoch.
    unix_s: f64,
    /// Session clock, seconds.
    session_s: f64,
    /// `"typed"` or the note's level.
    kind: &'a str,
    text: &'a str,
}

impl Journal {
    /// Open `path` for appending (created if missing).
    pub fn open(path: &Path) -> anyhow::Result<Self> {
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .with_context(|| format!("opening the journal {}", path.display()))?;
        Ok(Self { out: BufWriter::new(file) })
    }

    /// Record a typed line.
    pub fn typed(&mut self, session_s: f64, line: &str) {
        self.write(session_s, "typed", line);
    }

    /// Record notes.
    pub fn notes(&mut self, session_s: f64, notes: &[Note]) {
        for n in notes {
            self.write(session_s, n.level.name(), &n.text);
        }
    }

    fn write(&mut self, session_s: f64, kind: &str, text: &str) {
        let unix_s = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0.0, |d| d.as_secs_f64());
        let entry = Entry { unix_s, session_s, kind, text };
        // A journal that cannot be written must not stop the robots' control: drop the entry.
        if let Ok(line) = serde_json::to_string(&entry) {
            let _ = writeln!(self.out, "{line}").and_then(|()| self.out.flush());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::operator::session::Level;

    #[test]
    fn appends_one_json_object_per_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("j.jsonl");
        let mut j = Journal::open(&path).unwrap();
        j.typed(1.5, "robot 1, go north");
        j.notes(1.5, &[Note { level: Level::Error, text: "no".into() }]);
        drop(j);
        Journal::open(&path).unwrap().typed(2.0, "quit");
        let lines: Vec<serde_json::Value> = std::fs::read_to_string(&path)
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(lines.len(), 3, "appended, not overwritten");
        assert_eq!(lines[0]["kind"], "typed");
        assert_eq!(lines[1]["kind"], "error");
        assert_eq!(lines[1]["text"], "no");
        assert_eq!(lines[2]["session_s"], 2.0);
    }
}
