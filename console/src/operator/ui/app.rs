//! The TUI's view state and what keys do to it. No I/O here: an [`Action`] changes the view
//! and may return a [`Request`] for the session; the session's notes and fleet view come back
//! through [`App::push_notes`] and [`App::set_fleet`].

use std::collections::VecDeque;

use super::completion::complete;
use crate::operator::session::{FleetView, Note};

/// Log lines kept (the screen shows the newest that fit).
const LOG_KEEP: usize = 200;

/// What a key means.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    /// Type a character.
    Insert(char),
    /// Delete the character before the end of the line.
    Backspace,
    /// Clear the line.
    ClearLine,
    /// Run the line.
    Submit,
    /// Older line from the history.
    HistoryUp,
    /// Newer line from the history.
    HistoryDown,
    /// Tab completion.
    Complete,
    /// Show or hide the help.
    ToggleHelp,
    /// Engage the e-stop.
    EStop,
    /// Answer the pending question.
    Answer(bool),
    /// Leave (robots are stopped first).
    Quit,
}

/// What the session must do.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Request {
    /// Handle a typed line.
    Line(String),
    /// Engage the e-stop.
    EStop,
    /// Answer the question.
    Answer(bool),
    /// Stop everything and leave.
    Quit,
}

/// What the key map needs to know.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mode {
    /// Nothing typed yet (single keys are shortcuts then).
    pub input_empty: bool,
    /// The help is shown.
    pub help: bool,
    /// A y / n question is waiting.
    pub asking: bool,
}

/// The TUI's state.
#[derive(Debug, Clone)]
pub struct App {
    /// The command line.
    pub input: String,
    history: Vec<String>,
    browsing: Option<usize>,
    /// Notes, oldest first.
    pub log: VecDeque<Note>,
    /// The help is shown.
    pub help: bool,
    /// A line under the input (completion candidates, key hints).
    pub hint: String,
    /// The fleet as last seen.
    pub fleet: FleetView,
    phrases: Vec<String>,
    /// Colours allowed (`NO_COLOR` unset).
    pub color: bool,
}

/// The hint shown when nothing else is.
pub const KEYS_HINT: &str = "Esc E-STOP · ? help · Tab complete · Up/Down history · q quit";

impl App {
    /// A fresh screen for `fleet`; `phrases` feed Tab completion.
    pub fn new(fleet: FleetView, phrases: Vec<String>, color: bool) -> Self {
        Self {
            input: String::new(),
            history: Vec::new(),
            browsing: None,
            log: VecDeque::new(),
            help: false,
            hint: KEYS_HINT.into(),
            fleet,
            phrases,
            color,
        }
    }

    /// The key map's view of the state.
    pub fn mode(&self) -> Mode {
        Mode {
            input_empty: self.input.is_empty(),
            help: self.help,
            asking: self.fleet.question.is_some(),
        }
    }

    /// Apply `a`; returns what the session must do, if anything.
    pub fn update(&mut self, a: Action) -> Option<Request> {
        if !matches!(a, Action::Complete) {
            self.hint = KEYS_HINT.into();
        }
        match a {
            Action::Insert(c) => {
                self.input.push(c);
                self.browsing = None;
            }
            Action::Backspace => {
                self.input.pop();
            }
            Action::ClearLine => self.input.clear(),
            Action::Submit => return self.submit(),
            Action::HistoryUp => self.browse(true),
            Action::HistoryDown => self.browse(false),
            Action::Complete => self.complete(),
            Action::ToggleHelp => self.help = !self.help,
            Action::EStop => {
                // Esc stops the robots and clears the screen of the help, so the stop shows.
                self.help = false;
                return Some(Request::EStop);
            }
            Action::Answer(yes) => return Some(Request::Answer(yes)),
            Action::Quit => return Some(Request::Quit),
        }
        None
    }

    fn submit(&mut self) -> Option<Request> {
        let line = std::mem::take(&mut self.input);
        self.browsing = None;
        if line.trim().is_empty() {
            return None;
        }
        if self.history.last() != Some(&line) {
            self.history.push(line.clone());
        }
        self.push_notes(vec![Note {
            level: crate::operator::session::Level::Info,
            text: format!("> {line}"),
        }]);
        Some(Request::Line(line))
    }

    fn browse(&mut self, older: bool) {
        if self.history.is_empty() {
            return;
        }
        let last = self.history.len() - 1;
        self.browsing = match (self.browsing, older) {
            (None, true) => Some(last),
            (None, false) => None,
            (Some(i), true) => Some(i.saturating_sub(1)),
            (Some(i), false) if i < last => Some(i + 1),
            (Some(_), false) => None,
        };
        self.input = self.browsing.map_or_else(String::new, |i| self.history[i].clone());
    }

    fn complete(&mut self) {
        let c = complete(&self.input, &self.phrases);
        self.input = c.line;
        self.hint = match c.matches {
            0 => "no completion".into(),
            1 => KEYS_HINT.into(),
            n => format!(
                "{n} matches: {}{}",
                c.shown.join(" | "),
                if n > c.shown.len() { " ..." } else { "" }
            ),
        };
    }

    /// Add the session's notes to the log.
    pub fn push_notes(&mut self, notes: Vec<Note>) {
        for n in notes {
            if self.log.len() == LOG_KEEP {
                self.log.pop_front();
            }
            self.log.push_back(n);
        }
    }

    /// The fleet as the session sees it now.
    pub fn set_fleet(&mut self, fleet: FleetView) {
        self.fleet = fleet;
    }
}
