//! The goal decoder: an ensemble of probes (one per seed) from task vector to goal. The mean
//! of the members is the estimate; their spread says how sure the decoder is (members agree
//! where the training tasks pin the answer down and drift apart where they do not).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use murmur_policy_api::encoder::ProbeDataView;
use murmur_policy_api::host::{PluginLibrary, ProbeInstance};
use serde::{Deserialize, Serialize};

use super::{ProbeError, ProbeSettings};

/// One member's goals for `x`.
fn member_goals(m: &mut ProbeInstance, x: &[f32]) -> Result<Vec<[f64; 2]>, ProbeError> {
    let out = m.predict(x).map_err(ProbeError::plugin)?;
    Ok(out.chunks_exact(2).map(|g| [f64::from(g[0]), f64::from(g[1])]).collect())
}

/// Where a sentence points, according to the decoder.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GoalEstimate {
    /// Mean of the members' goals `[north, east]`, metres.
    pub goal: [f64; 2],
    /// RMS distance of the members' goals from that mean, metres: 0 when they agree. A
    /// confidence measure, not an error bound.
    pub spread_m: f64,
}

/// What `probe.json` records beside the members.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Layout version.
    pub format: u32,
    /// The encoder key (model id + representation) whose vectors it was trained on.
    pub embedding_key: String,
    /// The encoder's model id.
    pub model_id: String,
    /// Vector width.
    pub dim: usize,
    /// One seed per member, in member order (`seed-<s>/`).
    pub seeds: Vec<u64>,
    /// Learning rate used.
    pub lr: f64,
    /// Epochs used.
    pub epochs: usize,
    /// Where the training tasks came from (catalogue source).
    pub trained_on: String,
    /// How many training tasks.
    pub train_tasks: usize,
}

impl Manifest {
    /// For an ensemble that is scored but never saved (validation folds, benchmarks).
    pub fn unsaved(dim: usize, trained_on: &str) -> Self {
        Self {
            format: 1,
            embedding_key: String::new(),
            model_id: String::new(),
            dim,
            seeds: Vec::new(),
            lr: 0.0,
            epochs: 0,
            trained_on: trained_on.into(),
            train_tasks: 0,
        }
    }
}

/// Manifest file name in a probe directory.
pub const MANIFEST: &str = "probe.json";

/// A trained ensemble.
#[derive(Debug)]
pub struct GoalDecoder {
    members: Vec<ProbeInstance>,
    manifest: Manifest,
}

/// Flatten goals to f32 rows.
pub(crate) fn goal_rows(goals: &[[f64; 2]]) -> Vec<f32> {
    goals.iter().flat_map(|g| [g[0] as f32, g[1] as f32]).collect()
}

/// Training data for the decoder: flat `[n, dim]` vectors with their goals.
#[derive(Debug, Clone, Copy)]
pub struct GoalData<'a> {
    /// Vector width.
    pub dim: usize,
    /// `[n, dim]`.
    pub x: &'a [f32],
    /// `n` goals.
    pub goals: &'a [[f64; 2]],
}

impl GoalDecoder {
    /// Train one member per seed on `train`; `val` (may be empty) is only scored, into each
    /// member's report (JSON, in seed order).
    pub fn fit(
        lib: &Arc<PluginLibrary>,
        settings: &ProbeSettings,
        seeds: &[u64],
        train: GoalData<'_>,
        val: Option<GoalData<'_>>,
        manifest: Manifest,
    ) -> Result<(Self, Vec<String>), ProbeError> {
        if seeds.is_empty() {
            return Err(ProbeError::Invalid("at least one seed is needed".into()));
        }
        let y = goal_rows(train.goals);
        let vy = val.map(|v| goal_rows(v.goals)).unwrap_or_default();
        let data = ProbeDataView {
            in_dim: train.dim,
            out_dim: 2,
            x: train.x,
            y: &y,
            val_x: val.map_or(&[], |v| v.x),
            val_y: &vy,
        };
        let mut members = Vec::with_capacity(seeds.len());
        let mut reports = Vec::with_capacity(seeds.len());
        for &seed in seeds {
            let (m, r) = ProbeInstance::fit(lib, &settings.to_toml(seed), &data)
                .map_err(ProbeError::plugin)?;
            members.push(m);
            reports.push(r);
        }
        Ok((Self { members, manifest: Manifest { seeds: seeds.to_vec(), ..manifest } }, reports))
    }

    /// What it was trained on.
    pub fn manifest(&self) -> &Manifest {
        &self.manifest
    }

    /// Each member's goals for `x` (`[n, dim]`): `[member][row]`, the members one after
    /// another on this thread. (A sentence just typed costs mostly the reading of the
    /// members' weights from memory; splitting them over two threads was measured slower,
    /// 0.53-0.58 against 0.43-0.53 ms for five members, as starting the second thread costs
    /// more than the reading it takes over. docs/research/language.md, Cost per new sentence.)
    pub fn member_goals(&mut self, x: &[f32]) -> Result<Vec<Vec<[f64; 2]>>, ProbeError> {
        self.members.iter_mut().map(|m| member_goals(m, x)).collect()
    }

    /// The ensemble's estimate for each row of `x`.
    pub fn estimate(&mut self, x: &[f32]) -> Result<Vec<GoalEstimate>, ProbeError> {
        Ok(combine(&self.member_goals(x)?))
    }

    /// Save into `dir`: the members into a fresh sibling directory first, then swapped in,
    /// so `dir` always holds a complete probe (old or new).
    pub fn save(&self, dir: &Path) -> Result<(), ProbeError> {
        let fresh = sibling(dir, "new");
        let old = sibling(dir, "old");
        let io = |p: &Path, e: std::io::Error| ProbeError::Saved {
            path: p.to_path_buf(),
            msg: e.to_string(),
        };
        let _ = std::fs::remove_dir_all(&fresh);
        std::fs::create_dir_all(&fresh).map_err(|e| io(&fresh, e))?;
        for (m, seed) in self.members.iter().zip(&self.manifest.seeds) {
            let member_dir = fresh.join(format!("seed-{seed}"));
            m.save(&member_dir.to_string_lossy()).map_err(ProbeError::plugin)?;
        }
        let json = serde_json::to_string_pretty(&self.manifest)
            .map_err(|e| ProbeError::Invalid(e.to_string()))?;
        crate::files::replace(&fresh.join(MANIFEST), json.as_bytes()).map_err(|e| io(&fresh, e))?;
        let _ = std::fs::remove_dir_all(&old);
        if dir.exists() {
            std::fs::rename(dir, &old).map_err(|e| io(dir, e))?;
        }
        std::fs::rename(&fresh, dir).map_err(|e| io(dir, e))?;
        let _ = std::fs::remove_dir_all(&old);
        Ok(())
    }

    /// Load what [`GoalDecoder::save`] wrote.
    pub fn load(lib: &Arc<PluginLibrary>, dir: &Path) -> Result<Self, ProbeError> {
        let path = dir.join(MANIFEST);
        if !path.is_file() {
            return Err(ProbeError::NotTrained { dir: dir.to_path_buf() });
        }
        let bad = |msg: String| ProbeError::Saved { path: path.clone(), msg };
        let text = std::fs::read_to_string(&path).map_err(|e| bad(e.to_string()))?;
        let manifest: Manifest =
            serde_json::from_str(&text).map_err(|e| bad(format!("not a probe manifest: {e}")))?;
        if manifest.format != 1 || manifest.seeds.is_empty() {
            return Err(bad(format!(
                "format {} with {} members is not usable",
                manifest.format,
                manifest.seeds.len()
            )));
        }
        let members = manifest
            .seeds
            .iter()
            .map(|s| {
                let m = ProbeInstance::load(lib, &dir.join(format!("seed-{s}")).to_string_lossy())
                    .map_err(ProbeError::plugin)?;
                if m.in_dim() != manifest.dim || m.out_dim() != 2 {
                    return Err(bad(format!(
                        "member seed-{s} maps {} -> {}, expected {} -> 2",
                        m.in_dim(),
                        m.out_dim(),
                        manifest.dim
                    )));
                }
                Ok(m)
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self { members, manifest })
    }
}

fn sibling(dir: &Path, tag: &str) -> PathBuf {
    let name =
        dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "probe".into());
    dir.with_file_name(format!(".{name}.{tag}-{}", std::process::id()))
}

/// Mean and spread per row over members (`[member][row]`).
pub fn combine(member_goals: &[Vec<[f64; 2]>]) -> Vec<GoalEstimate> {
    let k = member_goals.len().max(1) as f64;
    let rows = member_goals.first().map_or(0, Vec::len);
    (0..rows)
        .map(|r| {
            let mean = [0, 1].map(|d| member_goals.iter().map(|m| m[r][d]).sum::<f64>() / k);
            let var = member_goals.iter().map(|m| dist2(m[r], mean)).sum::<f64>() / k;
            GoalEstimate { goal: mean, spread_m: var.sqrt() }
        })
        .collect()
}

fn dist2(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)
}

/// Euclidean distance between two goals, metres.
pub fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    dist2(a, b).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combine_gives_mean_and_rms_spread() {
        let m = vec![vec![[1.0, 0.0], [0.0, 0.0]], vec![[-1.0, 0.0], [0.0, 0.0]]];
        let e = combine(&m);
        assert_eq!(e[0], GoalEstimate { goal: [0.0, 0.0], spread_m: 1.0 });
        assert_eq!(e[1], GoalEstimate { goal: [0.0, 0.0], spread_m: 0.0 });
        assert_eq!(distance([0.0, 0.0], [3.0, 4.0]), 5.0);
    }
}
