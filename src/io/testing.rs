//! Helpers of the unit tests: parsing inline text or bytes through a real file.

use super::{MeshError, RawMesh, read_raw};

/// Writes `bytes` to a temporary file called `name` and parses it with [`read_raw`]. The returned
/// path (in errors and in the mesh) names a file that no longer exists.
pub(crate) fn read(name: &str, bytes: impl AsRef<[u8]>) -> Result<RawMesh, MeshError> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, bytes).unwrap();
    read_raw(&path)
}

/// The file name the error names, and the error's message with the folder part removed.
pub(crate) fn message(error: &MeshError, name: &str) -> String {
    let text = error.to_string();
    match text.find(name) {
        Some(at) => text[at..].to_string(),
        None => text,
    }
}
