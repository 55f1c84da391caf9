//! What a typed sentence was understood as, before anything moves: the policy's task vector
//! (the checkpoint's own encoder, representation stage and standardisation, as in training)
//! and the goal it points at. With a stage whose output is a goal, that is the decoder
//! ensemble's estimate and its spread, and a spread above the flag threshold makes the console
//! ask first (docs/language.md, "Confidence: when the console asks"). Without one the robots drive the nearest
//! training task, which is shown, and a sentence that is not itself a training task is asked
//! about first.

use crate::catalogue::Task;
use crate::place_words::{place_named, PlaceVerdict, PlaceWords};
use crate::representation::Representation;
use crate::SentenceReader;
use crate::{GoalTasks, TaskTable, TaskTransform};

/// A sentence this close (cosine of task vectors) to a training task is that task.
const SAME_TASK_COSINE: f64 = 0.9999;

/// Above which decoded spread the console asks before moving.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FlagThreshold {
    /// Given on the command line (`--flag-spread`), metres.
    Given(f64),
    /// The stage's own, chosen on folds of the training catalogue when it was fitted, metres.
    Calibrated(f64),
    /// The stage was fitted without `[flags]` and none was given: every decoded sentence is
    /// asked about, since nothing says which spreads mean "not understood".
    Missing,
}

impl FlagThreshold {
    /// `given` if set, else the stage's calibration, else [`FlagThreshold::Missing`].
    pub fn resolve(given: Option<f64>, calibrated: Option<f64>) -> Self {
        match (given, calibrated) {
            (Some(t), _) => Self::Given(t),
            (None, Some(t)) => Self::Calibrated(t),
            (None, None) => Self::Missing,
        }
    }

    /// Why a sentence decoded with `spread` should be asked about, if it should.
    fn doubt(self, spread: f64) -> Option<String> {
        let over = |t: f64, whose: &str| {
            (spread > t).then(|| format!(
                "the decoders disagree by {spread:.2} m (more than {t:.3} m, {whose}): the sentence may not be understood"
            ))
        };
        match self {
            Self::Given(t) => over(t, "--flag-spread"),
            Self::Calibrated(t) => over(t, "the stage's calibrated threshold"),
            Self::Missing => Some(format!(
                "the decoders disagree by {spread:.2} m, and this stage was fitted without a flag \
                 threshold ([tasks.representation.flags]), so every sentence is asked about: \
                 pass --flag-spread M, or train with [tasks.representation.flags]"
            )),
        }
    }
}

/// Why a decoded sentence whose words the stage never saw carry `unseen` of its weight is
/// asked about: the spread's reason first, else the share above `limit` (and whose it is).
fn unseen_doubt(
    flag: FlagThreshold,
    limit: Option<(f64, &str)>,
    spread: f64,
    unseen: f64,
) -> Option<String> {
    flag.doubt(spread).or_else(|| {
        let (limit, whose) = limit.filter(|&(l, _)| unseen > l)?;
        Some(format!(
            "words this stage never saw carry {:.0} % of the sentence's weight (more than {:.0} %, \
             {whose}): the sentence may not be understood; say it with the catalogue's words",
            unseen * 100.0,
            limit * 100.0
        ))
    })
}

/// How the goal shown to the operator was found.
#[derive(Debug, Clone, PartialEq)]
pub enum Basis {
    /// Decoded by the stage's ensemble; `spread` is its members' disagreement, metres.
    Decoded { spread: f64 },
    /// Decoded, by a stage that also flags on the share of its pool's weight on words the
    /// pool never saw (`unseen`, 0..1; see [`crate::probe::Calibration`]).
    DecodedWithUnseen { spread: f64, unseen: f64 },
    /// The most similar training task (cosine of the policy's task vectors), which the robots
    /// then drive.
    Nearest { task: String, cosine: f64 },
    /// Stated outright (coordinates, a move from where the robot is, another robot): `what`
    /// says how, e.g. "0.50 m north of where it was".
    Stated { what: String },
}

/// One sentence, understood.
#[derive(Debug, Clone, PartialEq)]
pub struct Understood {
    /// The sentence the encoder saw (the catalogue's prefix, then what was typed).
    pub sentence: String,
    /// The policy's task vector.
    pub vector: Vec<f32>,
    /// Where it points, `[north, east]` metres.
    pub goal: [f64; 2],
    /// How `goal` was found.
    pub basis: Basis,
    /// Why the console should ask before moving, if it should.
    pub unsure: Option<String>,
    /// Why it must not move at all, if so (it names no place): never offered as a move.
    pub refused: Option<String>,
    /// The location words it was read again without, used in a sense the catalogue never
    /// shows (the stage's `[sense]`): the goal, spread and share are that reading's.
    pub set_aside: Vec<String>,
}

impl Understood {
    /// "(+1.10 N, -1.10 E) +- 0.04 m" or "(+1.10 N, -1.10 E) like \"...\"".
    pub fn describe(&self) -> String {
        if self.set_aside.is_empty() {
            return self.how();
        }
        let words: Vec<String> = self.set_aside.iter().map(|w| format!("\"{w}\"")).collect();
        format!("{}, read without {} (used in another sense)", self.how(), words.join(", "))
    }

    fn how(&self) -> String {
        let g = format!("({:+.2} N, {:+.2} E)", self.goal[0], self.goal[1]);
        match &self.basis {
            Basis::Decoded { spread } => format!("{g} +- {spread:.2} m"),
            Basis::DecodedWithUnseen { spread, unseen } => {
                format!("{g} +- {spread:.2} m, {:.0} % unseen words", unseen * 100.0)
            }
            Basis::Nearest { task, cosine } => {
                format!("{g}, as the training task \"{task}\" (cosine {cosine:.2})")
            }
            Basis::Stated { what } => format!("{g}, {what}"),
        }
    }
}

/// Turns sentences into [`Understood`] the way the checkpoint was trained.
#[derive(Debug)]
pub struct Interpreter {
    encoder: SentenceReader,
    transform: TaskTransform,
    prefix: String,
    train: TaskTable,
    train_commands: Vec<String>,
    decodes: bool,
    flag: FlagThreshold,
    /// The unseen-share limit and whose it is (`--flag-unseen`, else the stage's calibrated
    /// one, if any).
    unseen_limit: Option<(f64, &'static str)>,
    /// The stage's place words, when its calibration uses them.
    places: Option<PlaceWords>,
    /// The site's places by name.
    place_names: Vec<(String, [f64; 2])>,
    half: f64,
    /// Goals as task vectors, when the policy reads goals.
    goals: Option<GoalTasks>,
}

/// What an [`Interpreter`] is built from.
#[derive(Debug)]
pub struct InterpreterParts {
    /// The checkpoint's encoder (and stage).
    pub encoder: SentenceReader,
    /// Its standardisation.
    pub transform: TaskTransform,
    /// The catalogue's sentence prefix ("Agent, ").
    pub prefix: String,
    /// The training tasks, standardised, and their sentences.
    pub train: TaskTable,
    /// Their sentences.
    pub train_commands: Vec<String>,
    /// Ask first when the decoded spread exceeds this, metres (`--flag-spread`; default:
    /// the stage's calibrated threshold).
    pub flag_spread: Option<f64>,
    /// Ask first when unseen words carry more than this share (`--flag-unseen`; default:
    /// the stage's calibrated limit, if any).
    pub flag_unseen: Option<f64>,
    /// Half the arena's side: a goal outside is refused.
    pub arena_half: f64,
    /// The site's places by name (questions name them).
    pub place_names: Vec<(String, [f64; 2])>,
}

impl Interpreter {
    /// Assemble one.
    pub fn new(p: InterpreterParts) -> Self {
        let stage = p.encoder.stage();
        let decodes = stage.is_some_and(Representation::decodes);
        let calibration = stage.and_then(|s| s.calibration());
        let calibrated = calibration.map(|c| c.threshold_m);
        let places = calibration.and_then(|c| c.places.clone());
        let unseen_limit = p.flag_unseen.map(|u| (u, "--flag-unseen")).or(calibration
            .and_then(|c| c.unseen_share)
            .map(|u| (u, "the stage's calibrated limit")));
        let flag = FlagThreshold::resolve(p.flag_spread, calibrated);
        let goals = GoalTasks::of(&p.transform, &p.train).filter(|_| decodes);
        Self {
            encoder: p.encoder,
            transform: p.transform,
            prefix: p.prefix,
            train: p.train,
            train_commands: p.train_commands,
            decodes,
            flag,
            unseen_limit,
            places,
            place_names: p.place_names,
            half: p.arena_half,
            goals,
        }
    }

    /// A goal stated outright, as the policy's task: `what` says how it was stated. Refused
    /// (with what to type instead) when this policy reads sentence vectors, not goals.
    pub fn stated(
        &self,
        instruction: &str,
        goal: [f64; 2],
        what: String,
    ) -> Result<Understood, String> {
        let goals = self.goals.as_ref().ok_or_else(|| {
            "this policy reads sentence vectors, not goals, so it can be sent only to the places its \
             catalogue names (train with a stage whose output is a goal to use coordinates)"
                .to_string()
        })?;
        Ok(Understood {
            sentence: instruction.trim().to_string(),
            vector: goals.stated(goal),
            goal,
            basis: Basis::Stated { what },
            unsure: None,
            refused: None,
            set_aside: Vec::new(),
        })
    }

    /// Goals as task vectors, when the policy reads goals.
    pub fn goal_tasks(&self) -> Option<&GoalTasks> {
        self.goals.as_ref()
    }

    /// When a decoded sentence is asked about (`None`: this policy's stage does not decode).
    pub fn flag_threshold(&self) -> Option<FlagThreshold> {
        self.decodes.then_some(self.flag)
    }

    /// Understand `instruction` (what followed the address).
    pub fn understand(&mut self, instruction: &str) -> anyhow::Result<Understood> {
        let sentence = format!("{}{}", self.prefix, instruction.trim());
        let task = Task { command: sentence.clone(), goal: [0.0; 2] };
        let reading = self.encoder.read(std::slice::from_ref(&task))?;
        let raw = reading.table.vector(0).to_vec();
        let other = reading.other.first().cloned().flatten();
        let set_aside = reading.set_aside.into_iter().next().unwrap_or_default();
        let words = reading.words.and_then(|w| w.into_iter().next());
        let plain = reading.plain.into_iter().next().unwrap_or_default();
        let mut vector = raw.clone();
        self.transform.apply(&mut vector);
        let (goal, basis) = if self.decodes && raw.len() >= 3 {
            let spread = f64::from(raw[2]);
            // With place words the unseen share is no reason to ask, so it is not shown
            // either, unless the operator asked for it (`--flag-unseen`).
            let shown = self.places.is_none() || self.unseen_given();
            let basis = match reading.shares.as_deref() {
                Some([unseen]) if shown => Basis::DecodedWithUnseen { spread, unseen: *unseen },
                _ => Basis::Decoded { spread },
            };
            ([f64::from(raw[0]), f64::from(raw[1])], basis)
        } else {
            // Drive the nearest training task itself, so the robots do what the operator was
            // shown; a sentence that is not one of them is asked about (see `doubt`).
            let (i, goal, basis) = self.nearest(&vector);
            vector = self.train.vector(i).to_vec();
            (goal, basis)
        };
        let verdict = match (&self.places, &words, &basis) {
            (Some(p), Some(w), Basis::Decoded { .. } | Basis::DecodedWithUnseen { .. }) => {
                Some(p.verdict(w, goal))
            }
            _ => None,
        };
        let refused = match &verdict {
            Some(v @ PlaceVerdict::NoPlace) => v.doubt(),
            _ => None,
        };
        let unsure = self
            .doubt(goal, &basis, verdict.as_ref())
            .or_else(|| other.filter(|_| verdict.is_some()).map(|o| o.doubt()))
            .or_else(|| verdict.as_ref().and_then(|_| crate::relations::doubt_plain(&plain)));
        Ok(Understood { sentence, vector, goal, basis, unsure, refused, set_aside })
    }

    fn doubt(
        &self,
        goal: [f64; 2],
        basis: &Basis,
        verdict: Option<&PlaceVerdict>,
    ) -> Option<String> {
        if goal.iter().any(|g| !g.is_finite() || g.abs() > self.half) {
            return Some(format!("the goal is outside the arena (+-{:.2} m)", self.half));
        }
        if let Some(why) = verdict.and_then(|v| v.doubt_naming(&|g| self.name(g))) {
            return Some(why);
        }
        match basis {
            Basis::Decoded { spread } => self.flag.doubt(*spread),
            // With place words the unseen share asks only when given (`--flag-unseen`).
            Basis::DecodedWithUnseen { spread, unseen } => {
                let limit = self.unseen_limit.filter(|_| verdict.is_none() || self.unseen_given());
                unseen_doubt(self.flag, limit, *spread, *unseen)
            }
            Basis::Nearest { task, cosine } if *cosine < SAME_TASK_COSINE => Some(format!(
                "this policy has no stage that decodes goals and was not trained on this sentence: it would drive as \"{task}\""
            )),
            _ => None,
        }
    }

    /// The site's name for place `g` with its coordinates, or the coordinates alone.
    fn name(&self, g: [f64; 2]) -> String {
        let at = format!("({:+.2} N, {:+.2} E)", g[0], g[1]);
        match place_named(&self.place_names, g, 1e-6) {
            Some(n) => format!("the {n} {at}"),
            None => at,
        }
    }

    fn unseen_given(&self) -> bool {
        self.unseen_limit.is_some_and(|(_, whose)| whose == "--flag-unseen")
    }

    /// The nearest training task: its index, goal and the basis naming it.
    fn nearest(&self, v: &[f32]) -> (usize, [f64; 2], Basis) {
        let mut best = (0, f64::NEG_INFINITY);
        for i in 0..self.train.len() {
            let c = cosine(v, self.train.vector(i));
            if c > best.1 {
                best = (i, c);
            }
        }
        let task = self.train_commands.get(best.0).cloned().unwrap_or_default();
        let task = task.strip_prefix(&self.prefix).map_or(task.clone(), str::to_string);
        let goal = self.train.goals.get(best.0).copied().unwrap_or([0.0; 2]);
        (best.0, goal, Basis::Nearest { task, cosine: best.1 })
    }
}

fn cosine(a: &[f32], b: &[f32]) -> f64 {
    let (mut ab, mut aa, mut bb) = (0.0f64, 0.0f64, 0.0f64);
    for (x, y) in a.iter().zip(b) {
        let (x, y) = (f64::from(*x), f64::from(*y));
        ab += x * y;
        aa += x * x;
        bb += y * y;
    }
    if aa == 0.0 || bb == 0.0 {
        return 0.0;
    }
    ab / (aa.sqrt() * bb.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cosine_is_the_angle_and_zero_for_a_zero_vector() {
        assert!((cosine(&[1.0, 0.0], &[2.0, 0.0]) - 1.0).abs() < 1e-12);
        assert!(cosine(&[1.0, 0.0], &[0.0, 3.0]).abs() < 1e-12);
        assert!((cosine(&[1.0, 1.0], &[-1.0, -1.0]) + 1.0).abs() < 1e-12);
        assert_eq!(cosine(&[0.0, 0.0], &[1.0, 0.0]), 0.0);
    }

    #[test]
    fn the_given_threshold_wins_then_the_calibrated_one_and_without_either_all_are_asked() {
        assert_eq!(FlagThreshold::resolve(Some(0.2), Some(0.1)), FlagThreshold::Given(0.2));
        assert_eq!(FlagThreshold::resolve(None, Some(0.1)), FlagThreshold::Calibrated(0.1));
        assert_eq!(FlagThreshold::resolve(None, None), FlagThreshold::Missing);
        let cal = FlagThreshold::Calibrated(0.133);
        assert_eq!(cal.doubt(0.133), None, "at the threshold: not flagged");
        let why = cal.doubt(0.2).unwrap();
        assert!(why.contains("0.20 m (more than 0.133 m, the stage's calibrated"), "{why}");
        assert!(FlagThreshold::Given(0.3).doubt(0.2).is_none());
        assert!(FlagThreshold::Given(0.1).doubt(0.2).unwrap().contains("--flag-spread"));
        let why = FlagThreshold::Missing.doubt(0.01).unwrap();
        assert!(
            why.contains("without a flag threshold") && why.contains("--flag-spread M"),
            "{why}"
        );
    }

    #[test]
    fn an_unseen_share_above_the_stages_limit_is_asked_about_when_the_spread_is_not() {
        let cal = FlagThreshold::Calibrated(0.1);
        let limit = Some((0.3, "the stage's calibrated limit"));
        assert_eq!(unseen_doubt(cal, limit, 0.05, 0.3), None, "at the limit: not flagged");
        let why = unseen_doubt(cal, limit, 0.05, 0.62).unwrap();
        assert!(
            why.contains("carry 62 % of the sentence's weight (more than 30 %, the stage's"),
            "{why}"
        );
        assert!(unseen_doubt(cal, limit, 0.2, 0.9).unwrap().contains("disagree by 0.20 m"));
        assert_eq!(unseen_doubt(cal, None, 0.05, 0.9), None, "no limit: the spread alone");
    }

    #[test]
    fn descriptions_say_how_the_goal_was_found() {
        let mut u = Understood {
            sentence: "Agent, go north".into(),
            vector: vec![],
            goal: [1.1, -1.1],
            basis: Basis::Decoded { spread: 0.04 },
            unsure: None,
            refused: None,
            set_aside: vec![],
        };
        assert_eq!(u.describe(), "(+1.10 N, -1.10 E) +- 0.04 m");
        u.set_aside = vec!["right".into()];
        assert_eq!(
            u.describe(),
            "(+1.10 N, -1.10 E) +- 0.04 m, read without \"right\" (used in another sense)"
        );
        u.set_aside = vec!["right".into(), "left".into()];
        assert!(u.describe().ends_with("without \"right\", \"left\" (used in another sense)"));
        u.set_aside = vec![];
        u.basis = Basis::DecodedWithUnseen { spread: 0.04, unseen: 0.25 };
        assert_eq!(u.describe(), "(+1.10 N, -1.10 E) +- 0.04 m, 25 % unseen words");
        u.basis = Basis::Nearest { task: "reach the north edge".into(), cosine: 0.91 };
        assert!(
            u.describe().contains("\"reach the north edge\" (cosine 0.91)"),
            "{}",
            u.describe()
        );
    }
}
