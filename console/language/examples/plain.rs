//! Each sentence on standard input (a paraphrase file's first column too) with its reading in
//! the catalogue's words, where the plain reading changes it; with `--steps`, what each
//! reader made of it: `cargo run -p murmur-language --example plain [-- --steps] < FILE.tsv`.

use std::borrow::Cow;
use std::io::BufRead;

use murmur_language::plain::{plain, READERS};

fn main() -> std::io::Result<()> {
    let steps = std::env::args().any(|a| a == "--steps");
    for line in std::io::stdin().lock().lines() {
        let line = line?;
        let sentence = line.split('\t').next().unwrap_or_default();
        if sentence.trim().is_empty() || sentence.starts_with('#') {
            continue;
        }
        let read = plain(sentence);
        if read == sentence {
            continue;
        }
        println!("{sentence}\n    -> {read}");
        if steps {
            let mut now = sentence.to_string();
            for (name, reader) in READERS {
                if let Cow::Owned(next) = reader(&now) {
                    println!("       {name}: {next}");
                    now = next;
                }
            }
        }
    }
    Ok(())
}
