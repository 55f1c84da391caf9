//! The model id: a SHA-256 over the files that define the model (weights, configs,
//! tokenizer), so embeddings are cached per model content, not per path. Hashing 90 MB takes
//! a noticeable fraction of a second, so the result is kept in a sidecar file in the model
//! directory, trusted while every file's size and modification time are unchanged.

use std::io::Read;
use std::path::Path;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::error::EncoderError;

/// The sidecar's name inside the model directory.
pub const SIDECAR: &str = ".murmur-model-id.json";

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Stamp {
    name: String,
    size: u64,
    mtime_ns: u128,
}

#[derive(Debug, Serialize, Deserialize)]
struct Sidecar {
    files: Vec<Stamp>,
    model_id: String,
}

fn stamp(dir: &Path, name: &str) -> Result<Stamp, EncoderError> {
    let path = dir.join(name);
    let meta = std::fs::metadata(&path).map_err(|e| EncoderError::Corrupt {
        path: path.clone(),
        msg: format!("cannot stat: {e}"),
    })?;
    let mtime_ns = meta
        .modified()
        .ok()
        .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
        .map_or(0, |d| d.as_nanos());
    Ok(Stamp { name: name.to_string(), size: meta.len(), mtime_ns })
}

fn hash_file(path: &Path) -> Result<[u8; 32], EncoderError> {
    let err = |e: std::io::Error| EncoderError::Corrupt {
        path: path.to_path_buf(),
        msg: format!("cannot read: {e}"),
    };
    let mut f = std::fs::File::open(path).map_err(err)?;
    let mut h = Sha256::new();
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let n = f.read(&mut buf).map_err(err)?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
    }
    Ok(h.finalize().into())
}

/// Lower-case hex.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The id of the model in `dir` made of `names` (relative paths), from the sidecar when it is
/// current, else computed (and the sidecar rewritten, if the directory is writable).
pub fn model_id(dir: &Path, names: &[String]) -> Result<String, EncoderError> {
    let stamps = names.iter().map(|n| stamp(dir, n)).collect::<Result<Vec<_>, _>>()?;
    let sidecar = dir.join(SIDECAR);
    if let Some(id) = read_sidecar(&sidecar, &stamps) {
        return Ok(id);
    }
    let mut h = Sha256::new();
    for s in &stamps {
        // Name and length framing, so moving bytes between files changes the id.
        h.update(s.name.as_bytes());
        h.update([0]);
        h.update(s.size.to_le_bytes());
        h.update(hash_file(&dir.join(&s.name))?);
    }
    let id = hex(&h.finalize());
    write_sidecar(&sidecar, &Sidecar { files: stamps, model_id: id.clone() });
    Ok(id)
}

fn read_sidecar(path: &Path, stamps: &[Stamp]) -> Option<String> {
    let text = std::fs::read_to_string(path).ok()?;
    let s: Sidecar = serde_json::from_str(&text).ok()?;
    (s.files == stamps && s.model_id.len() == 64).then_some(s.model_id)
}

/// Best effort: a read-only model directory just means hashing on every start.
fn write_sidecar(path: &Path, s: &Sidecar) {
    let Ok(text) = serde_json::to_string_pretty(s) else { return };
    let tmp = path.with_extension(format!("tmp.{}", std::process::id()));
    if std::fs::write(&tmp, text).and_then(|()| std::fs::rename(&tmp, path)).is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn id_follows_content_and_sidecar_is_refreshed() {
        let d = tempfile::tempdir().unwrap();
        std::fs::write(d.path().join("a"), "one").unwrap();
        std::fs::write(d.path().join("b"), "two").unwrap();
        let names = vec!["a".to_string(), "b".to_string()];
        let id1 = model_id(d.path(), &names).unwrap();
        assert_eq!(id1.len(), 64);
        assert!(d.path().join(SIDECAR).is_file());
        assert_eq!(model_id(d.path(), &names).unwrap(), id1);
        std::fs::write(d.path().join("b"), "twp").unwrap();
        // Size is equal; mtime may be too on coarse clocks, so force it to differ.
        let f = std::fs::File::options().write(true).open(d.path().join("b")).unwrap();
        f.set_modified(std::time::SystemTime::UNIX_EPOCH + std::time::Duration::from_secs(1))
            .unwrap();
        let id2 = model_id(d.path(), &names).unwrap();
        assert_ne!(id1, id2);
        // A garbage sidecar is ignored.
        std::fs::write(d.path().join(SIDECAR), "{nonsense").unwrap();
        assert_eq!(model_id(d.path(), &names).unwrap(), id2);
        let e = model_id(d.path(), &["absent".to_string()]).unwrap_err().to_string();
        assert!(e.contains("absent") && e.contains("cannot stat"), "{e}");
    }
}
