//! `murmur bench latency`: observation-to-action latency of the policy-model plugin — Q values
//! for every agent (task products cached, as in control) plus a Boltzmann draw per agent —
//! through the real plugin loaded from the registry.

use std::time::Instant;

use anyhow::Context;
use murmur_policy_api::host::ModelInstance;
use murmur_policy_api::PluginKind;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::quantile;
use super::train::{cpu_seconds, load_average};
use murmur_pipeline::policy::boltzmann;

/// Deployment temperature of the Boltzmann policy.
const TAU: f64 = 0.01;
/// Untimed calls first (they fill the task-product cache and the acting weights).
const WARMUP_CALLS: usize = 50;

/// Options of `murmur bench latency`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Agents acting together; without it, 1 to 5 agents are measured in turn.
    #[arg(long)]
    pub agents: Option<usize>,
    /// Hidden width of the network (the paper: 1024).
    #[arg(long, default_value_t = 1024)]
    pub hidden: usize,
    /// Task-vector width (MiniLM: 384).
    #[arg(long, default_value_t = 384)]
    pub task_dim: usize,
    /// Timed observation-to-action calls per agent count.
    #[arg(long, default_value_t = 2000)]
    pub iters: usize,
    /// The policy-model plugin.
    #[arg(long, default_value = "graph-q")]
    pub model: String,
    /// Acting precisions to measure, alternated in one run so each is a baseline for the
    /// others (`bf16`, the default acting path, and `f32`); without it, the model's default.
    #[arg(long, value_delimiter = ',')]
    pub precision: Vec<String>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Time `iters` observation-to-action calls for `agents` agents, each with its own task.
fn measure(
    model: &mut ModelInstance,
    agents: usize,
    args: &Args,
    rng: &mut ChaCha8Rng,
) -> anyhow::Result<serde_json::Value> {
    let tasks: Vec<f32> =
        (0..agents * args.task_dim).map(|_| rng.gen_range(-0.1f32..0.1)).collect();
    let mut obs: Vec<f32> = (0..agents * 4).map(|_| rng.gen_range(-1.5f32..1.5)).collect();
    let mut q = vec![0f32; agents * murmur_dataset::actions::COUNT];
    let mut chosen = vec![0usize; agents];
    let mut samples = Vec::with_capacity(args.iters);
    let mut cpu = 0.0;
    for i in 0..WARMUP_CALLS + args.iters {
        if i == WARMUP_CALLS {
            cpu = -cpu_seconds();
        }
        // A new observation every call, as the robots move.
        for o in &mut obs {
            *o += rng.gen_range(-0.01f32..0.01);
        }
        let t = Instant::now();
        model.q_values(&obs, &tasks, 1, agents, &mut q)?;
        for (c, row) in chosen.iter_mut().zip(q.chunks_exact(murmur_dataset::actions::COUNT)) {
            *c = boltzmann(row, TAU, rng);
        }
        let ms = t.elapsed().as_secs_f64() * 1e3;
        if i >= WARMUP_CALLS {
            samples.push(ms);
        }
    }
    cpu += cpu_seconds();
    anyhow::ensure!(
        chosen.iter().all(|&a| a < murmur_dataset::actions::COUNT),
        "action out of range"
    );
    samples.sort_by(f64::total_cmp);
    let mean = samples.iter().sum::<f64>() / samples.len().max(1) as f64;
    Ok(serde_json::json!({
        "agents": agents,
        "p50_ms": quantile(&samples, 0.5),
        "p99_ms": quantile(&samples, 0.99),
        "mean_ms": mean,
        "max_ms": samples.last().copied().unwrap_or(f64::NAN),
        "iters": samples.len(),
        "cpu_ms_per_call": cpu * 1e3 / samples.len().max(1) as f64,
        "load_average": load_average(),
        "hidden": args.hidden,
        "task_dim": args.task_dim,
    }))
}

/// Run the benchmark and print its numbers.
pub fn run(args: &Args, registry: &murmur_policy_api::host::Registry) -> anyhow::Result<()> {
    anyhow::ensure!(args.iters > 0, "--iters must be at least 1");
    let counts: Vec<usize> = match args.agents {
        Some(0) => anyhow::bail!("--agents must be at least 1"),
        Some(n) => vec![n],
        None => (1..=5).collect(),
    };
    let lib = registry.load(PluginKind::PolicyModel, &args.model)?;
    let precisions: Vec<Option<&str>> = match args.precision.as_slice() {
        [] => vec![None],
        given => given.iter().map(|p| Some(p.as_str())).collect(),
    };
    let mut models = Vec::new();
    for precision in &precisions {
        let mut config = format!(
            "obs_dim = 4\ntask_dim = {}\nactions = {}\nhidden = {}\nensemble = 2",
            args.task_dim,
            murmur_dataset::actions::COUNT,
            args.hidden
        );
        if let Some(p) = precision {
            config.push_str(&format!("\nact_precision = {}", toml::Value::from(*p)));
        }
        let model = ModelInstance::create(&lib, &config)
            .context("creating the model for the latency benchmark (--precision: f32 or bf16)")?;
        models.push(model);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut runs = Vec::new();
    for n in counts {
        for (model, precision) in models.iter_mut().zip(&precisions) {
            let mut r = measure(model, n, args, &mut rng)?;
            r["precision"] = serde_json::json!(precision.unwrap_or("default"));
            if !args.json {
                print_run(args.hidden, n, &r);
            }
            runs.push(r);
        }
    }
    if args.json {
        // The headline fields are the last (largest) agent count's.
        println!("{}", super::train::headline_json(runs));
    }
    Ok(())
}

/// One measurement as a line of text.
fn print_run(hidden: usize, n: usize, r: &serde_json::Value) {
    let ms = |key: &str| r[key].as_f64().unwrap_or(f64::NAN);
    println!(
        "{n} agent(s), hidden {hidden}, {} acting: p50 {:.3} ms, p99 {:.3} ms, mean {:.3} ms, \
         {:.3} CPU-ms per call ({} calls, load {:.1})",
        r["precision"].as_str().unwrap_or("default"),
        ms("p50_ms"),
        ms("p99_ms"),
        ms("mean_ms"),
        ms("cpu_ms_per_call"),
        r["iters"],
        ms("load_average")
    );
}
