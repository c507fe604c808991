//! A small reader of NumPy's `.npy` format (versions 1 to 3) and of `.npz` archives (zip files of `.npy`
//! entries, stored or deflated: `np.savez` and `np.savez_compressed`), for the arrays a motion file holds:
//! numbers (floats, signed and unsigned integers, booleans, read as f64) and fixed-width strings (`U`, UTF-32;
//! `S`, bytes). Object arrays (pickled Python objects) are refused: they would need a pickle interpreter.
//!
//! The format (numpy's `lib.format` documentation): the magic `\x93NUMPY`, a major and a minor version byte, the
//! header length (u16 little-endian in version 1, u32 in versions 2 and 3), the header — a Python dict literal
//! `{'descr': '<f8', 'fortran_order': False, 'shape': (100, 29), }` padded with spaces and a newline — then the
//! raw data in C (row-major) or Fortran (column-major) order.

use std::io::Read;
use std::path::Path;

use super::MotionError;

/// The values of an array, flattened in C (row-major) order.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum NpyData {
    /// Any numeric dtype, converted to f64.
    Numbers(Vec<f64>),
    /// Fixed-width strings, trailing NULs removed.
    Strings(Vec<String>),
}

/// One array: its shape (empty for a scalar) and its values in C order.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct NpyArray {
    /// Dimensions; `[]` for a 0-d array (one value).
    pub shape: Vec<usize>,
    /// The values.
    pub data: NpyData,
}

/// A value of the header's dict literal.
#[derive(Debug, PartialEq)]
enum Literal {
    Str(String),
    Bool(bool),
    Int(usize),
    Tuple(Vec<Literal>),
    List,
}

/// A cursor over the header text.
struct Lexer<'a> {
    s: &'a [u8],
    at: usize,
}

impl Lexer<'_> {
    fn skip_space(&mut self) {
        while self.at < self.s.len() && (self.s[self.at] as char).is_ascii_whitespace() {
            self.at += 1;
        }
    }

    fn peek(&mut self) -> Option<u8> {
        self.skip_space();
        self.s.get(self.at).copied()
    }

    fn expect(&mut self, c: u8) -> Result<(), String> {
        if self.peek() == Some(c) {
            self.at += 1;
            Ok(())
        } else {
            Err(format!(
                "header: expected {:?} at byte {}",
                c as char, self.at
            ))
        }
    }

    fn value(&mut self) -> Result<Literal, String> {
        match self.peek() {
            Some(q @ (b'\'' | b'"')) => {
                self.at += 1;
                let start = self.at;
                while self.at < self.s.len() && self.s[self.at] != q {
                    self.at += 1;
                }
                let text = std::str::from_utf8(&self.s[start..self.at])
                    .map_err(|_| "header: a string is not UTF-8".to_string())?
                    .to_string();
                self.expect(q)?;
                Ok(Literal::Str(text))
            }
            Some(b'(') => {
                self.at += 1;
                let mut items = Vec::new();
                while self.peek() != Some(b')') {
                    items.push(self.value()?);
                    if self.peek() == Some(b',') {
                        self.at += 1;
                    } else if self.peek() != Some(b')') {
                        return Err("header: bad tuple".into());
                    }
                }
                self.at += 1;
                Ok(Literal::Tuple(items))
            }
            Some(b'[') => Ok(Literal::List),
            Some(c) if c.is_ascii_digit() => {
                let start = self.at;
                while self.at < self.s.len() && self.s[self.at].is_ascii_digit() {
                    self.at += 1;
                }
                // Old numpy wrote Python 2 longs as `3L`.
                if self.s.get(self.at) == Some(&b'L') {
                    self.at += 1;
                }
                let digits = std::str::from_utf8(&self.s[start..self.at])
                    .unwrap_or("")
                    .trim_end_matches('L');
                digits
                    .parse()
                    .map(Literal::Int)
                    .map_err(|_| "header: bad integer".to_string())
            }
            _ => {
                let rest = &self.s[self.at..];
                for (word, value) in [(&b"True"[..], true), (&b"False"[..], false)] {
                    if rest.starts_with(word) {
                        self.at += word.len();
                        return Ok(Literal::Bool(value));
                    }
                }
                Err(format!("header: unexpected text at byte {}", self.at))
            }
        }
    }
}

/// The three header fields.
fn parse_header(text: &[u8]) -> Result<(String, bool, Vec<usize>), String> {
    let mut lx = Lexer { s: text, at: 0 };
    lx.expect(b'{')?;
    let (mut descr, mut fortran, mut shape) = (None, None, None);
    while lx.peek() != Some(b'}') {
        let Literal::Str(key) = lx.value()? else {
            return Err("header: a key is not a string".into());
        };
        lx.expect(b':')?;
        let value = lx.value()?;
        match (key.as_str(), value) {
            ("descr", Literal::Str(d)) => descr = Some(d),
            ("descr", Literal::List) => {
                return Err("structured dtypes (record arrays) are not supported".into())
            }
            ("fortran_order", Literal::Bool(b)) => fortran = Some(b),
            ("shape", Literal::Tuple(items)) => {
                let dims = items
                    .into_iter()
                    .map(|d| match d {
                        Literal::Int(n) => Ok(n),
                        _ => Err("header: a shape entry is not an integer".to_string()),
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                shape = Some(dims);
            }
            (k, _) => return Err(format!("header: unexpected value for {k:?}")),
        }
        if lx.peek() == Some(b',') {
            lx.at += 1;
        }
    }
    match (descr, fortran, shape) {
        (Some(d), Some(f), Some(s)) => Ok((d, f, s)),
        _ => Err("header: needs descr, fortran_order and shape".into()),
    }
}

/// Reads `n`-byte unsigned words in the given byte order.
fn word(b: &[u8], little: bool) -> u64 {
    let mut x = 0u64;
    if little {
        for &byte in b.iter().rev() {
            x = (x << 8) | u64::from(byte);
        }
    } else {
        for &byte in b {
            x = (x << 8) | u64::from(byte);
        }
    }
    x
}

/// Parses one `.npy` file.
pub(crate) fn parse_npy(bytes: &[u8]) -> Result<NpyArray, String> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err("not a .npy array (no \\x93NUMPY magic)".into());
    }
    let (len, start) = match bytes[6] {
        1 => (word(&bytes[8..10], true) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (word(&bytes[8..12], true) as usize, 12),
        v => return Err(format!("unsupported .npy version {v}")),
    };
    let header = bytes
        .get(start..start + len)
        .ok_or("truncated .npy header")?;
    let (descr, fortran, shape) = parse_header(header)?;
    let body = &bytes[start + len..];
    // dtype: byte order, kind, item size.
    let mut chars = descr.chars();
    let (order, kind) = match chars.next() {
        Some(c @ ('<' | '>' | '|' | '=')) => (c, chars.next()),
        c => ('|', c),
    };
    let little = match order {
        '>' => false,
        '<' => true,
        _ => cfg!(target_endian = "little"),
    };
    let kind = kind.ok_or_else(|| format!("bad dtype {descr:?}"))?;
    if kind == 'O' {
        return Err(
            "object array (pickled Python objects) is not supported: save it with a fixed-width \
                    dtype, e.g. np.array(names, dtype=str)"
                .into(),
        );
    }
    let size: usize = chars
        .as_str()
        .parse()
        .map_err(|_| format!("bad dtype {descr:?}"))?;
    let count: usize = shape.iter().product();
    let item = match kind {
        'U' => 4 * size,
        _ => size,
    };
    let need = count
        .checked_mul(item)
        .ok_or("array too large for this machine")?;
    if body.len() < need {
        return Err(format!(
            "truncated data: {} bytes for shape {shape:?} of {descr:?}, {need} needed",
            body.len()
        ));
    }
    let items = (0..count).map(|k| &body[k * item..(k + 1) * item]);
    let data = match (kind, size) {
        ('f', 4) => NpyData::Numbers(
            items
                .map(|b| f64::from(f32::from_bits(word(b, little) as u32)))
                .collect(),
        ),
        ('f', 8) => NpyData::Numbers(items.map(|b| f64::from_bits(word(b, little))).collect()),
        ('i', 1 | 2 | 4 | 8) => NpyData::Numbers(
            items
                .map(|b| {
                    // Sign-extend the n-byte word.
                    let shift = 64 - 8 * size as u32;
                    (((word(b, little) << shift) as i64) >> shift) as f64
                })
                .collect(),
        ),
        ('u' | 'b', 1 | 2 | 4 | 8) => {
            NpyData::Numbers(items.map(|b| word(b, little) as f64).collect())
        }
        ('U', _) => NpyData::Strings(
            items
                .map(|b| {
                    b.chunks_exact(4)
                        .map(|c| word(c, little) as u32)
                        .take_while(|&c| c != 0)
                        .map(|c| char::from_u32(c).ok_or("bad UTF-32 character in a string"))
                        .collect::<Result<String, _>>()
                })
                .collect::<Result<Vec<_>, _>>()?,
        ),
        ('S' | 'a', _) => NpyData::Strings(
            items
                .map(|b| {
                    let end = b.iter().position(|&c| c == 0).unwrap_or(b.len());
                    String::from_utf8(b[..end].to_vec())
                        .map_err(|_| "a byte string is not UTF-8".to_string())
                })
                .collect::<Result<Vec<_>, _>>()?,
        ),
        _ => return Err(format!("unsupported dtype {descr:?}")),
    };
    let data = if fortran && shape.len() > 1 {
        if shape.len() != 2 {
            return Err("Fortran-order arrays of more than 2 dimensions are not supported".into());
        }
        let (rows, cols) = (shape[0], shape[1]);
        let transpose = |k: usize| (k % cols) * rows + k / cols;
        match data {
            NpyData::Numbers(v) => NpyData::Numbers((0..count).map(|k| v[transpose(k)]).collect()),
            NpyData::Strings(v) => {
                NpyData::Strings((0..count).map(|k| v[transpose(k)].clone()).collect())
            }
        }
    } else {
        data
    };
    Ok(NpyArray { shape, data })
}

/// Every array of a `.npz` archive, by name (the entry name without `.npy`), in archive order.
pub(crate) fn read_npz(path: &Path) -> Result<Vec<(String, NpyArray)>, MotionError> {
    let file = std::fs::File::open(path).map_err(|source| MotionError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let bad_zip = |e: zip::result::ZipError| {
        MotionError::format(path, format!("not a readable .npz (zip) archive: {e}"))
    };
    let mut zip = zip::ZipArchive::new(std::io::BufReader::new(file)).map_err(bad_zip)?;
    let mut out = Vec::new();
    for k in 0..zip.len() {
        let mut entry = zip.by_index(k).map_err(bad_zip)?;
        let name = entry.name().map_err(bad_zip)?.to_string();
        if entry.is_dir() {
            continue;
        }
        let mut bytes = Vec::new();
        entry.read_to_end(&mut bytes).map_err(|e| {
            MotionError::format(path, format!("array {name}: cannot be unpacked: {e}"))
        })?;
        let key = name.strip_suffix(".npy").unwrap_or(&name).to_string();
        let array = parse_npy(&bytes)
            .map_err(|e| MotionError::format(path, format!("array {key}: {e}")))?;
        out.push((key, array));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A version-1 `.npy` file with the given dtype, shape and raw data.
    fn npy(descr: &str, fortran: bool, shape: &str, data: &[u8]) -> Vec<u8> {
        let f = if fortran { "True" } else { "False" };
        let mut h = format!("{{'descr': '{descr}', 'fortran_order': {f}, 'shape': {shape}, }}");
        while (10 + h.len() + 1) % 64 != 0 {
            h.push(' ');
        }
        h.push('\n');
        let mut out = b"\x93NUMPY\x01\x00".to_vec();
        out.extend_from_slice(&(h.len() as u16).to_le_bytes());
        out.extend_from_slice(h.as_bytes());
        out.extend_from_slice(data);
        out
    }

    #[test]
    fn reads_floats_ints_and_strings_in_both_orders() {
        let data: Vec<u8> = [1.0f64, 2.0, 3.0, 4.0, 5.0, 6.0]
            .iter()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        let c = parse_npy(&npy("<f8", false, "(2, 3)", &data)).unwrap();
        assert_eq!(c.shape, vec![2, 3]);
        assert_eq!(c.data, NpyData::Numbers(vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]));
        // The same bytes in Fortran order are the transpose.
        let f = parse_npy(&npy("<f8", true, "(2, 3)", &data)).unwrap();
        assert_eq!(f.data, NpyData::Numbers(vec![1.0, 3.0, 5.0, 2.0, 4.0, 6.0]));
        let be: Vec<u8> = [0.5f32, -2.0]
            .iter()
            .flat_map(|x| x.to_be_bytes())
            .collect();
        let b = parse_npy(&npy(">f4", false, "(2,)", &be)).unwrap();
        assert_eq!(b.data, NpyData::Numbers(vec![0.5, -2.0]));
        let i = parse_npy(&npy("<i8", false, "()", &(-30i64).to_le_bytes())).unwrap();
        assert_eq!((i.shape.len(), i.data), (0, NpyData::Numbers(vec![-30.0])));
        let mut u = Vec::new();
        for s in ["ab", "c"] {
            let mut chars: Vec<u32> = s.chars().map(|c| c as u32).collect();
            chars.resize(3, 0);
            u.extend(chars.iter().flat_map(|c| c.to_le_bytes()));
        }
        let s = parse_npy(&npy("<U3", false, "(2,)", &u)).unwrap();
        assert_eq!(s.data, NpyData::Strings(vec!["ab".into(), "c".into()]));
        let s = parse_npy(&npy("|S2", false, "(2,)", b"xyz\0")).unwrap();
        assert_eq!(s.data, NpyData::Strings(vec!["xy".into(), "z".into()]));
    }

    #[test]
    fn refuses_objects_truncation_and_garbage() {
        assert!(parse_npy(&npy("|O", false, "(2,)", &[0; 16]))
            .unwrap_err()
            .contains("object array"));
        assert!(parse_npy(&npy("<f8", false, "(3,)", &[0; 16]))
            .unwrap_err()
            .contains("truncated"));
        assert!(parse_npy(b"PK\x03\x04 not numpy").is_err());
    }
}
