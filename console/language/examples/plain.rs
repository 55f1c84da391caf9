//! Each sentence on standard input (a paraphrase file's first column too) with its reading in
//! the catalogue's words, where the plain reading changes it:
//! `cargo run -p murmur-language --example plain < configs/eval/FILE.tsv`.

use std::io::BufRead;

fn main() -> std::io::Result<()> {
    for line in std::io::stdin().lock().lines() {
        let line = line?;
        let sentence = line.split('\t').next().unwrap_or_default();
        if sentence.trim().is_empty() || sentence.starts_with('#') {
            continue;
        }
        let read = murmur_language::plain::plain(sentence);
        if read != sentence {
            println!("{sentence}\n    -> {read}");
        }
    }
    Ok(())
}
