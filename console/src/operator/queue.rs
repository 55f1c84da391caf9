//! A robot's queue of legs: a sequence runs its legs once, each started when the last was
//! reached (or its wait is over); a patrol runs them again and again until stopped.

use murmur_language::sequence::{Leg, Sequence};

/// Legs left for one robot.
#[derive(Debug, Clone, PartialEq)]
pub struct Queue {
    legs: Vec<Leg>,
    /// Index of the leg running now.
    current: usize,
    repeat: bool,
    /// Laps finished (a patrol).
    laps: usize,
    /// A wait leg ends at this session time, seconds.
    pub wait_until: Option<f64>,
}

impl Queue {
    /// A queue about to start `seq`'s first leg.
    pub fn new(seq: &Sequence) -> Self {
        Self { legs: seq.legs.clone(), current: 0, repeat: seq.repeat, laps: 0, wait_until: None }
    }

    /// The leg running now.
    pub fn leg(&self) -> Option<&Leg> {
        self.legs.get(self.current)
    }

    /// Move on to the next leg and return it; `None` when a sequence is done (a patrol never
    /// is).
    pub fn advance(&mut self) -> Option<&Leg> {
        self.wait_until = None;
        self.current += 1;
        if self.current >= self.legs.len() {
            if !self.repeat || self.legs.is_empty() {
                return None;
            }
            self.current = 0;
            self.laps += 1;
        }
        self.legs.get(self.current)
    }

    /// Whether it repeats.
    pub fn is_patrol(&self) -> bool {
        self.repeat
    }

    /// Laps finished.
    pub fn laps(&self) -> usize {
        self.laps
    }

    /// "leg 2/3", or "lap 2, leg 1/2" for a patrol.
    pub fn position(&self) -> String {
        let at = format!("leg {}/{}", self.current + 1, self.legs.len());
        if self.repeat {
            format!("lap {}, {at}", self.laps + 1)
        } else {
            at
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seq(repeat: bool) -> Sequence {
        Sequence { legs: vec![Leg::Go("a".into()), Leg::Wait(2.0), Leg::Go("b".into())], repeat }
    }

    #[test]
    fn a_sequence_runs_once_and_a_patrol_laps() {
        let mut q = Queue::new(&seq(false));
        assert_eq!(q.leg(), Some(&Leg::Go("a".into())));
        assert_eq!(q.position(), "leg 1/3");
        assert_eq!(q.advance(), Some(&Leg::Wait(2.0)));
        assert_eq!(q.advance(), Some(&Leg::Go("b".into())));
        assert_eq!(q.advance(), None);
        let mut p = Queue::new(&seq(true));
        for _ in 0..3 {
            p.advance();
        }
        assert_eq!(
            (p.leg(), p.laps(), p.position().as_str()),
            (Some(&Leg::Go("a".into())), 1, "lap 2, leg 1/3")
        );
    }
}
