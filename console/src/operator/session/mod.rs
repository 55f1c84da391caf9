//! One operator session: lines in, notes out, the control loop ticking in between. It owns
//! the fleet link, the interpreter and the policy; the TUI and the headless script drive it
//! the same way, so what a script proves is what an operator gets.

use std::time::Instant;

use murmur_robot_model::RobotConfig;

use super::command::{self, Command, Targets};
use super::control::{Assignment, Controller};
use super::fleet::{FleetBackend, State};
use super::fleet_view::StatusInputs;
pub use super::fleet_view::{Arrival, FleetView, LinkView, RobotStatus, RobotView};
use super::journal::Journal;
use super::link_health::LinkMeter;
use super::preview::{self, Plan, PlanSettings};
use super::queue::Queue;
use super::task_log::{TaskLog, TaskRecord};
use murmur_language::place_words::place_named;
use murmur_language::sequence::{self, Sequence};
use murmur_language::site::Site;
use murmur_language::understanding::Interpreter;
use murmur_pipeline::policy::QPolicy;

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

/// How a session is set up.
#[derive(Debug, Clone)]
pub struct SessionSettings {
    /// The policy's period, seconds (the rate its data was recorded at).
    pub period: f64,
    /// Half the arena's side, metres.
    pub arena_half: f64,
    /// A robot within this of its goal has arrived, metres.
    pub arrive_distance: f64,
    /// What to do with doubtful sentences.
    pub unsure: Unsure,
    /// The robot model plans are rolled forward in.
    pub robot: RobotConfig,
    /// The site's named places (a goal this close to one is shown by its name).
    pub places: Vec<(String, [f64; 2])>,
    /// The site: its own places are read by name before the encoder.
    pub site: Site,
    /// The most legs a sequence may hold.
    pub max_legs: usize,
}

/// A plan look this far ahead at most, seconds.
const PLAN_HORIZON: f64 = 40.0;
/// Noisy rollouts behind each plan's resting places.
pub const PLAN_SAMPLES: usize = 8;
/// Centres predicted closer than this are named in the question, metres.
const NEAR_DISTANCE: f64 = 0.4;
/// The time constant of the speed the status is judged on, seconds.
const SPEED_SMOOTHING: f64 = 0.5;
/// A goal this close to a named place is shown by the place's name, metres.
const NAMED_WITHIN: f64 = 0.15;

/// The plan on show: made at `made_at` for robots `robots`.
#[derive(Debug, Clone)]
struct ShownPlan {
    plan: Plan,
    made_at: f64,
    robots: Vec<usize>,
}

/// What a task line tells each robot it names: one assignment per robot (a sentence gives
/// them all the same one; a stated goal can differ per robot).
type Orders = Vec<(usize, Assignment)>;

/// A robot's task and queue as they were, for `undo`.
type Kept = (usize, Option<Assignment>, Option<Queue>);

struct Pending {
    targets: Targets,
    orders: Orders,
    /// A sequence waiting for the answer (its robots and legs) instead of `orders`.
    sequence: Option<(Vec<usize>, Sequence)>,
    /// The question, when it is not made from `orders`.
    text: Option<String>,
}

mod orders;
mod sequences;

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
    ages: Vec<Option<f64>>,
    plan: Option<ShownPlan>,
    estop_at: Option<f64>,
    told_to_stop: Vec<bool>,
    started: Vec<f64>,
    took: Vec<Option<f64>>,
    meter: LinkMeter,
    speeds: Vec<Option<f64>>,
    origins: Vec<Option<[f64; 2]>>,
    queues: Vec<Option<Queue>>,
    task_log: TaskLog,
    /// Each robot's place at its last [`TRAIL`] decisions.
    trails: Vec<std::collections::VecDeque<[f64; 2]>>,
    /// Per command, the robots it changed with their tasks and queues before it.
    history: Vec<Vec<Kept>>,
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
            ages: vec![None; n],
            plan: None,
            estop_at: None,
            told_to_stop: vec![false; n],
            started: vec![0.0; n],
            took: vec![None; n],
            meter: LinkMeter::default(),
            speeds: vec![None; n],
            origins: vec![None; n],
            queues: vec![None; n],
            task_log: TaskLog::new(n),
            trails: vec![std::collections::VecDeque::new(); n],
            history: Vec::new(),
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
                format!("not asked any more: \"{}\" for {}", instruction(&p.orders), p.targets),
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
            Ok(Command::Places) => notes.extend(self.places()),
            Ok(Command::Stop(t)) => notes.push(self.stop(&t)),
            Ok(Command::Cancel(t)) => notes.push(self.cancel(&t)),
            Ok(Command::Undo) => notes.push(self.undo()),
            Ok(Command::Swap(a, b)) => notes.extend(self.swap(a, b)),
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
            self.plan = None;
            return vec![Note::new(Level::Info, format!("{}: not moved", p.targets))];
        }
        if let Some((idx, seq)) = &p.sequence {
            return self.start_sequence(&p.targets, idx, seq);
        }
        vec![self.apply(&p.targets, &p.orders)]
    }

    /// The question waiting for an answer, if any.
    pub fn question(&self) -> Option<String> {
        self.pending.as_ref().map(|p| {
            if let Some(t) = &p.text {
                return t.clone();
            }
            let why = p.orders.first().and_then(|(_, a)| a.understood.unsure.as_deref());
            format!(
                "{}: {}. Move? y / n",
                self.seen(&p.targets, &p.orders),
                why.unwrap_or("unsure")
            )
        })
    }

    /// `robot 2 "..." -> south edge (-1.08 N, +0.00 E) +- 0.01 m, arrives in ~7 s (path on the
    /// map)`, with a predicted near-collision named.
    fn seen(&self, targets: &Targets, orders: &Orders) -> String {
        let plan = self.plan.as_ref().map_or(String::new(), |p| self.describe_plan(p));
        let goal = |a: &Assignment| {
            let name =
                self.place_name(a.understood.goal).map_or(String::new(), |n| format!("{n} "));
            format!("{name}{}", a.understood.describe())
        };
        let first = orders.first().map(|(_, a)| a);
        let same = orders
            .iter()
            .all(|(_, a)| Some(&a.understood.goal) == first.map(|f| &f.understood.goal));
        let goals = match first {
            Some(a) if same => goal(a),
            _ => {
                let each: Vec<String> =
                    orders.iter().map(|(i, a)| format!("robot {} {}", i + 1, goal(a))).collect();
                each.join("; ")
            }
        };
        format!("{targets} \"{}\" -> {goals}{plan}", instruction(orders))
    }

    /// ", arrives in ~7 s (path on the map)" and any near-collision.
    fn describe_plan(&self, p: &ShownPlan) -> String {
        let times: Vec<Option<f64>> = p.robots.iter().map(|&i| p.plan.arrival[i]).collect();
        let verb = if p.robots.len() == 1 { "arrives" } else { "arrive" };
        let mut out = match times.iter().copied().collect::<Option<Vec<f64>>>() {
            Some(t) if !t.is_empty() => {
                let last = t.iter().copied().fold(0.0, f64::max);
                format!(", {verb} in ~{last:.0} s (path on the map)")
            }
            _ => format!(", does not arrive within {PLAN_HORIZON:.0} s (path on the map)"),
        };
        if let Some(m) = p.plan.near_miss {
            out.push_str(&format!(
                "; robots {} and {} come within {:.2} m at ~{:.0} s",
                m.a + 1,
                m.b + 1,
                m.distance,
                m.at
            ));
        }
        out
    }

    /// The site's name for `goal`, if it is one of its places.
    fn place_name(&self, goal: [f64; 2]) -> Option<&str> {
        place_named(&self.set.places, goal, NAMED_WITHIN)
    }

    /// Roll the policy forward with the robots of `orders` given theirs, the others keeping
    /// their tasks.
    fn make_plan(&mut self, orders: &Orders) -> Result<ShownPlan, String> {
        let mut tasks = self.controller.goals();
        for (i, a) in orders {
            tasks[*i] = Some((a.understood.vector.clone(), a.understood.goal));
        }
        let set = PlanSettings {
            period: self.set.period,
            horizon: PLAN_HORIZON,
            arrive_distance: self.set.arrive_distance,
            near_distance: NEAR_DISTANCE,
            samples: PLAN_SAMPLES,
            tau: self.controller.tau(),
            shield: self.controller.shield(),
        };
        let plan = preview::plan(&self.states, &tasks, self.policy.as_mut(), &self.set.robot, set)
            .map_err(|e| format!("no plan: {e:#}"))?;
        let robots = orders.iter().map(|(i, _)| *i).collect();
        Ok(ShownPlan { plan, made_at: self.clock, robots })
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
        let refuse = |why: String| {
            vec![Note::new(Level::Error, format!("{targets} \"{instruction}\": not moved, {why}"))]
        };
        match sequence::parse(instruction, self.set.max_legs) {
            Err(e) => return refuse(e.to_string()),
            Ok(Some(seq)) => return self.sequence(targets, idx, seq),
            Ok(None) => {}
        }
        let planned = match self.plan_orders(&idx, instruction) {
            Ok(p) => p,
            Err(why) => return refuse(why),
        };
        let orders = planned.orders;
        let mut notes: Vec<Note> = planned
            .note
            .map(|n| Note::new(Level::Info, format!("{targets}: {n}")))
            .into_iter()
            .collect();
        match self.make_plan(&orders) {
            Ok(p) => self.plan = Some(p),
            Err(e) => {
                self.plan = None;
                notes.push(Note::new(Level::Warn, e));
            }
        }
        let unsure = orders.first().and_then(|(_, a)| a.understood.unsure.clone());
        let Some(why) = unsure else {
            notes.push(self.apply(&targets, &orders));
            return notes;
        };
        let seen = self.seen(&targets, &orders);
        notes.extend(match self.set.unsure {
            Unsure::Refuse => vec![Note::new(Level::Error, format!("{seen}: not moved, {why}"))],
            Unsure::Go => vec![
                Note::new(Level::Warn, format!("{seen}: {why}; moving anyway (--unsure go)")),
                self.apply(&targets, &orders),
            ],
            Unsure::Ask => {
                self.pending = Some(Pending { targets, orders, sequence: None, text: None });
                vec![Note::new(Level::Ask, self.question().unwrap_or_default())]
            }
        });
        notes
    }

    /// An operator's new command for the robots of `orders`: their queues go.
    fn apply(&mut self, _targets: &Targets, orders: &Orders) -> Note {
        let idx: Vec<usize> = orders.iter().map(|(i, _)| *i).collect();
        self.remember(&idx);
        self.assign_orders(orders, false)
    }

    /// `swap robots a and b` (1-based).
    fn swap(&mut self, a: usize, b: usize) -> Vec<Note> {
        let targets = Targets::Robots(vec![a.min(b), a.max(b)]);
        if let Err(e) = targets.resolve(self.names.len()) {
            return vec![Note::new(Level::Error, e.to_string())];
        }
        match self.swap_orders(a - 1, b - 1) {
            Ok(orders) => vec![self.apply(&targets, &orders)],
            Err(why) => {
                vec![Note::new(Level::Error, format!("swap robots {a} and {b}: not moved, {why}"))]
            }
        }
    }

    /// How far robot `i` is from its open task's goal.
    fn open_distance(&self, i: usize) -> Option<f64> {
        let (g, s) = (self.task_log.open_goal(i)?, self.states.get(i).copied().flatten()?);
        Some((s[0] - g[0]).hypot(s[1] - g[1]))
    }

    /// Robots `idx`'s open tasks end where they stand.
    fn end_tasks(&mut self, idx: &[usize]) {
        for &i in idx {
            let off = self.open_distance(i);
            self.task_log.ended(i, off);
        }
    }

    /// Every task so far; open ones with their distance now.
    pub fn task_records(&self) -> Vec<TaskRecord> {
        let mut log = self.task_log.clone();
        for i in 0..self.names.len() {
            log.ended(i, self.open_distance(i));
        }
        log.records().to_vec()
    }

    /// Stand robot `i` still, keeping its queue (a wait leg).
    fn hold(&mut self, i: usize) {
        self.end_tasks(&[i]);
        self.controller.stop(&[i]);
        self.commands[i] = [0.0; 2];
    }

    /// Give the robots of `orders` their assignments; `keep_queue`: a leg of their own queue.
    fn assign_orders(&mut self, orders: &Orders, keep_queue: bool) -> Note {
        if self.controller.engaged() {
            return Note::new(Level::Error, super::control::ControlError::EStopped.to_string());
        }
        for (i, a) in orders {
            if let Err(e) = self.controller.assign(&[*i], a) {
                return Note::new(Level::Error, e.to_string());
            }
        }
        for (i, a) in orders {
            let off = self.open_distance(*i);
            self.task_log.started(*i, &a.instruction, a.understood.goal, self.clock, off);
        }
        for &(i, _) in orders {
            if !keep_queue {
                self.queues[i] = None;
            }
            self.origins[i] = self.states[i].map(|s| [s[0], s[1]]);
            self.arrived[i] = false;
            self.told_to_stop[i] = false;
            self.started[i] = self.clock;
            self.took[i] = None;
        }
        // Decide at the next tick rather than a period later.
        self.decide_now = true;
        let robots: Vec<usize> = orders.iter().map(|(i, _)| i + 1).collect();
        let targets = match robots.as_slice() {
            [one] => Targets::Robots(vec![*one]),
            _ if robots.len() == self.names.len() => Targets::All,
            _ => Targets::Robots(robots),
        };
        Note::new(Level::Info, self.seen(&targets, orders))
    }

    fn stop(&mut self, targets: &Targets) -> Note {
        let idx = match targets.resolve(self.names.len()) {
            Ok(i) => i,
            Err(e) => return Note::new(Level::Error, e.to_string()),
        };
        self.controller.stop(&idx);
        self.end_tasks(&idx);
        for &i in &idx {
            self.queues[i] = None;
            self.commands[i] = [0.0; 2];
            self.told_to_stop[i] = true;
        }
        self.plan = None;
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
        self.plan = None;
        if !self.controller.engaged() {
            self.estop_at = Some(self.clock);
        }
        self.controller.estop();
        let mut notes = self.stop_all("E-STOP");
        notes.push(Note::new(
            Level::Warn,
            "E-STOP engaged: every task dropped; `release` to command again",
        ));
        notes
    }

    /// One note per robot: where it is, what it is doing, what it was told, how far from its
    /// goal.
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
                    (None, _) => "no task".into(),
                };
                let status = r.status.label();
                Note::new(
                    Level::Info,
                    format!("robot {} ({}): {status}, {at}, {task}", r.number, r.name),
                )
            })
            .collect();
        if v.estop {
            notes.push(Note::new(Level::Warn, "the e-stop is engaged"));
        }
        notes
    }

    /// The site's places by name.
    pub fn site_places(&self) -> &[(String, [f64; 2])] {
        &self.set.places
    }

    /// The site's places by name, and the goals that can be stated outright.
    fn places(&self) -> Vec<Note> {
        let named: Vec<String> = self
            .set
            .places
            .iter()
            .map(|(n, g)| format!("{n} ({:+.2} N, {:+.2} E)", g[0], g[1]))
            .collect();
        let lim = self.goal_limit();
        let aliases: Vec<String> = self
            .set
            .site
            .own()
            .iter()
            .filter(|p| !p.aliases.is_empty())
            .map(|p| format!("{} = {}", p.name, p.aliases.join(" = ")))
            .collect();
        let aliases = if aliases.is_empty() {
            String::new()
        } else {
            format!(" (also: {})", aliases.join("; "))
        };
        vec![
            Note::new(Level::Info, format!("places: {}{aliases}", named.join(" · "))),
            Note::new(
                Level::Info,
                format!(
                    "or state a goal: {} (inside +-{lim:.2} m)",
                    murmur_language::stated::FORMS
                ),
            ),
        ]
    }

    fn release(&mut self) -> Note {
        if !self.controller.engaged() {
            return Note::new(Level::Info, "the e-stop is not engaged");
        }
        self.controller.release();
        self.estop_at = None;
        self.told_to_stop.iter_mut().for_each(|t| *t = false);
        Note::new(Level::Info, "e-stop released: robots stay stopped until given a task")
    }

    fn stop_all(&mut self, why: &str) -> Vec<Note> {
        let all: Vec<usize> = (0..self.names.len()).collect();
        self.end_tasks(&all);
        self.controller.stop(&all);
        self.queues.iter_mut().for_each(|q| *q = None);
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
        let read = Instant::now();
        self.states = self.fleet.states();
        self.ages = self.fleet.state_ages();
        self.smooth_speeds(dt);
        notes.extend(self.end_waits());
        let due = std::mem::take(&mut self.decide_now);
        let decided = next_phase(self.since_decision, self.set.period, due);
        if let Some(since) = decided {
            self.since_decision = since;
            notes.extend(self.decide());
        }
        if let Err(e) = self.fleet.send(&self.commands) {
            notes.push(Note::new(Level::Error, format!("commands not sent: {e:#}")));
        }
        if decided.is_some() {
            self.meter.decided(self.clock, read.elapsed().as_secs_f64());
        }
        notes
    }

    /// Each robot's reported speed, low-passed over about [`SPEED_SMOOTHING`] seconds: a
    /// standing robot's measurement noise must not read as motion.
    fn smooth_speeds(&mut self, dt: f64) {
        let keep = (-dt / SPEED_SMOOTHING).exp();
        for (s, state) in self.speeds.iter_mut().zip(&self.states) {
            *s = state.map(|st| {
                let v = st[2].hypot(st[3]);
                s.map_or(v, |old| keep * old + (1.0 - keep) * v)
            });
        }
    }

    fn decide(&mut self) -> Vec<Note> {
        let mut notes = self.watch_states();
        let positions = self.positions();
        self.task_log.collided(&close_pairs(&positions, COLLISION_RADIUS));
        for (trail, p) in self.trails.iter_mut().zip(&positions) {
            if let Some(p) = p {
                if trail.len() == TRAIL {
                    trail.pop_front();
                }
                trail.push_back(*p);
            }
        }
        if let Some(goals) = self.interpreter.goal_tasks() {
            let limit = self.goal_limit();
            self.controller.retarget_followers(&self.states, goals, limit);
        }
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
        let mut reached = Vec::new();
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
                self.took[i] = Some(self.clock - self.started[i]);
                self.task_log.reached(i, self.clock);
                notes.push(Note::new(
                    Level::Info,
                    format!(
                        "robot {} reached its goal at {:.1} s ({d:.2} m off): \"{}\"",
                        i + 1,
                        self.clock,
                        t.instruction
                    ),
                ));
                reached.push(i);
            }
        }
        for i in reached {
            notes.extend(self.next_leg(i));
        }
        notes
    }

    /// What the screen shows.
    pub fn view(&self) -> FleetView {
        let robots = (0..self.names.len()).map(|i| self.robot_view(i)).collect();
        let paths = self.shown_plan().map_or_else(Vec::new, |p| p.plan.paths.clone());
        FleetView {
            fleet: self.fleet.describe(),
            robots,
            estop: self.controller.engaged(),
            clock: self.clock,
            arena_half: self.set.arena_half,
            arrive_distance: self.set.arrive_distance,
            question: self.question(),
            link: self.meter.view(&self.ages),
            paths,
            places: self.set.places.iter().map(|(_, g)| *g).collect(),
            trails: self.trails.iter().map(|t| t.iter().copied().collect()).collect(),
        }
    }

    /// The plan, while a robot it was made for still has that task and has not arrived.
    fn shown_plan(&self) -> Option<&ShownPlan> {
        let p = self.plan.as_ref()?;
        let live = |&i: &usize| self.controller.task(i).is_some() && !self.arrived[i];
        (self.pending.is_some() || p.robots.iter().any(live)).then_some(p)
    }

    fn robot_view(&self, i: usize) -> RobotView {
        // A queued robot's task says where in its queue it is: "[2/3] the SW corner".
        let queued = |text: &str| match &self.queues[i] {
            Some(q) => format!("[{}] {text}", q.position()),
            None => text.to_string(),
        };
        let task = self.controller.task(i).map(|t| (queued(&t.instruction), t.understood.goal));
        let mut view = RobotView {
            number: i + 1,
            name: self.names[i].clone(),
            position: self.states[i].map(|s| [s[0], s[1]]),
            goal_name: task.as_ref().and_then(|(_, g)| self.place_name(*g)).map(str::to_string),
            task,
            status: RobotStatus::Idle,
            arrival: None,
        };
        let inputs = StatusInputs {
            estop_for: self.estop_at.map(|t| self.clock - t),
            speed: self.speeds[i],
            state_age: self.ages.get(i).copied().flatten(),
            has_task: view.task.is_some(),
            told_to_stop: self.told_to_stop[i],
            goal_distance: view.goal_distance(),
        };
        view.status = RobotStatus::of(&inputs, self.set.arrive_distance);
        // Any robot whose task the plan was made with (it started before the plan).
        let planned = |p: &&ShownPlan| self.started[i] <= p.made_at && !self.arrived[i];
        let predicted = self.shown_plan().filter(planned).and_then(|p| {
            let left = p.plan.arrival[i]? - (self.clock - p.made_at);
            Some(Arrival::In(left.max(0.0)))
        });
        view.arrival = match (view.status, self.took[i]) {
            (RobotStatus::Arrived, Some(t)) => Some(Arrival::Took(t)),
            _ => predicted.filter(|_| view.task.is_some()),
        };
        view
    }

    /// Stop every robot (leaving the console, or on a signal).
    pub fn shutdown(&mut self) -> Vec<Note> {
        let notes = self.stop_all("shutdown");
        self.record(notes)
    }
}

/// Decisions a robot's trail on the map goes back.
const TRAIL: usize = 8;

/// Robots closer than this have collided (a task record counts it), metres.
const COLLISION_RADIUS: f64 = 0.4;

/// Pairs of robots (0-based) with states closer than `r`.
fn close_pairs(p: &[Option<[f64; 2]>], r: f64) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            if let (Some(a), Some(b)) = (p[i], p[j]) {
                if (a[0] - b[0]).hypot(a[1] - b[1]) < r {
                    out.push((i, j));
                }
            }
        }
    }
    out
}

/// What the robots of `orders` were told (the same line for all).
fn instruction(orders: &Orders) -> &str {
    orders.first().map_or("", |(_, a)| a.instruction.as_str())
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
    "\"robot 2, go to the north west corner\" · \"robot 1, go to 0.5, -0.3\" · \"robot 1, follow \
     robot 2\" · \"robots 1 and 3, ...\" · \"all, ...\" · \"stop [robot N]\" · \"estop\" / Esc · \
     \"release\" · \"status\" · \"places\" · \"quit\"";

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
