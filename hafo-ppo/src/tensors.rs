//! Named tensors and a hand-written reader/writer of the safetensors format:
//! `u64` little-endian header length `N`, then `N` bytes of JSON
//! `{"__metadata__": {string: string}, "<name>": {"dtype": "F32", "shape": [..],
//! "data_offsets": [begin, end]}, ...}` (padded with spaces to a multiple of 8), then the raw
//! little-endian tensor bytes; offsets are relative to the start of that byte buffer.
//! Files are written atomically (temporary file, fsync, rename, fsync of the directory).

use crate::error::PpoError;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

/// Tensor element storage.
#[derive(Clone, Debug, PartialEq)]
pub enum TensorData {
    /// 32-bit floats (safetensors dtype `F32`).
    F32(Vec<f32>),
    /// 64-bit floats (`F64`).
    F64(Vec<f64>),
    /// 64-bit signed integers (`I64`).
    I64(Vec<i64>),
    /// Bytes (`U8`).
    U8(Vec<u8>),
}

impl TensorData {
    fn dtype(&self) -> &'static str {
        match self {
            TensorData::F32(_) => "F32",
            TensorData::F64(_) => "F64",
            TensorData::I64(_) => "I64",
            TensorData::U8(_) => "U8",
        }
    }

    fn len(&self) -> usize {
        match self {
            TensorData::F32(v) => v.len(),
            TensorData::F64(v) => v.len(),
            TensorData::I64(v) => v.len(),
            TensorData::U8(v) => v.len(),
        }
    }

    fn write_bytes(&self, out: &mut Vec<u8>) {
        match self {
            TensorData::F32(v) => v
                .iter()
                .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
            TensorData::F64(v) => v
                .iter()
                .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
            TensorData::I64(v) => v
                .iter()
                .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
            TensorData::U8(v) => out.extend_from_slice(v),
        }
    }
}

/// A named, shaped tensor.
#[derive(Clone, Debug, PartialEq)]
pub struct Tensor {
    /// Name (unique in a file).
    pub name: String,
    /// Shape, row-major.
    pub shape: Vec<usize>,
    /// Elements.
    pub data: TensorData,
}

impl Tensor {
    /// An f32 tensor.
    pub fn f32(name: impl Into<String>, shape: Vec<usize>, data: Vec<f32>) -> Self {
        Self {
            name: name.into(),
            shape,
            data: TensorData::F32(data),
        }
    }

    /// An f64 tensor.
    pub fn f64(name: impl Into<String>, shape: Vec<usize>, data: Vec<f64>) -> Self {
        Self {
            name: name.into(),
            shape,
            data: TensorData::F64(data),
        }
    }
}

/// Tensors by name, as read from a file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TensorMap {
    /// The tensors.
    pub tensors: BTreeMap<String, Tensor>,
    /// The `__metadata__` string map.
    pub metadata: BTreeMap<String, String>,
}

impl TensorMap {
    fn get(&self, name: &str) -> Result<&Tensor, PpoError> {
        self.tensors
            .get(name)
            .ok_or_else(|| PpoError::MissingTensor(name.to_string()))
    }

    /// The f32 data of `name`, checked to have `len` elements.
    pub fn f32(&self, name: &str, len: usize) -> Result<&[f32], PpoError> {
        match &self.get(name)?.data {
            TensorData::F32(v) if v.len() == len => Ok(v),
            TensorData::F32(v) => Err(PpoError::shape(name, len, v.len())),
            other => Err(PpoError::Format {
                path: name.into(),
                reason: format!("dtype {} instead of F32", other.dtype()),
            }),
        }
    }

    /// The f64 data of `name`, checked to have `len` elements.
    pub fn f64(&self, name: &str, len: usize) -> Result<&[f64], PpoError> {
        match &self.get(name)?.data {
            TensorData::F64(v) if v.len() == len => Ok(v),
            TensorData::F64(v) => Err(PpoError::shape(name, len, v.len())),
            other => Err(PpoError::Format {
                path: name.into(),
                reason: format!("dtype {} instead of F64", other.dtype()),
            }),
        }
    }

    /// The i64 data of `name`.
    pub fn i64(&self, name: &str) -> Result<&[i64], PpoError> {
        match &self.get(name)?.data {
            TensorData::I64(v) => Ok(v),
            other => Err(PpoError::Format {
                path: name.into(),
                reason: format!("dtype {} instead of I64", other.dtype()),
            }),
        }
    }

    /// The u8 data of `name`.
    pub fn u8(&self, name: &str) -> Result<&[u8], PpoError> {
        match &self.get(name)?.data {
            TensorData::U8(v) => Ok(v),
            other => Err(PpoError::Format {
                path: name.into(),
                reason: format!("dtype {} instead of U8", other.dtype()),
            }),
        }
    }

    /// A metadata entry.
    pub fn meta(&self, key: &str) -> Result<&str, PpoError> {
        self.metadata
            .get(key)
            .map(String::as_str)
            .ok_or_else(|| PpoError::MissingTensor(format!("__metadata__.{key}")))
    }
}

/// Serialises tensors and metadata to safetensors bytes.
pub fn to_safetensors_bytes(
    tensors: &[Tensor],
    metadata: &BTreeMap<String, String>,
) -> Result<Vec<u8>, PpoError> {
    // Header entries with consecutive byte ranges.
    let mut header = serde_json::Map::new();
    if !metadata.is_empty() {
        header.insert(
            "__metadata__".into(),
            serde_json::to_value(metadata).map_err(fmt_err)?,
        );
    }
    let mut body = Vec::new();
    for t in tensors {
        let elems: usize = t.shape.iter().product();
        if elems != t.data.len() {
            return Err(PpoError::shape(
                format!("tensor {} shape {:?}", t.name, t.shape),
                elems,
                t.data.len(),
            ));
        }
        if header.contains_key(&t.name) {
            return Err(PpoError::Format {
                path: "<memory>".into(),
                reason: format!("duplicate tensor name {}", t.name),
            });
        }
        let begin = body.len();
        t.data.write_bytes(&mut body);
        header.insert(
            t.name.clone(),
            serde_json::json!({"dtype": t.data.dtype(), "shape": t.shape, "data_offsets": [begin, body.len()]}),
        );
    }
    let mut json = serde_json::to_vec(&serde_json::Value::Object(header)).map_err(fmt_err)?;
    // Pad the header so that the data starts 8-byte aligned.
    while (json.len() + 8) % 8 != 0 {
        json.push(b' ');
    }
    let mut out = Vec::with_capacity(8 + json.len() + body.len());
    out.extend_from_slice(&(json.len() as u64).to_le_bytes());
    out.extend_from_slice(&json);
    out.extend_from_slice(&body);
    Ok(out)
}

fn fmt_err(e: serde_json::Error) -> PpoError {
    PpoError::Format {
        path: "<memory>".into(),
        reason: e.to_string(),
    }
}

/// Parses safetensors bytes (dtypes F32, F64, I64, U8).
pub fn from_safetensors_bytes(bytes: &[u8], path: &str) -> Result<TensorMap, PpoError> {
    let bad = |reason: String| PpoError::Format {
        path: path.to_string(),
        reason,
    };
    let len_bytes: [u8; 8] = bytes
        .get(..8)
        .and_then(|b| b.try_into().ok())
        .ok_or_else(|| bad("shorter than 8 bytes".into()))?;
    let n = u64::from_le_bytes(len_bytes) as usize;
    let header = bytes
        .get(8..8usize.saturating_add(n))
        .ok_or_else(|| bad(format!("header length {n} beyond file end")))?;
    let body = &bytes[8 + n..];
    let value: serde_json::Value =
        serde_json::from_slice(header).map_err(|e| bad(e.to_string()))?;
    let obj = value
        .as_object()
        .ok_or_else(|| bad("header is not a JSON object".into()))?;
    let mut map = TensorMap::default();
    for (name, entry) in obj {
        if name == "__metadata__" {
            map.metadata = serde_json::from_value(entry.clone()).map_err(|e| bad(e.to_string()))?;
            continue;
        }
        // One tensor entry: dtype, shape, byte range.
        let dtype = entry["dtype"]
            .as_str()
            .ok_or_else(|| bad(format!("{name}: no dtype")))?;
        let shape: Vec<usize> = serde_json::from_value(entry["shape"].clone())
            .map_err(|e| bad(format!("{name}: {e}")))?;
        let offs: [usize; 2] = serde_json::from_value(entry["data_offsets"].clone())
            .map_err(|e| bad(format!("{name}: {e}")))?;
        let raw = body.get(offs[0]..offs[1]).ok_or_else(|| {
            bad(format!(
                "{name}: offsets {offs:?} beyond data ({} bytes)",
                body.len()
            ))
        })?;
        let elems = shape
            .iter()
            .try_fold(1usize, |acc, &d| acc.checked_mul(d))
            .ok_or_else(|| bad(format!("{name}: shape {shape:?} overflows")))?;
        let width = match dtype {
            "F32" => 4,
            "F64" | "I64" => 8,
            "U8" => 1,
            other => return Err(bad(format!("{name}: unsupported dtype {other}"))),
        };
        if Some(raw.len()) != elems.checked_mul(width) {
            return Err(bad(format!(
                "{name}: {} bytes for shape {shape:?} of {dtype}",
                raw.len()
            )));
        }
        let data = match dtype {
            "F32" => TensorData::F32(
                raw.chunks_exact(4)
                    .map(|c| f32::from_le_bytes(c.try_into().unwrap_or_default()))
                    .collect(),
            ),
            "F64" => TensorData::F64(
                raw.chunks_exact(8)
                    .map(|c| f64::from_le_bytes(c.try_into().unwrap_or_default()))
                    .collect(),
            ),
            "I64" => TensorData::I64(
                raw.chunks_exact(8)
                    .map(|c| i64::from_le_bytes(c.try_into().unwrap_or_default()))
                    .collect(),
            ),
            _ => TensorData::U8(raw.to_vec()),
        };
        map.tensors.insert(
            name.clone(),
            Tensor {
                name: name.clone(),
                shape,
                data,
            },
        );
    }
    Ok(map)
}

/// Writes `bytes` to `path` atomically: temporary file in the same directory, fsync, rename,
/// fsync of the directory. A reader sees either the old file or the complete new one.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), PpoError> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| PpoError::io(dir, e))?;
    let file_name = path
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{file_name}.tmp"));
    {
        let mut f = std::fs::File::create(&tmp).map_err(|e| PpoError::io(&tmp, e))?;
        f.write_all(bytes).map_err(|e| PpoError::io(&tmp, e))?;
        f.sync_all().map_err(|e| PpoError::io(&tmp, e))?;
    }
    std::fs::rename(&tmp, path).map_err(|e| PpoError::io(path, e))?;
    if let Ok(d) = std::fs::File::open(dir) {
        // Persist the rename; not all platforms allow fsync on a directory, so failure is ignored.
        let _ = d.sync_all();
    }
    Ok(())
}

/// Writes a safetensors file atomically.
pub fn write_safetensors(
    path: &Path,
    tensors: &[Tensor],
    metadata: &BTreeMap<String, String>,
) -> Result<(), PpoError> {
    write_atomic(path, &to_safetensors_bytes(tensors, metadata)?)
}

/// Reads a safetensors file.
pub fn read_safetensors(path: &Path) -> Result<TensorMap, PpoError> {
    let bytes = std::fs::read(path).map_err(|e| PpoError::io(path, e))?;
    from_safetensors_bytes(&bytes, &path.display().to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roundtrip_preserves_bits_and_layout() {
        let tensors = vec![
            Tensor::f32(
                "a.weight",
                vec![2, 3],
                vec![1.0, -2.5, 3.25, f32::MIN_POSITIVE, 0.1, -0.0],
            ),
            Tensor::f64("b", vec![1], vec![0.1]),
            Tensor {
                name: "c".into(),
                shape: vec![3],
                data: TensorData::U8(vec![1, 2, 3]),
            },
            Tensor {
                name: "d".into(),
                shape: vec![],
                data: TensorData::I64(vec![-7]),
            },
        ];
        let mut meta = BTreeMap::new();
        meta.insert("iteration".to_string(), "12".to_string());
        let bytes = to_safetensors_bytes(&tensors, &meta).unwrap();
        let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
        assert_eq!((8 + n) % 8, 0);
        let map = from_safetensors_bytes(&bytes, "mem").unwrap();
        assert_eq!(map.metadata, meta);
        for t in &tensors {
            assert_eq!(&map.tensors[&t.name], t);
        }
    }

    #[test]
    fn corrupt_input_is_an_error() {
        assert!(from_safetensors_bytes(&[1, 2, 3], "x").is_err());
        let mut bytes = to_safetensors_bytes(
            &[Tensor::f32("a", vec![2], vec![1.0, 2.0])],
            &BTreeMap::new(),
        )
        .unwrap();
        bytes.truncate(bytes.len() - 1);
        assert!(from_safetensors_bytes(&bytes, "x").is_err());
    }
}
