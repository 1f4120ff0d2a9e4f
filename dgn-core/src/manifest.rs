//! `manifest.json`: the size and CRC-32 of every file a checkpoint or a policy directory holds,
//! written last, so a flipped byte, a truncated copy or a missing file is found by name before
//! any of it is loaded. burn's records and our replay carry no checksum of their own: a byte
//! flipped inside a float loads without complaint.
//!
//! CRC-32 (IEEE, `crc32fast`) finds every error burst of up to 32 bits and all but 2⁻³² of the
//! rest; it guards against disks and copies, not against tampering.

use std::collections::BTreeMap;
use std::fs;
use std::io::Read;
use std::path::Path;

use serde::{Deserialize, Serialize};

/// The manifest's file name inside the directory it describes.
pub const FILE: &str = "manifest.json";

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    /// Always `"crc32"`: named, so a later checksum can be told apart.
    checksum: String,
    files: BTreeMap<String, Entry>,
    /// The checksum of `files` itself (compact JSON): a flipped byte in the manifest can leave
    /// it valid JSON that names another file or checksum.
    own_crc32: String,
}

#[derive(Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct Entry {
    bytes: u64,
    crc32: String,
}

/// What [`verify`] found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verified {
    /// Every listed file is present, of its size and checksum (this many files).
    Intact(usize),
    /// No `manifest.json`: written before checksums existed, so nothing could be checked.
    Unchecked,
}

/// Writes `dir/manifest.json` for every regular file directly in `dir` (a checkpoint and a
/// policy directory are flat). Call it after the last file is written.
pub fn write(dir: &Path) -> Result<(), String> {
    let mut files = BTreeMap::new();
    for name in file_names(dir)? {
        files.insert(name.clone(), entry(&dir.join(&name))?);
    }
    let own_crc32 = own_checksum(&files);
    let m = Manifest { checksum: "crc32".into(), files, own_crc32 };
    let json = serde_json::to_string_pretty(&m).map_err(|e| e.to_string())?;
    let path = dir.join(FILE);
    fs::write(&path, json).map_err(|e| format!("{}: {e}", path.display()))
}

/// Checks every file `dir/manifest.json` lists. The error names the first bad file and what
/// is wrong with it; files the manifest does not list are ignored.
pub fn verify(dir: &Path) -> Result<Verified, String> {
    let path = dir.join(FILE);
    let text = match fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Verified::Unchecked),
        Err(e) => return Err(format!("{FILE}: {e}")),
    };
    let m: Manifest = serde_json::from_str(&text)
        .map_err(|e| format!("{FILE}: unreadable ({e}); the manifest itself is damaged"))?;
    if m.checksum != "crc32" {
        return Err(format!("{FILE}: checksum \"{}\"; this dgn-core knows \"crc32\"", m.checksum));
    }
    if own_checksum(&m.files) != m.own_crc32 {
        return Err(format!("{FILE}: its own checksum does not match; the manifest is damaged"));
    }
    for (name, want) in &m.files {
        let file = dir.join(name);
        let len = match fs::metadata(&file) {
            Ok(md) => md.len(),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Err(format!("{name}: missing ({FILE} lists it)"));
            }
            Err(e) => return Err(format!("{name}: {e}")),
        };
        if len != want.bytes {
            return Err(format!(
                "{name}: {len} bytes where {FILE} recorded {} (truncated or partly copied)",
                want.bytes
            ));
        }
        let got = entry(&file)?;
        if got.crc32 != want.crc32 {
            return Err(format!(
                "{name}: CRC-32 {} where {FILE} recorded {} (the file is corrupt)",
                got.crc32, want.crc32
            ));
        }
    }
    Ok(Verified::Intact(m.files.len()))
}

fn own_checksum(files: &BTreeMap<String, Entry>) -> String {
    let json = serde_json::to_string(files).expect("strings and integers serialise");
    format!("{:08x}", crc32fast::hash(json.as_bytes()))
}

fn file_names(dir: &Path) -> Result<Vec<String>, String> {
    let entries = fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut names = Vec::new();
    for e in entries {
        let e = e.map_err(|e| format!("{}: {e}", dir.display()))?;
        let name = e.file_name().to_string_lossy().to_string();
        if name != FILE && e.file_type().map(|t| t.is_file()).unwrap_or(false) {
            names.push(name);
        }
    }
    Ok(names)
}

fn entry(path: &Path) -> Result<Entry, String> {
    let fail = |e: std::io::Error| format!("{}: {e}", path.display());
    let mut f = fs::File::open(path).map_err(fail)?;
    let mut h = crc32fast::Hasher::new();
    let mut buf = vec![0u8; 1 << 16];
    let mut bytes = 0u64;
    loop {
        let n = f.read(&mut buf).map_err(fail)?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
        bytes += n as u64;
    }
    Ok(Entry { bytes, crc32: format!("{:08x}", h.finalize()) })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("dgn-manifest-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        fs::write(d.join("a.bpk"), vec![7u8; 1000]).unwrap();
        fs::write(d.join("state.json"), b"{}").unwrap();
        d
    }

    /// The standard CRC-32 check value, so the manifest means the same to any other tool.
    #[test]
    fn the_checksum_is_standard_crc32() {
        let d = dir("check");
        fs::write(d.join("a.bpk"), b"123456789").unwrap();
        assert_eq!(entry(&d.join("a.bpk")).unwrap().crc32, "cbf43926");
        fs::remove_dir_all(d).unwrap();
    }

    #[test]
    fn every_kind_of_damage_is_named() {
        let d = dir("damage");
        assert_eq!(verify(&d).unwrap(), Verified::Unchecked);
        write(&d).unwrap();
        assert_eq!(verify(&d).unwrap(), Verified::Intact(2));

        let mut bytes = fs::read(d.join("a.bpk")).unwrap();
        bytes[500] ^= 0x01;
        fs::write(d.join("a.bpk"), &bytes).unwrap();
        let e = verify(&d).unwrap_err();
        assert!(e.starts_with("a.bpk: CRC-32") && e.contains("corrupt"), "{e}");

        fs::write(d.join("a.bpk"), &bytes[..400]).unwrap();
        let e = verify(&d).unwrap_err();
        assert!(e.starts_with("a.bpk: 400 bytes") && e.contains("recorded 1000"), "{e}");

        fs::remove_file(d.join("a.bpk")).unwrap();
        assert_eq!(verify(&d).unwrap_err(), "a.bpk: missing (manifest.json lists it)");

        // A flip that leaves valid JSON naming another file is still the manifest's damage.
        fs::write(d.join("a.bpk"), vec![7u8; 1000]).unwrap();
        write(&d).unwrap();
        let text = fs::read_to_string(d.join(FILE)).unwrap();
        fs::write(d.join(FILE), text.replace("a.bpk", "a.bpj")).unwrap();
        let e = verify(&d).unwrap_err();
        assert!(e.starts_with("manifest.json: its own checksum"), "{e}");
        fs::write(d.join(FILE), b"{\"checksum\": \"crc32\", \"fil").unwrap();
        let e = verify(&d).unwrap_err();
        assert!(e.starts_with("manifest.json: unreadable"), "{e}");
        fs::remove_dir_all(d).unwrap();
    }
}
