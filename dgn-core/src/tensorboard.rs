//! TensorBoard event files for scalars, written by hand: the Rust TensorBoard crates are
//! unmaintained or need `protoc`, and scalars take only record framing and four protobuf fields.
//! [`crate::train`] writes one file per (re)start of a run beside its CSVs; the tags are listed
//! at [`crate::train::TB_TRAIN_COLUMNS`].
//!
//! A file is a sequence of records: `len` (u64 LE), `masked_crc(len's 8 bytes)` (u32 LE), `data`,
//! `masked_crc(data)` (u32 LE), where `masked_crc` is CRC-32C rotated right by 15 plus
//! `0xa282ead8`. Each `data` is an `Event` message (`tensorflow/core/util/event.proto`):
//! `wall_time` (1, double), `step` (2, int64), `file_version` (3, string; the first record,
//! `"brain.Event:2"`), `summary` (5) holding `value`s (1) of `tag` (1) and `simple_value`
//! (2, float), and `session_log` (7, not 6: that is the deprecated `log_message`) with `status`
//! (1; `START` = 1). The tests compare the bytes with tensorboard 2.22's own `event_pb2`.
//!
//! Restarts: TensorBoard drops every earlier event of the run whose step is at or past a
//! `SessionLog.START`'s step (`x.step < event.step` is kept, in `_Purge` of tensorboard 2.22's
//! `plugin_event_accumulator.py` and `event_accumulator.py`; at, not only past). The server's
//! `plugin_event_accumulator` skips a run's first START, a start rather than a restart
//! (tensorflow/tensorboard#4763, fixing #4743), so every file the training loop writes begins
//! with a START (at step 0 for a fresh run), making a resumed run's START a second one.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

/// The file name's prefix; TensorBoard reads files whose name contains `tfevents`.
pub const FILE_PREFIX: &str = "events.out.tfevents.";

/// `SessionLog.status` of a (re)start.
pub const SESSION_START: u64 = 1;

// ---- CRC-32C -----------------------------------------------------------------------------------

const CRC32C_TABLE: [u32; 256] = {
    let mut table = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 == 1 { (c >> 1) ^ 0x82F6_3B78 } else { c >> 1 };
            k += 1;
        }
        table[i] = c;
        i += 1;
    }
    table
};

/// CRC-32C (Castagnoli, reflected polynomial `0x82F63B78`), one table lookup per byte.
pub fn crc32c(bytes: &[u8]) -> u32 {
    !bytes.iter().fold(!0u32, |c, &b| CRC32C_TABLE[((c ^ b as u32) & 0xff) as usize] ^ (c >> 8))
}

/// The record checksum: CRC-32C masked as TFRecord does (a CRC of data holding CRCs is weak).
pub fn masked_crc32c(bytes: &[u8]) -> u32 {
    crc32c(bytes).rotate_right(15).wrapping_add(0xa282_ead8)
}

// ---- writing -----------------------------------------------------------------------------------

fn varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push(v as u8 | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

/// A length-delimited field (wire type 2) with a one-byte key.
fn bytes_field(out: &mut Vec<u8>, key: u8, bytes: &[u8]) {
    out.push(key);
    varint(out, bytes.len() as u64);
    out.extend_from_slice(bytes);
}

/// An `Event`'s `wall_time` and `step`, then `rest` (already keyed).
fn event(wall_time: f64, step: u64, rest: &[u8]) -> Vec<u8> {
    let mut e = Vec::with_capacity(20 + rest.len());
    e.push(0x09);
    e.extend_from_slice(&wall_time.to_le_bytes());
    if step != 0 {
        e.push(0x10);
        varint(&mut e, step);
    }
    e.extend_from_slice(rest);
    e
}

fn file_version_field() -> Vec<u8> {
    let mut f = Vec::new();
    bytes_field(&mut f, 0x1a, b"brain.Event:2");
    f
}

/// `summary { value { tag, simple_value } }`.
fn summary_field(tag: &str, value: f32) -> Vec<u8> {
    let mut v = Vec::with_capacity(tag.len() + 8);
    bytes_field(&mut v, 0x0a, tag.as_bytes());
    v.push(0x15);
    v.extend_from_slice(&value.to_le_bytes());
    let (mut summary, mut field) = (Vec::new(), Vec::new());
    bytes_field(&mut summary, 0x0a, &v);
    bytes_field(&mut field, 0x2a, &summary);
    field
}

/// `session_log { status: START }`.
fn session_start_field() -> Vec<u8> {
    let mut f = Vec::new();
    bytes_field(&mut f, 0x3a, &[0x08, SESSION_START as u8]);
    f
}

fn now() -> f64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_secs_f64()).unwrap_or(0.0)
}

/// Appends scalars to a new events file; records are buffered until [`flush`](Self::flush)
/// (or drop), so a caller flushes once per logged row.
pub struct EventWriter {
    path: PathBuf,
    file: BufWriter<File>,
}

impl EventWriter {
    /// Creates a new events file in `dir` (never replacing one) and writes its `file_version`.
    ///
    /// The name is `events.out.tfevents.<unix secs>.<host>.<nnn>`, `nnn` counting the events
    /// files already there; `secs` is at least theirs, so the new file sorts after them, which
    /// is the order TensorBoard reads (and purges) them in, even when created in the same
    /// second or after the clock went back.
    pub fn create(dir: &Path) -> io::Result<EventWriter> {
        let mut secs = now() as u64;
        let mut count = 0;
        for entry in fs::read_dir(dir)? {
            let name = entry?.file_name();
            if let Some(rest) = name.to_str().and_then(|n| n.strip_prefix(FILE_PREFIX)) {
                count += 1;
                if let Some(s) = rest.split('.').next().and_then(|s| s.parse::<u64>().ok()) {
                    secs = secs.max(s);
                }
            }
        }
        let path = dir.join(format!("{FILE_PREFIX}{secs}.{}.{count:03}", hostname()));
        let file = File::options().write(true).create_new(true).open(&path)?;
        let mut w = EventWriter { path, file: BufWriter::new(file) };
        w.record(&event(now(), 0, &file_version_field()))?;
        Ok(w)
    }

    /// The events file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// One scalar (`simple_value`, as TensorBoard stores it: f32).
    pub fn scalar(&mut self, tag: &str, step: u64, value: f32) -> io::Result<()> {
        self.record(&event(now(), step, &summary_field(tag, value)))
    }

    /// A `SessionLog.START` at `step`: TensorBoard then drops the run's earlier events at steps
    /// ≥ `step` (orphans of a killed run), unless this is the run's first START.
    pub fn session_start(&mut self, step: u64) -> io::Result<()> {
        self.record(&event(now(), step, &session_start_field()))
    }

    /// Flushes to disk.
    pub fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }

    fn record(&mut self, data: &[u8]) -> io::Result<()> {
        let len = (data.len() as u64).to_le_bytes();
        self.file.write_all(&len)?;
        self.file.write_all(&masked_crc32c(&len).to_le_bytes())?;
        self.file.write_all(data)?;
        self.file.write_all(&masked_crc32c(data).to_le_bytes())
    }
}

/// The host name for file names (as TensorFlow's writers use), restricted to `[A-Za-z0-9._-]`.
fn hostname() -> String {
    let raw = fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::env::var("HOSTNAME"))
        .unwrap_or_default();
    let name: String = raw
        .trim()
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || "._-".contains(c) { c } else { '_' })
        .collect();
    if name.is_empty() {
        "localhost".into()
    } else {
        name
    }
}

// ---- reading -----------------------------------------------------------------------------------

/// A decoded `Event` (the fields [`EventWriter`] writes; others are skipped).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Event {
    /// Seconds since the epoch.
    pub wall_time: f64,
    /// The step.
    pub step: i64,
    /// The file-version record's value, if this is one.
    pub file_version: Option<String>,
    /// `(tag, simple_value)` of each summary value that has one.
    pub scalars: Vec<(String, f32)>,
    /// `SessionLog.status` ([`SESSION_START`] for a start).
    pub session_log: Option<u64>,
}

/// Reads every record of an events file, checking both CRCs of each. Errors name the file and
/// the byte offset of the bad record (or field).
pub fn read_events(path: &Path) -> Result<Vec<Event>, String> {
    let bytes = fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let err = |at: usize, msg: &str| format!("{}: byte {at}: {msg}", path.display());
    let (mut at, mut events) = (0, Vec::new());
    while at < bytes.len() {
        let header = bytes.get(at..at + 12).ok_or_else(|| err(at, "truncated record header"))?;
        let (len, crc) = header.split_at(8);
        if masked_crc32c(len) != u32::from_le_bytes(crc.try_into().expect("4 bytes")) {
            return Err(err(at, "record length fails its CRC"));
        }
        let len = u64::from_le_bytes(len.try_into().expect("8 bytes"));
        let start = at + 12;
        let end = usize::try_from(len)
            .ok()
            .and_then(|n| start.checked_add(n))
            .filter(|&end| end.checked_add(4).is_some_and(|e| e <= bytes.len()))
            .ok_or_else(|| err(at, &format!("record of {len} bytes runs past the end")))?;
        let (data, crc) = (&bytes[start..end], &bytes[end..end + 4]);
        if masked_crc32c(data) != u32::from_le_bytes(crc.try_into().expect("4 bytes")) {
            return Err(err(start, "record data fails its CRC"));
        }
        events.push(decode_event(data, start).map_err(|(at, msg)| err(at, msg))?);
        at = end + 4;
    }
    Ok(events)
}

/// A protobuf field's value.
enum Wire<'a> {
    Varint(u64),
    Fixed64([u8; 8]),
    /// The bytes and their absolute offset.
    Bytes(&'a [u8], usize),
    Fixed32([u8; 4]),
}

type DecodeError = (usize, &'static str);

/// Visits the fields of one message; `base` is its absolute offset, for errors.
fn fields<'a>(
    buf: &'a [u8],
    base: usize,
    mut visit: impl FnMut(u64, Wire<'a>) -> Result<(), DecodeError>,
) -> Result<(), DecodeError> {
    let mut at = 0;
    let varint = |at: &mut usize| -> Result<u64, DecodeError> {
        let mut v = 0u64;
        for shift in (0..64).step_by(7) {
            let b = *buf.get(*at).ok_or((base + *at, "truncated varint"))?;
            *at += 1;
            v |= ((b & 0x7f) as u64) << shift;
            if b < 0x80 {
                return Ok(v);
            }
        }
        Err((base + *at, "varint longer than 10 bytes"))
    };
    while at < buf.len() {
        let key = varint(&mut at)?;
        let mut take = |n: usize| {
            let s = buf.get(at..at + n).ok_or((base + at, "field runs past its message"))?;
            at += n;
            Ok::<_, DecodeError>(s)
        };
        let value = match key & 7 {
            0 => Wire::Varint(varint(&mut at)?),
            1 => Wire::Fixed64(take(8)?.try_into().expect("8 bytes")),
            2 => {
                let n = varint(&mut at)? as usize;
                let start = base + at;
                let s = buf.get(at..at.saturating_add(n)).ok_or((start, "field past its end"))?;
                at += n;
                Wire::Bytes(s, start)
            }
            5 => Wire::Fixed32(take(4)?.try_into().expect("4 bytes")),
            _ => return Err((base + at, "unsupported protobuf wire type")),
        };
        visit(key >> 3, value)?;
    }
    Ok(())
}

fn decode_event(data: &[u8], base: usize) -> Result<Event, DecodeError> {
    let mut e = Event::default();
    fields(data, base, |field, v| {
        match (field, v) {
            (1, Wire::Fixed64(b)) => e.wall_time = f64::from_le_bytes(b),
            (2, Wire::Varint(s)) => e.step = s as i64,
            (3, Wire::Bytes(s, at)) => {
                let v = std::str::from_utf8(s).map_err(|_| (at, "file_version is not UTF-8"))?;
                e.file_version = Some(v.to_string());
            }
            (5, Wire::Bytes(s, at)) => fields(s, at, |f, v| match (f, v) {
                (1, Wire::Bytes(s, at)) => {
                    if let Some(scalar) = decode_value(s, at)? {
                        e.scalars.push(scalar);
                    }
                    Ok(())
                }
                _ => Ok(()),
            })?,
            (7, Wire::Bytes(s, at)) => fields(s, at, |f, v| {
                if let (1, Wire::Varint(status)) = (f, v) {
                    e.session_log = Some(status);
                }
                Ok(())
            })?,
            _ => {}
        }
        Ok(())
    })?;
    Ok(e)
}

/// A `Summary.Value`'s tag and `simple_value` (`None` for other kinds of value).
fn decode_value(buf: &[u8], base: usize) -> Result<Option<(String, f32)>, DecodeError> {
    let (mut tag, mut value) = (None, None);
    fields(buf, base, |f, v| {
        match (f, v) {
            (1, Wire::Bytes(s, at)) => {
                tag = Some(String::from_utf8(s.to_vec()).map_err(|_| (at, "tag is not UTF-8"))?)
            }
            (2, Wire::Fixed32(b)) => value = Some(f32::from_le_bytes(b)),
            _ => {}
        }
        Ok(())
    })?;
    Ok(tag.zip(value))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("dgn-tb-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn crc32c_matches_the_known_vectors() {
        assert_eq!(crc32c(b"123456789"), 0xE306_9283);
        assert_eq!(crc32c(b""), 0);
        // Both from tensorboard 2.22's own `pywrap_tensorflow.masked_crc32c`.
        assert_eq!(masked_crc32c(b"123456789"), 0xc78a_b0e5);
        assert_eq!(masked_crc32c(&24u64.to_le_bytes()), u32::from_le_bytes(*b"\xa3\x7f\x4b\x22"));
    }

    fn hex(bytes: &[u8]) -> String {
        bytes.iter().map(|b| format!("{b:02x}")).collect()
    }

    /// The bytes tensorboard 2.22's `event_pb2.Event(...).SerializeToString()` gives.
    #[test]
    fn events_encode_as_tensorboards_protobuf_does() {
        assert_eq!(
            hex(&event(2.0, 0, &file_version_field())),
            "0900000000000000401a0d627261696e2e4576656e743a32"
        );
        assert_eq!(
            hex(&event(1.5, 7, &summary_field("eval/success_rate", 0.25))),
            "09000000000000f83f10072a1a0a180a116576616c2f737563636573735f72617465150000803e"
        );
        assert_eq!(
            hex(&event(1.0, 485, &session_start_field())),
            "09000000000000f03f10e5033a020801"
        );
    }

    #[test]
    fn scalars_round_trip_through_a_file() {
        let dir = temp_dir("round-trip");
        let mut w = EventWriter::create(&dir).unwrap();
        w.session_start(0).unwrap();
        w.scalar("eval/success_rate", 0, 0.25).unwrap();
        w.scalar("train/return", 1 << 40, -3.5).unwrap();
        w.session_start(300).unwrap();
        let path = w.path().to_path_buf();
        drop(w); // flushes
        assert!(path.file_name().unwrap().to_str().unwrap().starts_with(FILE_PREFIX));
        let events = read_events(&path).unwrap();
        assert_eq!(events.len(), 5);
        assert_eq!(events[0].file_version.as_deref(), Some("brain.Event:2"));
        assert!(events[0].scalars.is_empty() && events[0].session_log.is_none());
        assert_eq!(events[1].session_log, Some(SESSION_START));
        assert_eq!(events[2].step, 0);
        assert_eq!(events[2].scalars, [("eval/success_rate".to_string(), 0.25)]);
        assert_eq!(events[3].step, 1 << 40);
        assert_eq!(events[3].scalars, [("train/return".to_string(), -3.5)]);
        assert_eq!((events[4].step, events[4].session_log), (300, Some(SESSION_START)));
        assert!(events.iter().all(|e| e.wall_time > 1.6e9), "wall times are unix seconds");
        // A second writer gets its own file, sorting after the first.
        let second = EventWriter::create(&dir).unwrap().path().to_path_buf();
        assert!(second > path, "{} after {}", second.display(), path.display());
        assert_eq!(read_events(&path).unwrap().len(), 5, "the first file is untouched");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_flipped_byte_is_a_crc_error_naming_file_and_offset() {
        let dir = temp_dir("flip");
        let mut w = EventWriter::create(&dir).unwrap();
        w.scalar("a", 1, 1.0).unwrap();
        w.scalar("b", 2, 2.0).unwrap();
        let path = w.path().to_path_buf();
        drop(w);
        let good = fs::read(&path).unwrap();
        let next =
            |at: usize| at + 16 + u64::from_le_bytes(good[at..at + 8].try_into().unwrap()) as usize;
        let (second, third) = (next(0), next(next(0)));
        for (at, want) in [
            (second + 12 + 3, format!("byte {}: record data fails its CRC", second + 12)),
            (second + 1, format!("byte {second}: record length fails its CRC")),
            (second + 9, format!("byte {second}: record length fails its CRC")),
            (good.len() - 1, format!("byte {}: record data fails its CRC", third + 12)),
        ] {
            let mut bad = good.clone();
            bad[at] ^= 0x10;
            fs::write(&path, &bad).unwrap();
            let err = read_events(&path).unwrap_err();
            assert!(err.contains(&path.display().to_string()) && err.ends_with(&want), "{err}");
        }
        fs::write(&path, &good[..good.len() - 2]).unwrap();
        let err = read_events(&path).unwrap_err();
        assert!(err.contains(&format!("byte {third}: record of")), "{err}");
        fs::remove_dir_all(&dir).unwrap();
    }
}
