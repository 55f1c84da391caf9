//! Checkpoint files: written atomically (temp name in the same directory, then rename), read
//! with errors that name the file and what is wrong with it.
//!
//! * `model.safetensors`: the online network (`q.*`), all that acting needs.
//! * `train-state.safetensors`: the target network (`target.q.*`) and the AdamW moments and
//!   step (`adam.*`), for an exact resume.
//! * `model.json`: the resolved model config; `load` refuses a checkpoint whose config differs.

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use candle_core::{Device, Tensor};

use crate::config::ModelConfig;
use crate::error::ModelError;
use crate::network::ParamSpec;

/// The online weights.
pub const MODEL_FILE: &str = "model.safetensors";
/// Target network and optimiser state.
pub const STATE_FILE: &str = "train-state.safetensors";
/// The resolved config.
pub const CONFIG_FILE: &str = "model.json";
/// Prefix of the target network's tensors in [`STATE_FILE`].
pub const TARGET_PREFIX: &str = "target.";

fn ck(path: &Path, what: &str, e: impl std::fmt::Display) -> ModelError {
    ModelError::Checkpoint(format!("{what} {}: {e}", path.display()))
}

fn temp_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push(format!(".tmp-{}", std::process::id()));
    path.with_file_name(name)
}

/// Write `path` through a temp file and a rename, so a reader sees the old or the new file.
fn write_atomic(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), ModelError> {
    let tmp = temp_path(path);
    let result = write(&tmp).and_then(|()| {
        std::fs::File::open(&tmp).and_then(|f| f.sync_all()).map_err(|e| e.to_string())?;
        std::fs::rename(&tmp, path).map_err(|e| e.to_string())
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(|e| ck(path, "cannot write", e))
}

/// Save named tensors as safetensors, atomically.
pub fn save_tensors(path: &Path, tensors: &HashMap<String, Tensor>) -> Result<(), ModelError> {
    write_atomic(path, |tmp| {
        candle_core::safetensors::save(tensors, tmp).map_err(|e| e.to_string())
    })
}

/// Save the resolved config, atomically.
pub fn save_config(path: &Path, cfg: &ModelConfig) -> Result<(), ModelError> {
    let text =
        serde_json::to_string_pretty(&cfg.to_json()).map_err(|e| ck(path, "cannot encode", e))?;
    write_atomic(path, |tmp| {
        let mut f = std::fs::File::create(tmp).map_err(|e| e.to_string())?;
        f.write_all(text.as_bytes()).and_then(|()| f.write_all(b"\n")).map_err(|e| e.to_string())
    })
}

/// Refuse a checkpoint written by another config, naming every differing key.
pub fn check_config(path: &Path, cfg: &ModelConfig) -> Result<(), ModelError> {
    let text = std::fs::read_to_string(path).map_err(|e| ck(path, "cannot read", e))?;
    let theirs: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| ck(path, "is not valid JSON (corrupt checkpoint?)", e))?;
    let diff = cfg.differences(&theirs);
    if diff.is_empty() {
        return Ok(());
    }
    Err(ModelError::Checkpoint(format!(
        "checkpoint {} was written by another model config ({}); build the model from that file's \
         config to load it",
        path.display(),
        diff.join("; ")
    )))
}

/// Read a safetensors file; a truncated or corrupt file is an error naming it.
pub fn read_tensors(path: &Path, device: &Device) -> Result<HashMap<String, Tensor>, ModelError> {
    let bytes = std::fs::read(path).map_err(|e| ck(path, "cannot read", e))?;
    candle_core::safetensors::load_buffer(&bytes, device)
        .map_err(|e| ck(path, "is corrupt or truncated (not a readable safetensors file)", e))
}

/// Take every tensor `specs` names (with `prefix`) out of `file`, checking shapes.
pub fn take_params(
    path: &Path,
    file: &mut HashMap<String, Tensor>,
    specs: &[ParamSpec],
    prefix: &str,
) -> Result<HashMap<String, Tensor>, ModelError> {
    let mut out = HashMap::with_capacity(specs.len());
    for s in specs {
        let key = format!("{prefix}{}", s.name);
        let t = file.remove(&key).ok_or_else(|| ck(path, "lacks tensor", format!("`{key}`")))?;
        if t.dims() != s.shape.as_slice() {
            return Err(ck(
                path,
                "has a wrong shape",
                format!("`{key}` is {:?}, expected {:?}", t.dims(), s.shape),
            ));
        }
        let t = t.to_dtype(candle_core::DType::F32)?;
        // A diverged run saves NaN weights; acting on them drives robots anywhere.
        if t.flatten_all()?.to_vec1::<f32>()?.iter().any(|x| !x.is_finite()) {
            return Err(ck(
                path,
                "holds weights that are not finite numbers",
                format!("`{key}` has NaN or infinite values (the run diverged): use an earlier checkpoint"),
            ));
        }
        out.insert(s.name.clone(), t);
    }
    Ok(out)
}
