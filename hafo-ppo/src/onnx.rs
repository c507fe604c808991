//! ONNX export of an inference policy (the safetensors + JSON layout of [`crate::Runner::export_policy`]), for
//! onnxruntime and every other ONNX consumer.
//!
//! The model is written with a small protobuf encoder over the `onnx.proto` schema (only the messages and fields
//! a feed-forward policy needs: `ModelProto`, `GraphProto`, `NodeProto`, `AttributeProto`, `TensorProto`,
//! `ValueInfoProto`), opset 13. Per agent the graph computes, on a batch `[N, obs_dim]`:
//! optional `Clip(x, −c, c)` (the environment's observation clip), optional `Mul(Sub(x, mean), scale)` (the
//! observation normaliser), then per layer `Gemm(x, W, b, transB = 1)` with `Elu`/`Tanh`/`Relu` between layers,
//! giving the Gaussian mean. The joint model concatenates the agents' outputs along axis 1 in action order.
//! Metadata (`metadata_props`) records the input and output names, the observation feature names, the action
//! (joint) names and each agent's action slice.
//!
//! ```
//! use hafo_ppo::onnx::{encode_model, OnnxOptions};
//! # use hafo_ppo::tensors::{Tensor, TensorMap};
//! # use std::collections::BTreeMap;
//! // A one-layer "policy": 2 observations → 1 action, y = 2·x₀ − x₁ + 0.5.
//! let mut weights = TensorMap { tensors: BTreeMap::new(), metadata: BTreeMap::new() };
//! for t in [Tensor::f32("a.actor.0.weight", vec![1, 2], vec![2.0, -1.0]),
//!           Tensor::f32("a.actor.0.bias", vec![1], vec![0.5])] {
//!     weights.tensors.insert(t.name.clone(), t);
//! }
//! let layout = serde_json::json!({
//!     "num_actions": 1, "action_names": ["j"],
//!     "observation_groups": [{"name": "actor", "dim": 2, "feature_names": ["x0", "x1"], "normalizer": null}],
//!     "agents": [{"name": "a", "observation_group": "actor", "action_start": 0, "action_dim": 1,
//!                 "actor": {"activation": "elu", "layers": [{"weight": "a.actor.0.weight", "bias": "a.actor.0.bias"}]}}]
//! });
//! let bytes = encode_model(&weights, &layout, None, &OnnxOptions::default())?;
//! assert!(bytes.len() > 100);
//! # Ok::<(), hafo_ppo::PpoError>(())
//! ```

use crate::error::PpoError;
use crate::tensors::TensorMap;

/// Options of the export.
#[derive(Clone, Debug, PartialEq)]
pub struct OnnxOptions {
    /// Clip raw observations to `[−c, c]` before normalising (the environment's own clip; `None`: no clip).
    pub observation_clip: Option<f32>,
    /// Name of the graph input.
    pub input_name: String,
    /// Name of the graph output.
    pub output_name: String,
    /// Extra metadata entries (key, value), e.g. the environment configuration.
    pub metadata: Vec<(String, String)>,
    /// The names of a wider joint action the joint model writes (`None`: the export's own action): a policy
    /// trained for part of a robot's actions (HAFO's lower-body-only baselines) then outputs
    /// `[N, names.len()]`, each of its actions at the position of its name (`action_names` of the layout) and
    /// 0 elsewhere, through a constant 0/1 selection matrix (`MatMul`). Per-agent models are not widened.
    pub pad_actions: Option<Vec<String>>,
}

impl Default for OnnxOptions {
    fn default() -> Self {
        Self {
            observation_clip: None,
            input_name: "obs".into(),
            output_name: "actions".into(),
            metadata: Vec::new(),
            pad_actions: None,
        }
    }
}

/// The opset the graphs use.
pub const OPSET: i64 = 13;

// Protobuf wire encoding.

fn varint(out: &mut Vec<u8>, mut v: u64) {
    loop {
        let byte = (v & 0x7f) as u8;
        v >>= 7;
        if v == 0 {
            out.push(byte);
            return;
        }
        out.push(byte | 0x80);
    }
}

fn key(out: &mut Vec<u8>, field: u32, wire: u8) {
    varint(out, (u64::from(field) << 3) | u64::from(wire));
}

fn int_field(out: &mut Vec<u8>, field: u32, v: i64) {
    key(out, field, 0);
    varint(out, v as u64);
}

fn bytes_field(out: &mut Vec<u8>, field: u32, v: &[u8]) {
    key(out, field, 2);
    varint(out, v.len() as u64);
    out.extend_from_slice(v);
}

fn str_field(out: &mut Vec<u8>, field: u32, v: &str) {
    bytes_field(out, field, v.as_bytes());
}

fn float_field(out: &mut Vec<u8>, field: u32, v: f32) {
    key(out, field, 5);
    out.extend_from_slice(&v.to_le_bytes());
}

/// `TensorProto` of f32 data.
fn tensor(name: &str, dims: &[usize], data: &[f32]) -> Vec<u8> {
    let mut t = Vec::new();
    for &d in dims {
        int_field(&mut t, 1, d as i64);
    }
    int_field(&mut t, 2, 1); // FLOAT
    str_field(&mut t, 8, name);
    let raw: Vec<u8> = data.iter().flat_map(|x| x.to_le_bytes()).collect();
    bytes_field(&mut t, 9, &raw);
    t
}

/// `ValueInfoProto` of a float tensor `[batch, width]` with a symbolic batch dimension.
fn value_info(name: &str, width: usize) -> Vec<u8> {
    let mut shape = Vec::new();
    let mut d0 = Vec::new();
    str_field(&mut d0, 2, "batch");
    bytes_field(&mut shape, 1, &d0);
    let mut d1 = Vec::new();
    int_field(&mut d1, 1, width as i64);
    bytes_field(&mut shape, 1, &d1);
    let mut tensor_type = Vec::new();
    int_field(&mut tensor_type, 1, 1); // FLOAT
    bytes_field(&mut tensor_type, 2, &shape);
    let mut ty = Vec::new();
    bytes_field(&mut ty, 1, &tensor_type);
    let mut v = Vec::new();
    str_field(&mut v, 1, name);
    bytes_field(&mut v, 2, &ty);
    v
}

/// An attribute value.
enum Attr {
    Int(i64),
    Float(f32),
}

fn node(
    op: &str,
    name: &str,
    inputs: &[&str],
    outputs: &[&str],
    attrs: &[(&str, Attr)],
) -> Vec<u8> {
    let mut n = Vec::new();
    for i in inputs {
        str_field(&mut n, 1, i);
    }
    for o in outputs {
        str_field(&mut n, 2, o);
    }
    str_field(&mut n, 3, name);
    str_field(&mut n, 4, op);
    for (an, av) in attrs {
        let mut a = Vec::new();
        str_field(&mut a, 1, an);
        match av {
            Attr::Float(f) => {
                float_field(&mut a, 2, *f);
                int_field(&mut a, 20, 1);
            }
            Attr::Int(i) => {
                int_field(&mut a, 3, *i);
                int_field(&mut a, 20, 2);
            }
        }
        bytes_field(&mut n, 5, &a);
    }
    n
}

/// Nodes and initialisers of a graph under construction.
#[derive(Default)]
struct Graph {
    nodes: Vec<Vec<u8>>,
    inits: Vec<Vec<u8>>,
}

fn bad(reason: String) -> PpoError {
    PpoError::Format {
        path: "policy.json".into(),
        reason,
    }
}

/// Adds one agent's subgraph reading `input` and writing `output`.
fn agent_graph(
    g: &mut Graph,
    weights: &TensorMap,
    layout: &serde_json::Value,
    agent: &serde_json::Value,
    input: &str,
    output: &str,
    opts: &OnnxOptions,
) -> Result<(), PpoError> {
    let name = agent["name"]
        .as_str()
        .ok_or_else(|| bad("agent without a name".into()))?;
    let gname = agent["observation_group"]
        .as_str()
        .ok_or_else(|| bad(format!("{name}: observation_group")))?;
    let group = layout["observation_groups"]
        .as_array()
        .and_then(|gs| gs.iter().find(|x| x["name"] == gname))
        .ok_or_else(|| bad(format!("{name}: no observation group {gname}")))?;
    let dim = group["dim"]
        .as_u64()
        .ok_or_else(|| bad(format!("group {gname}: dim")))? as usize;
    let mut x = input.to_string();
    if let Some(c) = opts.observation_clip {
        let (lo, hi) = (format!("{name}.clip_min"), format!("{name}.clip_max"));
        g.inits.push(tensor(&lo, &[], &[-c]));
        g.inits.push(tensor(&hi, &[], &[c]));
        let y = format!("{name}.clipped");
        g.nodes.push(node("Clip", &y, &[&x, &lo, &hi], &[&y], &[]));
        x = y;
    }
    if let Some(norm) = group["normalizer"].as_object() {
        let key = |k: &str| norm[k].as_str().unwrap_or_default().to_string();
        let (mean_name, scale_name) = (key("mean"), key("scale"));
        let mean = weights.f32(&mean_name, dim)?;
        let scale = weights.f32(&scale_name, dim)?;
        let (m, s) = (format!("{name}.obs_mean"), format!("{name}.obs_scale"));
        g.inits.push(tensor(&m, &[1, dim], mean));
        g.inits.push(tensor(&s, &[1, dim], scale));
        let centred = format!("{name}.centred");
        let normed = format!("{name}.normalised");
        g.nodes
            .push(node("Sub", &centred, &[&x, &m], &[&centred], &[]));
        g.nodes
            .push(node("Mul", &normed, &[&centred, &s], &[&normed], &[]));
        x = normed;
    }
    let actor = &agent["actor"];
    let activation = actor["activation"].as_str().unwrap_or("elu");
    let layers = actor["layers"]
        .as_array()
        .ok_or_else(|| bad(format!("{name}: layers")))?;
    let mut width = dim;
    for (l, layer) in layers.iter().enumerate() {
        let wname = layer["weight"].as_str().unwrap_or_default();
        let bname = layer["bias"].as_str().unwrap_or_default();
        let t = weights
            .tensors
            .get(wname)
            .ok_or_else(|| PpoError::MissingTensor(wname.into()))?;
        if t.shape.len() != 2 || t.shape[1] != width {
            return Err(bad(format!(
                "{wname}: shape {:?}, expected [out, {width}]",
                t.shape
            )));
        }
        let n_out = t.shape[0];
        let w = weights.f32(wname, n_out * width)?;
        let b = weights.f32(bname, n_out)?;
        let (wi, bi) = (format!("{name}.{l}.weight"), format!("{name}.{l}.bias"));
        g.inits.push(tensor(&wi, &[n_out, width], w));
        g.inits.push(tensor(&bi, &[n_out], b));
        let last = l + 1 == layers.len();
        let lin = if last {
            output.to_string()
        } else {
            format!("{name}.{l}.linear")
        };
        g.nodes.push(node(
            "Gemm",
            &lin,
            &[&x, &wi, &bi],
            &[&lin],
            &[("transB", Attr::Int(1))],
        ));
        x = lin;
        if !last {
            let y = format!("{name}.{l}.{activation}");
            let n = match activation {
                "elu" => node("Elu", &y, &[&x], &[&y], &[("alpha", Attr::Float(1.0))]),
                "tanh" => node("Tanh", &y, &[&x], &[&y], &[]),
                "relu" => node("Relu", &y, &[&x], &[&y], &[]),
                "identity" => node("Identity", &y, &[&x], &[&y], &[]),
                other => return Err(bad(format!("{name}: activation {other}"))),
            };
            g.nodes.push(n);
            x = y;
        }
        width = n_out;
    }
    Ok(())
}

/// Encodes the ONNX model of the export (`weights` from `policy.safetensors`, `layout` from `policy.json`):
/// the joint policy of every agent (`agent = None`, output `[N, num_actions]`) or one agent's policy.
///
/// # Errors
/// A layout or tensor that does not describe a feed-forward policy, agents reading different observation
/// groups in a joint export, or agent slices that do not tile the joint action.
pub fn encode_model(
    weights: &TensorMap,
    layout: &serde_json::Value,
    agent: Option<&str>,
    opts: &OnnxOptions,
) -> Result<Vec<u8>, PpoError> {
    let agents = layout["agents"]
        .as_array()
        .ok_or_else(|| bad("agents".into()))?;
    let chosen: Vec<&serde_json::Value> = match agent {
        Some(a) => vec![agents
            .iter()
            .find(|x| x["name"] == a)
            .ok_or_else(|| bad(format!("no agent {a}")))?],
        None => {
            let mut v: Vec<&serde_json::Value> = agents.iter().collect();
            v.sort_by_key(|x| x["action_start"].as_u64().unwrap_or(0));
            v
        }
    };
    let group = chosen
        .first()
        .and_then(|a| a["observation_group"].as_str())
        .ok_or_else(|| bad("no agent to export".into()))?
        .to_string();
    if chosen
        .iter()
        .any(|a| a["observation_group"] != group.as_str())
    {
        return Err(bad(
            "a joint ONNX export needs every agent to read the same observation group".into(),
        ));
    }
    let groups = layout["observation_groups"]
        .as_array()
        .ok_or_else(|| bad("observation_groups".into()))?;
    let gdesc = groups
        .iter()
        .find(|x| x["name"] == group.as_str())
        .ok_or_else(|| bad(format!("no group {group}")))?;
    let obs_dim = gdesc["dim"].as_u64().unwrap_or(0) as usize;
    // Action slices must follow each other.
    let mut next = chosen[0]["action_start"].as_u64().unwrap_or(0);
    let mut out_dim = 0usize;
    for a in &chosen {
        if a["action_start"].as_u64() != Some(next) {
            return Err(bad("agent action slices do not tile the action".into()));
        }
        let d = a["action_dim"].as_u64().unwrap_or(0);
        next += d;
        out_dim += d as usize;
    }
    // Metadata names of the output's actions, and where a padded output puts the export's actions.
    let start = chosen[0]["action_start"].as_u64().unwrap_or(0) as usize;
    let own_names: Vec<String> = layout["action_names"]
        .as_array()
        .map(|v| {
            v.iter()
                .skip(start)
                .take(out_dim)
                .map(|s| s.as_str().unwrap_or_default().to_string())
                .collect()
        })
        .unwrap_or_default();
    // Padding to the export's own action changes nothing and is left out of the graph.
    let padding = match (&opts.pad_actions, agent) {
        (Some(full), None) => {
            let columns = padding_columns(&own_names, out_dim, full)?;
            let identity =
                full.len() == out_dim && columns.iter().enumerate().all(|(k, &c)| k == c);
            (!identity).then_some((full, columns))
        }
        _ => None,
    };
    let mut g = Graph::default();
    let mut outs = Vec::new();
    // The joint action before any padding.
    let joint = if padding.is_some() {
        "policy_actions".to_string()
    } else {
        opts.output_name.clone()
    };
    for a in &chosen {
        let name = a["name"].as_str().unwrap_or("agent").to_string();
        let out = if chosen.len() == 1 {
            joint.clone()
        } else {
            format!("{name}.mean")
        };
        agent_graph(&mut g, weights, layout, a, &opts.input_name, &out, opts)?;
        outs.push(out);
    }
    if chosen.len() > 1 {
        let refs: Vec<&str> = outs.iter().map(String::as_str).collect();
        g.nodes.push(node(
            "Concat",
            "concat_actions",
            &refs,
            &[&joint],
            &[("axis", Attr::Int(1))],
        ));
    }
    let (out_width, names) = match padding {
        Some((full, columns)) => {
            // actions = policy_actions · S with S[k, columns[k]] = 1: exact copies and exact zeros.
            let mut select = vec![0.0f32; out_dim * full.len()];
            for (k, &c) in columns.iter().enumerate() {
                select[k * full.len() + c] = 1.0;
            }
            g.inits
                .push(tensor("pad_selection", &[out_dim, full.len()], &select));
            g.nodes.push(node(
                "MatMul",
                "pad_actions",
                &[&joint, "pad_selection"],
                &[&opts.output_name],
                &[],
            ));
            (full.len(), full.clone())
        }
        None => (out_dim, own_names),
    };
    let mut graph = Vec::new();
    for n in &g.nodes {
        bytes_field(&mut graph, 1, n);
    }
    str_field(&mut graph, 2, "hafo_policy");
    for t in &g.inits {
        bytes_field(&mut graph, 5, t);
    }
    bytes_field(&mut graph, 11, &value_info(&opts.input_name, obs_dim));
    bytes_field(&mut graph, 12, &value_info(&opts.output_name, out_width));
    // Metadata.
    let slices: Vec<serde_json::Value> = chosen
        .iter()
        .map(|a| {
            serde_json::json!({"name": a["name"], "action_start": a["action_start"], "action_dim": a["action_dim"]})
        })
        .collect();
    let mut meta: Vec<(String, String)> = vec![
        ("input".into(), opts.input_name.clone()),
        ("output".into(), opts.output_name.clone()),
        ("observation_group".into(), group.clone()),
        ("observation_dim".into(), obs_dim.to_string()),
        (
            "observation_names".into(),
            gdesc["feature_names"].to_string(),
        ),
        ("action_names".into(), serde_json::json!(names).to_string()),
        ("agents".into(), serde_json::json!(slices).to_string()),
        (
            "observation_clip".into(),
            opts.observation_clip
                .map_or("none".into(), |c| c.to_string()),
        ),
        (
            "action".into(),
            "actions = Gaussian mean of each agent's actor, concatenated in joint order".into(),
        ),
    ];
    meta.extend(opts.metadata.iter().cloned());
    let mut model = Vec::new();
    int_field(&mut model, 1, 8); // IR version 8 (ONNX 1.13+)
    str_field(&mut model, 2, "hafo-ppo");
    str_field(&mut model, 3, env!("CARGO_PKG_VERSION"));
    bytes_field(&mut model, 7, &graph);
    let mut opset = Vec::new();
    str_field(&mut opset, 1, "");
    int_field(&mut opset, 2, OPSET);
    bytes_field(&mut model, 8, &opset);
    for (k, v) in &meta {
        let mut e = Vec::new();
        str_field(&mut e, 1, k);
        str_field(&mut e, 2, v);
        bytes_field(&mut model, 14, &e);
    }
    Ok(model)
}

/// Column of each of the export's `out_dim` actions (named `own`) in the wider action `full`.
fn padding_columns(
    own: &[String],
    out_dim: usize,
    full: &[String],
) -> Result<Vec<usize>, PpoError> {
    if own.len() != out_dim {
        return Err(bad(format!(
            "padding the actions needs a name for each of the {out_dim} actions, the layout has {}",
            own.len()
        )));
    }
    let mut columns = Vec::with_capacity(out_dim);
    for name in own {
        let c = full.iter().position(|f| f == name).ok_or_else(|| {
            bad(format!(
                "action {name:?} is not among the {} padded action names",
                full.len()
            ))
        })?;
        if columns.contains(&c) {
            return Err(bad(format!("action {name:?} appears twice")));
        }
        columns.push(c);
    }
    Ok(columns)
}

/// Reads an export (`policy.safetensors` + `policy.json`) and writes its ONNX model(s): `out` holds the joint
/// policy; with `per_agent`, `<out stem>_<agent>.onnx` beside it holds each agent's. Files are written
/// atomically. Returns the paths written.
///
/// # Errors
/// Unreadable files, or what [`encode_model`] rejects.
pub fn export_files(
    weights: &std::path::Path,
    layout: &std::path::Path,
    out: &std::path::Path,
    per_agent: bool,
    opts: &OnnxOptions,
) -> Result<Vec<std::path::PathBuf>, PpoError> {
    let map = crate::tensors::read_safetensors(weights)?;
    let text = std::fs::read_to_string(layout).map_err(|e| PpoError::io(layout, e))?;
    let json: serde_json::Value = serde_json::from_str(&text).map_err(|e| PpoError::Format {
        path: layout.display().to_string(),
        reason: e.to_string(),
    })?;
    let mut written = vec![out.to_path_buf()];
    crate::tensors::write_atomic(out, &encode_model(&map, &json, None, opts)?)?;
    if per_agent {
        let stem = out
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "policy".into());
        for a in json["agents"].as_array().into_iter().flatten() {
            let name = a["name"].as_str().unwrap_or("agent");
            let path = out.with_file_name(format!("{stem}_{name}.onnx"));
            let agent_opts = OnnxOptions {
                output_name: format!("{name}_actions"),
                ..opts.clone()
            };
            crate::tensors::write_atomic(
                &path,
                &encode_model(&map, &json, Some(name), &agent_opts)?,
            )?;
            written.push(path);
        }
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn varints_match_the_protobuf_spec() {
        let mut v = Vec::new();
        varint(&mut v, 1);
        varint(&mut v, 300);
        varint(&mut v, 0);
        assert_eq!(v, [0x01, 0xac, 0x02, 0x00]);
        let mut k = Vec::new();
        int_field(&mut k, 1, 150);
        assert_eq!(k, [0x08, 0x96, 0x01]);
        let mut s = Vec::new();
        str_field(&mut s, 2, "testing");
        assert_eq!(s, [0x12, 0x07, b't', b'e', b's', b't', b'i', b'n', b'g']);
    }

    #[test]
    fn missing_tensors_and_bad_layouts_are_errors() {
        let weights = TensorMap {
            tensors: Default::default(),
            metadata: Default::default(),
        };
        let layout = serde_json::json!({
            "num_actions": 1, "action_names": ["j"],
            "observation_groups": [{"name": "actor", "dim": 2, "normalizer": null}],
            "agents": [{"name": "a", "observation_group": "actor", "action_start": 0, "action_dim": 1,
                        "actor": {"layers": [{"weight": "w", "bias": "b"}]}}]
        });
        assert!(matches!(
            encode_model(&weights, &layout, None, &OnnxOptions::default()),
            Err(PpoError::MissingTensor(_))
        ));
        assert!(encode_model(&weights, &layout, Some("nobody"), &OnnxOptions::default()).is_err());
        assert!(encode_model(
            &weights,
            &serde_json::json!({}),
            None,
            &OnnxOptions::default()
        )
        .is_err());
    }
}
