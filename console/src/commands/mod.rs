//! The headless commands, one module each.

pub mod bench;
pub mod cache;
pub mod collect;
pub mod console;
pub mod embed;
pub mod eval;
pub mod plugins;
pub mod probe;
pub mod probe_variants;
pub mod train;

/// Print `report` as pretty JSON (`json`), else as `text` writes it, to stdout.
pub fn print_report<T: serde::Serialize>(
    json: bool,
    report: &T,
    text: impl FnOnce(&mut std::io::StdoutLock<'static>, &T) -> std::io::Result<()>,
) -> anyhow::Result<()> {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    if json {
        serde_json::to_writer_pretty(&mut out, report)?;
        writeln!(out)?;
    } else {
        text(&mut out, report)?;
    }
    Ok(())
}
