//! One operator session: lines in, notes out, the control loop ticking in between. It owns
//! the fleet link, the interpreter and the policy; the TUI and the headless script drive it
//! the same way, so what a script proves is what an operator gets.

use super::command::{self, Command, Targets};
use super::control::{Assignment, Controller};
use super::fleet::{FleetBackend, State};
use super::journal::Journal;
use crate::policy::QPolicy;
use murmur_language::understanding::Interpreter;

/// How important a note is (the TUI colours it; a script prints it with this tag).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Level {
    /// What happened.
    Info,
    /// Something the operator should look at; nothing was refused.
    Warn,
    /// A refused line: nothing changed.
    Error,
    /// A question: answer `y` or `n`.
    Ask,
}

/// One line for the operator.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Note {
    /// Its level.
    pub level: Level,
    /// Its text.
    pub text: String,
}

impl Level {
    /// Its name, as JSON writes it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Info => "info",
            Self::Warn => "warn",
            Self::Error => "error",
            Self::Ask => "ask",
        }
    }
}

impl Note {
    fn new(level: Level, text: impl Into<String>) -> Self {
        Self { level, text: text.into() }
    }
}

/// What to do with a sentence the interpreter is unsure of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Unsure {
    /// Ask the operator (y / n) before moving.
    Ask,
    /// Refuse it (scripts: nothing moves on a doubtful sentence).
    Refuse,
    /// Move anyway, with a warning.
    Go,
}

/// Whether the session goes on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Keep going.
    Continue,
    /// The operator asked to leave (robots already stopped).
    Quit,
}

/// A robot as the screen shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotView {
    /// Its number on screen (1-based).
    pub number: usize,
    /// Its name in the fleet.
    pub name: String,
    /// Its last reported position, if fresh.
    pub position: Option<[f64; 2]>,
    /// Its task (what was typed after the address) and where it was understood to point.
    pub task: Option<(String, [f64; 2])>,
}

impl RobotView {
    /// Metres from its position to its goal, when it has both.
    pub fn goal_distance(&self) -> Option<f64> {
        let (p, (_, g)) = (self.position?, self.task.as_ref()?);
        Some((p[0] - g[0]).hypot(p[1] - g[1]))
    }
}

/// Everything the screen shows about the fleet.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetView {
    /// What the fleet is (`sim`, `zenoh ...`).
    pub fleet: String,
    /// The robots, in order.
    pub robots: Vec<RobotView>,
    /// Whether the e-stop is engaged.
    pub estop: bool,
    /// Seconds since the session started (simulated for a simulated fleet).
    pub clock: f64,
    /// Half the arena's side, metres.
    pub arena_half: f64,
    /// A robot within this of its goal has arrived, metres.
    pub arrive_distance: f64,
    /// A question waiting for y / n.
    pub question: Option<String>,
}

/// How a session is set up.
#[derive(Debug, Clone, Copy)]
pub struct SessionSettings {
    /// The policy's period, seconds (the rate its data was recorded at).
    pub period: f64,
    /// Half the arena's side, metres.
    pub arena_half: f64,
    /// A robot within this of its goal has arrived, metres.
    pub arrive_distance: f64,
    /// What to do with doubtful sentences.
    pub unsure: Unsure,
}

struct Pending {
    targets: Targets,
    idx: Vec<usize>,
    assignment: Assignment,
}

/// A running session.
pub struct Session {
    fleet: Box<dyn FleetBackend>,
    interpreter: Interpreter,
    policy: Box<dyn QPolicy>,
    controller: Controller,
    set: SessionSettings,
    names: Vec<String>,
    states: Vec<Option<State>>,
    commands: Vec<[f64; 2]>,
    arrived: Vec<bool>,
    stale: Vec<bool>,
    pending: Option<Pending>,
    clock: f64,
    since_decision: f64,
    decide_now: bool,
    budget: f64,
    journal: Option<Journal>,
}

/// A simulated fleet's sub-steps per policy period.
const SUB_STEPS: f64 = 10.0;

impl std::fmt::Debug for Session {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Session").field("robots", &self.names).finish_non_exhaustive()
    }
}

impl Session {
    /// A session over `fleet`; `controller` holds the acting temperature and seed.
    pub fn new(
        mut fleet: Box<dyn FleetBackend>,
        interpreter: Interpreter,
        policy: Box<dyn QPolicy>,
        controller: Controller,
        set: SessionSettings,
    ) -> Self {
        let names = fleet.names();
        let n = names.len();
        let states = fleet.states();
        Self {
            fleet,
            interpreter,
            policy,
            controller,
            set,
            names,
            states,
            commands: vec![[0.0; 2]; n],
            arrived: vec![false; n],
            stale: vec![false; n],
            pending: None,
            clock: 0.0,
            since_decision: 0.0,
            decide_now: false,
            budget: 0.0,
            journal: None,
        }
    }

    /// Record every typed line and every note from now on.
    pub fn set_journal(&mut self, journal: Journal) {
        self.journal = Some(journal);
    }

    fn record(&mut self, notes: Vec<Note>) -> Vec<Note> {
        if let Some(j) = &mut self.journal {
            j.notes(self.clock, &notes);
        }
        notes
    }

    /// Whether the fleet's time is simulated.
    pub fn simulated(&self) -> bool {
        self.fleet.simulated()
    }

    /// Handle one typed line. A refused line changes nothing.
    pub fn submit(&mut self, line: &str) -> (Vec<Note>, Flow) {
        if let Some(j) = &mut self.journal {
            j.typed(self.clock, line);
        }
        let (notes, flow) = self.handle_line(line);
        (self.record(notes), flow)
    }

    fn handle_line(&mut self, line: &str) -> (Vec<Note>, Flow) {
        let mut notes = Vec::new();
        if let Some(p) = self.pending.take() {
            notes.push(Note::new(
                Level::Info,
                format!("not asked any more: \"{}\" for {}", p.assignment.instruction, p.targets),
            ));
        }
        match command::parse(line) {
            Err(command::CommandError::Empty) => {}
            Err(e) => notes.push(Note::new(Level::Error, e.to_string())),
            Ok(Command::Quit) => {
                notes.extend(self.stop_all("quit"));
                return (notes, Flow::Quit);
            }
            Ok(Command::Help) => notes.push(Note::new(Level::Info, HELP_LINE)),
            Ok(Command::EStop) => notes.extend(self.engage_estop()),
            Ok(Command::Release) => notes.push(self.release()),
            Ok(Command::Status) => notes.extend(self.status()),
            Ok(Command::Stop(t)) => notes.push(self.stop(&t)),
            Ok(Command::Task { targets, instruction }) => {
                notes.extend(self.task(targets, &instruction));
            }
        }
        (notes, Flow::Continue)
    }

    /// Answer the pending question.
    pub fn answer(&mut self, yes: bool) -> Vec<Note> {
        let notes = self.handle_answer(yes);
        self.record(notes)
    }

    fn handle_answer(&mut self, yes: bool) -> Vec<Note> {
        let Some(p) = self.pending.take() else {
            return vec![Note::new(Level::Info, "nothing was asked")];
        };
        if !yes {
            return vec![Note::new(Level::Info, format!("{}: not moved", p.targets))];
        }
        vec![self.apply(&p.targets, &p.idx, &p.assignment)]
    }

    /// The question waiting for an answer, if any.
    pub fn question(&self) -> Option<String> {
        self.pending.as_ref().map(|p| {
            format!(
                "{} \"{}\" -> {}: {}. Move anyway? y / n",
                p.targets,
                p.assignment.instruction,
                p.assignment.understood.describe(),
                p.assignment.understood.unsure.as_deref().unwrap_or("unsure")
            )
        })
    }

    fn task(&mut self, targets: Targets, instruction: &str) -> Vec<Note> {
        let idx = match targets.resolve(self.names.len()) {
            Ok(i) => i,
            Err(e) => return vec![Note::new(Level::Error, e.to_string())],
        };
        if self.controller.engaged() {
            let e = super::control::ControlError::EStopped;
            return vec![Note::new(Level::Error, e.to_string())];
        }
        let understood = match self.interpreter.understand(instruction) {
            Ok(u) => u,
            Err(e) => return vec![Note::new(Level::Error, format!("not understood: {e:#}"))],
        };
        if let Some(why) = &understood.refused {
            return vec![Note::new(
                Level::Error,
                format!("{targets} \"{instruction}\": not moved, {why}"),
            )];
        }
        let assignment = Assignment { instruction: instruction.to_string(), understood };
        let Some(why) = assignment.understood.unsure.clone() else {
            return vec![self.apply(&targets, &idx, &assignment)];
        };
        let seen = format!("{targets} \"{instruction}\" -> {}", assignment.understood.describe());
        match self.set.unsure {
            Unsure::Refuse => vec![Note::new(Level::Error, format!("{seen}: not moved, {why}"))],
            Unsure::Go => vec![
                Note::new(Level::Warn, format!("{seen}: {why}; moving anyway (--unsure go)")),
                self.apply(&targets, &idx, &assignment),
            ],
            Unsure::Ask => {
                self.pending = Some(Pending { targets, idx, assignment });
                vec![Note::new(Level::Ask, self.question().unwrap_or_default())]
            }
        }
    }

    fn apply(&mut self, targets: &Targets, idx: &[usize], a: &Assignment) -> Note {
        if let Err(e) = self.controller.assign(idx, a) {
            return Note::new(Level::Error, e.to_string());
        }
        for &i in idx {
            self.arrived[i] = false;
        }
        // Decide at the next tick rather than a period later.
        self.decide_now = true;
        Note::new(
            Level::Info,
            format!("{targets} \"{}\" -> {}", a.instruction, a.understood.describe()),
        )
    }

    fn stop(&mut self, targets: &Targets) -> Note {
        let idx = match targets.resolve(self.names.len()) {
            Ok(i) => i,
            Err(e) => return Note::new(Level::Error, e.to_string()),
        };
        self.controller.stop(&idx);
        for &i in &idx {
            self.commands[i] = [0.0; 2];
        }
        match self.fleet.send(&self.commands) {
            Ok(()) => Note::new(Level::Info, format!("{targets}: stopped")),
            Err(e) => Note::new(Level::Error, format!("{targets}: stop not sent: {e:#}")),
        }
    }

    /// Engage the e-stop: every robot commanded to zero now, every task dropped.
    pub fn estop(&mut self) -> Vec<Note> {
        let notes = self.engage_estop();
        self.record(notes)
    }

    fn engage_estop(&mut self) -> Vec<Note> {
        self.pending = None;
        self.controller.estop();
        let mut notes = self.stop_all("E-STOP");
        notes.push(Note::new(
            Level::Warn,
            "E-STOP engaged: every task dropped; `release` to command again",
        ));
        notes
    }

    /// One note per robot: where it is, what it was told, how far from its goal.
    fn status(&self) -> Vec<Note> {
        let v = self.view();
        let mut notes: Vec<Note> = v
            .robots
            .iter()
            .map(|r| {
                let at = r.position.map_or("no fresh state".into(), |p| {
                    format!("at ({:+.2}, {:+.2})", p[0], p[1])
                });
                let task = match (&r.task, r.goal_distance()) {
                    (Some((t, g)), Some(d)) => {
                        format!("\"{t}\" -> ({:+.2}, {:+.2}), {d:.2} m away", g[0], g[1])
                    }
                    (Some((t, _)), None) => format!("\"{t}\""),
                    (None, _) => "idle".into(),
                };
                Note::new(Level::Info, format!("robot {} ({}): {at}, {task}", r.number, r.name))
            })
            .collect();
        if v.estop {
            notes.push(Note::new(Level::Warn, "the e-stop is engaged"));
        }
        notes
    }

    fn release(&mut self) -> Note {
        if !self.controller.engaged() {
            return Note::new(Level::Info, "the e-stop is not engaged");
        }
        self.controller.release();
        Note::new(Level::Info, "e-stop released: robots stay stopped until given a task")
    }

    fn stop_all(&mut self, why: &str) -> Vec<Note> {
        self.controller.stop(&(0..self.names.len()).collect::<Vec<_>>());
        self.commands.iter_mut().for_each(|c| *c = [0.0; 2]);
        match self.fleet.send(&self.commands) {
            Ok(()) => vec![Note::new(Level::Info, format!("{why}: every robot commanded to zero"))],
            Err(e) => vec![Note::new(Level::Error, format!("{why}: zero command not sent: {e:#}"))],
        }
    }

    /// Let `dt` seconds pass: the fleet moves, the policy acts once per period, and the
    /// current commands are sent every tick (the bridge's deadman wants them repeated). A
    /// simulated fleet moves in fixed sub-steps of a tenth of the period, so the policy acts
    /// exactly once per period of simulated time, as in its data, whatever the tick.
    pub fn tick(&mut self, dt: f64) -> Vec<Note> {
        let mut notes = Vec::new();
        if self.fleet.simulated() {
            let step = self.set.period / SUB_STEPS;
            self.budget += dt;
            while self.budget + 1e-9 >= step {
                self.budget -= step;
                notes.extend(self.step(step));
            }
        } else {
            notes.extend(self.step(dt));
        }
        self.record(notes)
    }

    fn step(&mut self, dt: f64) -> Vec<Note> {
        let mut notes = Vec::new();
        self.fleet.advance(dt);
        self.clock += dt;
        self.since_decision += dt;
        self.states = self.fleet.states();
        let due = std::mem::take(&mut self.decide_now);
        if let Some(since) = next_phase(self.since_decision, self.set.period, due) {
            self.since_decision = since;
            notes.extend(self.decide());
        }
        if let Err(e) = self.fleet.send(&self.commands) {
            notes.push(Note::new(Level::Error, format!("commands not sent: {e:#}")));
        }
        notes
    }

    fn decide(&mut self) -> Vec<Note> {
        let mut notes = self.watch_states();
        match self.controller.decide(&self.states, self.policy.as_mut()) {
            Ok(v) => self.commands = v,
            Err(e) => {
                // A policy that fails must not leave robots driving on its last output.
                notes.extend(self.engage_estop());
                notes.push(Note::new(Level::Error, format!("the policy failed: {e:#}")));
            }
        }
        notes
    }

    /// Arrivals and robots going stale or coming back, each said once.
    fn watch_states(&mut self) -> Vec<Note> {
        let mut notes = Vec::new();
        for i in 0..self.names.len() {
            let stale = self.states[i].is_none();
            if stale != self.stale[i] {
                self.stale[i] = stale;
                let text = if stale {
                    format!("robot {} ({}): no fresh state, held still", i + 1, self.names[i])
                } else {
                    format!("robot {} ({}): state again", i + 1, self.names[i])
                };
                notes.push(Note::new(if stale { Level::Warn } else { Level::Info }, text));
            }
            let (Some(s), Some(t)) = (self.states[i], self.controller.task(i)) else { continue };
            let d = (s[0] - t.understood.goal[0]).hypot(s[1] - t.understood.goal[1]);
            if !self.arrived[i] && d < self.set.arrive_distance {
                self.arrived[i] = true;
                notes.push(Note::new(
                    Level::Info,
                    format!(
                        "robot {} reached its goal at {:.1} s ({d:.2} m off): \"{}\"",
                        i + 1,
                        self.clock,
                        t.instruction
                    ),
                ));
            }
        }
        notes
    }

    /// What the screen shows.
    pub fn view(&self) -> FleetView {
        let robots = self
            .names
            .iter()
            .enumerate()
            .map(|(i, name)| RobotView {
                number: i + 1,
                name: name.clone(),
                position: self.states[i].map(|s| [s[0], s[1]]),
                task: self.controller.task(i).map(|t| (t.instruction.clone(), t.understood.goal)),
            })
            .collect();
        FleetView {
            fleet: self.fleet.describe(),
            robots,
            estop: self.controller.engaged(),
            clock: self.clock,
            arena_half: self.set.arena_half,
            arrive_distance: self.set.arrive_distance,
            question: self.question(),
        }
    }

    /// Stop every robot (leaving the console, or on a signal).
    pub fn shutdown(&mut self) -> Vec<Note> {
        let notes = self.stop_all("shutdown");
        self.record(notes)
    }
}

/// Whether the policy acts now, `since` seconds after its last decision (`due`: a new task
/// wants one at once), and if so the time since that decision to carry on from. A regular
/// decision keeps the phase (the period is subtracted, so a real fleet's tick jitter does
/// not stretch the period); a forced one, or a stall of more than a period, starts it again.
fn next_phase(since: f64, period: f64, due: bool) -> Option<f64> {
    if !due && since + 1e-9 < period {
        return None;
    }
    let rest = since - period;
    Some(if due || rest + 1e-9 >= period { 0.0 } else { rest.max(0.0) })
}

/// The one-line help a `help` command prints (the TUI's `?` shows the full screen).
pub const HELP_LINE: &str =
    "\"robot 2, go to the north west corner\" · \"robots 1 and 3, ...\" · \"all, ...\" · \
     \"stop [robot N]\" · \"estop\" / Esc · \"release\" · \"status\" · \"quit\"";

#[cfg(test)]
mod tests {
    use super::next_phase;

    #[test]
    fn decisions_keep_their_phase_under_tick_jitter() {
        // Ticks of 0.1 s that arrive 0-30 ms late: decisions stay one period apart on
        // average instead of drifting by the lateness of the tick that crossed the period.
        let (mut since, mut clock, mut decisions) = (0.0, 0.0, Vec::new());
        for i in 0..1000 {
            let dt = 0.1 + 0.03 * f64::from(i % 4) / 3.0;
            clock += dt;
            since += dt;
            if let Some(rest) = next_phase(since, 1.0, false) {
                since = rest;
                decisions.push(clock);
            }
        }
        let span = decisions.last().unwrap() - decisions[0];
        let mean = span / (decisions.len() - 1) as f64;
        assert!((mean - 1.0).abs() < 0.02, "mean period {mean}");
        assert!(decisions.windows(2).all(|w| w[1] - w[0] < 1.2));
    }

    #[test]
    fn a_new_task_decides_at_once_and_a_stall_does_not_burst() {
        assert_eq!(next_phase(0.3, 1.0, false), None);
        assert_eq!(next_phase(0.3, 1.0, true), Some(0.0));
        let rest = next_phase(1.04, 1.0, false).unwrap();
        assert!((rest - 0.04).abs() < 1e-12);
        // A 3.5 s stall gives one decision, then a full period again.
        assert_eq!(next_phase(3.5, 1.0, false), Some(0.0));
    }
}
