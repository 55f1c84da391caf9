//! `murmur probe --variants FILE`: the representation variant benchmark, printed as a
//! markdown table (or JSON): validation (chooses lr, epochs), then train / test / paraphrase
//! mean goal error over the seed ensemble's members (mean ± std over seeds).

use std::io::Write;
use std::path::Path;

use murmur_policy_api::PluginKind;
use serde::Serialize;

use murmur_language::catalogue::{load_tsv, Catalogue};
use murmur_language::embedding::{Embedder, DEFAULT_ENCODER_PLUGIN};
use murmur_language::probe::describe_repeats;
use murmur_language::representation::{run_variant, Split, VariantResult, VariantsFile};
use murmur_policy_api::host::Registry;

#[derive(Serialize)]
struct Report<'a> {
    variants_file: String,
    benchmark: &'a murmur_language::representation::BenchmarkConfig,
    results: Vec<VariantResult>,
}

/// Run every variant of `file` and print the table.
pub fn run(
    file: &Path,
    args: &super::probe::Args,
    cat: &Catalogue,
    registry: &Registry,
) -> anyhow::Result<()> {
    let mut vf = VariantsFile::load(file)?;
    if !args.only.is_empty() {
        let known: Vec<&str> = vf.variants.iter().map(|v| v.name.as_str()).collect();
        if let Some(bad) = args.only.iter().find(|n| !known.contains(&n.as_str())) {
            anyhow::bail!(
                "--only {bad}: {} has no variant of that name (it has: {})",
                file.display(),
                known.join(", ")
            );
        }
        vf.variants.retain(|v| args.only.contains(&v.name));
    }
    let lib = registry.load(PluginKind::Encoder, DEFAULT_ENCODER_PLUGIN)?;
    let para_path = args.tasks.clone().or_else(|| vf.benchmark.paraphrases.clone());
    let extra: Vec<Split> = match &para_path {
        Some(p) => vec![Split { name: "paraphrases".into(), tasks: load_tsv(p)? }],
        None => Vec::new(),
    };
    let mut results = Vec::new();
    for v in &vf.variants {
        let opts = v.representation.embedder_options(args.model.clone(), None);
        let mut embedder = Embedder::open_with(registry, &opts)?;
        eprintln!("murmur: variant {} ...", v.name);
        let r = run_variant(&lib, cat, &vf.benchmark, v, &mut embedder, &extra)?;
        for w in embedder.take_warnings() {
            eprintln!("murmur: warning: {w}");
        }
        eprintln!("murmur: variant {} done in {:.0} s", v.name, r.seconds);
        results.push(r);
    }
    let report =
        Report { variants_file: file.display().to_string(), benchmark: &vf.benchmark, results };
    super::print_report(args.json, &report, print_table)
}

fn print_table(out: &mut impl Write, r: &Report<'_>) -> std::io::Result<()> {
    let b = r.benchmark;
    let families: Vec<&str> = b.families.iter().map(|k| k.name()).collect();
    writeln!(
        out,
        "Mean goal error (m), mean ± std over {} seeds; validation = mean of the {} fold \
         families (seed 0), which chose lr and epochs.\n",
        b.seeds,
        families.join(", ")
    )?;
    let val_heads: String = families.iter().map(|f| format!(" val {f} |")).collect();
    let rules: String = families.iter().map(|_| " --- |").collect();
    writeln!(
        out,
        "| variant | aug rows | lr | epochs | val |{val_heads} train | test | paraphrases |"
    )?;
    writeln!(out, "| --- | --- | --- | --- | --- |{rules} --- | --- | --- |")?;
    for v in &r.results {
        let fam = |name: &str| {
            v.validation
                .best_per_family
                .iter()
                .find(|(f, _)| f == name)
                .map_or("-".to_string(), |(_, m)| format!("{m:.3}"))
        };
        let split = |name: &str| {
            v.splits
                .iter()
                .find(|s| s.name == name)
                .map_or("-".to_string(), |s| format!("{:.3} ± {:.3}", s.mean_m, s.std_m))
        };
        let vals: String = families.iter().map(|f| format!(" {} |", fam(f))).collect();
        writeln!(
            out,
            "| {} | {} | {:e} | {} | {:.3} |{vals} {} | {} | {} |",
            v.name,
            v.augmented_rows,
            v.validation.best_lr,
            v.validation.best_epochs,
            v.validation.best_val_m,
            split("train"),
            split("test"),
            split("paraphrases")
        )?;
    }
    // Every variant runs the same folds.
    if let Some(line) = r.results.first().and_then(|v| describe_repeats(&v.validation.repeated)) {
        writeln!(out, "\nValidation {line}.")?;
    }
    for v in &r.results {
        let Some(c) = &v.calibration else { continue };
        writeln!(out, "\n{}: {} (chosen on the folds)", v.name, c.rule())?;
        let rows = std::iter::once(("validation folds".to_string(), c.validation))
            .chain(v.flags.iter().cloned());
        for (name, f) in rows {
            writeln!(out, "  {name}: {f}")?;
        }
    }
    Ok(())
}
