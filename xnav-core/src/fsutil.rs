//! File writing that never leaves a half-written file behind.

use std::io::Write;
use std::path::Path;

/// Writes `bytes` to `path` through a temporary file in the same folder, then renames it over
/// `path`: readers see the old file or the new one, never a partial one.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let name = path.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_else(|| "out".into());
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    {
        let mut file = std::fs::File::create(&tmp)?;
        file.write_all(bytes)?;
        file.sync_all()?;
    }
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

/// A stable 64-bit FNV-1a digest of the files' contents, in order, as 16 hex digits: names the
/// exact expert checkpoint a dataset came from (not a cryptographic hash).
pub fn content_hash(paths: &[&Path]) -> std::io::Result<String> {
    let mut hash = Fnv1a::new();
    for path in paths {
        hash.update(&std::fs::read(path)?);
    }
    Ok(hash.hex())
}

/// 64-bit FNV-1a, fed in pieces: stable across platforms and releases, which std's hashers
/// do not promise, so it can name files and runner jobs in committed results.
#[derive(Debug, Clone, Copy)]
pub struct Fnv1a(u64);

impl Fnv1a {
    pub fn new() -> Self {
        Fnv1a(0xcbf2_9ce4_8422_2325)
    }

    pub fn update(&mut self, bytes: &[u8]) {
        for &byte in bytes {
            self.0 ^= u64::from(byte);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }

    /// The digest as 16 hex digits.
    pub fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}

impl Default for Fnv1a {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_the_file_and_leaves_no_temporary_behind() {
        let dir = std::env::temp_dir().join(format!("xnav-fsutil-{}", std::process::id()));
        let path = dir.join("nested").join("a.txt");
        write_atomic(&path, b"first").unwrap();
        write_atomic(&path, b"second").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "second");
        let leftovers: Vec<_> = std::fs::read_dir(path.parent().unwrap()).unwrap().flatten().collect();
        assert_eq!(leftovers.len(), 1);
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn content_hash_is_fnv1a_and_sees_every_byte() {
        let dir = std::env::temp_dir().join(format!("xnav-hash-{}", std::process::id()));
        let a = dir.join("a");
        write_atomic(&a, b"a").unwrap();
        // FNV-1a of "a" (the published test vector).
        assert_eq!(content_hash(&[&a]).unwrap(), "af63dc4c8601ec8c");
        write_atomic(&a, b"b").unwrap();
        assert_ne!(content_hash(&[&a]).unwrap(), "af63dc4c8601ec8c");
        std::fs::remove_dir_all(dir).unwrap();
    }
}
