//! `murmur embed [--model DIR] [--json] TEXT...`: print sentence vectors.

use std::io::Write;
use std::path::PathBuf;

use murmur_language::embedding::{Embedder, EmbedderOptions};
use murmur_policy_api::host::Registry;

/// Options of `murmur embed`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Sentence-transformers model directory (default: the one `scripts/setup` installs, or
    /// $MURMUR_MODEL_DIR).
    #[arg(long, value_name = "DIR")]
    pub model: Option<PathBuf>,
    /// Print a JSON list of {"text": ..., "embedding": [...]}.
    #[arg(long)]
    pub json: bool,
    /// Neither read nor write the embedding cache.
    #[arg(long)]
    pub no_cache: bool,
    /// The sentences.
    #[arg(required = true, value_name = "TEXT")]
    pub texts: Vec<String>,
}

#[derive(serde::Serialize)]
struct Item<'a> {
    text: &'a str,
    embedding: &'a [f32],
}

/// Run the command.
pub fn run(args: &Args, registry: &Registry) -> anyhow::Result<()> {
    let opts = EmbedderOptions {
        model_dir: args.model.clone(),
        no_cache: args.no_cache,
        ..Default::default()
    };
    let mut embedder = Embedder::open_with(registry, &opts)?;
    let texts: Vec<&str> = args.texts.iter().map(String::as_str).collect();
    let vectors = embedder.embed(&texts)?;
    for w in embedder.take_warnings() {
        eprintln!("murmur: warning: {w}");
    }
    let mut out = std::io::stdout().lock();
    if args.json {
        let items: Vec<Item> =
            texts.iter().zip(&vectors).map(|(t, v)| Item { text: t, embedding: v }).collect();
        serde_json::to_writer(&mut out, &items)?;
        writeln!(out)?;
    } else {
        for (t, v) in texts.iter().zip(&vectors) {
            let values: Vec<String> = v.iter().map(|x| format!("{x:.6}")).collect();
            writeln!(out, "{t}\t{}", values.join(" "))?;
        }
    }
    Ok(())
}
