//! The checkpoint file's container: a fixed header, then tagged sections, all covered by one
//! CRC-32 (docs/checkpoints.md gives the layout byte by byte).
//!
//! ```text
//! 0   8  magic "MACSPHCK"
//! 8   4  format version, u32 LE
//! 12  4  CRC-32 (IEEE, as zlib and PNG) of every byte from offset 16 to the end, u32 LE
//! 16  8  length of the rest of the file, u64 LE
//! 24  …  sections: tag (4 ASCII bytes), length (u64 LE), that many bytes
//! ```
//!
//! Why a plain layout and not one serde blob: the particles, the bulk of the file, are columns a
//! reader (numpy's `frombuffer`, say) takes without knowing any Rust type, and the length and the
//! checksum are checked before a byte of state is believed.

use std::io::Write;
use std::path::Path;

use super::CheckpointError;

/// The file's first eight bytes.
pub const MAGIC: [u8; 8] = *b"MACSPHCK";
/// The layout's version; a file of another version is refused.
pub const FORMAT_VERSION: u32 = 1;
/// Bytes before the first section.
pub const HEADER_LEN: usize = 24;

/// A file being assembled: the header is filled in by [`Writer::finish`].
pub struct Writer {
    buf: Vec<u8>,
}

impl Writer {
    pub fn with_capacity(bytes: usize) -> Self {
        let mut buf = Vec::with_capacity(bytes + HEADER_LEN);
        buf.extend_from_slice(&MAGIC);
        buf.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        buf.extend_from_slice(&[0; 12]);
        Self { buf }
    }

    /// Start a section; `fill` writes its bytes.
    pub fn section(&mut self, tag: [u8; 4], fill: impl FnOnce(&mut Vec<u8>)) {
        self.buf.extend_from_slice(&tag);
        let at = self.buf.len();
        self.buf.extend_from_slice(&[0; 8]);
        fill(&mut self.buf);
        let len = (self.buf.len() - at - 8) as u64;
        self.buf[at..at + 8].copy_from_slice(&len.to_le_bytes());
    }

    /// The whole file, its length and checksum in place.
    pub fn finish(mut self) -> Vec<u8> {
        let rest = (self.buf.len() - HEADER_LEN) as u64;
        self.buf[16..24].copy_from_slice(&rest.to_le_bytes());
        let crc = crc32fast::hash(&self.buf[16..]);
        self.buf[12..16].copy_from_slice(&crc.to_le_bytes());
        self.buf
    }
}

/// The sections of a file whose header, length and checksum have been checked.
pub struct Sections<'a> {
    list: Vec<([u8; 4], &'a [u8])>,
}

impl<'a> Sections<'a> {
    /// Check the header, the length and the checksum, and split the sections.
    pub fn parse(bytes: &'a [u8]) -> Result<Self, CheckpointError> {
        if bytes.len() < HEADER_LEN || bytes[..8] != MAGIC {
            return Err(CheckpointError::NotACheckpoint);
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
        if version != FORMAT_VERSION {
            return Err(CheckpointError::Version {
                found: version,
                expected: FORMAT_VERSION,
            });
        }
        let stored = u32::from_le_bytes(bytes[12..16].try_into().expect("4 bytes"));
        let rest = u64::from_le_bytes(bytes[16..24].try_into().expect("8 bytes"));
        let actual = (bytes.len() - HEADER_LEN) as u64;
        if rest != actual {
            return Err(CheckpointError::Length {
                expected: rest + HEADER_LEN as u64,
                found: bytes.len() as u64,
            });
        }
        let computed = crc32fast::hash(&bytes[16..]);
        if computed != stored {
            return Err(CheckpointError::Checksum { stored, computed });
        }
        let mut list = Vec::new();
        let mut at = HEADER_LEN;
        while at < bytes.len() {
            let bad = || CheckpointError::Corrupt("a section runs past the file's end".into());
            let head = bytes.get(at..at + 12).ok_or_else(bad)?;
            let tag: [u8; 4] = head[..4].try_into().expect("4 bytes");
            let len = u64::from_le_bytes(head[4..].try_into().expect("8 bytes"));
            let start = at + 12;
            let end = usize::try_from(len)
                .ok()
                .and_then(|l| start.checked_add(l))
                .filter(|&e| e <= bytes.len())
                .ok_or_else(bad)?;
            list.push((tag, &bytes[start..end]));
            at = end;
        }
        Ok(Self { list })
    }

    /// The section tagged `tag`.
    pub fn get(&self, tag: [u8; 4]) -> Result<&'a [u8], CheckpointError> {
        (self.list.iter())
            .find(|(t, _)| *t == tag)
            .map(|(_, b)| *b)
            .ok_or_else(|| {
                CheckpointError::Corrupt(format!("no {} section", String::from_utf8_lossy(&tag)))
            })
    }
}

/// Reads little-endian values off a section, failing (not panicking) at its end.
pub struct Reader<'a> {
    bytes: &'a [u8],
    what: &'static str,
}

impl<'a> Reader<'a> {
    pub fn new(bytes: &'a [u8], what: &'static str) -> Self {
        Self { bytes, what }
    }

    pub fn take(&mut self, n: usize) -> Result<&'a [u8], CheckpointError> {
        if n > self.bytes.len() {
            return Err(CheckpointError::Corrupt(format!(
                "the {} section ends early",
                self.what
            )));
        }
        let (head, rest) = self.bytes.split_at(n);
        self.bytes = rest;
        Ok(head)
    }

    pub fn u64(&mut self) -> Result<u64, CheckpointError> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().expect("8")))
    }

    pub fn string(&mut self) -> Result<String, CheckpointError> {
        let n = self.u64()? as usize;
        let b = self.take(n)?;
        String::from_utf8(b.to_vec()).map_err(|_| {
            CheckpointError::Corrupt(format!("the {} section holds bad UTF-8", self.what))
        })
    }

    /// `n` values of `W` bytes each, decoded by `f`.
    pub fn column<T, const W: usize>(
        &mut self,
        n: usize,
        f: impl Fn([u8; W]) -> T,
    ) -> Result<Vec<T>, CheckpointError> {
        let bytes = self.take(n.checked_mul(W).ok_or_else(|| {
            CheckpointError::Corrupt(format!("the {} section's count overflows", self.what))
        })?)?;
        Ok(bytes
            .chunks_exact(W)
            .map(|c| f(c.try_into().expect("W bytes")))
            .collect())
    }

    pub fn is_empty(&self) -> bool {
        self.bytes.is_empty()
    }
}

pub fn put_string(buf: &mut Vec<u8>, s: &str) {
    buf.extend_from_slice(&(s.len() as u64).to_le_bytes());
    buf.extend_from_slice(s.as_bytes());
}

/// Write `bytes` to `path` so that a kill at any instant leaves either the old file or the new
/// one whole: into `.<name>.part` beside it, flushed to the disk, renamed over `path`, and the
/// folder's entry flushed too.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.part"));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)?;
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        std::fs::File::open(dir)?.sync_all()
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
