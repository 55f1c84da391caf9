//! One record per task a robot was given: reached or not, when, how far off it ended, and the
//! collisions it was in on the way. A script's JSON report carries them, and `murmur console
//! --script --min-success` gates CI on the share reached.

use serde::Serialize;

/// One task of one robot.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TaskRecord {
    /// The robot (1-based, as the table numbers it).
    pub robot: usize,
    /// What it was told (a leg's own instruction, for a queue).
    pub instruction: String,
    /// Where the task pointed when it was given, `[north, east]` metres.
    pub goal: [f64; 2],
    /// Session time it was given, seconds.
    pub started_at: f64,
    /// Whether the robot came within the arrival distance of its goal.
    pub reached: bool,
    /// Seconds from the start to arrival.
    pub time_s: Option<f64>,
    /// Distance to its goal when the task ended (replaced, stopped, or the session ended).
    pub final_distance: Option<f64>,
    /// Periods during the task in which the robot's centre was within the collision radius
    /// of another's.
    pub collisions: usize,
}

/// Every task so far, and each robot's open one.
#[derive(Debug, Clone, Default)]
pub struct TaskLog {
    records: Vec<TaskRecord>,
    open: Vec<Option<usize>>,
}

impl TaskLog {
    /// A log for `n` robots.
    pub fn new(n: usize) -> Self {
        Self { records: Vec::new(), open: vec![None; n] }
    }

    /// Robot `i` (0-based) got a task; its open one ends where it stands (`distance` to that
    /// one's goal).
    pub fn started(
        &mut self,
        i: usize,
        instruction: &str,
        goal: [f64; 2],
        at: f64,
        distance: Option<f64>,
    ) {
        self.ended(i, distance);
        self.open[i] = Some(self.records.len());
        self.records.push(TaskRecord {
            robot: i + 1,
            instruction: instruction.to_string(),
            goal,
            started_at: at,
            reached: false,
            time_s: None,
            final_distance: None,
            collisions: 0,
        });
    }

    /// Robot `i` reached its open task's goal at session time `at`.
    pub fn reached(&mut self, i: usize, at: f64) {
        if let Some(r) = self.open_record(i) {
            if !r.reached {
                r.reached = true;
                r.time_s = Some(at - r.started_at);
            }
        }
    }

    /// Robot `i`'s open task ends, `distance` from its goal.
    pub fn ended(&mut self, i: usize, distance: Option<f64>) {
        if let Some(r) = self.open_record(i) {
            r.final_distance = distance;
        }
        if let Some(o) = self.open.get_mut(i) {
            *o = None;
        }
    }

    /// One period's collisions: `pairs` of robots (0-based) within the collision radius.
    pub fn collided(&mut self, pairs: &[(usize, usize)]) {
        for &(a, b) in pairs {
            for i in [a, b] {
                if let Some(r) = self.open_record(i) {
                    r.collisions += 1;
                }
            }
        }
    }

    /// Robot `i`'s open task's goal, if it has one.
    pub fn open_goal(&self, i: usize) -> Option<[f64; 2]> {
        let k = self.open.get(i).copied().flatten()?;
        Some(self.records[k].goal)
    }

    /// Every record.
    pub fn records(&self) -> &[TaskRecord] {
        &self.records
    }

    fn open_record(&mut self, i: usize) -> Option<&mut TaskRecord> {
        let k = self.open.get(i).copied().flatten()?;
        self.records.get_mut(k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_task_is_reached_timed_ended_and_charged_its_collisions() {
        let mut log = TaskLog::new(2);
        log.started(0, "go to the NE corner", [1.1, 1.1], 2.0, None);
        log.started(1, "go to the SW corner", [-1.1, -1.1], 2.0, None);
        log.collided(&[(0, 1)]);
        log.reached(0, 7.5);
        log.reached(0, 9.0);
        log.started(0, "come back", [0.0, 0.0], 10.0, Some(0.05));
        log.ended(1, Some(0.9));
        log.collided(&[(0, 1)]);
        let r = log.records();
        assert_eq!(r.len(), 3);
        assert!(r[0].reached && r[0].time_s == Some(5.5) && r[0].final_distance == Some(0.05));
        assert_eq!((r[0].collisions, r[1].collisions, r[2].collisions), (1, 1, 1));
        assert!(!r[1].reached && r[1].final_distance == Some(0.9));
        assert_eq!(log.open_goal(0), Some([0.0, 0.0]));
        assert_eq!(log.open_goal(1), None);
    }
}
