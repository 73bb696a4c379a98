//! Zip archives, read-only: the container of Sweet Home 3D furniture
//! catalogues (`.sh3f`).
//!
//! Only what those archives use is supported: stored and deflated entries
//! without encryption or Zip64. The central directory is read once; each
//! entry is read on demand, its size checked against [`LoadLimits`] before
//! anything is allocated, and its CRC-32 checked after it is inflated, so a
//! truncated or corrupt archive fails with an error that names the entry.
//! [`write_zip`] writes such archives (a catalogue of one's own models, test
//! fixtures).

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use std::string::{String, ToString};
use std::vec::Vec;

use super::{FormatError, LoadLimits};

const EOCD_SIGNATURE: u32 = 0x0605_4b50;
const CENTRAL_SIGNATURE: u32 = 0x0201_4b50;
const LOCAL_SIGNATURE: u32 = 0x0403_4b50;
/// End-of-central-directory record size, without its comment.
const EOCD_LEN: usize = 22;

/// Where the archive's bytes are.
#[derive(Debug)]
enum Source {
    File(PathBuf),
    Bytes(Vec<u8>),
}

/// One entry of the central directory.
#[derive(Clone, Copy, Debug)]
struct Entry {
    method: u16,
    crc: u32,
    compressed: u64,
    size: u64,
    local_header: u64,
}

/// A zip archive whose entries can be read by name.
///
/// ```
/// use homeseek_geometry::formats::zip::ZipArchive;
/// use homeseek_geometry::formats::LoadLimits;
/// // The smallest archive: no entries, only the end-of-directory record.
/// let mut empty = vec![0x50, 0x4b, 0x05, 0x06];
/// empty.extend([0u8; 18]);
/// let zip = ZipArchive::from_bytes("empty.zip", empty).unwrap();
/// assert_eq!(zip.names().count(), 0);
/// assert!(zip.read("x", &LoadLimits::default()).is_err());
/// ```
#[derive(Debug)]
pub struct ZipArchive {
    name: String,
    source: Source,
    entries: BTreeMap<String, Entry>,
}

fn u16_at(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([b[at], b[at + 1]])
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

impl ZipArchive {
    /// Opens the archive at `path`, reading its central directory.
    pub fn open(path: &Path) -> Result<Self, FormatError> {
        let name = path.display().to_string();
        let io = |e: std::io::Error| FormatError::new(&name, e.to_string());
        let mut f = File::open(path).map_err(io)?;
        let len = f.metadata().map_err(io)?.len();
        // The directory's end record sits in the last 64 KiB + 22 bytes.
        let tail_len = len.min(EOCD_LEN as u64 + 0xffff);
        f.seek(SeekFrom::Start(len - tail_len)).map_err(io)?;
        let mut tail = vec![0; tail_len as usize];
        f.read_exact(&mut tail).map_err(io)?;
        let mut zip = ZipArchive {
            name,
            source: Source::File(path.to_path_buf()),
            entries: BTreeMap::new(),
        };
        zip.read_directory(&tail, len - tail_len, len)?;
        Ok(zip)
    }

    /// An archive held in memory; `name` is used in errors.
    pub fn from_bytes(name: &str, bytes: Vec<u8>) -> Result<Self, FormatError> {
        let len = bytes.len() as u64;
        let mut zip = ZipArchive {
            name: name.to_string(),
            source: Source::Bytes(Vec::new()),
            entries: BTreeMap::new(),
        };
        zip.read_directory(&bytes, 0, len)?;
        zip.source = Source::Bytes(bytes);
        Ok(zip)
    }

    /// The archive's name, as errors give it.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The entries' names, sorted.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.entries.keys().map(String::as_str)
    }

    /// Whether the archive has an entry of this name.
    pub fn contains(&self, name: &str) -> bool {
        self.entries.contains_key(name)
    }

    fn err(&self, problem: impl Into<String>) -> FormatError {
        FormatError::new(&self.name, problem)
    }

    /// Parses the central directory; `tail` holds the archive's bytes from
    /// `tail_at` to its end, `len`.
    fn read_directory(&mut self, tail: &[u8], tail_at: u64, len: u64) -> Result<(), FormatError> {
        let Some(eocd) = (0..=tail.len().saturating_sub(EOCD_LEN))
            .rev()
            .find(|&i| tail.len() >= EOCD_LEN && u32_at(tail, i) == EOCD_SIGNATURE)
        else {
            return Err(self.err("has no end-of-central-directory record: not a zip archive"));
        };
        let count = u16_at(tail, eocd + 10) as usize;
        let dir_len = u32_at(tail, eocd + 12) as u64;
        let dir_at = u32_at(tail, eocd + 16) as u64;
        if count == 0xffff || dir_at == 0xffff_ffff {
            return Err(self.err("is a Zip64 archive, which is not supported"));
        }
        if dir_at + dir_len > tail_at + eocd as u64 {
            return Err(self.err(format!(
                "its central directory ({dir_len} bytes at {dir_at}) runs past its end record"
            )));
        }
        let dir = self.bytes_at(tail, tail_at, dir_at, dir_len)?;
        let mut at = 0usize;
        for k in 0..count {
            if at + 46 > dir.len() || u32_at(&dir, at) != CENTRAL_SIGNATURE {
                return Err(self.err(format!(
                    "central directory entry {k} is cut short or corrupt"
                )));
            }
            let flags = u16_at(&dir, at + 8);
            let method = u16_at(&dir, at + 10);
            let crc = u32_at(&dir, at + 16);
            let compressed = u32_at(&dir, at + 20) as u64;
            let size = u32_at(&dir, at + 24) as u64;
            let name_len = u16_at(&dir, at + 28) as usize;
            let extra_len = u16_at(&dir, at + 30) as usize;
            let comment_len = u16_at(&dir, at + 32) as usize;
            let local_header = u32_at(&dir, at + 42) as u64;
            let end = at + 46 + name_len + extra_len + comment_len;
            if end > dir.len() {
                return Err(self.err(format!("central directory entry {k} is cut short")));
            }
            let name = String::from_utf8_lossy(&dir[at + 46..at + 46 + name_len]).into_owned();
            at = end;
            if flags & 1 != 0 {
                return Err(self.err(format!("entry {name:?} is encrypted")));
            }
            if local_header >= len || compressed > len {
                return Err(self.err(format!("entry {name:?} lies outside the archive")));
            }
            self.entries.insert(
                name,
                Entry {
                    method,
                    crc,
                    compressed,
                    size,
                    local_header,
                },
            );
        }
        Ok(())
    }

    /// `len` bytes at `at`, from the tail already read or from the source.
    fn bytes_at(
        &self,
        tail: &[u8],
        tail_at: u64,
        at: u64,
        len: u64,
    ) -> Result<Vec<u8>, FormatError> {
        if at >= tail_at {
            let i = (at - tail_at) as usize;
            return Ok(tail[i..i + len as usize].to_vec());
        }
        self.read_at(at, len)
    }

    fn read_at(&self, at: u64, len: u64) -> Result<Vec<u8>, FormatError> {
        match &self.source {
            Source::Bytes(b) => {
                let end = at.checked_add(len).filter(|&e| e <= b.len() as u64);
                let Some(end) = end else {
                    return Err(self.err(format!("is cut short: {len} bytes at {at} are missing")));
                };
                Ok(b[at as usize..end as usize].to_vec())
            }
            Source::File(path) => {
                let io = |e: std::io::Error| self.err(e.to_string());
                let mut f = File::open(path).map_err(io)?;
                f.seek(SeekFrom::Start(at)).map_err(io)?;
                let mut out = Vec::new();
                f.take(len).read_to_end(&mut out).map_err(io)?;
                if out.len() as u64 != len {
                    return Err(self.err(format!("is cut short: {len} bytes at {at} are missing")));
                }
                Ok(out)
            }
        }
    }

    /// The contents of entry `name`.
    pub fn read(&self, name: &str, limits: &LoadLimits) -> Result<Vec<u8>, FormatError> {
        let what = format!("{} entry {name:?}", self.name);
        let err = |m: String| FormatError::new(&what, m);
        let Some(e) = self.entries.get(name) else {
            return Err(err("is not in the archive".into()));
        };
        if e.size > limits.max_file_bytes {
            return Err(err(format!(
                "is {} bytes, more than the {}-byte limit",
                e.size, limits.max_file_bytes
            )));
        }
        let header = self.read_at(e.local_header, 30)?;
        if u32_at(&header, 0) != LOCAL_SIGNATURE {
            return Err(err("its local header is corrupt".into()));
        }
        let skip = 30 + u16_at(&header, 26) as u64 + u16_at(&header, 28) as u64;
        let data = self.read_at(e.local_header + skip, e.compressed)?;
        let out = match e.method {
            0 => data,
            8 => {
                // The directory's size is a claim: reserve little until it is met.
                let mut out = Vec::with_capacity(e.size.min(1 << 20) as usize);
                let mut inflate = flate2::read::DeflateDecoder::new(&data[..]).take(e.size + 1);
                inflate
                    .read_to_end(&mut out)
                    .map_err(|x| err(format!("does not inflate: {x}")))?;
                out
            }
            m => {
                return Err(err(format!(
                    "uses compression method {m}, which is not supported"
                )));
            }
        };
        if out.len() as u64 != e.size {
            return Err(err(format!(
                "holds {} bytes but the directory says {}",
                out.len(),
                e.size
            )));
        }
        let mut crc = flate2::Crc::new();
        crc.update(&out);
        if crc.sum() != e.crc {
            return Err(err("fails its CRC-32 check: the archive is corrupt".into()));
        }
        Ok(out)
    }
}

/// How [`write_zip`] stores an entry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// As is.
    Stored,
    /// Deflated.
    Deflated,
}

/// A zip archive of `(name, bytes, method)` entries, laid out as the zip
/// specification (APPNOTE) says: local headers and data, then the central
/// directory and its end record. Entries and the archive stay under 4 GiB
/// (no Zip64).
///
/// ```
/// use homeseek_geometry::formats::zip::{write_zip, Method, ZipArchive};
/// use homeseek_geometry::formats::LoadLimits;
/// let bytes = write_zip(&[("a.txt", b"hello", Method::Stored), ("b.txt", b"world", Method::Deflated)]);
/// let zip = ZipArchive::from_bytes("t.zip", bytes).unwrap();
/// assert_eq!(zip.read("b.txt", &LoadLimits::default()).unwrap(), b"world");
/// ```
pub fn write_zip(entries: &[(&str, &[u8], Method)]) -> Vec<u8> {
    use std::io::Write;
    let mut out = Vec::new();
    let mut central = Vec::new();
    for &(name, data, method) in entries {
        let mut crc = flate2::Crc::new();
        crc.update(data);
        let body = match method {
            Method::Stored => data.to_vec(),
            Method::Deflated => {
                let mut e =
                    flate2::write::DeflateEncoder::new(Vec::new(), flate2::Compression::default());
                e.write_all(data).expect("writing to memory cannot fail");
                e.finish().expect("writing to memory cannot fail")
            }
        };
        let code: u16 = if method == Method::Stored { 0 } else { 8 };
        let at = out.len() as u32;
        let header = |signature: u32, central: bool| {
            let mut h = Vec::new();
            h.extend(signature.to_le_bytes());
            if central {
                h.extend(20u16.to_le_bytes()); // version made by
            }
            h.extend(20u16.to_le_bytes()); // version needed
            h.extend(0u16.to_le_bytes()); // flags
            h.extend(code.to_le_bytes());
            h.extend(0u32.to_le_bytes()); // time and date
            h.extend(crc.sum().to_le_bytes());
            h.extend((body.len() as u32).to_le_bytes());
            h.extend((data.len() as u32).to_le_bytes());
            h.extend((name.len() as u16).to_le_bytes());
            h.extend(0u16.to_le_bytes()); // extra field
            if central {
                h.extend(0u16.to_le_bytes()); // comment
                h.extend(0u16.to_le_bytes()); // disk
                h.extend(0u16.to_le_bytes()); // internal attributes
                h.extend(0u32.to_le_bytes()); // external attributes
                h.extend(at.to_le_bytes());
            }
            h.extend(name.as_bytes());
            h
        };
        out.extend(header(LOCAL_SIGNATURE, false));
        out.extend(&body);
        central.extend(header(CENTRAL_SIGNATURE, true));
    }
    let dir_at = out.len() as u32;
    out.extend(&central);
    out.extend(EOCD_SIGNATURE.to_le_bytes());
    out.extend([0u8; 4]); // disk numbers
    out.extend((entries.len() as u16).to_le_bytes());
    out.extend((entries.len() as u16).to_le_bytes());
    out.extend((central.len() as u32).to_le_bytes());
    out.extend(dir_at.to_le_bytes());
    out.extend(0u16.to_le_bytes()); // comment
    out
}
