//! What training, evaluation and the console share: task tables (sentences through the
//! encoder), a checkpoint's policy, the robot model for evaluation and the evaluation settings.

use std::path::Path;

use anyhow::Context;
use murmur_policy_api::host::ModelInstance;
use murmur_policy_api::PluginKind;
use murmur_robot_model::RobotConfig;

use super::{
    load_task_transform, EvalConfig, TasksConfig, TrainConfig, TrainState, TASK_TRANSFORM_FILE,
};
use crate::batch::{TaskTable, TaskTransform};
use crate::collect::load_robot_config;
use crate::dataset::Dataset;
use crate::embedding::{TaskEmbedder, DEFAULT_ENCODER_PLUGIN};
use crate::evaluation::EvalSettings;
use crate::plugins::Registry;
use crate::probe::Calibration;
use crate::representation::{flagged_rows, splice, Representation, STAGE_FILE};
use crate::tasks::{Catalogue, Task};

/// Train and test tasks with their vectors.
#[derive(Debug)]
pub struct TaskTables {
    /// Training tasks.
    pub train: TaskTable,
    /// Their sentences.
    pub train_commands: Vec<String>,
    /// Held-out tasks.
    pub test: TaskTable,
    /// Their sentences.
    pub test_commands: Vec<String>,
    /// The encoder's content hash (a checkpoint is only valid with the same encoder).
    pub encoder_id: String,
    /// The standardisation applied to both tables (saved with checkpoints).
    pub transform: TaskTransform,
    /// What turns any further sentence into a task vector the same way.
    pub encoder: TaskEncoder,
}

/// Sentences to policy task vectors: the sentence encoder, then the representation stage
/// when the config has one. Training, evaluation and the console share it, so a sentence
/// means the same vector everywhere.
#[derive(Debug)]
pub struct TaskEncoder {
    embedder: TaskEmbedder,
    stage: Option<Representation>,
    /// With `[sense]`: the encoder that re-reads the sentences the stage's flags doubt,
    /// without the location words used in a sense the catalogue never shows.
    reader: Option<TaskEmbedder>,
}

/// Flagged rows [`TaskEncoder`]'s reader reads differently: their indices, the stage's
/// outputs for them and their unseen shares as re-read.
struct Reread {
    rows: Vec<usize>,
    outputs: Vec<f32>,
    shares: Option<Vec<f64>>,
}

/// Sub-directory of a checkpoint holding the fitted representation stage.
pub const REPRESENTATION_DIR: &str = "representation";

impl TaskEncoder {
    /// Open the encoder `cfg` names. With a representation stage: load it from `saved` (a
    /// checkpoint's `representation/`) when that exists, else fit it on `cat`'s training split.
    pub fn open(
        registry: &Registry,
        cfg: &TasksConfig,
        cat: &Catalogue,
        saved: Option<&Path>,
    ) -> anyhow::Result<Self> {
        let Some(rep) = &cfg.representation else {
            let embedder = TaskEmbedder::open(registry, cfg.model_dir.as_deref())?;
            return Ok(Self { embedder, stage: None, reader: None });
        };
        let lib = registry.load(PluginKind::Encoder, DEFAULT_ENCODER_PLUGIN)?;
        let (embedder, stage) = match saved.filter(|d| d.join(STAGE_FILE).is_file()) {
            Some(dir) => {
                let stage = Representation::load(dir, &lib)?;
                if stage.config() != rep {
                    anyhow::bail!(
                        "{} was fitted with other [tasks.representation] settings than the config's",
                        dir.display()
                    );
                }
                let opts = rep.embedder_options(cfg.model_dir.clone(), stage.pool());
                let embedder = TaskEmbedder::open_with(registry, &opts)?;
                if embedder.info().cache_key != stage.embedding_key() {
                    anyhow::bail!(
                        "{} was fitted on vectors of another encoder (key {:.12}, this one gives {:.12}): \
                         use the model it was fitted with, or train again",
                        dir.display(),
                        stage.embedding_key(),
                        embedder.info().cache_key
                    );
                }
                (embedder, stage)
            }
            None => {
                let mut embedder = TaskEmbedder::open_with(
                    registry,
                    &rep.embedder_options(cfg.model_dir.clone(), None),
                )?;
                // Minutes at most, but silent work that long looks like a hang.
                eprintln!(
                    "murmur: fitting the task representation on {} training tasks (output {:?}, {} decoder members{}{}) ...",
                    cat.train().len(),
                    rep.output,
                    rep.decoder.seeds,
                    if rep.encoder.attention.is_some() { ", attention pool" } else { "" },
                    rep.flags.as_ref().map_or(String::new(), |f| format!(
                        ", flag threshold on {} + {} folds",
                        f.folds, f.folds
                    ))
                );
                let t0 = std::time::Instant::now();
                let stage = Representation::fit(rep, cat, &mut embedder, &lib)
                    .context("fitting the task representation on the training tasks")?;
                eprintln!(
                    "murmur: task representation fitted in {:.0} s{}",
                    t0.elapsed().as_secs_f64(),
                    stage.calibration().map_or(String::new(), describe_calibration)
                );
                (embedder, stage)
            }
        };
        let reader = match (&rep.sense, stage.pool()) {
            (Some(_), Some(pool)) => Some(
                embedder
                    .reopen(&rep.encoder.to_reader_toml(pool))
                    .context("opening the encoder that re-reads doubted sentences ([sense])")?,
            ),
            _ => None,
        };
        Ok(Self { embedder, stage: Some(stage), reader })
    }

    /// The encoder's content hash.
    pub fn model_id(&self) -> &str {
        self.embedder.model_id()
    }

    /// The fitted stage, if any (saved beside checkpoints).
    pub fn stage(&self) -> Option<&Representation> {
        self.stage.as_ref()
    }

    /// Each sentence's unseen share when the stage's pool keeps its vocabulary
    /// ([`crate::representation::RepresentationConfig::reports_unseen`]); `None` otherwise.
    /// A sentence the stage re-reads ([`Self::table`]) has the share of its re-reading.
    pub fn unseen_shares(&mut self, commands: &[&str]) -> anyhow::Result<Option<Vec<f64>>> {
        let mut shares = self.first_shares(commands)?;
        if let (Some(all), Some(r)) = (&mut shares, self.reread_afresh(commands)?) {
            for (i, s) in r.rows.iter().zip(r.shares.unwrap_or_default()) {
                all[*i] = s;
            }
        }
        Ok(shares)
    }

    /// Which of `commands` the stage reads again, and differently: flagged, with a location
    /// word used in a sense the catalogue never shows (`[sense]`; always false without it).
    pub fn rereads(&mut self, commands: &[&str]) -> anyhow::Result<Vec<bool>> {
        let mut out = vec![false; commands.len()];
        for i in self.reread_afresh(commands)?.map(|r| r.rows).unwrap_or_default() {
            out[i] = true;
        }
        Ok(out)
    }

    /// The unseen shares as the encoder first reads the sentences.
    fn first_shares(&mut self, commands: &[&str]) -> anyhow::Result<Option<Vec<f64>>> {
        let Some(stage) = &self.stage else { return Ok(None) };
        stage.config().unseen_shares(&mut self.embedder, commands).context("the unseen share")
    }

    /// [`Self::reread`] from the first reading's vectors, encoded (or taken from the cache)
    /// here.
    fn reread_afresh(&mut self, texts: &[&str]) -> anyhow::Result<Option<Reread>> {
        if self.reader.is_none() {
            return Ok(None);
        }
        let x = self.embedder.embed_checked(texts)?.concat();
        let outputs = self.apply_stage(x.clone())?;
        self.reread(texts, &x, &outputs)
    }

    /// With a reader: the rows that the stage's flags doubt (from `outputs`, the stage's
    /// for the first reading `x`) and that the reader reads differently, with the stage's
    /// outputs and unseen shares for them as re-read.
    fn reread(
        &mut self,
        texts: &[&str],
        x: &[f32],
        outputs: &[f32],
    ) -> anyhow::Result<Option<Reread>> {
        if self.reader.is_none() {
            return Ok(None);
        }
        let Some(calibration) = self.stage.as_ref().and_then(|s| s.calibration()).cloned() else {
            return Ok(None);
        };
        let shares = self.first_shares(texts)?;
        let doubted = flagged_rows(outputs, shares.as_deref(), &calibration);
        let (Some(stage), Some(reader)) = (&mut self.stage, &mut self.reader) else {
            return Ok(None);
        };
        if doubted.is_empty() {
            return Ok(None);
        }
        let said: Vec<&str> = doubted.iter().map(|&i| texts[i]).collect();
        let again = reader.embed_checked(&said)?;
        let d = stage.input_dim();
        // A sentence with no such word reads the same: it keeps its first reading.
        let (rows, vectors): (Vec<usize>, Vec<Vec<f32>>) = doubted
            .iter()
            .zip(again)
            .filter(|(&i, v)| v.as_slice() != &x[i * d..(i + 1) * d])
            .map(|(&i, v)| (i, v))
            .unzip();
        if rows.is_empty() {
            return Ok(None);
        }
        let changed: Vec<&str> = rows.iter().map(|&i| texts[i]).collect();
        let outputs = stage.apply(&vectors.concat()).context("the task representation, re-read")?;
        let shares = stage.config().unseen_shares(reader, &changed).context("the unseen share")?;
        Ok(Some(Reread { rows, outputs, shares }))
    }

    /// Whether its stage's pool reports each sentence's unseen share.
    pub fn reports_unseen(&self) -> bool {
        self.stage.as_ref().is_some_and(|s| s.config().reports_unseen())
    }

    /// Encode `tasks` into a table (and their sentences).
    pub fn table(&mut self, tasks: &[Task]) -> anyhow::Result<(TaskTable, Vec<String>)> {
        let (table, commands) = table(&mut self.embedder, tasks)?;
        let Some(dim) = self.stage.as_ref().map(Representation::dim) else {
            return Ok((table, commands));
        };
        let first = table.vectors.clone();
        let mut x = self.apply_stage(table.vectors)?;
        let texts: Vec<&str> = commands.iter().map(String::as_str).collect();
        if let Some(r) = self.reread(&texts, &first, &x)? {
            splice(&mut x, dim, &r.rows, &r.outputs);
        }
        let vectors: Vec<Vec<f32>> = x.chunks(dim).map(<[f32]>::to_vec).collect();
        Ok((TaskTable::new(&vectors, table.goals)?, commands))
    }

    /// Encoder vectors `[n, dim]` of `texts` computed afresh, bypassing the cache: what a
    /// sentence nobody typed before costs (`murmur bench representation`).
    pub fn embed_uncached(&mut self, texts: &[&str]) -> anyhow::Result<Vec<f32>> {
        Ok(self.embedder.encode_uncached(texts)?.concat())
    }

    /// The stage applied to encoder vectors `[n, dim]` (returned unchanged without one).
    pub fn apply_stage(&mut self, x: Vec<f32>) -> anyhow::Result<Vec<f32>> {
        match &mut self.stage {
            Some(stage) => stage.apply(&x).context("the task representation"),
            None => Ok(x),
        }
    }

    /// Save the stage (if any) into `dir/representation`.
    pub fn save(&self, dir: &Path) -> anyhow::Result<()> {
        if let Some(stage) = &self.stage {
            stage.save(&dir.join(REPRESENTATION_DIR))?;
        }
        Ok(())
    }
}

/// The catalogue `cfg` names.
pub fn catalogue(cfg: &TasksConfig) -> anyhow::Result<Catalogue> {
    let mut cat = match &cfg.catalogue {
        Some(dir) => Catalogue::from_dir(dir)?,
        None => Catalogue::builtin(),
    };
    if let Some(k) = cfg.goal_offset {
        cat = cat.with_goal_offset(k)?;
    }
    Ok(cat)
}

/// Encode the catalogue's train and test tasks; a representation stage is loaded from
/// `saved` (a checkpoint's directory) when it holds one, else fitted.
pub fn task_tables(
    registry: &Registry,
    cfg: &TasksConfig,
    saved: Option<&Path>,
) -> anyhow::Result<TaskTables> {
    let cat = catalogue(cfg)?;
    let stage_dir = saved.map(|d| d.join(REPRESENTATION_DIR));
    let mut encoder = TaskEncoder::open(registry, cfg, &cat, stage_dir.as_deref())?;
    let (mut train, train_commands) = encoder.table(cat.train())?;
    let (mut test, test_commands) = encoder.table(cat.test())?;
    // A checkpoint's own standardisation, else one fitted on the training tasks.
    let saved_transform = saved.filter(|d| d.join(TASK_TRANSFORM_FILE).is_file());
    let transform = match saved_transform {
        Some(dir) => load_task_transform(dir)?,
        None if cfg.standardize.unwrap_or(true) => TaskTransform::fit(&train),
        None => TaskTransform::identity(train.dim),
    };
    transform.apply_table(&mut train);
    transform.apply_table(&mut test);
    let encoder_id = encoder.model_id().to_string();
    Ok(TaskTables { train, train_commands, test, test_commands, encoder_id, transform, encoder })
}

/// The policy of checkpoint `dir` (trained with `cfg`): its model plugin, rebuilt and loaded.
pub fn load_policy(
    registry: &Registry,
    cfg: &TrainConfig,
    dir: &Path,
) -> anyhow::Result<ModelInstance> {
    let lib = registry.load(PluginKind::PolicyModel, &cfg.model_plugin)?;
    let mut model = ModelInstance::create(&lib, &cfg.model_toml()?)
        .with_context(|| format!("rebuilding the model of {}", dir.display()))?;
    let d = dir.to_str().ok_or_else(|| anyhow::anyhow!("{} is not UTF-8", dir.display()))?;
    model.load(d).with_context(|| format!("loading checkpoint {}", dir.display()))?;
    Ok(model)
}

/// The task tables of checkpoint `dir` (its own stage and standardisation); refused when this
/// machine's encoder is not the one the checkpoint was trained with.
pub fn checkpoint_tasks(
    registry: &Registry,
    cfg: &TrainConfig,
    state: &TrainState,
    dir: &Path,
) -> anyhow::Result<TaskTables> {
    let t = task_tables(registry, &cfg.tasks, Some(dir))?;
    if t.encoder_id != state.encoder_id {
        anyhow::bail!(
            "the checkpoint was trained with another sentence encoder (id {}), this one is {}",
            state.encoder_id,
            t.encoder_id
        );
    }
    Ok(t)
}

/// Embed `tasks` into a table (and their sentences).
pub fn table(
    embedder: &mut TaskEmbedder,
    tasks: &[Task],
) -> anyhow::Result<(TaskTable, Vec<String>)> {
    let texts: Vec<&str> = tasks.iter().map(|t| t.command.as_str()).collect();
    let vectors = embedder.embed(&texts).context("embedding the tasks")?;
    let goals = tasks.iter().map(|t| t.goal).collect();
    Ok((TaskTable::new(&vectors, goals)?, texts.iter().map(|s| s.to_string()).collect()))
}

/// The robot model evaluation uses: the config file given, else the robot recorded in the
/// dataset's first simulated session, else the defaults.
pub fn robot_config_for(
    eval: &EvalConfig,
    dataset: Option<&Dataset>,
) -> anyhow::Result<RobotConfig> {
    if eval.robot_config.is_some() {
        return load_robot_config(eval.robot_config.as_deref());
    }
    let recorded = dataset
        .and_then(|d| d.sessions.iter().find(|s| s.source == "sim"))
        .and_then(|s| serde_json::from_value::<RobotConfig>(s.robot.clone()).ok());
    Ok(recorded.unwrap_or_default())
}

/// Evaluation settings from `[eval]` and the robot (starts keep a body's clearance).
pub fn eval_settings(
    eval: &EvalConfig,
    robot: &RobotConfig,
    collision_radius: f64,
    seed: u64,
) -> EvalSettings {
    EvalSettings {
        agents: eval.agents,
        episodes: eval.episodes,
        steps: eval.steps,
        tau: eval.tau,
        collision_radius,
        success_distance: eval.success_distance,
        start_limit: robot.arena.half() - robot.radius - 0.1,
        seed,
        goals: eval.goals,
    }
}

/// "; flag threshold 0.144 m (folds: flagged 100 / 100 decoding > 0.5 m off, 3 / 692 within)".
fn describe_calibration(c: &Calibration) -> String {
    format!("; {} (folds: {})", c.rule(), c.validation)
}
