//! `murmur bench representation`: what a checkpoint's task-representation stage adds to the
//! cost of a new sentence, against the plain encoder (the model's own vectors), with the
//! target (<= 1 ms added per sentence). Every sentence is really encoded (no cache), one per
//! call, as an operator's command is. The two paths are timed alternately on the same
//! sentence so a change in machine load hits both alike; the added cost is the median of
//! those paired differences. A stage whose pool counts unseen words also pays for each
//! sentence's unseen share (the console computes it to decide whether to ask), so that is
//! timed too and counted in the stage's total; so is, with `[sense]`, the second reading of
//! a sentence the flags doubt (the encoder's layers up to the check's, for those only).

use std::io::Write;
use std::path::PathBuf;

use serde::Serialize;

use super::{quantile, seconds};
use murmur_language::catalogue::{load_tsv, Catalogue};
use murmur_language::embedding::{Embedder, EmbedderOptions};
use murmur_language::{SentenceReader, REPRESENTATION_DIR};
use murmur_policy_api::host::Registry;

use murmur_pipeline::training::{resolve_checkpoint, TrainState};

/// Target for the stage's added cost per new sentence, ms.
const ADDED_TARGET_MS: f64 = 1.0;

/// Options of `murmur bench representation`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A checkpoint trained with `[tasks.representation]` (or its run directory).
    #[arg(long, value_name = "DIR")]
    pub checkpoint: PathBuf,
    /// Sentences to time (TSV as `murmur eval --tasks`; default: the test tasks and every
    /// 33rd training task).
    #[arg(long, value_name = "FILE")]
    pub tasks: Option<PathBuf>,
    /// Timed passes over the sentences.
    #[arg(long, default_value_t = 5)]
    pub repeats: usize,
    /// Print the numbers as JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct Numbers {
    checkpoint: String,
    sentences: usize,
    calls: usize,
    plain_p50_ms: f64,
    stage_encoder_p50_ms: f64,
    stage_apply_p50_ms: f64,
    /// The unseen share's call, when the stage's pool counts unseen words.
    #[serde(skip_serializing_if = "Option::is_none")]
    unseen_share_p50_ms: Option<f64>,
    /// With `[sense]`: the second reading's cost on the calls that doubted their sentence
    /// (a sentence read again or not), how many those were and how many were read again.
    #[serde(skip_serializing_if = "Option::is_none")]
    reread: Option<RereadCost>,
    stage_total_p50_ms: f64,
    added_p50_ms: f64,
    added_p90_ms: f64,
    added_target_ms: f64,
    meets_target: bool,
}

/// The `[sense]` second reading, on the calls that paid for it.
#[derive(Serialize)]
struct RereadCost {
    /// `None` when no call was doubted.
    p50_ms: Option<f64>,
    p90_ms: Option<f64>,
    doubted_calls: usize,
    read_differently_calls: usize,
}

/// Per-call times, ms, of one path.
#[derive(Default)]
struct Times(Vec<f64>);

impl Times {
    fn push(&mut self, s: f64) {
        self.0.push(s * 1e3);
    }

    fn p(&self, q: f64) -> f64 {
        let mut v = self.0.clone();
        v.sort_by(f64::total_cmp);
        quantile(&v, q)
    }
}

fn sentences(args: &Args, cat: &Catalogue) -> anyhow::Result<Vec<String>> {
    if let Some(file) = &args.tasks {
        return Ok(load_tsv(file)?.into_iter().map(|t| t.command).collect());
    }
    let test = cat.test().iter();
    let some_train = cat.train().iter().step_by(33);
    Ok(test.chain(some_train).map(|t| t.command.clone()).collect())
}

/// Run the benchmark and print its numbers.
pub fn run(args: &Args, registry: &Registry) -> anyhow::Result<()> {
    anyhow::ensure!(args.repeats > 0, "--repeats must be at least 1");
    let dir = resolve_checkpoint(&args.checkpoint)?;
    let cfg = TrainState::load(&dir)?.config()?;
    anyhow::ensure!(
        cfg.tasks.representation.is_some(),
        "{} was trained without [tasks.representation]: its task vectors are the encoder's own, \
         so there is no stage to time (`murmur bench encoder` times the encoder)",
        dir.display()
    );
    let cat = cfg.tasks.load_catalogue()?;
    let texts = sentences(args, &cat)?;
    anyhow::ensure!(!texts.is_empty(), "no sentences to time");
    let mut stage =
        SentenceReader::open(registry, &cfg.tasks, &cat, Some(&dir.join(REPRESENTATION_DIR)))?;
    let opts = EmbedderOptions {
        model_dir: cfg.tasks.model_dir.clone(),
        no_cache: true,
        ..Default::default()
    };
    let mut plain = Embedder::open_with(registry, &opts)?;
    // Warm-up: first-call allocations and page faults on both paths.
    let all: Vec<&str> = texts.iter().map(String::as_str).collect();
    plain.encode_uncached(&all)?;
    let warm = stage.embed_uncached(&all)?;
    stage.apply_stage(warm)?;
    let counts_unseen = stage.reports_unseen();
    stage.unseen_shares(&all)?;
    let sensing = stage.stage().is_some_and(|r| r.config().sense.is_some());
    let [mut p, mut e, mut a, mut u, mut r]: [Times; 5] = Default::default();
    let (mut total, mut added) = (Times::default(), Times::default());
    let mut read_again = 0;
    for _ in 0..args.repeats {
        for s in &all {
            let tp = seconds(|| Ok(plain.encode_uncached(&[s]).map(drop)?))?;
            let call = stage_call(&mut stage, s, counts_unseen)?;
            p.push(tp);
            e.push(call.encoder);
            a.push(call.apply);
            u.push(call.share);
            if call.doubted {
                r.push(call.reread);
                read_again += usize::from(call.read_again);
            }
            let t = call.encoder + call.apply + call.share + call.reread;
            total.push(t);
            added.push(t - tp);
        }
    }
    let n = Numbers {
        checkpoint: dir.display().to_string(),
        sentences: all.len(),
        calls: p.0.len(),
        plain_p50_ms: p.p(0.5),
        stage_encoder_p50_ms: e.p(0.5),
        stage_apply_p50_ms: a.p(0.5),
        unseen_share_p50_ms: counts_unseen.then(|| u.p(0.5)),
        reread: sensing.then(|| RereadCost {
            p50_ms: (!r.0.is_empty()).then(|| r.p(0.5)),
            p90_ms: (!r.0.is_empty()).then(|| r.p(0.9)),
            doubted_calls: r.0.len(),
            read_differently_calls: read_again,
        }),
        stage_total_p50_ms: total.p(0.5),
        added_p50_ms: added.p(0.5),
        added_p90_ms: added.p(0.9),
        added_target_ms: ADDED_TARGET_MS,
        meets_target: added.p(0.5) <= ADDED_TARGET_MS,
    };
    print(&n, args.json)
}

/// One new sentence through the stage, each part timed, seconds.
struct StageCall {
    encoder: f64,
    apply: f64,
    share: f64,
    /// The flags' check and, when they doubt the sentence, the second reading.
    reread: f64,
    doubted: bool,
    read_again: bool,
}

fn stage_call(
    stage: &mut SentenceReader,
    s: &str,
    counts_unseen: bool,
) -> anyhow::Result<StageCall> {
    // As the reader does: the sentence in the catalogue's words first (microseconds).
    let plain = murmur_language::plain::plain(s);
    let s = plain.as_ref();
    let mut x = Vec::new();
    let encoder = seconds(|| {
        x = stage.embed_uncached(&[s])?;
        Ok(())
    })?;
    let mut out = Vec::new();
    let apply = seconds(|| {
        out = stage.apply_stage(x)?;
        Ok(())
    })?;
    let mut shares = None;
    let share = if counts_unseen {
        seconds(|| {
            shares = stage.unseen_shares(&[s])?;
            Ok(())
        })?
    } else {
        0.0
    };
    // The flags' check is timed with it: the console pays for both.
    let mut again = None;
    let reread = seconds(|| {
        let words = stage.words_read(&[s]);
        again = stage.reread_doubted(&[s], &out, shares.as_deref(), words.as_deref())?;
        Ok(())
    })?;
    let (doubted, read_again) = (again.is_some(), again.is_some_and(|n| n > 0));
    Ok(StageCall { encoder, apply, share, reread, doubted, read_again })
}

fn print(n: &Numbers, json: bool) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    if json {
        serde_json::to_writer_pretty(&mut out, n)?;
        writeln!(out)?;
        return Ok(());
    }
    writeln!(out, "representation stage of {}", n.checkpoint)?;
    writeln!(
        out,
        "one new sentence ({} sentences, {} timed calls): plain encoder p50 {:.2} ms; \
         stage encoder {:.2} ms + stage {:.3} ms{} = {:.2} ms",
        n.sentences,
        n.calls,
        n.plain_p50_ms,
        n.stage_encoder_p50_ms,
        n.stage_apply_p50_ms,
        n.unseen_share_p50_ms.map_or(String::new(), |u| format!(" + unseen share {u:.2} ms")),
        n.stage_total_p50_ms
    )?;
    match n.reread.as_ref().map(|r| (r, r.p50_ms.zip(r.p90_ms))) {
        Some((r, Some((p50, p90)))) => writeln!(
            out,
            "read again ([sense]) on the {} calls the flags doubted: p50 {p50:.2} ms, p90 \
             {p90:.2} ms ({} read differently)",
            r.doubted_calls, r.read_differently_calls
        )?,
        Some((_, None)) => writeln!(out, "read again ([sense]): the flags doubted no call")?,
        None => {}
    }
    writeln!(
        out,
        "added per sentence (paired): p50 {:.2} ms, p90 {:.2} ms ({} target {} ms)",
        n.added_p50_ms,
        n.added_p90_ms,
        if n.meets_target { "meets" } else { "MISSES" },
        n.added_target_ms
    )?;
    Ok(())
}
