//! From a task line to each robot's assignment: a team order (spread out, line up, gather),
//! a goal stated outright, or a sentence for the encoder; robots told one place get distinct
//! spots around it.

use murmur_language::team_forms::{self, TeamForm};
use murmur_language::understanding::Understood;

use super::super::control::Assignment;
use super::super::stated_goals::{self, Fleet};
use super::super::team;
use super::{Orders, Session};

/// What a task line gives its robots, and what the log should say about how.
pub(super) struct Planned {
    pub orders: Orders,
    pub note: Option<String>,
}

impl Planned {
    fn plain(orders: Orders) -> Self {
        Self { orders, note: None }
    }
}

impl Session {
    /// Each robot's assignment for `instruction`. `Err`: why nothing moves.
    pub(super) fn plan_orders(
        &mut self,
        idx: &[usize],
        instruction: &str,
    ) -> Result<Planned, String> {
        if let Some(form) = team_forms::parse(instruction) {
            return self.team_orders(idx, instruction, &form).map(Planned::plain);
        }
        let orders = self.orders(idx, instruction)?;
        let planned = self.spread_shared(orders)?;
        Ok(self.avoid_held(planned))
    }

    /// A robot sent to a spot another robot's task holds (told earlier, or a leg of a
    /// sequence started before) takes the nearest free spot around it instead, and the log
    /// says so. Followers hold no spot: theirs moves.
    fn avoid_held(&self, mut planned: Planned) -> Planned {
        if self.interpreter.goal_tasks().is_none() {
            return planned;
        }
        let movers: Vec<usize> = planned.orders.iter().map(|(i, _)| *i).collect();
        let mut held: Vec<[f64; 2]> = (0..self.names.len())
            .filter(|j| !movers.contains(j))
            .filter_map(|j| self.controller.task(j))
            .filter(|a| a.follow.is_none())
            .map(|a| a.understood.goal)
            .collect();
        let mut moved = Vec::new();
        for (i, a) in &mut planned.orders {
            let goal = a.understood.goal;
            if a.follow.is_some() {
                continue;
            }
            let taken = held.iter().any(|h| team::dist(*h, goal) < team::SPACING - 1e-9);
            let spot = match taken {
                true => team::free_spot(goal, &held, self.goal_limit()).unwrap_or(goal),
                false => goal,
            };
            if spot != goal {
                self.move_goal(a, spot);
                moved.push(format!("robot {}", *i + 1));
            }
            held.push(spot);
        }
        if !moved.is_empty() {
            let who = match moved.len() == planned.orders.len() {
                true => String::new(),
                false => format!(" ({})", moved.join(", ")),
            };
            let note = format!(
                "another robot's task holds that place: the nearest free spot{who}, {} m away",
                team::SPACING
            );
            planned.note = Some(planned.note.map_or(note.clone(), |n| format!("{n}; {note}")));
        }
        planned
    }

    /// A goal stated outright made concrete for each robot, else what the sentence was
    /// understood as (the same for every robot).
    pub(super) fn orders(&mut self, idx: &[usize], instruction: &str) -> Result<Orders, String> {
        let stated = murmur_language::stated::parse(instruction).map_err(|e| e.to_string())?;
        let Some(goal) = stated else {
            if let Some(place) = self.set.site.find(instruction)? {
                let (at, what) = (place.at, format!("the site's {}", place.name));
                stated_goals::inside(at, self.goal_limit())
                    .map_err(|why| format!("the site's {}: {why}", place.name))?;
                let mut understood = self.interpreter.stated(instruction, at, what)?;
                // Said through another place ("the spot opposite the charger"), a site place
                // is asked about as a catalogue place is.
                let doubt = murmur_language::relations::doubt(instruction);
                understood.unsure = understood.unsure.or(doubt);
                return Ok(for_all(idx, instruction, understood));
            }
            let understood = self
                .interpreter
                .understand(instruction)
                .map_err(|e| format!("not understood: {e:#}"))?;
            if let Some(why) = understood.refused {
                return Err(format!(
                    "{why} (`places` lists the site's places and the other forms)"
                ));
            }
            return Ok(for_all(idx, instruction, understood));
        };
        let positions = self.positions();
        let fleet =
            Fleet { positions: &positions, origins: &self.origins, limit: self.goal_limit() };
        let mut orders = Vec::with_capacity(idx.len());
        for o in stated_goals::resolve(goal, idx, &fleet)? {
            let understood = self.interpreter.stated(instruction, o.goal, o.what)?;
            let a =
                Assignment { instruction: instruction.to_string(), understood, follow: o.follow };
            orders.push((o.robot, a));
        }
        Ok(orders)
    }

    /// Several robots told one place: each gets its own spot around it ([`team::around`]),
    /// matched by the least total distance, so the nearest takes the place itself.
    fn spread_shared(&mut self, orders: Orders) -> Result<Planned, String> {
        let first = orders.first().map(|(_, a)| a.understood.goal);
        let shared =
            orders.len() > 1 && orders.iter().all(|(_, a)| Some(a.understood.goal) == first);
        let (Some(place), true) = (first, shared) else { return Ok(Planned::plain(orders)) };
        if orders.iter().any(|(_, a)| a.follow.is_some()) || self.interpreter.goal_tasks().is_none()
        {
            return Ok(Planned::plain(orders));
        }
        let idx: Vec<usize> = orders.iter().map(|(i, _)| *i).collect();
        let spots = team::around(place, idx.len(), self.goal_limit())?;
        let of = self.match_spots(&idx, &spots)?;
        let mut out = Vec::with_capacity(orders.len());
        for ((i, mut a), s) in orders.into_iter().zip(of) {
            self.move_goal(&mut a, spots[s]);
            out.push((i, a));
        }
        let note = format!(
            "{} robots told one place: each takes its own spot around it, {} m apart, the nearest the place itself",
            idx.len(),
            team::SPACING
        );
        Ok(Planned { orders: out, note: Some(note) })
    }

    /// `spread out`, `line up along <edge>`, `gather at <place>`.
    fn team_orders(
        &mut self,
        idx: &[usize],
        instruction: &str,
        form: &TeamForm,
    ) -> Result<Orders, String> {
        if self.interpreter.goal_tasks().is_none() {
            return Err(
                "team orders need a policy that reads goals (a stage with output = \"goal\")"
                    .into(),
            );
        }
        let limit = self.goal_limit();
        let (spots, names): (Vec<[f64; 2]>, Vec<String>) = match form {
            TeamForm::SpreadOut => {
                if idx.len() > self.set.places.len() {
                    return Err(format!(
                        "{} robots and {} places: spread out gives each robot its own place",
                        idx.len(),
                        self.set.places.len()
                    ));
                }
                self.set
                    .places
                    .iter()
                    .map(|(n, g)| (*g, format!("the {n}, one place each")))
                    .unzip()
            }
            TeamForm::LineUp { place } => {
                let at = self.place_of(place)?;
                let line = team::along_edge(at, idx.len(), limit - team::SPACING / 2.0)?;
                let names = (0..line.len())
                    .map(|k| format!("spot {} of {} on the edge", k + 1, line.len()))
                    .collect();
                (line, names)
            }
            TeamForm::Gather { place } => {
                let at = self.place_of(place)?;
                let spots = team::around(at, idx.len(), limit)?;
                (
                    spots,
                    vec![format!("a spot {} m apart around the place", team::SPACING); idx.len()],
                )
            }
        };
        let of = self.match_spots(idx, &spots)?;
        let mut orders = Vec::with_capacity(idx.len());
        for (&i, s) in idx.iter().zip(of) {
            let understood = self.interpreter.stated(instruction, spots[s], names[s].clone())?;
            orders.push((
                i,
                Assignment { instruction: instruction.to_string(), understood, follow: None },
            ));
        }
        Ok(orders)
    }

    /// `swap robots a and b` (0-based): each to where the other is now.
    pub(super) fn swap_orders(&mut self, a: usize, b: usize) -> Result<Orders, String> {
        let positions = self.positions();
        let at = |i: usize| {
            positions
                .get(i)
                .copied()
                .flatten()
                .ok_or_else(|| format!("robot {} has no position yet", i + 1))
        };
        let (pa, pb) = (at(a)?, at(b)?);
        let mut orders = Vec::with_capacity(2);
        let instruction = format!("swap robots {} and {}", a + 1, b + 1);
        for (me, other, goal) in [(a, b, pb), (b, a, pa)] {
            let what = format!("where robot {} was", other + 1);
            let understood = self.interpreter.stated(&instruction, goal, what)?;
            orders.push((
                me,
                Assignment { instruction: instruction.clone(), understood, follow: None },
            ));
        }
        Ok(orders)
    }

    /// Where `place` (a sentence naming a place) was understood to be; refused when doubtful.
    fn place_of(&mut self, place: &str) -> Result<[f64; 2], String> {
        if let Some(p) = self.set.site.find(place)? {
            return Ok(p.at);
        }
        let u = self.interpreter.understand(place).map_err(|e| format!("not understood: {e:#}"))?;
        if let Some(why) = u.refused.or(u.unsure) {
            return Err(format!("\"{place}\": {why}"));
        }
        Ok(u.goal)
    }

    /// For robots `idx`, their spot indices (least total distance); every robot needs a state.
    fn match_spots(&self, idx: &[usize], spots: &[[f64; 2]]) -> Result<Vec<usize>, String> {
        let positions = self.positions();
        let at: Vec<[f64; 2]> = idx
            .iter()
            .map(|&i| positions[i].ok_or_else(|| format!("robot {} has no position yet", i + 1)))
            .collect::<Result<_, _>>()?;
        team::assign(&at, spots)
    }

    /// `a` sent to `spot` instead, as the policy reads a goal.
    fn move_goal(&self, a: &mut Assignment, spot: [f64; 2]) {
        if let Some(goals) = self.interpreter.goal_tasks() {
            a.understood.goal = spot;
            a.understood.vector = goals.stated(spot);
        }
    }

    pub(super) fn positions(&self) -> Vec<Option<[f64; 2]>> {
        self.states.iter().map(|s| s.map(|s| [s[0], s[1]])).collect()
    }

    /// Where a robot's centre can be: the arena less the robot's radius.
    pub(super) fn goal_limit(&self) -> f64 {
        self.set.arena_half - self.set.robot.radius
    }
}

/// The same assignment for every robot of `idx`.
fn for_all(idx: &[usize], instruction: &str, understood: Understood) -> Orders {
    let a = Assignment { instruction: instruction.to_string(), understood, follow: None };
    idx.iter().map(|&i| (i, a.clone())).collect()
}
