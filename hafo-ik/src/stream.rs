//! Operator hand-pose streams: CSV and JSON-lines readers.
//!
//! Both formats carry one sample per line: a time stamp (seconds) and the left and right wrist poses
//! in the operator frame, each as a position (metres) and a scalar-last unit quaternion.
//!
//! **CSV**: 15 comma-separated numbers per line,
//! `time, lx, ly, lz, lqx, lqy, lqz, lqw, rx, ry, rz, rqx, rqy, rqz, rqw`.
//! Blank lines and lines starting with `#` are skipped; a first line that does not parse as numbers
//! is taken as a header.
//!
//! **JSON lines**: one object per line,
//! `{"time": 0.02, "left": {"position": [x, y, z], "orientation": [qx, qy, qz, qw]}, "right": {...}}`.
//!
//! Quaternions are normalised on reading; a non-finite number, a quaternion far from unit norm
//! (outside [0.5, 2]), a wrong column count or a time that goes backwards is an error naming the line.

use crate::calibration::pose_from_xyz_quat;
use crate::error::IkError;
use nalgebra::Isometry3;
use serde::Deserialize;

/// One operator sample: time stamp and both wrist poses in the operator frame.
#[derive(Debug, Clone, PartialEq)]
pub struct HandPoseSample {
    /// Time stamp (s), non-decreasing along a stream.
    pub time: f64,
    /// Left wrist pose, operator frame.
    pub left: Isometry3<f64>,
    /// Right wrist pose, operator frame.
    pub right: Isometry3<f64>,
}

impl HandPoseSample {
    /// The pose of one hand (index 0 left, 1 right).
    pub fn hand(&self, index: usize) -> &Isometry3<f64> {
        if index == 0 {
            &self.left
        } else {
            &self.right
        }
    }
}

/// Stream file formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StreamFormat {
    /// Comma-separated values (see the module docs).
    Csv,
    /// One JSON object per line (see the module docs).
    JsonLines,
}

impl StreamFormat {
    /// Guesses the format from the first non-blank, non-comment character: `{` means JSON lines.
    pub fn detect(text: &str) -> Self {
        let first = text
            .lines()
            .map(str::trim)
            .find(|l| !l.is_empty() && !l.starts_with('#'));
        match first {
            Some(l) if l.starts_with('{') => StreamFormat::JsonLines,
            _ => StreamFormat::Csv,
        }
    }
}

#[derive(Deserialize)]
struct JsonPose {
    position: [f64; 3],
    orientation: [f64; 4],
}

#[derive(Deserialize)]
struct JsonSample {
    time: f64,
    left: JsonPose,
    right: JsonPose,
}

/// Parses a whole stream (format detected with [`StreamFormat::detect`]).
pub fn parse_stream(text: &str) -> Result<Vec<HandPoseSample>, IkError> {
    parse_stream_as(text, StreamFormat::detect(text))
}

/// Parses a whole stream in the given format.
pub fn parse_stream_as(text: &str, format: StreamFormat) -> Result<Vec<HandPoseSample>, IkError> {
    let mut samples: Vec<HandPoseSample> = Vec::new();
    let mut header_allowed = true;
    for (index, raw) in text.lines().enumerate() {
        let line_no = index + 1;
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let sample = match format {
            StreamFormat::Csv => {
                let fields: Vec<&str> = line.split(',').map(str::trim).collect();
                let numbers: Result<Vec<f64>, _> =
                    fields.iter().map(|f| f.parse::<f64>()).collect();
                match numbers {
                    Err(_) if header_allowed => {
                        header_allowed = false;
                        continue;
                    }
                    Err(e) => {
                        return Err(IkError::Stream {
                            line: line_no,
                            reason: format!("not a number: {e}"),
                        })
                    }
                    Ok(v) if v.len() != 15 => {
                        return Err(IkError::Stream {
                            line: line_no,
                            reason: format!("expected 15 columns, got {}", v.len()),
                        })
                    }
                    Ok(v) => sample_from_numbers(&v, line_no)?,
                }
            }
            StreamFormat::JsonLines => {
                let s: JsonSample = serde_json::from_str(line).map_err(|e| IkError::Stream {
                    line: line_no,
                    reason: format!("bad JSON sample: {e}"),
                })?;
                let mut v = vec![s.time];
                for pose in [&s.left, &s.right] {
                    v.extend_from_slice(&pose.position);
                    v.extend_from_slice(&pose.orientation);
                }
                sample_from_numbers(&v, line_no)?
            }
        };
        header_allowed = false;
        if let Some(previous) = samples.last() {
            if sample.time < previous.time {
                return Err(IkError::Stream {
                    line: line_no,
                    reason: format!(
                        "time goes backwards: {} after {}",
                        sample.time, previous.time
                    ),
                });
            }
        }
        samples.push(sample);
    }
    Ok(samples)
}

/// Builds a sample from `[time, left xyz, left quat xyzw, right xyz, right quat xyzw]`.
fn sample_from_numbers(v: &[f64], line: usize) -> Result<HandPoseSample, IkError> {
    let err = |e: IkError| IkError::Stream {
        line,
        reason: e.to_string(),
    };
    if !v[0].is_finite() {
        return Err(IkError::Stream {
            line,
            reason: format!("time must be finite, got {}", v[0]),
        });
    }
    let left = pose_from_xyz_quat([v[1], v[2], v[3]], [v[4], v[5], v[6], v[7]]).map_err(err)?;
    let right =
        pose_from_xyz_quat([v[8], v[9], v[10]], [v[11], v[12], v[13], v[14]]).map_err(err)?;
    Ok(HandPoseSample {
        time: v[0],
        left,
        right,
    })
}

/// Writes samples as CSV (with a header line) in the format [`parse_stream`] reads.
pub fn write_csv(samples: &[HandPoseSample]) -> String {
    let mut out = String::from("time,lx,ly,lz,lqx,lqy,lqz,lqw,rx,ry,rz,rqx,rqy,rqz,rqw\n");
    for s in samples {
        let mut fields = vec![s.time];
        for pose in [&s.left, &s.right] {
            let q = pose.rotation.coords;
            fields.extend(pose.translation.vector.iter());
            fields.extend([q.x, q.y, q.z, q.w]);
        }
        let line: Vec<String> = fields.iter().map(|v| format!("{v}")).collect();
        out.push_str(&line.join(","));
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const CSV: &str = "time,lx,ly,lz,lqx,lqy,lqz,lqw,rx,ry,rz,rqx,rqy,rqz,rqw\n\
                       # comment\n\
                       0.0, 0.3,0.2,0.1, 0,0,0,1, 0.3,-0.2,0.1, 0,0,0,2\n\
                       0.02,0.31,0.2,0.1, 0,0,0.3826834,0.9238795, 0.3,-0.2,0.1, 0,0,0,1\n";

    #[test]
    fn csv_round_trip_and_json_lines_agree() {
        let samples = parse_stream(CSV).unwrap();
        assert_eq!(samples.len(), 2);
        assert!((samples[1].left.rotation.angle() - std::f64::consts::FRAC_PI_4).abs() < 1e-6);
        assert!((samples[0].right.rotation.norm() - 1.0).abs() < 1e-12);
        let again = parse_stream(&write_csv(&samples)).unwrap();
        assert_eq!(samples, again);
        let json = "{\"time\":0.0,\"left\":{\"position\":[0.3,0.2,0.1],\"orientation\":[0,0,0,1]},\
                    \"right\":{\"position\":[0.3,-0.2,0.1],\"orientation\":[0,0,0,2]}}\n";
        assert_eq!(StreamFormat::detect(json), StreamFormat::JsonLines);
        let from_json = parse_stream(json).unwrap();
        assert_eq!(from_json[0], samples[0]);
    }

    #[test]
    fn bad_lines_name_the_line() {
        let bad = "0,1,2\n";
        assert!(matches!(
            parse_stream(bad),
            Err(IkError::Stream { line: 1, .. })
        ));
        let nan = "0,0,0,0,0,0,0,1,0,0,0,0,0,0,1\n0.1,NaN,0,0,0,0,0,1,0,0,0,0,0,0,1\n";
        assert!(matches!(
            parse_stream(nan),
            Err(IkError::Stream { line: 2, .. })
        ));
        let backwards = "1,0,0,0,0,0,0,1,0,0,0,0,0,0,1\n0.5,0,0,0,0,0,0,1,0,0,0,0,0,0,1\n";
        assert!(matches!(
            parse_stream(backwards),
            Err(IkError::Stream { line: 2, .. })
        ));
        let zero_quat = "0,0,0,0,0,0,0,0,0,0,0,0,0,0,1\n";
        assert!(matches!(
            parse_stream(zero_quat),
            Err(IkError::Stream { line: 1, .. })
        ));
    }
}
