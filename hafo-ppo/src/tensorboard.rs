//! TensorBoard event files: a small writer (and reader) of the `tfevents` format, so a run can be watched with
//! `tensorboard --logdir runs/` as rsl_rl users do.
//!
//! A file `events.out.tfevents.<seconds>.<host>` is a sequence of records
//! `[u64 length LE][u32 masked crc32c of the length][data][u32 masked crc32c of the data]`, where the masked
//! CRC is `((crc >> 15) | (crc << 17)) + 0xa282ead8` of the CRC-32C (Castagnoli) and every data block is a
//! protobuf `Event`. The first event carries `file_version = "brain.Event:2"`; each further one a wall time,
//! a step and a `Summary` of scalar values:
//!
//! ```text
//! Event   { double wall_time = 1; int64 step = 2; string file_version = 3; Summary summary = 5; }
//! Summary { repeated Value value = 1; }
//! Value   { string tag = 1; float simple_value = 2; }
//! ```
//!
//! Only these fields are written; the reader ([`read_events`]) checks both CRCs of every record and skips
//! fields it does not know.
//!
//! ```
//! use hafo_ppo::tensorboard::{read_events, EventWriter};
//!
//! let dir = std::env::temp_dir().join(format!("hafo_tb_doc_{}", std::process::id()));
//! let mut w = EventWriter::create(&dir)?;
//! w.add_scalars(0, 1.0e9, &[("loss", 0.5)])?;
//! let events = read_events(w.path())?;
//! assert_eq!(events[0].file_version.as_deref(), Some("brain.Event:2"));
//! assert_eq!(events[1].scalars, vec![("loss".to_string(), 0.5)]);
//! # std::fs::remove_dir_all(&dir).ok();
//! # Ok::<(), hafo_ppo::PpoError>(())
//! ```

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::error::PpoError;

/// The `file_version` of the first event.
pub const FILE_VERSION: &str = "brain.Event:2";

/// CRC-32C (Castagnoli, reflected polynomial 0x82F63B78) lookup table.
const CRC_TABLE: [u32; 256] = {
    let mut table = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 {
                (c >> 1) ^ 0x82F6_3B78
            } else {
                c >> 1
            };
            k += 1;
        }
        table[i] = c;
        i += 1;
    }
    table
};

/// CRC-32C of `data`.
#[must_use]
pub fn crc32c(data: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in data {
        crc = CRC_TABLE[((crc ^ u32::from(b)) & 0xFF) as usize] ^ (crc >> 8);
    }
    !crc
}

/// The masked CRC-32C TensorFlow's record format stores.
#[must_use]
pub fn masked_crc32c(data: &[u8]) -> u32 {
    let crc = crc32c(data);
    crc.rotate_right(15).wrapping_add(0xa282_ead8)
}

/// One decoded event.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Event {
    /// Seconds since the Unix epoch.
    pub wall_time: f64,
    /// Global step (the runner logs the iteration).
    pub step: i64,
    /// Set on the first event of a file.
    pub file_version: Option<String>,
    /// The summary's scalar values, in file order.
    pub scalars: Vec<(String, f32)>,
}

fn put_varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

/// Field key: number and wire type (0 varint, 1 fixed64, 2 length-delimited, 5 fixed32).
fn put_key(out: &mut Vec<u8>, field: u64, wire: u64) {
    put_varint(out, (field << 3) | wire);
}

fn put_bytes(out: &mut Vec<u8>, field: u64, bytes: &[u8]) {
    put_key(out, field, 2);
    put_varint(out, bytes.len() as u64);
    out.extend_from_slice(bytes);
}

/// The protobuf encoding of an event.
#[must_use]
pub fn encode_event(event: &Event) -> Vec<u8> {
    let mut out = Vec::new();
    put_key(&mut out, 1, 1);
    out.extend_from_slice(&event.wall_time.to_le_bytes());
    if event.step != 0 {
        put_key(&mut out, 2, 0);
        put_varint(&mut out, event.step as u64);
    }
    if let Some(v) = &event.file_version {
        put_bytes(&mut out, 3, v.as_bytes());
    }
    if !event.scalars.is_empty() {
        let mut summary = Vec::new();
        for (tag, value) in &event.scalars {
            let mut v = Vec::new();
            put_bytes(&mut v, 1, tag.as_bytes());
            put_key(&mut v, 2, 5);
            v.extend_from_slice(&value.to_le_bytes());
            put_bytes(&mut summary, 1, &v);
        }
        put_bytes(&mut out, 5, &summary);
    }
    out
}

/// One record of the file format around `data`.
#[must_use]
pub fn encode_record(data: &[u8]) -> Vec<u8> {
    let len = (data.len() as u64).to_le_bytes();
    let mut out = Vec::with_capacity(data.len() + 16);
    out.extend_from_slice(&len);
    out.extend_from_slice(&masked_crc32c(&len).to_le_bytes());
    out.extend_from_slice(data);
    out.extend_from_slice(&masked_crc32c(data).to_le_bytes());
    out
}

fn malformed(path: &str, reason: String) -> PpoError {
    PpoError::Format {
        path: path.into(),
        reason,
    }
}

/// The data blocks of a record file, with both CRCs of every record checked.
///
/// # Errors
/// [`PpoError::Format`] for a truncated record or a CRC mismatch (naming the record's offset).
pub fn read_records(bytes: &[u8], path: &str) -> Result<Vec<Vec<u8>>, PpoError> {
    let mut records = Vec::new();
    let mut at = 0usize;
    let u32_at = |b: &[u8], i: usize| u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    while at < bytes.len() {
        if bytes.len() - at < 12 {
            return Err(malformed(
                path,
                format!("truncated record header at byte {at}"),
            ));
        }
        let len_bytes = &bytes[at..at + 8];
        if u32_at(bytes, at + 8) != masked_crc32c(len_bytes) {
            return Err(malformed(path, format!("length CRC mismatch at byte {at}")));
        }
        let len = u64::from_le_bytes(len_bytes.try_into().expect("8 bytes"));
        let start = at + 12;
        let end = usize::try_from(len)
            .ok()
            .and_then(|l| start.checked_add(l))
            .filter(|&e| e.checked_add(4).is_some_and(|x| x <= bytes.len()))
            .ok_or_else(|| malformed(path, format!("truncated record data at byte {at}")))?;
        let data = &bytes[start..end];
        if u32_at(bytes, end) != masked_crc32c(data) {
            return Err(malformed(path, format!("data CRC mismatch at byte {at}")));
        }
        records.push(data.to_vec());
        at = end + 4;
    }
    Ok(records)
}

/// A protobuf field: number and value.
enum Field<'a> {
    Varint(u64),
    Fixed64([u8; 8]),
    Bytes(&'a [u8]),
    Fixed32([u8; 4]),
}

/// Splits a protobuf message into its fields.
fn fields<'a>(mut b: &'a [u8], path: &str) -> Result<Vec<(u64, Field<'a>)>, PpoError> {
    fn varint(b: &mut &[u8], path: &str) -> Result<u64, PpoError> {
        let mut v = 0u64;
        for shift in (0..64).step_by(7) {
            let (&byte, rest) = b
                .split_first()
                .ok_or_else(|| malformed(path, "truncated varint".into()))?;
            *b = rest;
            v |= u64::from(byte & 0x7F) << shift;
            if byte & 0x80 == 0 {
                return Ok(v);
            }
        }
        Err(malformed(path, "varint longer than 10 bytes".into()))
    }
    fn take<'a>(b: &mut &'a [u8], n: usize, path: &str) -> Result<&'a [u8], PpoError> {
        if b.len() < n {
            return Err(malformed(path, "truncated protobuf field".into()));
        }
        let (head, rest) = b.split_at(n);
        *b = rest;
        Ok(head)
    }
    let mut out = Vec::new();
    while !b.is_empty() {
        let key = varint(&mut b, path)?;
        let value = match key & 7 {
            0 => Field::Varint(varint(&mut b, path)?),
            1 => Field::Fixed64(take(&mut b, 8, path)?.try_into().expect("8 bytes")),
            2 => {
                let n = usize::try_from(varint(&mut b, path)?)
                    .map_err(|_| malformed(path, "field length overflows".into()))?;
                Field::Bytes(take(&mut b, n, path)?)
            }
            5 => Field::Fixed32(take(&mut b, 4, path)?.try_into().expect("4 bytes")),
            w => return Err(malformed(path, format!("unsupported wire type {w}"))),
        };
        out.push((key >> 3, value));
    }
    Ok(out)
}

fn utf8(b: &[u8], path: &str) -> Result<String, PpoError> {
    String::from_utf8(b.to_vec()).map_err(|e| malformed(path, format!("string field: {e}")))
}

/// Decodes one event (unknown fields and non-scalar summary values are skipped).
///
/// # Errors
/// [`PpoError::Format`] for malformed protobuf.
pub fn decode_event(data: &[u8], path: &str) -> Result<Event, PpoError> {
    let mut event = Event::default();
    for (number, field) in fields(data, path)? {
        match (number, field) {
            (1, Field::Fixed64(b)) => event.wall_time = f64::from_le_bytes(b),
            (2, Field::Varint(v)) => event.step = v as i64,
            (3, Field::Bytes(b)) => event.file_version = Some(utf8(b, path)?),
            (5, Field::Bytes(summary)) => {
                for (n, value) in fields(summary, path)? {
                    let (1, Field::Bytes(value)) = (n, value) else {
                        continue;
                    };
                    let (mut tag, mut simple) = (None, None);
                    for (k, f) in fields(value, path)? {
                        match (k, f) {
                            (1, Field::Bytes(t)) => tag = Some(utf8(t, path)?),
                            (2, Field::Fixed32(v)) => simple = Some(f32::from_le_bytes(v)),
                            _ => {}
                        }
                    }
                    if let (Some(t), Some(v)) = (tag, simple) {
                        event.scalars.push((t, v));
                    }
                }
            }
            _ => {}
        }
    }
    Ok(event)
}

/// Reads an event file: every record checked ([`read_records`]) and decoded ([`decode_event`]).
///
/// # Errors
/// [`PpoError::Io`] if the file cannot be read, [`PpoError::Format`] if it is malformed.
pub fn read_events(path: &Path) -> Result<Vec<Event>, PpoError> {
    let bytes = std::fs::read(path).map_err(|e| PpoError::io(path, e))?;
    let name = path.display().to_string();
    read_records(&bytes, &name)?
        .iter()
        .map(|r| decode_event(r, &name))
        .collect()
}

/// The host name for the file name (`localhost` if unknown), reduced to characters safe in a file name.
fn host_name() -> String {
    let raw = std::env::var("HOSTNAME")
        .ok()
        .or_else(|| std::fs::read_to_string("/proc/sys/kernel/hostname").ok())
        .or_else(|| std::fs::read_to_string("/etc/hostname").ok())
        .unwrap_or_default();
    let clean: String = raw
        .trim()
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '.' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if clean.is_empty() {
        "localhost".into()
    } else {
        clean
    }
}

/// Seconds since the Unix epoch.
#[must_use]
pub fn now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// Appends scalar events to a new `events.out.tfevents.<seconds>.<host>` file (flushed after every event, so
/// TensorBoard sees a live run).
#[derive(Debug)]
pub struct EventWriter {
    file: BufWriter<File>,
    path: PathBuf,
}

impl EventWriter {
    /// Creates `dir` if needed and a new event file in it, starting with the `file_version` event. If a file
    /// of that name exists (two writers in the same second), `.1`, `.2`... is appended.
    ///
    /// # Errors
    /// [`PpoError::Io`] naming the folder or file.
    pub fn create(dir: &Path) -> Result<Self, PpoError> {
        std::fs::create_dir_all(dir).map_err(|e| PpoError::io(dir, e))?;
        let wall = now();
        let base = format!("events.out.tfevents.{}.{}", wall as u64, host_name());
        let mut suffix = 0usize;
        let (file, path) = loop {
            let name = if suffix == 0 {
                base.clone()
            } else {
                format!("{base}.{suffix}")
            };
            let path = dir.join(name);
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(f) => break (f, path),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && suffix < 1000 => {
                    suffix += 1;
                }
                Err(e) => return Err(PpoError::io(&path, e)),
            }
        };
        let mut writer = Self {
            file: BufWriter::new(file),
            path,
        };
        writer.write_event(&Event {
            wall_time: wall,
            step: 0,
            file_version: Some(FILE_VERSION.into()),
            scalars: Vec::new(),
        })?;
        Ok(writer)
    }

    /// The file written.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes one event and flushes it.
    ///
    /// # Errors
    /// [`PpoError::Io`] naming the file.
    pub fn write_event(&mut self, event: &Event) -> Result<(), PpoError> {
        let record = encode_record(&encode_event(event));
        self.file
            .write_all(&record)
            .and_then(|()| self.file.flush())
            .map_err(|e| PpoError::io(&self.path, e))
    }

    /// Writes one event of scalar values at `step` and `wall_time` (seconds since the Unix epoch).
    ///
    /// # Errors
    /// [`PpoError::Io`] naming the file.
    pub fn add_scalars<S: AsRef<str>>(
        &mut self,
        step: i64,
        wall_time: f64,
        scalars: &[(S, f32)],
    ) -> Result<(), PpoError> {
        self.write_event(&Event {
            wall_time,
            step,
            file_version: None,
            scalars: scalars
                .iter()
                .map(|(t, v)| (t.as_ref().to_string(), *v))
                .collect(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[allow(clippy::manual_rotate)] // the mask spelled as TensorFlow's crc32c.h spells it
    fn crc32c_known_answers() {
        // The standard check value of CRC-32C, and RFC 3720's 32 zero bytes.
        assert_eq!(crc32c(b"123456789"), 0xE306_9283);
        assert_eq!(crc32c(&[0u8; 32]), 0x8A91_36AA);
        assert_eq!(crc32c(&[0xFFu8; 32]), 0x62A8_AB43);
        // Masking: rotate right by 15 bits, add the constant (the empty input's CRC is 0).
        assert_eq!(masked_crc32c(b""), 0xa282_ead8);
        let c = crc32c(b"abc");
        assert_eq!(
            masked_crc32c(b"abc"),
            ((c >> 15) | (c << 17)).wrapping_add(0xa282_ead8)
        );
    }

    #[test]
    fn varints_and_events_round_trip() {
        let mut v = Vec::new();
        put_varint(&mut v, 300);
        assert_eq!(v, [0xAC, 0x02]);
        let event = Event {
            wall_time: 1.7e9 + 0.25,
            step: 123_456_789_012,
            file_version: None,
            scalars: vec![
                ("lower_body/mean_episode_return".into(), -3.5),
                ("env/force_level".into(), f32::NAN),
                ("x".into(), 0.0),
            ],
        };
        let back = decode_event(&encode_event(&event), "mem").unwrap();
        assert_eq!(back.wall_time, event.wall_time);
        assert_eq!(back.step, event.step);
        assert_eq!(back.scalars.len(), 3);
        assert_eq!(back.scalars[0], event.scalars[0]);
        assert!(back.scalars[1].1.is_nan());
        assert_eq!(back.scalars[2], event.scalars[2]);
    }

    #[test]
    fn the_file_version_event_is_byte_exact() {
        // What TensorFlow writes for Event{wall_time: 1.0, file_version: "brain.Event:2"}.
        let e = Event {
            wall_time: 1.0,
            file_version: Some(FILE_VERSION.into()),
            ..Event::default()
        };
        let mut expected = vec![0x09];
        expected.extend_from_slice(&1.0f64.to_le_bytes());
        expected.push(0x1A);
        expected.push(13);
        expected.extend_from_slice(b"brain.Event:2");
        assert_eq!(encode_event(&e), expected);
    }

    #[test]
    fn corrupted_records_are_errors() {
        let mut rec = encode_record(&encode_event(&Event {
            wall_time: 2.0,
            step: 3,
            ..Event::default()
        }));
        assert_eq!(read_records(&rec, "mem").unwrap().len(), 1);
        let last = rec.len() - 5;
        rec[last] ^= 1;
        let err = read_records(&rec, "mem").unwrap_err().to_string();
        assert!(err.contains("data CRC mismatch"), "{err}");
        rec[0] ^= 1;
        let err = read_records(&rec, "mem").unwrap_err().to_string();
        assert!(err.contains("length CRC mismatch"), "{err}");
        let err = read_records(&rec[..10], "mem").unwrap_err().to_string();
        assert!(err.contains("truncated"), "{err}");
    }
}
