//! Progress for the headless commands: a bar on a terminal; when stderr is a file (CI logs,
//! `2> log`), a line at least every [`LINE_EVERY`] instead, so a long step is never silent.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A line this often when stderr is not a terminal.
pub const LINE_EVERY: Duration = Duration::from_secs(20);

/// A bar, or timed lines.
#[derive(Debug)]
pub struct Progress {
    bar: ProgressBar,
    lines: Option<Lines>,
}

#[derive(Debug)]
struct Lines {
    what: String,
    len: u64,
    started: Instant,
    last: Instant,
    message: String,
}

/// Progress of `len` steps labelled `what`.
pub fn bar(len: u64, what: &str) -> Progress {
    let bar = ProgressBar::new(len);
    let style = ProgressStyle::with_template(
        "{prefix} [{bar:40}] {pos}/{len} {msg} ({elapsed}, eta {eta})",
    )
    .map(|s| s.progress_chars("=> "))
    .unwrap_or_else(|_| ProgressStyle::default_bar());
    bar.set_style(style);
    bar.set_prefix(what.to_string());
    let lines = (!std::io::stderr().is_terminal()).then(|| Lines {
        what: what.to_string(),
        len,
        started: Instant::now(),
        last: Instant::now(),
        message: String::new(),
    });
    Progress { bar, lines }
}

impl Progress {
    /// Neither bar nor lines (`--quiet`).
    pub fn hide(&mut self) {
        self.bar.set_draw_target(ProgressDrawTarget::hidden());
        self.lines = None;
    }

    /// At step `pos`.
    pub fn set_position(&mut self, pos: u64) {
        self.bar.set_position(pos);
        if let Some(l) = &mut self.lines {
            if l.last.elapsed() >= LINE_EVERY {
                l.last = Instant::now();
                eprintln!("{}", l.line(pos));
            }
        }
    }

    /// A note beside the count ("loss 0.0123").
    pub fn set_message(&mut self, message: String) {
        if let Some(l) = &mut self.lines {
            l.message.clone_from(&message);
        }
        self.bar.set_message(message);
    }

    /// Done: the bar goes.
    pub fn finish_and_clear(&self) {
        self.bar.finish_and_clear();
    }
}

impl Lines {
    /// "train: 5000 / 25000 (20 %), 47 s, about 188 s left, loss 0.0123".
    fn line(&self, pos: u64) -> String {
        let spent = self.started.elapsed().as_secs_f64();
        let share = pos as f64 / self.len.max(1) as f64;
        let left = if share > 0.0 { spent / share - spent } else { f64::NAN };
        let message =
            if self.message.is_empty() { String::new() } else { format!(", {}", self.message) };
        format!(
            "{}: {pos} / {} ({:.0} %), {spent:.0} s, about {left:.0} s left{message}",
            self.what,
            self.len,
            share * 100.0
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_says_where_it_is_and_what_is_left() {
        let l = Lines {
            what: "train".into(),
            len: 200,
            started: Instant::now() - Duration::from_secs(10),
            last: Instant::now(),
            message: "loss 0.5000".into(),
        };
        let s = l.line(50);
        assert!(s.starts_with("train: 50 / 200 (25 %), 10 s, about 30 s left, loss 0.5000"), "{s}");
    }
}
