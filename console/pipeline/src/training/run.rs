//! The training loop: check every input before writing anything, then update, log, evaluate
//! and checkpoint on schedule; resume continues from the newest checkpoint.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use murmur_policy_api::host::{ModelInstance, ObjectiveInstance};
use murmur_policy_api::PluginKind;
use murmur_robot_model::RobotConfig;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};

use super::{
    eval_settings, latest_checkpoint, robot_config_for, save_checkpoint, task_tables, MetricsLog,
    TaskTables, TrainConfig, TrainState,
};
use crate::batch::{Batch, GoalDraws, RewardSettings, Sampler};
use crate::evaluation::{
    evaluate, LearnedSim, LinearDynamics, RobotSim, SimKind, Simulator, SplitReport,
};
use murmur_dataset::{self as dataset, Dataset};
use murmur_language::GoalTasks;
use murmur_policy_api::host::Registry;

/// What `murmur train` was asked to do.
#[derive(Debug, Clone)]
pub struct TrainOptions {
    /// The training config file.
    pub config: PathBuf,
    /// The run directory.
    pub out: PathBuf,
    /// Continue from the newest checkpoint in `out`.
    pub resume: bool,
    /// Overrides `[data] dataset`.
    pub dataset: Option<PathBuf>,
    /// No progress bar.
    pub quiet: bool,
}

/// What a finished run reports.
#[derive(Debug, Clone)]
pub struct TrainSummary {
    /// Updates done in total.
    pub steps: u64,
    /// The final checkpoint.
    pub checkpoint: PathBuf,
    /// The final evaluation.
    pub eval: Vec<SplitReport>,
    /// Seconds this invocation trained.
    pub seconds: f64,
}

/// Everything a run needs, checked before anything is written.
struct Prepared {
    cfg: TrainConfig,
    dataset: Dataset,
    objective: ObjectiveInstance,
    model: ModelInstance,
    describe: Value,
    tables: TaskTables,
    robot: RobotConfig,
    transition: LinearDynamics,
    rng: ChaCha8Rng,
    step: u64,
}

/// Run (or resume) training.
pub fn train(opts: &TrainOptions, registry: &Registry) -> anyhow::Result<TrainSummary> {
    let mut p = prepare(opts, registry)?;
    std::fs::create_dir_all(&opts.out)
        .with_context(|| format!("creating {}", opts.out.display()))?;
    murmur_language::files::replace_named(
        &opts.out.join("config.toml"),
        p.cfg.to_toml()?.as_bytes(),
    )?;
    murmur_language::files::replace_named(
        &opts.out.join(super::TRANSITION_FILE),
        &serde_json::to_vec_pretty(&p.transition)?,
    )?;
    super::checkpoint::remove_partials(&opts.out);
    let mut log = MetricsLog::open(&opts.out.join("metrics.jsonl"), p.step)?;
    let started = Instant::now();
    let sampler = Sampler::new(
        p.dataset.rows.clone(),
        p.tables.train.clone(),
        p.cfg.batch.agents,
        p.cfg.batch.size,
        reward(&p),
    )?;
    let sampler = match random_goals(&p)? {
        Some(draws) => sampler.with_random_goals(draws)?,
        None => sampler,
    };
    let sched = p.cfg.schedule.clone();
    let mut bar = crate::progress::bar(sched.updates, "train");
    if opts.quiet {
        bar.hide();
    }
    bar.set_position(p.step);
    let mut batch = Batch::default();
    // A resumed run starts at a saved checkpoint, and its evaluation at that step is in the
    // log when it was made: a finished run resumed again is neither rewritten (a kill during
    // the rewrite would leave `latest` naming a removed checkpoint) nor logged twice.
    let resumed_at = (p.step > 0).then_some(p.step);
    let logged_eval_at = log.eval_kept();
    let (mut window, mut saved_at, mut evaluated_at) = (Vec::new(), resumed_at, None);
    let mut last_eval = Vec::new();
    while p.step < sched.updates {
        sampler.fill(&mut p.rng, &mut batch);
        let text = p
            .model
            .train_step(&batch.view(), &p.objective)
            .with_context(|| format!("update {}", p.step + 1))?;
        p.step += 1;
        let metrics: Value =
            serde_json::from_str(&text).with_context(|| format!("model metrics {text:?}"))?;
        window.push(metrics["loss"].as_f64().unwrap_or(f64::NAN));
        if p.step % sched.log_every == 0 || p.step == sched.updates {
            let avg = window.iter().sum::<f64>() / window.len().max(1) as f64;
            bar.set_message(format!("loss {avg:.4}"));
            log.write(&train_record(metrics, p.step, avg, started.elapsed().as_secs_f64()))?;
            window.clear();
        }
        if sched.eval_every > 0 && p.step % sched.eval_every == 0 {
            last_eval = run_eval(&mut p, Some(&mut log))?;
            evaluated_at = Some(p.step);
        }
        if p.step % sched.checkpoint_every == 0 {
            checkpoint(&p, &opts.out)?;
            saved_at = Some(p.step);
        }
        bar.set_position(p.step);
    }
    bar.finish_and_clear();
    if evaluated_at != Some(p.step) {
        let log_it = logged_eval_at != Some(p.step);
        last_eval = run_eval(&mut p, log_it.then_some(&mut log))?;
    }
    let dir = match saved_at {
        Some(s) if s == p.step => latest_checkpoint(&opts.out)?.unwrap_or_default(),
        _ => checkpoint(&p, &opts.out)?,
    };
    plot(&opts.out);
    Ok(TrainSummary {
        steps: p.step,
        checkpoint: dir,
        eval: last_eval,
        seconds: started.elapsed().as_secs_f64(),
    })
}

fn prepare(opts: &TrainOptions, registry: &Registry) -> anyhow::Result<Prepared> {
    let mut cfg = TrainConfig::load(&opts.config)?;
    if let Some(d) = &opts.dataset {
        cfg.data.dataset = d.clone();
    }
    let prior = prior_checkpoint(&opts.out, opts.resume)?;
    let dataset = dataset::load(&cfg.data.dataset)?;
    dataset.warnings.iter().for_each(|w| eprintln!("murmur: warning: {w}"));
    let objective = objective(registry, &cfg, &opts.config)?;
    let lib = registry.load(PluginKind::PolicyModel, &cfg.model_plugin)?;
    let mut model = ModelInstance::create(&lib, &cfg.model_toml()?)
        .map_err(|e| anyhow::anyhow!("[model] in {}: {e}", opts.config.display()))?;
    let describe: Value =
        serde_json::from_str(&model.describe()?).context("the model's describe()")?;
    // On resume the stage comes from the checkpoint, so the policy keeps its task vectors.
    let tables = task_tables(registry, &cfg.tasks, prior.as_deref())?;
    check_dims(&describe, tables.train.dim, &opts.config)?;
    let robot = robot_config_for(&cfg.eval, Some(&dataset))?;
    let transition = LinearDynamics::fit(&dataset.rows, robot.arena.half() - robot.radius)
        .with_context(|| format!("dataset {}", dataset.path.display()))?;
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.schedule.seed);
    let mut step = 0;
    if let Some(dir) = prior {
        let st = TrainState::load(&dir)?;
        if let Some(why) = cfg.resume_conflict(&st.config()?) {
            anyhow::bail!("cannot resume {} with {}: {why}", dir.display(), opts.config.display());
        }
        if st.dataset_hash != dataset.hash {
            anyhow::bail!(
                "cannot resume {}: it was trained on dataset {} (sha256 {}), and {} has sha256 {}",
                dir.display(),
                st.dataset.display(),
                st.dataset_hash,
                dataset.path.display(),
                dataset.hash
            );
        }
        if st.encoder_id != tables.encoder_id {
            anyhow::bail!(
                "cannot resume {}: it was trained with another sentence encoder",
                dir.display()
            );
        }
        let d = dir.to_str().ok_or_else(|| anyhow::anyhow!("{} is not UTF-8", dir.display()))?;
        model.load(d).with_context(|| format!("loading checkpoint {}", dir.display()))?;
        rng.set_word_pos(st.word_pos()?);
        step = st.step;
        eprintln!("murmur: resuming {} at update {step}", dir.display());
    }
    let p =
        Prepared { cfg, dataset, objective, model, describe, tables, robot, transition, rng, step };
    // Checked here, before the run directory is written.
    random_goals(&p)?;
    Ok(p)
}

/// The checkpoint to resume from; refuses to reuse a run directory without `--resume`.
fn prior_checkpoint(out: &Path, resume: bool) -> anyhow::Result<Option<PathBuf>> {
    let has_run = out.join("metrics.jsonl").exists() || out.join("latest").exists();
    if !resume {
        if has_run {
            anyhow::bail!(
                "{} already holds a training run; pass --resume to continue it, or choose another --out",
                out.display()
            );
        }
        return Ok(None);
    }
    let found = latest_checkpoint(out)?;
    if found.is_none() && has_run {
        eprintln!("murmur: {} has no checkpoint yet; starting from update 0", out.display());
    }
    Ok(found)
}

fn objective(
    registry: &Registry,
    cfg: &TrainConfig,
    file: &Path,
) -> anyhow::Result<ObjectiveInstance> {
    let name = &cfg.objective.name;
    let lib = registry.load(PluginKind::Objective, name).map_err(|e| {
        let mut known = registry.names(PluginKind::Objective);
        known.sort();
        known.dedup();
        let known = known.join(", ");
        anyhow::anyhow!(
            "[objective] name = {name:?} in {}: {e} (installed objectives: {known})",
            file.display()
        )
    })?;
    ObjectiveInstance::create(&lib, &cfg.objective_toml()?)
        .map_err(|e| anyhow::anyhow!("[objective.config] in {}: {e}", file.display()))
}

fn check_dims(describe: &Value, task_dim: usize, file: &Path) -> anyhow::Result<()> {
    let want = [
        ("obs_dim", crate::batch::OBS_DIM),
        ("actions", murmur_dataset::actions::COUNT),
        ("task_dim", task_dim),
    ];
    for (key, value) in want {
        let got = describe[key].as_u64();
        if got != Some(value as u64) {
            anyhow::bail!(
                "[model] in {}: {key} is {got:?}, but the pipeline needs {value} (set `{key} = {value}`)",
                file.display()
            );
        }
    }
    Ok(())
}

/// `[batch] random_goals` as the sampler takes it; refused for a policy that reads sentence
/// vectors (a random point has no sentence).
fn random_goals(p: &Prepared) -> anyhow::Result<Option<GoalDraws>> {
    let Some(r) = p.cfg.batch.random_goals else { return Ok(None) };
    let goals = GoalTasks::of(&p.tables.transform, &p.tables.train).ok_or_else(|| {
        anyhow::anyhow!(
            "[batch] random_goals needs a stage whose output is a goal ([tasks.representation] output = \"goal\"): this policy reads {}-d sentence vectors",
            p.tables.train.dim
        )
    })?;
    let limit = p.robot.arena.half() - r.margin;
    if limit <= 0.0 {
        anyhow::bail!(
            "[batch] random_goals.margin = {} m leaves no room in a {} m arena",
            r.margin,
            p.robot.arena.size
        );
    }
    Ok(Some(GoalDraws { goals, share: r.share, limit }))
}

fn reward(p: &Prepared) -> RewardSettings {
    RewardSettings {
        collision_radius: p.cfg.batch.collision_radius,
        collision_penalty: p.cfg.batch.collision_penalty,
        arena_size: p.robot.arena.size,
    }
}

fn train_record(mut metrics: Value, step: u64, loss_avg: f64, wall_s: f64) -> Value {
    if let Some(m) = metrics.as_object_mut() {
        m.insert("kind".into(), json!("train"));
        m.insert("step".into(), json!(step));
        m.insert("loss_avg".into(), json!(loss_avg));
        m.insert("wall_s".into(), json!(wall_s));
    }
    metrics
}

/// Evaluate `p` on the train and test tasks; the record goes to `log` when one is given.
/// Goals in the "random" split (episodes draw theirs from these, kept apart).
const RANDOM_SPLIT_GOALS: usize = 256;

fn run_eval(p: &mut Prepared, log: Option<&mut MetricsLog>) -> anyhow::Result<Vec<SplitReport>> {
    let period = 1.0 / p.dataset.meta.rate_hz;
    let radius = p.cfg.batch.collision_radius;
    let set = eval_settings(&p.cfg.eval, &p.robot, radius, period, p.cfg.eval.seed);
    let mut sim: Box<dyn Simulator> = match p.cfg.eval.sim {
        SimKind::Robot => {
            Box::new(RobotSim::new(p.robot.clone(), 1.0 / p.dataset.meta.rate_hz, set.seed)?)
        }
        SimKind::Learned => Box::new(LearnedSim::new(p.transition.clone())),
    };
    let mut reports = Vec::new();
    let mut record = json!({"kind": "eval", "step": p.step, "sim": p.cfg.eval.sim});
    // A run that trains on random goals is scored on them too (the same goals every time).
    let random = p.cfg.batch.random_goals.and_then(|_| {
        super::random_split(&p.cfg, &p.tables, &p.robot, RANDOM_SPLIT_GOALS, p.cfg.eval.seed)
    });
    let mut splits = vec![("train", &p.tables.train), ("test", &p.tables.test)];
    if let Some((table, _)) = &random {
        splits.push(("random", table));
    }
    for (name, table) in splits {
        let mut agents = set;
        agents.agents = set.agents.min(table.len());
        let (r, _) = evaluate(sim.as_mut(), &mut p.model, table, name, &agents)?;
        record[format!("{name}_success")] = json!(r.success_rate);
        record[format!("{name}_mean_distance")] = json!(r.mean_distance);
        record[format!("{name}_final_distance")] = json!(r.final_distance);
        record[format!("{name}_collisions")] = json!(r.collisions_per_episode);
        reports.push(r);
    }
    if let Some(log) = log {
        log.write(&record)?;
    }
    Ok(reports)
}

fn checkpoint(p: &Prepared, out: &Path) -> anyhow::Result<PathBuf> {
    let state = TrainState {
        step: p.step,
        rng_word_pos: p.rng.get_word_pos().to_string(),
        dataset: p.dataset.path.clone(),
        dataset_hash: p.dataset.hash.clone(),
        encoder_id: p.tables.encoder_id.clone(),
        config_toml: p.cfg.to_toml()?,
        model: p.describe.clone(),
    };
    let t = &p.tables;
    save_checkpoint(
        out,
        &p.model,
        &state,
        &p.transition,
        &t.transform,
        &t.encoder,
        p.cfg.schedule.keep,
    )
}

/// Learning curves into `out/plots` (a failure to plot is reported, not fatal).
fn plot(out: &Path) {
    let dir = out.join("plots");
    let done = std::fs::create_dir_all(&dir)
        .map_err(anyhow::Error::from)
        .and_then(|()| super::read_metrics(&out.join("metrics.jsonl")))
        .and_then(|records| crate::evaluation::plot_learning_curves(&records, &dir));
    if let Err(e) = done {
        eprintln!("murmur: warning: plotting learning curves: {e:#}");
    }
}
