//! File writing that never leaves a half-written file behind.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `bytes` to `path` through a temporary file in the same folder, then renames it over
/// `path`: readers see the old file or the new one, never a partial one.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let name = path.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_else(|| "out".into());
    // Unique across threads, processes and hosts sharing the folder: two writers of one file
    // each rename their own complete copy into place.
    static WRITES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let tmp = dir.join(format!(
        ".{name}.tmp{}-{}-{}",
        std::process::id(),
        WRITES.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
        host_name()
    ));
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

/// The name of the list of files [`write_folder_manifest`] writes into a folder.
pub const FOLDER_MANIFEST: &str = "files.json";

fn folder_files(dir: &Path) -> std::io::Result<Vec<String>> {
    let mut names: Vec<String> = std::fs::read_dir(dir)?
        .flatten()
        .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n != FOLDER_MANIFEST && !n.starts_with('.'))
        .collect();
    names.sort();
    Ok(names)
}

/// This machine's name: the kernel's host name, else `$HOSTNAME`, else `localhost` (read once).
pub fn host_name() -> &'static str {
    static NAME: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    NAME.get_or_init(|| {
        std::fs::read_to_string("/proc/sys/kernel/hostname")
            .ok()
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .or_else(|| std::env::var("HOSTNAME").ok().filter(|s| !s.is_empty()))
            .unwrap_or_else(|| "localhost".into())
    })
}

/// A file's size in bytes and its FNV-1a digest (16 hex digits).
pub fn file_digest(path: &Path) -> std::io::Result<(u64, String)> {
    let bytes = std::fs::read(path)?;
    let mut hash = Fnv1a::new();
    hash.update(&bytes);
    Ok((bytes.len() as u64, hash.hex()))
}

/// Writes `dir/files.json`: the size and content hash of each file directly in `dir`, so a
/// reader can tell a complete, unchanged folder from a damaged one ([`check_folder_manifest`]).
pub fn write_folder_manifest(dir: &Path) -> std::io::Result<()> {
    let mut files = Vec::new();
    for name in folder_files(dir)? {
        let (bytes, hash) = file_digest(&dir.join(&name))?;
        files.push(serde_json::json!({ "name": name, "bytes": bytes, "hash": hash }));
    }
    write_atomic(&dir.join(FOLDER_MANIFEST), serde_json::json!({ "files": files }).to_string().as_bytes())
}

/// Why a folder does not match its `files.json`: the file at fault and what is wrong with it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ManifestError {
    /// The manifest, or the listed file that differs.
    pub path: PathBuf,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for ManifestError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.path.display(), self.message)
    }
}

impl std::error::Error for ManifestError {}

/// Checks `dir` against its `files.json`: `Ok(false)` when there is none (a folder written
/// before manifests were), `Ok(true)` when every listed file is as listed, else why not.
pub fn check_folder_manifest(dir: &Path) -> Result<bool, ManifestError> {
    let path = dir.join(FOLDER_MANIFEST);
    let Ok(text) = std::fs::read_to_string(&path) else { return Ok(false) };
    let wrong = |path: &Path, message: String| ManifestError { path: path.to_path_buf(), message };
    let value: serde_json::Value = serde_json::from_str(&text).map_err(|e| wrong(&path, e.to_string()))?;
    let files = value["files"].as_array().ok_or_else(|| wrong(&path, "no \"files\" list".into()))?;
    for f in files {
        let (Some(name), Some(bytes), Some(hash)) = (f["name"].as_str(), f["bytes"].as_u64(), f["hash"].as_str())
        else {
            return Err(wrong(&path, "an entry lacks name, bytes or hash".into()));
        };
        let file = dir.join(name);
        let (found, digest) = file_digest(&file).map_err(|e| wrong(&file, e.to_string()))?;
        if found != bytes {
            return Err(wrong(&file, format!("{found} bytes, {bytes} when it was written")));
        }
        if digest != hash {
            return Err(wrong(&file, "changed since it was written".into()));
        }
    }
    Ok(true)
}

/// 64-bit FNV-1a, fed in pieces: stable across platforms and releases, which std's hashers
/// do not promise, so it can name files and runner jobs in committed results.
#[derive(Debug, Clone, Copy)]
pub struct Fnv1a(u64);

impl Fnv1a {
    /// The hash of nothing.
    pub fn new() -> Self {
        Fnv1a(0xcbf2_9ce4_8422_2325)
    }

    /// Feeds `bytes`.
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
    fn a_folder_manifest_tells_a_damaged_folder_from_an_intact_one() {
        let dir = std::env::temp_dir().join(format!("xnav-manifest-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        assert_eq!(check_folder_manifest(&dir), Ok(false));
        std::fs::write(dir.join("model.bpk"), b"weights").unwrap();
        std::fs::write(dir.join("state.json"), b"{}").unwrap();
        write_folder_manifest(&dir).unwrap();
        assert_eq!(check_folder_manifest(&dir), Ok(true));
        std::fs::write(dir.join("model.bpk"), b"weighs").unwrap();
        assert!(check_folder_manifest(&dir).unwrap_err().to_string().contains("6 bytes, 7 when it was written"));
        std::fs::write(dir.join("model.bpk"), b"weightz").unwrap();
        assert!(check_folder_manifest(&dir).unwrap_err().to_string().contains("changed since it was written"));
        std::fs::remove_file(dir.join("state.json")).unwrap();
        std::fs::write(dir.join("model.bpk"), b"weights").unwrap();
        assert!(check_folder_manifest(&dir).unwrap_err().to_string().contains("state.json"));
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
