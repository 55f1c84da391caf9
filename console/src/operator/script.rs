//! The console without a terminal: a script of operator lines and `wait SECONDS`, run on the
//! same [`Session`] the TUI drives. Simulated time runs as fast as it can; a real fleet waits
//! in real time. CI and the end-to-end tests command robots this way.
//!
//! ```text
//! # comment
//! robot 1, go to the north east corner
//! all, reach the south edge
//! wait 40
//! ```

use murmur_bridge::numbers::MAX_SECONDS;
use std::time::Duration;

use serde::Serialize;

use super::session::{Flow, Level, Note, Session};
use super::task_log::TaskRecord;

/// One script line and what the console said to it.
#[derive(Debug, Clone, Serialize)]
pub struct LineReport {
    /// 1-based line number in the script.
    pub line: usize,
    /// The line.
    pub text: String,
    /// Session time when it ran, seconds.
    pub at: f64,
    /// What the console said (to the line, and while waiting after it).
    pub notes: Vec<Note>,
    /// Every robot's position after the line (`null` without a fresh state).
    pub positions: Vec<Option<[f64; 2]>>,
}

/// Where a robot ended.
#[derive(Debug, Clone, Serialize)]
pub struct RobotReport {
    /// Its number.
    pub robot: usize,
    /// Its name.
    pub name: String,
    /// Its last position, if fresh.
    pub position: Option<[f64; 2]>,
    /// Its task at the end.
    pub task: Option<String>,
    /// Where that task was understood to point.
    pub goal: Option<[f64; 2]>,
    /// Distance from position to goal, metres.
    pub distance: Option<f64>,
}

/// A script's outcome.
#[derive(Debug, Clone, Serialize)]
pub struct ScriptReport {
    /// Every line that ran.
    pub lines: Vec<LineReport>,
    /// Every robot at the end (before the final stop).
    pub robots: Vec<RobotReport>,
    /// Lines the console refused (nothing changed for them) or that failed while running.
    pub refused: usize,
    /// Session time at the end, seconds.
    pub seconds: f64,
    /// Every task a robot was given: reached or not, time, final distance, collisions.
    pub tasks: Vec<TaskRecord>,
}

/// Why a script could not run at all.
#[derive(Debug, thiserror::Error)]
pub enum ScriptError {
    /// A `wait` with no valid number.
    #[error(
        "script line {line}: `{text}`: wait takes seconds, 0 to {MAX_SECONDS} (e.g. `wait 30`)"
    )]
    BadWait { line: usize, text: String },
}

/// Check a script before anything moves: every `wait` must have a valid number.
pub fn check(text: &str) -> Result<(), ScriptError> {
    for (i, line) in lines(text) {
        if let Some(arg) = wait_arg(line) {
            seconds(arg).ok_or_else(|| ScriptError::BadWait { line: i, text: line.into() })?;
        }
    }
    Ok(())
}

fn lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'))
}

fn wait_arg(line: &str) -> Option<&str> {
    let lower = line.strip_prefix("wait")?;
    (lower.is_empty() || lower.starts_with(' ')).then(|| lower.trim())
}

fn seconds(arg: &str) -> Option<f64> {
    murmur_bridge::numbers::seconds(arg.trim_end_matches('s')).ok()
}

/// Run `text` (checked first) with ticks of `tick` seconds; stops every robot at the end.
pub fn run(session: &mut Session, text: &str, tick: f64) -> Result<ScriptReport, ScriptError> {
    check(text)?;
    let mut out: Vec<LineReport> = Vec::new();
    let mut clock = 0.0;
    for (i, line) in lines(text) {
        let mut report = LineReport {
            line: i,
            text: line.into(),
            at: clock,
            notes: Vec::new(),
            positions: Vec::new(),
        };
        if let Some(s) = wait_arg(line).and_then(seconds) {
            let steps = (s / tick).round() as usize;
            for _ in 0..steps {
                if !session.simulated() {
                    std::thread::sleep(Duration::from_secs_f64(tick));
                }
                report.notes.extend(session.tick(tick));
            }
            clock += steps as f64 * tick;
            report.positions = positions(session);
            out.push(report);
            continue;
        }
        let (notes, flow) = session.submit(line);
        report.notes = notes;
        report.positions = positions(session);
        out.push(report);
        if flow == Flow::Quit {
            break;
        }
    }
    let robots = robots(session);
    let tasks = session.task_records();
    session.shutdown();
    let refused = out.iter().filter(|l| l.notes.iter().any(|n| n.level == Level::Error)).count();
    Ok(ScriptReport { lines: out, robots, refused, seconds: clock, tasks })
}

fn positions(session: &Session) -> Vec<Option<[f64; 2]>> {
    session.view().robots.iter().map(|r| r.position).collect()
}

fn robots(session: &Session) -> Vec<RobotReport> {
    session
        .view()
        .robots
        .into_iter()
        .map(|r| {
            let (goal, distance) = (r.task.as_ref().map(|t| t.1), r.goal_distance());
            RobotReport {
                robot: r.number,
                name: r.name,
                position: r.position,
                task: r.task.map(|t| t.0),
                goal,
                distance,
            }
        })
        .collect()
}

impl ScriptReport {
    /// The plain-text report.
    pub fn text(&self) -> String {
        let mut s = String::new();
        for l in &self.lines {
            for n in &l.notes {
                let tag = match n.level {
                    Level::Info => "",
                    Level::Warn => "warning: ",
                    Level::Error => "refused: ",
                    Level::Ask => "asks: ",
                };
                s.push_str(&format!("[{:>6.1} s] line {}: {tag}{}\n", l.at, l.line, n.text));
            }
        }
        s.push_str(&format!("after {:.1} s:\n", self.seconds));
        for r in &self.robots {
            let pos =
                r.position.map_or("no state".into(), |p| format!("({:+.2}, {:+.2})", p[0], p[1]));
            let task = match (&r.task, r.goal, r.distance) {
                (Some(t), Some(g), Some(d)) => {
                    format!("\"{t}\" -> ({:+.2}, {:+.2}), {d:.2} m away", g[0], g[1])
                }
                (Some(t), _, _) => format!("\"{t}\""),
                _ => "idle".into(),
            };
            s.push_str(&format!("  robot {} ({}): at {pos}, {task}\n", r.robot, r.name));
        }
        let (reached, all) = self.reached();
        s.push_str(&format!("tasks: {reached} / {all} reached\n"));
        for t in &self.tasks {
            let how = match (t.reached, t.time_s) {
                (true, Some(secs)) => format!("reached in {secs:.1} s"),
                _ => "not reached".into(),
            };
            let off = t.final_distance.map_or(String::new(), |d| format!(", ended {d:.2} m off"));
            let hits = if t.collisions > 0 {
                format!(", {} collision periods", t.collisions)
            } else {
                String::new()
            };
            s.push_str(&format!("  robot {} \"{}\": {how}{off}{hits}\n", t.robot, t.instruction));
        }
        s
    }

    /// Tasks reached, and tasks given.
    pub fn reached(&self) -> (usize, usize) {
        (self.tasks.iter().filter(|t| t.reached).count(), self.tasks.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn waits_are_checked_before_anything_runs() {
        assert!(check("# a comment\nrobot 1, go north\nwait 3\nwait 2.5s\n").is_ok());
        let e = check("robot 1, go north\n\nwait soon\n").unwrap_err();
        assert!(e.to_string().contains("script line 3"), "{e}");
        assert!(check("wait -1").is_err() && check("wait").is_err());
        assert!(check("wait 1e300").is_err() && check("wait inf").is_err());
        // "waiting room" is a sentence, not a wait.
        assert_eq!(wait_arg("waiting room"), None);
        assert_eq!(seconds("30"), Some(30.0));
    }
}
