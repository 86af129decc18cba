//! The frame around a checkpoint's bytes: what makes a damaged, truncated or foreign
//! checkpoint refused with a message instead of resumed into a different run.
//!
//! The frame knows nothing of what a checkpoint holds. Its layout (integers little-endian):
//!
//! | bytes | field |
//! | --- | --- |
//! | 16 | magic, `BRISANCE-CKPT\r\n\x1a` |
//! | 4 | frame format version ([`FRAME_VERSION`]) |
//! | 4 | content version (the caller's: the layout of the payload) |
//! | 8 | payload length in bytes |
//! | 16 | case fingerprint: XXH3-128 of the resolved case's TOML ([`fingerprint`]) |
//! | 16 | checksum: XXH3-128 of every byte after the magic except the checksum itself |
//! | n | payload |
//!
//! [`open`] checks, in this order, the magic, the versions, the length against the file's
//! size, the checksum and the fingerprint the caller expects, and only then hands out the
//! payload; the caller decodes it with [`decode`], which never allocates more than the
//! payload could hold.

use crate::case::Case;
use serde::de::DeserializeOwned;
use std::fmt;
use std::path::Path;
use xxhash_rust::xxh3::xxh3_128;

/// The first bytes of every checkpoint. The `\r\n` and `\x1a` catch a file mangled as text.
pub const MAGIC: &[u8; 16] = b"BRISANCE-CKPT\r\n\x1a";
/// The layout of the frame itself (not of what it carries).
pub const FRAME_VERSION: u32 = 1;
/// Bytes before the payload.
pub const HEADER_LEN: usize = 16 + 4 + 4 + 8 + 16 + 16;
const CHECKSUM_AT: usize = HEADER_LEN - 16;

/// The fingerprint of a case: XXH3-128 of its TOML text, as 16 bytes.
pub fn fingerprint(case_toml: &str) -> [u8; 16] {
    xxh3_128(case_toml.as_bytes()).to_le_bytes()
}

/// A fingerprint as 32 hex digits, for messages.
pub fn hex(f: &[u8; 16]) -> String {
    f.iter().map(|b| format!("{b:02x}")).collect()
}

/// Why a file is not a checkpoint this build can resume.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FrameError {
    /// Shorter than the header, or the magic bytes differ.
    NotACheckpoint,
    /// The frame's layout is of another version.
    FrameVersion { found: u32 },
    /// The payload's layout is of another version.
    ContentVersion { found: u32, expected: u32 },
    /// The file ends before the payload the header announces.
    Truncated { expected: u64, found: u64 },
    /// The file goes on past the payload the header announces.
    Trailing { expected: u64, found: u64 },
    /// The bytes are not the bytes that were written.
    Checksum,
    /// The checkpoint is of another case.
    Foreign { found: [u8; 16], expected: [u8; 16] },
}

impl fmt::Display for FrameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FrameError::NotACheckpoint => write!(
                f,
                "not a brisance checkpoint (it does not start with the checkpoint's magic bytes; \
                 checkpoints written before the checksummed format cannot be resumed)"
            ),
            FrameError::FrameVersion { found } => write!(
                f,
                "written by a different version of brisance (checkpoint frame version {found}, \
                 this build reads {FRAME_VERSION})"
            ),
            FrameError::ContentVersion { found, expected } => write!(
                f,
                "written by a different version of brisance (checkpoint version {found}, this \
                 build reads {expected})"
            ),
            FrameError::Truncated { expected, found } => write!(
                f,
                "truncated: the file has {found} bytes, its header announces {expected}"
            ),
            FrameError::Trailing { expected, found } => write!(
                f,
                "trailing bytes: the file has {found} bytes, its header announces {expected}"
            ),
            FrameError::Checksum => write!(
                f,
                "damaged: checksum mismatch (the file is not the one brisance wrote)"
            ),
            FrameError::Foreign { found, expected } => write!(
                f,
                "the checkpoint is of another case (case fingerprint {}, expected {})",
                hex(found),
                hex(expected)
            ),
        }
    }
}

impl std::error::Error for FrameError {}

/// A checked frame: the header's fields and the payload they vouch for.
#[derive(Debug)]
pub struct Frame<'a> {
    pub content_version: u32,
    pub fingerprint: [u8; 16],
    pub payload: &'a [u8],
}

fn checksum(header: &[u8], payload: &[u8]) -> [u8; 16] {
    let mut h = xxhash_rust::xxh3::Xxh3::new();
    h.update(&header[MAGIC.len()..CHECKSUM_AT]);
    h.update(payload);
    h.digest128().to_le_bytes()
}

/// The header that goes before `payload`, written with `content_version` and the case's
/// fingerprint (the file is the header, then the payload).
pub fn header(content_version: u32, fingerprint: [u8; 16], payload: &[u8]) -> [u8; HEADER_LEN] {
    let mut h = [0u8; HEADER_LEN];
    h[..16].copy_from_slice(MAGIC);
    h[16..20].copy_from_slice(&FRAME_VERSION.to_le_bytes());
    h[20..24].copy_from_slice(&content_version.to_le_bytes());
    h[24..32].copy_from_slice(&(payload.len() as u64).to_le_bytes());
    h[32..48].copy_from_slice(&fingerprint);
    let sum = checksum(&h, payload);
    h[CHECKSUM_AT..].copy_from_slice(&sum);
    h
}

/// The framed bytes of `payload`: [`header`], then the payload.
pub fn seal(content_version: u32, fingerprint: [u8; 16], payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER_LEN + payload.len());
    out.extend_from_slice(&header(content_version, fingerprint, payload));
    out.extend_from_slice(payload);
    out
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}

/// Check a framed file's bytes and hand out its payload. The versions are checked before
/// the checksum, so that a checkpoint of another version is named as such; the fingerprint
/// after it, so that a damaged one is named as damaged. `expected_fingerprint` is the case the
/// checkpoint must be of, where the caller knows it.
pub fn open(
    bytes: &[u8],
    content_version: u32,
    expected_fingerprint: Option<[u8; 16]>,
) -> Result<Frame<'_>, FrameError> {
    if bytes.len() < HEADER_LEN || &bytes[..MAGIC.len()] != MAGIC {
        return Err(FrameError::NotACheckpoint);
    }
    let frame_version = u32_at(bytes, 16);
    if frame_version != FRAME_VERSION {
        return Err(FrameError::FrameVersion {
            found: frame_version,
        });
    }
    let found_version = u32_at(bytes, 20);
    if found_version != content_version {
        return Err(FrameError::ContentVersion {
            found: found_version,
            expected: content_version,
        });
    }
    let len = u64::from_le_bytes(bytes[24..32].try_into().unwrap());
    let expected = (HEADER_LEN as u64).saturating_add(len);
    let found = bytes.len() as u64;
    if found < expected {
        return Err(FrameError::Truncated { expected, found });
    }
    if found > expected {
        return Err(FrameError::Trailing { expected, found });
    }
    let (header, payload) = bytes.split_at(HEADER_LEN);
    if checksum(header, payload)[..] != header[CHECKSUM_AT..] {
        return Err(FrameError::Checksum);
    }
    let fingerprint: [u8; 16] = header[32..48].try_into().unwrap();
    if let Some(e) = expected_fingerprint {
        if e != fingerprint {
            return Err(FrameError::Foreign {
                found: fingerprint,
                expected: e,
            });
        }
    }
    Ok(Frame {
        content_version: found_version,
        fingerprint,
        payload,
    })
}

/// Decode a payload with bincode (as `bincode::serialize` wrote it), refusing any length
/// prefix that reaches past the payload's end instead of allocating for it, and any bytes
/// left over.
pub fn decode<T: DeserializeOwned>(payload: &[u8]) -> Result<T, String> {
    use bincode::Options;
    bincode::DefaultOptions::new()
        .with_fixint_encoding()
        .with_limit(payload.len() as u64)
        .reject_trailing_bytes()
        .deserialize(payload)
        .map_err(|e| format!("cannot decode the checkpoint: {e}"))
}

/// The fingerprint of the case a results folder's case.resolved.toml describes, or `None`
/// where the folder has none. The file is read as a case (its comment lines fall away) and
/// written again as the checkpoint writes its case, so the fingerprints of the same case
/// agree whatever the comments say.
pub fn resolved_case_fingerprint(path: &Path) -> Result<Option<[u8; 16]>, String> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(format!("{}: {e}", path.display())),
    };
    let unreadable = |e: String| {
        format!(
            "{}: cannot be read as a case ({e}); the results folder's resolved case must be \
             the checkpoint's (move it away to resume from the checkpoint alone)",
            path.display()
        )
    };
    let case: Case = toml::from_str(&text).map_err(|e| unreadable(e.to_string()))?;
    let again = toml::to_string(&case).map_err(|e| unreadable(e.to_string()))?;
    Ok(Some(fingerprint(&again)))
}

/// The message refusing `checkpoint`: it names the file, and for a foreign one the
/// resolved case it is not of.
pub fn refusal(checkpoint: &Path, resolved: &Path, e: &FrameError) -> String {
    match e {
        FrameError::Foreign { found, expected } => format!(
            "{}: a checkpoint of another case than {} (case fingerprint {}, the folder's {}): \
             refused",
            checkpoint.display(),
            resolved.display(),
            hex(found),
            hex(expected)
        ),
        e => format!("{}: {e}", checkpoint.display()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_each_refusal() {
        let fp = fingerprint("title = \"a\"\n");
        let b = seal(7, fp, b"payload bytes");
        let f = open(&b, 7, Some(fp)).unwrap();
        assert_eq!(f.payload, b"payload bytes");
        assert_eq!(f.fingerprint, fp);
        assert_eq!(
            open(&b[..10], 7, None).unwrap_err(),
            FrameError::NotACheckpoint
        );
        assert!(matches!(
            open(&b, 8, None),
            Err(FrameError::ContentVersion { found: 7, .. })
        ));
        assert!(matches!(
            open(&b[..b.len() - 1], 7, None),
            Err(FrameError::Truncated { .. })
        ));
        let mut t = b.clone();
        t.push(0);
        assert!(matches!(
            open(&t, 7, None),
            Err(FrameError::Trailing { .. })
        ));
        let mut d = b.clone();
        *d.last_mut().unwrap() ^= 1;
        assert_eq!(open(&d, 7, None).unwrap_err(), FrameError::Checksum);
        let other = fingerprint("title = \"b\"\n");
        assert!(matches!(
            open(&b, 7, Some(other)),
            Err(FrameError::Foreign { .. })
        ));
    }

    #[test]
    fn decode_refuses_a_length_past_the_end() {
        let v: Vec<u8> = vec![1, 2, 3];
        let mut b = bincode::serialize(&v).unwrap();
        assert_eq!(decode::<Vec<u8>>(&b).unwrap(), v);
        b[..8].copy_from_slice(&u64::MAX.to_le_bytes());
        assert!(decode::<Vec<u8>>(&b).is_err());
    }
}
