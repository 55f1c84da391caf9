//! The on-disk embedding cache: one small file per (encoder key, sentence), so each sentence
//! is encoded once across runs and processes. Files are written atomically (temp + rename);
//! a file that is unreadable, truncated or fails its checksum is reported as a warning and
//! treated as a miss (then rewritten), never as an error. Write failures are warnings too:
//! the cache only ever saves time. Opening a key's entries marks them used
//! (`store::mark_used`), for `murmur cache prune`.
//!
//! Layout: `<root>/<hash(key)>/<hash(text)>.emb`, plus `key.json` naming the encoder.
//! File: `MMEMB001`, dim (u32 LE), text length (u32 LE), text, dim x f32 LE, then the first
//! 8 bytes of the SHA-256 of everything before.

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

const MAGIC: &[u8; 8] = b"MMEMB001";
const CHECK_LEN: usize = 8;

/// Cache of one encoder's embeddings (one key: model id plus representation).
#[derive(Debug)]
pub struct EmbeddingCache {
    dir: PathBuf,
    dim: usize,
    warnings: Vec<String>,
}

/// Short hex SHA-256 of a string, for file names.
pub(crate) fn hex_hash(s: &str, chars: usize) -> String {
    Sha256::digest(s.as_bytes())
        .iter()
        .flat_map(|b| [b >> 4, b & 15])
        .take(chars)
        .map(|n| char::from_digit(n.into(), 16).unwrap_or('0'))
        .collect()
}

impl EmbeddingCache {
    /// The cache for `key` (vectors of width `dim`) under `root`. `describe` (the encoder's
    /// JSON) is written beside the entries for people looking at the directory.
    pub fn open(root: &Path, key: &str, dim: usize, describe: &str) -> Self {
        let dir = root.join(hex_hash(key, 32));
        let mut cache = Self { dir, dim, warnings: Vec::new() };
        let label = cache.dir.join("key.json");
        if label.is_file() {
            super::store::mark_used(&cache.dir);
        } else {
            if let Err(e) = std::fs::create_dir_all(&cache.dir)
                .and_then(|()| crate::files::replace(&label, describe.as_bytes()))
            {
                cache.warn(format!(
                    "cannot write to the embedding cache {} ({e}); embeddings will not be cached",
                    cache.dir.display()
                ));
            }
        }
        cache
    }

    /// The directory holding this key's entries.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn path(&self, text: &str) -> PathBuf {
        self.dir.join(format!("{}.emb", hex_hash(text, 40)))
    }

    /// The cached vector for `text`, or `None` (absent or unusable: a warning says which).
    pub fn get(&mut self, text: &str) -> Option<Vec<f32>> {
        let path = self.path(text);
        let bytes = match std::fs::read(&path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return None,
            Err(e) => {
                self.warn(format!(
                    "ignoring unreadable embedding cache file {} ({e})",
                    path.display()
                ));
                return None;
            }
        };
        match decode(&bytes, text, self.dim) {
            Ok(v) => Some(v),
            Err(why) => {
                self.warn(format!(
                    "ignoring corrupt embedding cache file {} ({why}); re-encoding",
                    path.display()
                ));
                None
            }
        }
    }

    /// Store `vector` for `text` (atomically); failures become warnings.
    pub fn put(&mut self, text: &str, vector: &[f32]) {
        let path = self.path(text);
        let result = std::fs::create_dir_all(&self.dir)
            .and_then(|()| crate::files::replace(&path, &encode(text, vector)));
        if let Err(e) = result {
            self.warn(format!("cannot write embedding cache file {} ({e})", path.display()));
        }
    }

    fn warn(&mut self, msg: String) {
        self.warnings.push(msg);
    }

    /// Warnings collected since the last call (corrupt files, write failures).
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.warnings)
    }
}

fn encode(text: &str, v: &[f32]) -> Vec<u8> {
    let mut out = Vec::with_capacity(16 + text.len() + 4 * v.len() + CHECK_LEN);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&(v.len() as u32).to_le_bytes());
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(text.as_bytes());
    v.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes()));
    let check = Sha256::digest(&out);
    out.extend_from_slice(&check[..CHECK_LEN]);
    out
}

fn decode(bytes: &[u8], text: &str, dim: usize) -> Result<Vec<f32>, String> {
    let want = 16 + text.len() + 4 * dim + CHECK_LEN;
    if bytes.len() != want {
        return Err(format!("{} bytes, expected {want}", bytes.len()));
    }
    let (body, check) = bytes.split_at(want - CHECK_LEN);
    if Sha256::digest(body)[..CHECK_LEN] != *check {
        return Err("checksum mismatch".into());
    }
    if &body[..8] != MAGIC {
        return Err("not a murmur embedding file".into());
    }
    let u32_at =
        |i: usize| body.get(i..i + 4).and_then(|b| b.try_into().ok()).map(u32::from_le_bytes);
    if u32_at(8) != Some(dim as u32) || u32_at(12) != Some(text.len() as u32) {
        return Err(format!("header says another width or text (expected dim {dim})"));
    }
    if &body[16..16 + text.len()] != text.as_bytes() {
        return Err("stored for another sentence (hash collision)".into());
    }
    let floats = &body[16 + text.len()..];
    Ok(floats.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_corruption_is_a_miss() {
        let root = tempfile::tempdir().unwrap();
        let mut c = EmbeddingCache::open(root.path(), "model-a", 3, "{}");
        assert_eq!(c.get("hello"), None);
        c.put("hello", &[1.0, -2.5, 3.25]);
        assert_eq!(c.get("hello"), Some(vec![1.0, -2.5, 3.25]));
        assert!(c.take_warnings().is_empty());
        // Another key (model) does not see it.
        let mut other = EmbeddingCache::open(root.path(), "model-b", 3, "{}");
        assert_eq!(other.get("hello"), None);
        // Flip one float byte: checksum catches it.
        let p = c.path("hello");
        let mut b = std::fs::read(&p).unwrap();
        b[16 + 5 + 1] ^= 0x40;
        std::fs::write(&p, &b).unwrap();
        assert_eq!(c.get("hello"), None);
        let w = c.take_warnings();
        assert!(
            w.len() == 1 && w[0].contains("checksum mismatch") && w[0].contains("re-encoding"),
            "{w:?}"
        );
        // Truncated.
        std::fs::write(&p, &b[..10]).unwrap();
        assert_eq!(c.get("hello"), None);
        assert!(c.take_warnings()[0].contains("10 bytes"));
        // A rewrite repairs it.
        c.put("hello", &[0.5, 0.5, 0.5]);
        assert_eq!(c.get("hello"), Some(vec![0.5, 0.5, 0.5]));
        // A different width under the same key is refused, not misread.
        let mut wide = EmbeddingCache::open(root.path(), "model-a", 4, "{}");
        assert_eq!(wide.get("hello"), None);
        assert!(!wide.take_warnings().is_empty());
    }

    #[test]
    fn unwritable_cache_only_warns() {
        let root = tempfile::tempdir().unwrap();
        let file = root.path().join("not-a-dir");
        std::fs::write(&file, "x").unwrap();
        let mut c = EmbeddingCache::open(&file, "k", 2, "{}");
        c.put("a", &[1.0, 2.0]);
        assert_eq!(c.get("a"), None);
        assert!(c.take_warnings().len() >= 2);
    }
}
