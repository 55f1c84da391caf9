//! What the screen shows about the fleet: each robot's place, goal, status and arrival, the
//! link's health and the predicted paths. Made by the session, drawn by the TUI, nothing else.

/// Below this speed a robot counts as standing, m/s.
pub const STILL_SPEED: f64 = 0.02;
/// A robot with no state for longer than this is stale, seconds.
pub const STALE_AFTER: f64 = 1.0;
/// A robot still moving this long after the e-stop shows NOT STOPPED, seconds.
pub const ESTOP_GRACE: f64 = 1.0;

/// What a robot is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RobotStatus {
    /// No task since the console started (or since the e-stop was released).
    Idle,
    /// Driving to its goal.
    Moving,
    /// Within the arrival distance of its goal.
    Arrived,
    /// Told to stop (or e-stopped) and still moving, within the grace.
    Stopping,
    /// Told to stop, and standing.
    Stopped,
    /// The e-stop is engaged and it stands.
    EStopped,
    /// The e-stop is engaged and it still moves after the grace.
    NotStopped,
    /// No state for more than [`STALE_AFTER`].
    Stale,
}

impl RobotStatus {
    /// The word the table shows.
    pub fn label(self) -> &'static str {
        match self {
            Self::Idle => "idle",
            Self::Moving => "moving",
            Self::Arrived => "arrived",
            Self::Stopping => "stopping",
            Self::Stopped => "stopped",
            Self::EStopped => "e-stopped",
            Self::NotStopped => "NOT STOPPED",
            Self::Stale => "stale",
        }
    }

    /// What a robot is doing from what is known of it: whether the e-stop is engaged and for
    /// how long, whether it was told to stop, its task, state age and speed, and its distance
    /// to its goal against `arrive`.
    pub fn of(r: &StatusInputs, arrive: f64) -> Self {
        let stale = r.state_age.is_none_or(|a| a > STALE_AFTER);
        match (r.estop_for, r.speed) {
            (_, _) if stale => Self::Stale,
            (Some(_), Some(v)) if v < STILL_SPEED => Self::EStopped,
            (Some(t), _) if t >= ESTOP_GRACE => Self::NotStopped,
            (Some(_), _) => Self::Stopping,
            (None, _) => match (r.has_task, r.goal_distance, r.told_to_stop, r.speed) {
                (true, Some(d), _, _) if d < arrive => Self::Arrived,
                (true, _, _, _) => Self::Moving,
                (false, _, true, Some(v)) if v < STILL_SPEED => Self::Stopped,
                (false, _, true, _) => Self::Stopping,
                (false, _, false, _) => Self::Idle,
            },
        }
    }
}

/// What [`RobotStatus::of`] decides from.
#[derive(Debug, Clone, Copy, Default)]
pub struct StatusInputs {
    /// Seconds since the e-stop was engaged, if it is.
    pub estop_for: Option<f64>,
    /// Its reported speed, m/s.
    pub speed: Option<f64>,
    /// Age of its latest state, seconds.
    pub state_age: Option<f64>,
    /// Whether it has a task.
    pub has_task: bool,
    /// Whether it was told to stop since its last task.
    pub told_to_stop: bool,
    /// Metres to its goal.
    pub goal_distance: Option<f64>,
}

/// When a robot arrives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Arrival {
    /// Predicted by the plan, seconds from now.
    In(f64),
    /// It arrived this many seconds after its task began.
    Took(f64),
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
    /// The site's name for its goal, when the goal is one of the site's places.
    pub goal_name: Option<String>,
    /// What it is doing.
    pub status: RobotStatus,
    /// When it arrives or arrived.
    pub arrival: Option<Arrival>,
}

impl RobotView {
    /// Metres from its position to its goal, when it has both.
    pub fn goal_distance(&self) -> Option<f64> {
        let (p, (_, g)) = (self.position?, self.task.as_ref()?);
        Some((p[0] - g[0]).hypot(p[1] - g[1]))
    }
}

/// The link's health, for the status line.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LinkView {
    /// The oldest robot state, seconds (`None`: no robot seen).
    pub state_age: Option<f64>,
    /// Policy decisions per second (of the session's clock).
    pub rate_hz: Option<f64>,
    /// Median time from reading the states to sending the commands, milliseconds.
    pub latency_ms: Option<f64>,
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
    /// The link's health.
    pub link: LinkView,
    /// The predicted paths of the plan on show, per robot (empty: none).
    pub paths: Vec<Vec<[f64; 2]>>,
    /// The site's places.
    pub places: Vec<[f64; 2]>,
    /// Where each robot was at its last few decisions, oldest first.
    pub trails: Vec<Vec<[f64; 2]>>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs() -> StatusInputs {
        StatusInputs { speed: Some(0.0), state_age: Some(0.1), ..Default::default() }
    }

    #[test]
    fn under_the_estop_a_robot_is_stopped_only_when_it_stands() {
        let at = |estop_for, speed| {
            RobotStatus::of(&StatusInputs { estop_for: Some(estop_for), speed, ..inputs() }, 0.25)
        };
        assert_eq!(at(0.2, Some(0.01)), RobotStatus::EStopped);
        assert_eq!(at(0.2, Some(0.3)), RobotStatus::Stopping, "within the grace");
        assert_eq!(at(1.5, Some(0.3)), RobotStatus::NotStopped);
        assert_eq!(at(1.5, None), RobotStatus::NotStopped, "no speed known: not shown stopped");
        assert_eq!(RobotStatus::NotStopped.label(), "NOT STOPPED");
    }

    #[test]
    fn tasks_stops_and_stale_states() {
        let of = |i: StatusInputs| RobotStatus::of(&i, 0.25);
        assert_eq!(of(inputs()), RobotStatus::Idle);
        let task = StatusInputs { has_task: true, goal_distance: Some(1.0), ..inputs() };
        assert_eq!(of(task), RobotStatus::Moving);
        assert_eq!(of(StatusInputs { goal_distance: Some(0.1), ..task }), RobotStatus::Arrived);
        let told = StatusInputs { told_to_stop: true, ..inputs() };
        assert_eq!(of(told), RobotStatus::Stopped);
        assert_eq!(of(StatusInputs { speed: Some(0.2), ..told }), RobotStatus::Stopping);
        assert_eq!(of(StatusInputs { state_age: Some(1.5), ..task }), RobotStatus::Stale);
        assert_eq!(of(StatusInputs { state_age: None, ..task }), RobotStatus::Stale);
    }
}
