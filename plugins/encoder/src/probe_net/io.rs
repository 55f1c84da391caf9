//! Saving and loading a trained decoder: `decoder.safetensors` (weights) and `decoder.json`
//! (config and widths) in one directory, each written to a temp name and renamed.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use candle_core::{Device, Tensor};
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use super::net::Mlp;
use super::{Bounds, MlpProbe, ProbeConfig};
use crate::error::EncoderError;

/// Weights file.
pub const WEIGHTS: &str = "decoder.safetensors";
/// Metadata file.
pub const META: &str = "decoder.json";

/// What `decoder.json` holds.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Meta {
    format: u32,
    in_dim: usize,
    out_dim: usize,
    config: ProbeConfig,
    /// The training targets' box, with `config.bounded` only (absent in older files).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    bounds: Option<Bounds>,
}

impl Meta {
    pub fn of(p: &MlpProbe) -> Self {
        Self {
            format: 1,
            in_dim: p.in_dim,
            out_dim: p.out_dim,
            config: p.cfg.clone(),
            bounds: p.bounds.clone(),
        }
    }

    /// `bounds` present exactly when `config.bounded`, and usable for `out_dim`.
    fn checked_bounds(&self) -> Result<Option<Bounds>, String> {
        match (&self.bounds, self.config.bounded) {
            (Some(b), true) => b.check(self.out_dim).map(|()| Some(b.clone())),
            (None, false) => Ok(None),
            (None, true) => Err("bounded = true but no bounds".into()),
            (Some(_), false) => Err("bounds given but bounded = false".into()),
        }
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }
}

pub(crate) fn io_err(path: &Path, what: &str, e: impl std::fmt::Display) -> EncoderError {
    EncoderError::Corrupt { path: path.to_path_buf(), msg: format!("{what}: {e}") }
}

fn tmp_name(p: &Path) -> PathBuf {
    let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("file");
    p.with_file_name(format!(".{name}.tmp.{}", std::process::id()))
}

/// Write both files under temp names, then rename them into place (weights first, so a
/// `decoder.json` present always has its weights beside it).
pub fn save(p: &MlpProbe, dir: &Path) -> Result<(), EncoderError> {
    save_weights_and_meta(dir, (WEIGHTS, &p.net.state()?), (META, &Meta::of(p).to_json()))
}

/// Into `dir` (created): the tensors as safetensors file `weights.0` and the text as
/// `meta.0`, each under a temp name, then renamed into place weights first (so a metadata
/// file present always has its weights beside it). Shared by every weights + JSON pair this
/// plugin saves.
pub(crate) fn save_weights_and_meta(
    dir: &Path,
    weights: (&str, &HashMap<String, Tensor>),
    meta: (&str, &str),
) -> Result<(), EncoderError> {
    std::fs::create_dir_all(dir).map_err(|e| io_err(dir, "cannot create", e))?;
    let (w, m) = (dir.join(weights.0), dir.join(meta.0));
    let (tw, tm) = (tmp_name(&w), tmp_name(&m));
    candle_core::safetensors::save(weights.1, &tw).map_err(|e| io_err(&tw, "cannot write", e))?;
    std::fs::write(&tm, meta.1).map_err(|e| io_err(&tm, "cannot write", e))?;
    std::fs::rename(&tw, &w).map_err(|e| io_err(&w, "cannot rename into place", e))?;
    std::fs::rename(&tm, &m).map_err(|e| io_err(&m, "cannot rename into place", e))?;
    Ok(())
}

/// Read what [`save`] wrote; a missing or mismatched file is an error naming it.
pub fn load(dir: &Path) -> Result<MlpProbe, EncoderError> {
    let (w, m) = (dir.join(WEIGHTS), dir.join(META));
    for (p, what) in [(&m, "the probe's config"), (&w, "the probe's weights")] {
        if !p.is_file() {
            return Err(EncoderError::Missing { path: p.clone(), what });
        }
    }
    let text = std::fs::read_to_string(&m).map_err(|e| io_err(&m, "cannot read", e))?;
    let meta: Meta =
        serde_json::from_str(&text).map_err(|e| io_err(&m, "not a probe description", e))?;
    if meta.format != 1 {
        return Err(io_err(&m, "unsupported format", meta.format));
    }
    let bounds = meta.checked_bounds().map_err(|e| io_err(&m, "damaged", e))?;
    let device = Device::Cpu;
    let tensors = candle_core::safetensors::load(&w, &device)
        .map_err(|e| io_err(&w, "not a safetensors file", e))?;
    // Fresh parameters of the right shapes, then overwritten with the saved values.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let mut net = Mlp::init(&meta.config, meta.in_dim, meta.out_dim, &mut rng, &device)?;
    net.set_from(&tensors).map_err(|e| io_err(&w, "does not match decoder.json", e))?;
    MlpProbe::new(meta.config, net, bounds, (meta.in_dim, meta.out_dim), device)
}
