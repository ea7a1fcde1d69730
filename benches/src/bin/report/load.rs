//! Reading what the benches left: criterion's estimates and the compare bench's JSON
//! records (run, scenes, memory sweeps, move-only times).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::UNIX_EPOCH;

use serde_json::Value;

/// One criterion estimate, nanoseconds per iteration.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Est {
    pub(crate) median: f64,
    pub(crate) lo: f64,
    pub(crate) hi: f64,
}

/// `(group, function, parameter)` → estimate.
pub(crate) type Results = BTreeMap<(String, String, String), Est>;

pub(crate) fn read_json(path: &Path) -> Result<Value, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

pub(crate) fn mtime(path: &Path) -> u64 {
    std::fs::metadata(path)
        .and_then(|m| m.modified())
        .ok()
        .and_then(|t| t.duration_since(UNIX_EPOCH).ok())
        .map_or(0, |d| d.as_secs())
}

/// Every `*/new/benchmark.json` under `dir` with its `estimates.json`, not older than
/// `since` (Unix seconds).
pub(crate) fn load_results(dir: &Path, since: u64) -> Results {
    let mut out = Results::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let path = e.path();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            if path.file_name().is_none_or(|n| n != "benchmark.json")
                || path
                    .parent()
                    .and_then(|p| p.file_name())
                    .is_none_or(|n| n != "new")
            {
                continue;
            }
            let estimates = path.with_file_name("estimates.json");
            if mtime(&estimates) + 5 < since {
                continue;
            }
            let (Ok(b), Ok(e)) = (read_json(&path), read_json(&estimates)) else {
                continue;
            };
            let s = |v: &Value, k: &str| v[k].as_str().unwrap_or("").to_string();
            let m = &e["median"];
            let (Some(median), Some(lo), Some(hi)) = (
                m["point_estimate"].as_f64(),
                m["confidence_interval"]["lower_bound"].as_f64(),
                m["confidence_interval"]["upper_bound"].as_f64(),
            ) else {
                continue;
            };
            out.insert(
                (s(&b, "group_id"), s(&b, "function_id"), s(&b, "value_str")),
                Est { median, lo, hi },
            );
        }
    }
    out
}

pub(crate) fn family_rank(f: &str) -> usize {
    ["uniform", "clustered", "sunflower", "mesh", "spd"]
        .iter()
        .position(|x| *x == f)
        .unwrap_or(9)
}

/// A scene record, with the fields the report reads often.
pub(crate) struct SceneRec {
    pub(crate) v: Value,
    pub(crate) name: String,
    pub(crate) family: String,
    pub(crate) p: u64,
}

impl SceneRec {
    pub(crate) fn contender(&self, name: &str) -> Option<&Value> {
        self.v["contenders"]
            .as_array()?
            .iter()
            .find(|c| c["name"] == name)
    }
    pub(crate) fn names(&self) -> Vec<String> {
        self.v["contenders"]
            .as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|c| c["name"].as_str().map(String::from))
                    .collect()
            })
            .unwrap_or_default()
    }
    pub(crate) fn kind(&self, name: &str) -> &str {
        self.contender(name)
            .and_then(|c| c["kind"].as_str())
            .unwrap_or("")
    }
}

/// How a group's iteration divides into operations, and what one operation is.
pub(crate) fn per_op(group: &str, s: &SceneRec) -> (f64, &'static str) {
    let v = &s.v;
    let n = |x: &Value| x.as_f64().unwrap_or(1.0);
    match group {
        "build" => (1.0, "per build"),
        "cells" => (n(&v["cells"]), "per cell"),
        "box_small" => (n(&v["queries_per_batch"][0]), "per query"),
        "box_medium" => (n(&v["queries_per_batch"][1]), "per query"),
        "box_large" => (n(&v["queries_per_batch"][2]), "per query"),
        "q1" => (n(&v["q1_ids"]), "per object"),
        "pairs" => (1.0, "per sweep of all pairs"),
        _ => (1.0, "per step"),
    }
}

/// The records the compare bench leaves in `extra` (not older than `since`): scene
/// records sorted by family, p and name; memory sweeps; the move-only times.
pub(crate) struct Extra {
    pub(crate) scenes: Vec<SceneRec>,
    pub(crate) sweeps: Vec<Value>,
    /// `(group, contender, scene)` → median ns of the move part of one move step.
    pub(crate) move_only: BTreeMap<(String, String, String), f64>,
}

pub(crate) fn load_extra(extra: &Path, since: u64) -> Result<Extra, String> {
    let mut scenes = Vec::new();
    let mut sweeps = Vec::new();
    let mut move_only = BTreeMap::new();
    let mut files: Vec<PathBuf> = std::fs::read_dir(extra)
        .map_err(|e| format!("{}: {e}", extra.display()))?
        .flatten()
        .map(|e| e.path())
        .collect();
    files.sort();
    for f in files {
        let name = f
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("")
            .to_string();
        if mtime(&f) + 5 < since {
            continue;
        }
        if name.starts_with("scene-") {
            let v = read_json(&f)?;
            scenes.push(SceneRec {
                name: v["scene"].as_str().unwrap_or("").to_string(),
                family: v["family"].as_str().unwrap_or("").to_string(),
                p: v["p"].as_u64().unwrap_or(0),
                v,
            });
        } else if name.starts_with("sweep-") {
            sweeps.push(read_json(&f)?);
        } else if name.starts_with("moves-") {
            let v = read_json(&f)?;
            let scene = v["scene"].as_str().unwrap_or("").to_string();
            for row in v["move_only"].as_array().into_iter().flatten() {
                if let (Some(g), Some(c), Some(ns)) = (
                    row["group"].as_str(),
                    row["contender"].as_str(),
                    row["median_ns"].as_f64(),
                ) {
                    move_only.insert((g.to_string(), c.to_string(), scene.clone()), ns);
                }
            }
        }
    }
    scenes.sort_by(|a, b| {
        (family_rank(&a.family), a.p, a.name.clone()).cmp(&(
            family_rank(&b.family),
            b.p,
            b.name.clone(),
        ))
    });
    Ok(Extra {
        scenes,
        sweeps,
        move_only,
    })
}
