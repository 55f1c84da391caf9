//! `murmur bench train`: training updates per second through the real plugins (the policy
//! model and the config's objective, loaded from the registry) on random synthetic batches of
//! the config's shape, with the process's peak resident memory.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;
use murmur_policy_api::host::{ModelInstance, ObjectiveInstance};
use murmur_policy_api::PluginKind;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use murmur_pipeline::batch::Batch;
use murmur_pipeline::training::TrainConfig;

/// Distinct task vectors the synthetic batches draw from (the size of the train split).
const TASK_POOL: usize = 396;
/// Untimed updates before timing (first-call allocations, page faults).
const WARMUP_UPDATES: u64 = 2;
/// Timed updates at least, however long they take.
const MIN_UPDATES: u64 = 3;

/// Options of `murmur bench train`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// `paper`, `ci` (the built-in configs/paper.toml and configs/ci.toml), `all` (both) or
    /// the path of a training config.
    #[arg(long, default_value = "all")]
    pub config: String,
    /// Timed seconds per configuration.
    #[arg(long, default_value_t = 20.0, value_parser = murmur_bridge::numbers::seconds)]
    pub seconds: f64,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The configs compiled in, so the benchmark runs from any directory.
const BUILTIN: [(&str, &str); 2] = [
    ("ci", include_str!("../../../../configs/ci.toml")),
    ("paper", include_str!("../../../../configs/paper.toml")),
];

fn configs(choice: &str) -> anyhow::Result<Vec<(String, TrainConfig)>> {
    let parse = |name: &str, text: &str| -> anyhow::Result<(String, TrainConfig)> {
        let cfg = toml::from_str(text).with_context(|| format!("built-in configs/{name}.toml"))?;
        Ok((name.to_string(), cfg))
    };
    match choice {
        "all" => BUILTIN.iter().map(|(n, t)| parse(n, t)).collect(),
        name => match BUILTIN.iter().find(|(n, _)| *n == name) {
            Some((n, t)) => Ok(vec![parse(n, t)?]),
            None => {
                let path = PathBuf::from(name);
                anyhow::ensure!(
                    path.is_file(),
                    "--config {name}: not `paper`, `ci`, `all` or an existing config file"
                );
                Ok(vec![(name.to_string(), TrainConfig::load(&path)?)])
            }
        },
    }
}

/// A synthetic batch in the pipeline's own `Batch` type: states in the arena, one-second
/// moves, tasks from a fixed pool of unit vectors, uniform actions, rewards in [-1, 1], 5%
/// terminal.
fn synthetic_batch(
    batch: usize,
    agents: usize,
    task_dim: usize,
    actions: u32,
    rng: &mut ChaCha8Rng,
    pool: &[Vec<f32>],
) -> Batch {
    let rows = batch * agents;
    let obs: Vec<f32> = (0..rows * 4).map(|_| rng.gen_range(-1.9..1.9)).collect();
    let next_obs = obs.iter().map(|x| x + rng.gen_range(-0.3..0.3)).collect();
    Batch {
        batch,
        agents,
        task_dim,
        obs,
        next_obs,
        tasks: (0..rows).flat_map(|_| pool[rng.gen_range(0..pool.len())].iter().copied()).collect(),
        actions: (0..rows).map(|_| rng.gen_range(0..actions)).collect(),
        rewards: (0..rows).map(|_| rng.gen_range(-1.0..1.0)).collect(),
        dones: (0..rows).map(|_| f32::from(u8::from(rng.gen_bool(0.05)))).collect(),
        task_ids: Vec::new(),
    }
}

fn unit_vector(dim: usize, rng: &mut ChaCha8Rng) -> Vec<f32> {
    let v: Vec<f32> = (0..dim).map(|_| rng.gen_range(-1.0f32..1.0)).collect();
    let norm = v.iter().map(|x| x * x).sum::<f32>().sqrt().max(1e-6);
    v.into_iter().map(|x| x / norm).collect()
}

/// A `/proc/self/status` field in kB, as MB.
fn status_mb(field: &str) -> Option<f64> {
    let text = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = text.lines().find(|l| l.starts_with(field))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// CPU time (user + system) this process has used, seconds: unlike wall time it does not grow
/// while other processes hold the cores, so runs on a shared machine stay comparable.
pub(super) fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // Fields after the parenthesised command name; utime and stime are the 12th and 13th.
    let after = stat.rsplit_once(')').map_or("", |(_, rest)| rest);
    let ticks: Vec<f64> =
        after.split_whitespace().skip(11).take(2).filter_map(|t| t.parse().ok()).collect();
    // Linux reports USER_HZ = 100 ticks per second on every mainstream architecture.
    ticks.iter().sum::<f64>() / 100.0
}

/// The 1-minute load average, so a reader can tell how busy the machine was.
pub(super) fn load_average() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg").ok()?.split_whitespace().next()?.parse().ok()
}

/// Reset the peak-RSS counter (Linux: writing 5 to clear_refs), so each configuration reports
/// its own peak.
fn reset_peak_rss() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

fn model_usize(cfg: &TrainConfig, key: &str, default: usize) -> usize {
    cfg.model
        .get(key)
        .and_then(toml::Value::as_integer)
        .and_then(|v| usize::try_from(v).ok())
        .unwrap_or(default)
}

/// Measure one configuration.
fn measure(
    name: &str,
    cfg: &TrainConfig,
    seconds: f64,
    registry: &murmur_policy_api::host::Registry,
) -> anyhow::Result<serde_json::Value> {
    reset_peak_rss();
    let model_lib = registry.load(PluginKind::PolicyModel, &cfg.model_plugin)?;
    let obj_lib = registry.load(PluginKind::Objective, &cfg.objective.name)?;
    let objective = ObjectiveInstance::create(&obj_lib, &cfg.objective_toml()?)?;
    let mut model = ModelInstance::create(&model_lib, &cfg.model_toml()?)?;
    let resolved: serde_json::Value =
        serde_json::from_str(&model.describe()?).context("model describe() is not JSON")?;
    let dim = |k: &str, d: usize| {
        resolved
            .get(k)
            .and_then(serde_json::Value::as_u64)
            .map_or(model_usize(cfg, k, d), |v| v as usize)
    };
    let (task_dim, actions) = (dim("task_dim", 384), dim("actions", 9));

    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let pool: Vec<Vec<f32>> = (0..TASK_POOL).map(|_| unit_vector(task_dim, &mut rng)).collect();
    let batches: Vec<Batch> = (0..4)
        .map(|_| {
            synthetic_batch(
                cfg.batch.size,
                cfg.batch.agents,
                task_dim,
                actions as u32,
                &mut rng,
                &pool,
            )
        })
        .collect();
    let mut step = |i: u64| -> anyhow::Result<()> {
        model.train_step(&batches[i as usize % batches.len()].view(), &objective)?;
        Ok(())
    };
    for i in 0..WARMUP_UPDATES {
        step(i)?;
    }
    let budget = Duration::from_secs_f64(seconds.max(0.0));
    let (start, cpu_start) = (Instant::now(), cpu_seconds());
    let mut updates = 0u64;
    while updates < MIN_UPDATES || start.elapsed() < budget {
        step(updates)?;
        updates += 1;
    }
    let elapsed = start.elapsed().as_secs_f64();
    let cpu = cpu_seconds() - cpu_start;
    Ok(serde_json::json!({
        "config": name,
        "updates_per_s": updates as f64 / elapsed,
        "ms_per_update": elapsed * 1e3 / updates as f64,
        "updates": updates,
        "cpu_ms_per_update": cpu * 1e3 / updates as f64,
        "load_average": load_average(),
        "seconds": elapsed,
        "peak_rss_mb": status_mb("VmHWM:"),
        "batch": cfg.batch.size,
        "agents": cfg.batch.agents,
        "hidden": resolved.get("hidden"),
        "ensemble": resolved.get("ensemble"),
        "task_dim": task_dim,
        "objective": cfg.objective.name,
        "model_plugin": cfg.model_plugin,
        "threads": std::thread::available_parallelism().map_or(1, usize::from),
    }))
}

/// Run the benchmark and print its numbers.
pub fn run(args: &Args, registry: &murmur_policy_api::host::Registry) -> anyhow::Result<()> {
    let mut runs = Vec::new();
    for (name, cfg) in configs(&args.config)? {
        let r = measure(&name, &cfg, args.seconds, registry)
            .with_context(|| format!("bench train ({name})"))?;
        if !args.json {
            println!(
                "{name:>6}: {:.3} updates/s ({:.0} ms/update, {:.0} CPU-ms/update, {} updates), batch {} x {} agents, hidden {}, peak RSS {:.0} MB, load {:.1}",
                r["updates_per_s"].as_f64().unwrap_or(0.0),
                r["ms_per_update"].as_f64().unwrap_or(0.0),
                r["cpu_ms_per_update"].as_f64().unwrap_or(f64::NAN),
                r["updates"],
                r["batch"],
                r["agents"],
                r["hidden"],
                r["peak_rss_mb"].as_f64().unwrap_or(f64::NAN),
                r["load_average"].as_f64().unwrap_or(f64::NAN),
            );
        }
        runs.push(r);
    }
    if args.json {
        // The headline fields are the last run's (paper when both run).
        println!("{}", headline_json(runs));
    }
    Ok(())
}

/// One JSON object for tools: the last run's fields, and every run under `runs`.
pub(super) fn headline_json(runs: Vec<serde_json::Value>) -> serde_json::Value {
    let mut out = runs.last().cloned().unwrap_or_default();
    out["runs"] = serde_json::Value::Array(runs);
    out
}
