//! Sequences and patrols in a session: every leg is checked before the first moves, each
//! leg starts when the last was reached (or its wait is over), `cancel` drops what is left,
//! and `undo` puts back the tasks and queues from before the last command.

use murmur_language::sequence::{Leg, Sequence};

use super::super::command::Targets;
use super::super::queue::Queue;
use super::{Level, Note, Pending, Session, Unsure};

/// Commands `undo` can go back over.
const UNDO_DEPTH: usize = 32;

impl Session {
    /// `targets` told `seq`: refused when a leg would be, asked about (or refused, in a
    /// script) when a leg is doubtful, else started.
    pub(super) fn sequence(
        &mut self,
        targets: Targets,
        idx: Vec<usize>,
        seq: Sequence,
    ) -> Vec<Note> {
        let doubt = match self.check_legs(&idx, &seq) {
            Ok(d) => d,
            Err(why) => {
                return vec![Note::new(Level::Error, format!("{targets}: not moved, {why}"))]
            }
        };
        let what = describe(&seq);
        match (doubt, self.set.unsure) {
            (None, _) => self.start_sequence(&targets, &idx, &seq),
            (Some(why), Unsure::Refuse) => {
                vec![Note::new(Level::Error, format!("{targets} {what}: not moved, {why}"))]
            }
            (Some(why), Unsure::Go) => {
                let mut notes = vec![Note::new(
                    Level::Warn,
                    format!("{targets} {what}: {why}; moving anyway (--unsure go)"),
                )];
                notes.extend(self.start_sequence(&targets, &idx, &seq));
                notes
            }
            (Some(why), Unsure::Ask) => {
                let q = format!("{targets} {what}: {why}. Move? y / n");
                let sequence = Some((idx, seq));
                self.pending =
                    Some(Pending { targets, orders: Vec::new(), sequence, text: Some(q.clone()) });
                vec![Note::new(Level::Ask, q)]
            }
        }
    }

    /// Why a leg cannot be done (`Err`) or is doubtful (`Ok(Some)`). Sentence legs are read
    /// now; legs stated from where a robot will be are checked when they start.
    fn check_legs(&mut self, idx: &[usize], seq: &Sequence) -> Result<Option<String>, String> {
        let mut doubt = None;
        for (k, leg) in seq.legs.iter().enumerate() {
            let Leg::Go(text) = leg else { continue };
            let at =
                |why: String| format!("leg {} of {} (\"{text}\"): {why}", k + 1, seq.legs.len());
            let stated = murmur_language::stated::parse(text).map_err(|e| at(e.to_string()))?;
            if stated.is_some() {
                continue;
            }
            let planned = self.plan_orders(idx, text).map_err(at)?;
            let unsure = planned.orders.first().and_then(|(_, a)| a.understood.unsure.clone());
            doubt = doubt.or(unsure.map(at));
        }
        Ok(doubt)
    }

    pub(super) fn start_sequence(
        &mut self,
        targets: &Targets,
        idx: &[usize],
        seq: &Sequence,
    ) -> Vec<Note> {
        self.remember(idx);
        let mut notes = vec![Note::new(Level::Info, format!("{targets}: {}", describe(seq)))];
        for &i in idx {
            self.queues[i] = Some(Queue::new(seq));
            notes.extend(self.start_leg(i));
        }
        notes
    }

    /// Start robot `i`'s current leg; a leg that cannot start drops the rest of its queue.
    fn start_leg(&mut self, i: usize) -> Vec<Note> {
        let Some(q) = &mut self.queues[i] else { return Vec::new() };
        let (leg, at) = (q.leg().cloned(), q.position());
        match leg {
            None => {
                self.queues[i] = None;
                Vec::new()
            }
            Some(Leg::Wait(s)) => {
                q.wait_until = Some(self.clock + s);
                self.hold(i);
                vec![Note::new(Level::Info, format!("robot {} waits {s:.0} s ({at})", i + 1))]
            }
            Some(Leg::Go(text)) => match self.plan_orders(&[i], &text) {
                Ok(p) => {
                    self.plan = self.make_plan(&p.orders).ok();
                    let note = self.assign_orders(&p.orders, true);
                    let spread =
                        p.note.map(|n| Note::new(Level::Info, format!("robot {}: {n}", i + 1)));
                    spread
                        .into_iter()
                        .chain([Note::new(note.level, format!("{} ({at})", note.text))])
                        .collect()
                }
                Err(why) => {
                    self.queues[i] = None;
                    let text = format!("robot {} ({at}) \"{text}\": not moved, {why}; the rest of its queue is dropped", i + 1);
                    vec![Note::new(Level::Error, text)]
                }
            },
        }
    }

    /// Robot `i` reached its leg's goal (or its wait is over): the next leg, or done.
    pub(super) fn next_leg(&mut self, i: usize) -> Vec<Note> {
        let Some(q) = &mut self.queues[i] else { return Vec::new() };
        let laps = q.laps();
        let patrol = q.is_patrol();
        if q.advance().is_none() {
            self.queues[i] = None;
            return vec![Note::new(Level::Info, format!("robot {} finished its sequence", i + 1))];
        }
        let mut notes = Vec::new();
        if patrol && self.queues[i].as_ref().is_some_and(|q| q.laps() > laps) {
            notes.push(Note::new(
                Level::Info,
                format!("robot {}: patrol lap {} done", i + 1, laps + 1),
            ));
        }
        notes.extend(self.start_leg(i));
        notes
    }

    /// Robots whose wait is over move on.
    pub(super) fn end_waits(&mut self) -> Vec<Note> {
        let over: Vec<usize> = (0..self.queues.len())
            .filter(|&i| {
                self.queues[i]
                    .as_ref()
                    .and_then(|q| q.wait_until)
                    .is_some_and(|t| self.clock + 1e-9 >= t)
            })
            .collect();
        over.into_iter().flat_map(|i| self.next_leg(i)).collect()
    }

    /// `cancel`: drop the queues of `targets`; their current legs go on.
    pub(super) fn cancel(&mut self, targets: &Targets) -> Note {
        let idx = match targets.resolve(self.names.len()) {
            Ok(i) => i,
            Err(e) => return Note::new(Level::Error, e.to_string()),
        };
        let dropped: Vec<String> = idx
            .iter()
            .filter_map(|&i| {
                self.queues[i].take().map(|q| format!("robot {} (was at {})", i + 1, q.position()))
            })
            .collect();
        if dropped.is_empty() {
            return Note::new(Level::Info, format!("{targets}: no queue to cancel"));
        }
        Note::new(
            Level::Info,
            format!(
                "queue dropped for {}; each carries on to its current goal",
                dropped.join(", ")
            ),
        )
    }

    /// Keep robots `idx`'s tasks and queues as they are, for `undo`.
    pub(super) fn remember(&mut self, idx: &[usize]) {
        if self.history.len() == UNDO_DEPTH {
            self.history.remove(0);
        }
        let kept = idx
            .iter()
            .map(|&i| (i, self.controller.task(i).cloned(), self.queues[i].clone()))
            .collect();
        self.history.push(kept);
    }

    /// `undo`: the tasks and queues from before the last command.
    pub(super) fn undo(&mut self) -> Note {
        if self.controller.engaged() {
            return Note::new(
                Level::Error,
                super::super::control::ControlError::EStopped.to_string(),
            );
        }
        let Some(kept) = self.history.pop() else {
            return Note::new(Level::Info, "nothing to undo");
        };
        let mut tasks = self.controller.all_tasks();
        let mut changed = Vec::with_capacity(kept.len());
        for (i, task, queue) in kept {
            tasks[i] = task;
            self.queues[i] = queue;
            changed.push(i);
        }
        self.controller.restore(tasks);
        for &i in &changed {
            self.arrived[i] = false;
            self.started[i] = self.clock;
            self.took[i] = None;
            if self.controller.task(i).is_none() {
                self.commands[i] = [0.0; 2];
            }
        }
        self.plan = None;
        self.decide_now = true;
        let list: Vec<String> = changed.iter().map(|i| (i + 1).to_string()).collect();
        Note::new(
            Level::Info,
            format!(
                "undone: robots {} have their tasks from before the last command",
                list.join(", ")
            ),
        )
    }
}

/// "a sequence of 3 legs" / "a patrol between A and B".
fn describe(seq: &Sequence) -> String {
    let legs: Vec<String> = seq
        .legs
        .iter()
        .map(|l| match l {
            Leg::Go(t) => format!("\"{t}\""),
            Leg::Wait(s) => format!("wait {s:.0} s"),
        })
        .collect();
    if seq.repeat {
        format!("a patrol between {} until stopped", legs.join(" and "))
    } else {
        format!("a sequence of {} legs: {}", legs.len(), legs.join(", then "))
    }
}
