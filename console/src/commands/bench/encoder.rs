//! `murmur bench encoder`: sentence-encoder throughput and latency on this machine, with the
//! targets (one sentence <= 10 ms, the 396 training tasks in one batch <= 2 s). The cache is
//! bypassed: every sentence is really encoded.

use std::io::Write;
use std::path::PathBuf;

use serde::Serialize;

use super::{quantile, seconds};
use murmur_language::catalogue::Catalogue;
use murmur_language::embedding::{Embedder, EmbedderOptions};
use murmur_policy_api::host::Registry;

/// Target latency for one sentence, ms.
const SINGLE_TARGET_MS: f64 = 10.0;
/// Target for the whole training split in one call, s.
const BATCH_TARGET_S: f64 = 2.0;

/// Options of `murmur bench encoder`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Sentence-transformers model directory (default: the installed MiniLM).
    #[arg(long, value_name = "DIR")]
    pub model: Option<PathBuf>,
    /// Print the numbers as JSON.
    #[arg(long)]
    pub json: bool,
    /// Timed repetitions of each measurement.
    #[arg(long, default_value_t = 5)]
    pub repeats: usize,
    /// TOML for the encoder plugin, e.g. `threads = 1` (all work on one thread).
    #[arg(long, value_name = "TOML", default_value = "")]
    pub encoder_config: String,
}

#[derive(Serialize)]
struct Numbers {
    model_dir: String,
    load_s: f64,
    single_sentences: usize,
    single_p50_ms: f64,
    single_p90_ms: f64,
    single_mean_ms: f64,
    batch_sentences: usize,
    batch_median_s: f64,
    batch_best_s: f64,
    batch_sentences_per_s: f64,
    batch_per_sentence_ms: f64,
    single_target_ms: f64,
    batch_target_s: f64,
    single_meets_target: bool,
    batch_meets_target: bool,
}

/// Run the benchmark and print its numbers.
pub fn run(args: &Args, registry: &Registry) -> anyhow::Result<()> {
    anyhow::ensure!(args.repeats > 0, "--repeats must be at least 1");
    let opts =
        EmbedderOptions { model_dir: args.model.clone(), no_cache: true, ..Default::default() };
    let mut embedder = None;
    let load_s = seconds(|| {
        embedder = Some(Embedder::open_with(registry, &opts)?);
        Ok(())
    })?;
    let mut enc = embedder.ok_or_else(|| anyhow::anyhow!("the encoder did not open"))?;
    let cat = Catalogue::builtin();
    let train: Vec<&str> = cat.train().iter().map(|t| t.command.as_str()).collect();
    let singles: Vec<&str> = cat
        .test()
        .iter()
        .map(|t| t.command.as_str())
        .chain(train.iter().step_by(33).copied())
        .collect();
    enc.encode_uncached(&singles)?; // warm-up: first-call allocations and page faults
    let mut single_ms = Vec::new();
    for _ in 0..args.repeats {
        for s in &singles {
            single_ms.push(seconds(|| Ok(enc.encode_uncached(&[s]).map(drop)?))? * 1e3);
        }
    }
    single_ms.sort_by(f64::total_cmp);
    let mut batch_s = Vec::new();
    for _ in 0..args.repeats {
        batch_s.push(seconds(|| Ok(enc.encode_uncached(&train).map(drop)?))?);
    }
    batch_s.sort_by(f64::total_cmp);
    let median = quantile(&batch_s, 0.5);
    let n = Numbers {
        model_dir: enc.model_dir().display().to_string(),
        load_s,
        single_sentences: singles.len(),
        single_p50_ms: quantile(&single_ms, 0.5),
        single_p90_ms: quantile(&single_ms, 0.9),
        single_mean_ms: single_ms.iter().sum::<f64>() / single_ms.len() as f64,
        batch_sentences: train.len(),
        batch_median_s: median,
        batch_best_s: batch_s[0],
        batch_sentences_per_s: train.len() as f64 / median,
        batch_per_sentence_ms: median * 1e3 / train.len() as f64,
        single_target_ms: SINGLE_TARGET_MS,
        batch_target_s: BATCH_TARGET_S,
        single_meets_target: quantile(&single_ms, 0.5) <= SINGLE_TARGET_MS,
        batch_meets_target: median <= BATCH_TARGET_S,
    };
    let mut out = std::io::stdout().lock();
    if args.json {
        serde_json::to_writer_pretty(&mut out, &n)?;
        writeln!(out)?;
        return Ok(());
    }
    let ok = |b: bool| if b { "meets" } else { "MISSES" };
    writeln!(out, "encoder: {} (loaded in {:.2} s)", n.model_dir, n.load_s)?;
    writeln!(
        out,
        "one sentence:  p50 {:.1} ms, p90 {:.1} ms, mean {:.1} ms over {} calls ({} target {} ms)",
        n.single_p50_ms,
        n.single_p90_ms,
        n.single_mean_ms,
        single_ms.len(),
        ok(n.single_meets_target),
        SINGLE_TARGET_MS
    )?;
    writeln!(
        out,
        "{} sentences in one call: median {:.2} s (best {:.2} s), {:.0} sentences/s, {:.2} ms/sentence ({} target {} s)",
        n.batch_sentences,
        n.batch_median_s,
        n.batch_best_s,
        n.batch_sentences_per_s,
        n.batch_per_sentence_ms,
        ok(n.batch_meets_target),
        BATCH_TARGET_S
    )?;
    Ok(())
}
