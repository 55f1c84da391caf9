//! `murmur eval`: score a checkpoint on train and test tasks (or a task file) in the simulated
//! robot model or the learned transition model; optional CI gate and trajectory plots.

use std::path::PathBuf;

use anyhow::Context;

use murmur_language::catalogue::Task;
use murmur_language::representation::Representation;
use murmur_language::site::Site;
use murmur_language::understanding::SplitUnderstanding;
use murmur_language::{Reading, SentenceReader};
use murmur_pipeline::evaluation::{
    evaluate_with, plot_trajectories, GoalDraw, LearnedSim, RobotSim, SimKind, Simulator,
    SplitReport,
};
use murmur_pipeline::training::{
    checkpoint_tasks, eval_settings, load_policy, load_transition, random_split,
    resolve_checkpoint, robot_config_for, TrainState,
};

/// Options of `murmur eval`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A checkpoint directory, or a training run directory (its newest checkpoint).
    #[arg(long)]
    pub checkpoint: PathBuf,
    /// Evaluate on these tasks instead (TSV: command<TAB>goal_north_m<TAB>goal_east_m).
    #[arg(long)]
    pub tasks: Option<PathBuf>,
    /// Agents per episode (default: the training config's `[eval] agents`).
    #[arg(long)]
    pub agents: Option<usize>,
    /// Episodes per split (default: the training config's `[eval] episodes`).
    #[arg(long)]
    pub episodes: Option<usize>,
    /// Simulator: the robot model or the learned transition model.
    #[arg(long, value_enum)]
    pub sim: Option<SimKind>,
    /// Boltzmann temperature for acting (default: the training config's, 0.01; 0 = greedy).
    #[arg(long)]
    pub tau: Option<f64>,
    /// How tasks are drawn: goals kept apart where the split allows, or any, or goals drawn
    /// anywhere inside the arena as one split, "random" (default: the training config's
    /// `[eval] goals`, distinct).
    #[arg(long, value_enum)]
    pub goals: Option<GoalDraw>,
    /// The safety layer's clearance, metres (0: off; default: the training config's `[eval]
    /// shield`, 0.45).
    #[arg(long, value_parser = murmur_bridge::numbers::clearance_m)]
    pub shield: Option<f64>,
    /// With --tasks: a site file; sentences naming its own places go there, as in the
    /// console (`murmur console --site`).
    #[arg(long, requires = "tasks")]
    pub site: Option<PathBuf>,
    /// Seed of starts, task draws and action sampling.
    #[arg(long, default_value_t = 12345)]
    pub seed: u64,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Exit non-zero when the success rate (train tasks, or the --tasks file) is below this.
    #[arg(long)]
    pub min_success: Option<f64>,
    /// Write trajectory plots (SVG, first episode of each split) into this directory.
    #[arg(long)]
    pub plots: Option<PathBuf>,
}

/// Run the command.
pub fn run(args: &Args, registry: &murmur_policy_api::host::Registry) -> anyhow::Result<()> {
    let dir = resolve_checkpoint(&args.checkpoint)?;
    let state = TrainState::load(&dir)?;
    let cfg = state.config()?;
    let mut eval = cfg.eval.clone();
    eval.agents = args.agents.unwrap_or(eval.agents);
    eval.episodes = args.episodes.unwrap_or(eval.episodes);
    eval.sim = args.sim.unwrap_or(eval.sim);
    eval.tau = args.tau.unwrap_or(eval.tau);
    eval.goals = args.goals.unwrap_or(eval.goals);
    eval.shield = args.shield.unwrap_or(eval.shield);
    let mut model = load_policy(registry, &cfg, &dir)?;
    let dataset = murmur_dataset::load(&state.dataset).ok();
    let robot = robot_config_for(&eval, dataset.as_ref())?;
    // The policy runs at the rate its data was recorded at (1 Hz unless the dataset says).
    let period = dataset.as_ref().map_or(1.0, |d| 1.0 / d.meta.rate_hz);
    let set = eval_settings(&eval, &robot, cfg.batch.collision_radius, period, args.seed);
    let mut sim: Box<dyn Simulator> = match eval.sim {
        SimKind::Robot => Box::new(RobotSim::new(robot.clone(), period, set.seed)?),
        SimKind::Learned => Box::new(LearnedSim::new(load_transition(&dir)?)),
    };
    let (splits, understood) = splits(args, registry, &cfg, &state, &robot)?;
    let mut reports: Vec<SplitReport> = Vec::new();
    let mut details = Vec::new();
    for (name, table, commands) in &splits {
        let mut bar = murmur_pipeline::progress::bar(set.episodes as u64, &format!("eval {name}"));
        let (report, episodes) =
            evaluate_with(sim.as_mut(), &mut model, table, name, &set, &mut |n| {
                bar.set_position(n as u64);
            })?;
        bar.finish_and_clear();
        if let (Some(plots), Some(first)) = (&args.plots, episodes.first()) {
            std::fs::create_dir_all(plots)
                .with_context(|| format!("creating {}", plots.display()))?;
            let labels: Vec<String> = first.tasks.iter().map(|t| commands[*t].clone()).collect();
            let file = plots.join(format!("trajectories-{}.svg", sanitize(name)));
            plot_trajectories(first, &labels, robot.arena.size, set.success_distance, &file)?;
        }
        details.push(episode_details(&episodes, commands));
        reports.push(report);
    }
    print(args, &dir, eval.sim, &reports, &understood, &details)?;
    gate(args.min_success, &reports)
}

type Split = (String, murmur_language::TaskTable, Vec<String>);

/// The splits to run, and (with a stage that decodes goals) how its decoders read each.
fn splits(
    args: &Args,
    registry: &murmur_policy_api::host::Registry,
    cfg: &murmur_pipeline::training::TrainConfig,
    state: &TrainState,
    robot: &murmur_robot_model::RobotConfig,
) -> anyhow::Result<(Vec<Split>, Vec<SplitUnderstanding>)> {
    let dir = args.checkpoint_dir()?;
    let t = checkpoint_tasks(registry, cfg, state, &dir)?;
    if args.goals.unwrap_or(cfg.eval.goals) == GoalDraw::Random {
        return Ok((vec![random(args, cfg, &t, robot)?], Vec::new()));
    }
    let goals = murmur_language::GoalTasks::of(&t.transform, &t.train);
    let mut encoder = t.encoder;
    let mut understood = Vec::new();
    let splits = match &args.tasks {
        Some(file) => {
            let tasks = murmur_language::catalogue::load_tsv(file)?;
            let mut reading = encoder.read(&tasks)?;
            let name = file.file_stem().map_or("tasks".into(), |s| s.to_string_lossy().to_string());
            let named = match &args.site {
                Some(path) => site_rows(&mut reading, &site(path, cfg)?, goals.as_ref())?,
                None => Vec::new(),
            };
            // Read before standardising: the file goes through the encoder once.
            understood.extend(understand(&encoder, &name, &reading, &named));
            let mut table = reading.table;
            t.transform.apply_table(&mut table);
            vec![(name, table, reading.commands)]
        }
        None => {
            let splits: Vec<Split> = vec![
                ("train".into(), t.train, t.train_commands),
                ("test".into(), t.test, t.test_commands),
            ];
            for (name, table, commands) in &splits {
                understood.extend(understand_again(&mut encoder, name, commands, &table.goals)?);
            }
            splits
        }
    };
    Ok((splits, understood))
}

/// `--goals random`: one split of goals drawn uniformly inside the arena.
fn random(
    args: &Args,
    cfg: &murmur_pipeline::training::TrainConfig,
    t: &murmur_pipeline::training::TaskTables,
    robot: &murmur_robot_model::RobotConfig,
) -> anyhow::Result<Split> {
    if args.tasks.is_some() {
        anyhow::bail!(
            "--goals random draws its own goals: leave out --tasks, or use --goals distinct"
        );
    }
    let count = (args.episodes.unwrap_or(cfg.eval.episodes) * 4).max(64);
    let (table, names) = random_split(cfg, t, robot, count, args.seed).ok_or_else(|| {
        anyhow::anyhow!(
            "--goals random needs a policy that reads goals (a stage with output = \"goal\"); this one reads {}-d sentence vectors",
            t.train.dim
        )
    })?;
    Ok(("random".into(), table, names))
}

fn decodes(encoder: &SentenceReader) -> bool {
    encoder.stage().is_some_and(Representation::decodes)
}

/// [`understand`] for a table `checkpoint_tasks` standardised in place: its sentences go
/// through the encoder again, and only when the stage decodes goals.
fn understand_again(
    encoder: &mut SentenceReader,
    name: &str,
    commands: &[String],
    goals: &[[f64; 2]],
) -> anyhow::Result<Option<SplitUnderstanding>> {
    if !decodes(encoder) {
        return Ok(None);
    }
    let tasks: Vec<Task> =
        commands.iter().zip(goals).map(|(c, g)| Task { command: c.clone(), goal: *g }).collect();
    let reading = encoder.read(&tasks)?;
    Ok(understand(encoder, name, &reading, &[]))
}

/// The site of `--site`, with the checkpoint's catalogue places.
fn site(
    path: &std::path::Path,
    cfg: &murmur_pipeline::training::TrainConfig,
) -> anyhow::Result<Site> {
    let cat = cfg.tasks.load_catalogue()?;
    Ok(Site::load(path, &cat.places())?)
}

/// Sentences of `reading` that name one of the site's own places go there, as the console
/// sends them (the place, as certain as a typical training sentence); returns their rows.
fn site_rows(
    reading: &mut Reading,
    site: &Site,
    goals: Option<&murmur_language::GoalTasks>,
) -> anyhow::Result<Vec<usize>> {
    let goals = goals.ok_or_else(|| {
        anyhow::anyhow!("--site needs a policy that reads goals (a stage with output = \"goal\")")
    })?;
    let mut rows = Vec::new();
    for (k, command) in reading.commands.iter().enumerate() {
        let Ok(Some(place)) = site.find(command) else { continue };
        let d = reading.table.dim;
        let row = &mut reading.table.vectors[k * d..(k + 1) * d];
        row.copy_from_slice(&[place.at[0] as f32, place.at[1] as f32, goals.typical_spread()]);
        if let Some(s) = reading.shares.as_mut() {
            s[k] = 0.0;
        }
        rows.push(k);
    }
    Ok(rows)
}

/// How the stage's decoders read the sentences (`reading`, unstandardised); `None` without a
/// stage that decodes goals.
/// How the stage read the sentences; rows `named` name a site place and were not doubted.
fn understand(
    encoder: &SentenceReader,
    name: &str,
    reading: &Reading,
    named: &[usize],
) -> Option<SplitUnderstanding> {
    if !decodes(encoder) {
        return None;
    }
    let calibration = encoder.stage().and_then(Representation::calibration);
    let shares = reading.shares.as_deref();
    let mut doubts =
        calibration.and_then(|c| c.places.as_ref()).and_then(|p| reading.place_doubts(p));
    if let Some(d) = doubts.as_mut() {
        named.iter().for_each(|&k| d[k] = None);
    }
    let doubts = doubts.as_deref();
    SplitUnderstanding::of(name, &reading.commands, &reading.table, calibration, shares, doubts)
        .map(|u| u.with_set_aside(&reading.set_aside))
}

impl Args {
    fn checkpoint_dir(&self) -> anyhow::Result<PathBuf> {
        resolve_checkpoint(&self.checkpoint)
    }
}

fn print(
    args: &Args,
    dir: &std::path::Path,
    sim: SimKind,
    reports: &[SplitReport],
    understood: &[SplitUnderstanding],
    details: &[serde_json::Value],
) -> anyhow::Result<()> {
    if args.json {
        let v = serde_json::json!({"checkpoint": dir, "sim": sim, "splits": reports,
            "understanding": understood, "episodes": details});
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!("checkpoint {} ({:?} simulator)", dir.display(), sim);
        reports.iter().for_each(|r| println!("  {}", r.line()));
        understood.iter().for_each(|u| println!("  {}", u.line()));
    }
    Ok(())
}

/// Per episode: each agent's command, goal and final position (for diagnosis).
fn episode_details(
    episodes: &[murmur_pipeline::evaluation::EpisodeResult],
    commands: &[String],
) -> serde_json::Value {
    let rows: Vec<serde_json::Value> = episodes
        .iter()
        .map(|e| {
            let agents: Vec<serde_json::Value> = e
                .tasks
                .iter()
                .zip(&e.goals)
                .zip(&e.trajectories)
                .map(|((t, g), traj)| {
                    serde_json::json!({"command": commands[*t], "goal": g, "final": traj.last()})
                })
                .collect();
            serde_json::json!({"final_distance": e.final_distance, "success": e.success,
                "collisions": e.collisions, "agents": agents})
        })
        .collect();
    serde_json::Value::Array(rows)
}

fn gate(min: Option<f64>, reports: &[SplitReport]) -> anyhow::Result<()> {
    let Some(min) = min else { return Ok(()) };
    let gated = reports.first().ok_or_else(|| anyhow::anyhow!("nothing was evaluated"))?;
    if gated.success_rate < min {
        anyhow::bail!(
            "success rate on {} tasks is {:.3}, below --min-success {min}",
            gated.split,
            gated.success_rate
        );
    }
    Ok(())
}

fn sanitize(s: &str) -> String {
    s.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' { c } else { '_' }).collect()
}
