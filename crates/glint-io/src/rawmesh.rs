//! Raw little-endian binary meshes and ray batches, the interchange format of
//! `../shared/tools/embree_rays.py` and `glint bench rays`:
//!
//! - `.mesh`: `u32 nv, u32 nt, f32[nv*3] positions, u32[nt*3] indices`
//! - `.rays`: `u32 n, f32[n*3] origins, f32[n*3] directions` (closest hit, t in [0, ∞))
//!
//! The readers check the size against the header before allocating, and reject truncated or
//! over-long files, indices out of range and non-finite values, naming the file and what was
//! expected.

use glam::Vec3;
use std::path::{Path, PathBuf};

/// A malformed or unreadable raw file.
#[derive(Debug, thiserror::Error)]
#[error("{}: {message}", path.display())]
pub struct RawError {
    pub path: PathBuf,
    pub message: String,
}

fn err(path: &Path, message: impl Into<String>) -> RawError {
    RawError {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// An indexed triangle mesh: `indices` holds three vertex indices per triangle.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RawMesh {
    pub positions: Vec<Vec3>,
    pub indices: Vec<u32>,
}

/// A batch of rays (directions not necessarily normalised).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RawRays {
    pub origins: Vec<Vec3>,
    pub directions: Vec<Vec3>,
}

fn u32_at(b: &[u8], i: usize) -> u32 {
    u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]])
}

fn f32_at(b: &[u8], i: usize) -> f32 {
    f32::from_bits(u32_at(b, i))
}

/// `count` little-endian `[f32; 3]` starting at byte `at`; the first non-finite one is an
/// error naming `what` and its index.
fn vec3s(
    path: &Path,
    b: &[u8],
    at: usize,
    count: usize,
    what: &str,
) -> Result<Vec<Vec3>, RawError> {
    let mut v = Vec::with_capacity(count);
    for i in 0..count {
        let o = at + 12 * i;
        let p = Vec3::new(f32_at(b, o), f32_at(b, o + 4), f32_at(b, o + 8));
        if !p.is_finite() {
            return Err(err(
                path,
                format!("{what} {i} (at byte {o}) is not finite: {p}"),
            ));
        }
        v.push(p);
    }
    Ok(v)
}

/// Expected total size of a file with a `header`-byte header and `items` of `item` bytes;
/// `None` when it overflows.
fn expected_len(header: u64, items: u64, item: u64) -> Option<u64> {
    items.checked_mul(item)?.checked_add(header)
}

fn check_len(path: &Path, got: usize, want: Option<u64>, what: &str) -> Result<(), RawError> {
    match want {
        Some(w) if w == got as u64 => Ok(()),
        Some(w) if w > got as u64 => Err(err(
            path,
            format!("truncated: {what} need {w} bytes, the file has {got}"),
        )),
        Some(w) => Err(err(
            path,
            format!(
                "{} unexpected bytes after {what} ({w} bytes expected)",
                got as u64 - w
            ),
        )),
        None => Err(err(path, format!("counts too large: {what}"))),
    }
}

/// Parses a `.mesh` from bytes (`path` only names it in errors).
pub fn parse_mesh(path: &Path, b: &[u8]) -> Result<RawMesh, RawError> {
    if b.len() < 8 {
        return Err(err(
            path,
            format!(
                "truncated: expected an 8-byte header (u32 vertex count, u32 triangle count), the file has {} bytes",
                b.len()
            ),
        ));
    }
    let nv = u32_at(b, 0) as u64;
    let nt = u32_at(b, 4) as u64;
    let want = expected_len(8, nv, 12).and_then(|n| n.checked_add(nt.checked_mul(12)?));
    check_len(
        path,
        b.len(),
        want,
        &format!("{nv} vertices (12 bytes each) and {nt} triangles (12 bytes each)"),
    )?;
    let (nv, nt) = (nv as usize, nt as usize);
    let positions = vec3s(path, b, 8, nv, "vertex")?;
    let at = 8 + 12 * nv;
    let mut indices = Vec::with_capacity(3 * nt);
    for i in 0..3 * nt {
        let v = u32_at(b, at + 4 * i);
        if v as usize >= nv {
            return Err(err(
                path,
                format!(
                    "triangle {} has vertex index {v}, out of range (the mesh has {nv} vertices)",
                    i / 3
                ),
            ));
        }
        indices.push(v);
    }
    Ok(RawMesh { positions, indices })
}

/// Parses a `.rays` batch from bytes. Zero directions are rejected (they have no hit).
pub fn parse_rays(path: &Path, b: &[u8]) -> Result<RawRays, RawError> {
    if b.len() < 4 {
        return Err(err(
            path,
            format!(
                "truncated: expected a 4-byte header (u32 ray count), the file has {} bytes",
                b.len()
            ),
        ));
    }
    let n = u32_at(b, 0) as u64;
    check_len(
        path,
        b.len(),
        expected_len(4, n, 24),
        &format!("{n} rays (24 bytes each)"),
    )?;
    let n = n as usize;
    let origins = vec3s(path, b, 4, n, "ray origin")?;
    let directions = vec3s(path, b, 4 + 12 * n, n, "ray direction")?;
    if let Some(i) = directions.iter().position(|d| *d == Vec3::ZERO) {
        return Err(err(path, format!("ray {i} has a zero direction")));
    }
    Ok(RawRays {
        origins,
        directions,
    })
}

fn read(path: &Path) -> Result<Vec<u8>, RawError> {
    std::fs::read(path).map_err(|e| err(path, format!("cannot read: {e}")))
}

/// Reads a `.mesh` file.
pub fn read_mesh(path: &Path) -> Result<RawMesh, RawError> {
    parse_mesh(path, &read(path)?)
}

/// Reads a `.rays` file.
pub fn read_rays(path: &Path) -> Result<RawRays, RawError> {
    parse_rays(path, &read(path)?)
}

/// Encodes a mesh in the `.mesh` format (for tests and tools).
pub fn encode_mesh(m: &RawMesh) -> Vec<u8> {
    let mut b = Vec::with_capacity(8 + 12 * m.positions.len() + 4 * m.indices.len());
    b.extend((m.positions.len() as u32).to_le_bytes());
    b.extend(((m.indices.len() / 3) as u32).to_le_bytes());
    for p in &m.positions {
        for c in p.to_array() {
            b.extend(c.to_le_bytes());
        }
    }
    for i in &m.indices {
        b.extend(i.to_le_bytes());
    }
    b
}

/// Encodes a ray batch in the `.rays` format.
pub fn encode_rays(r: &RawRays) -> Vec<u8> {
    let mut b = Vec::with_capacity(4 + 24 * r.origins.len());
    b.extend((r.origins.len() as u32).to_le_bytes());
    for v in r.origins.iter().chain(&r.directions) {
        for c in v.to_array() {
            b.extend(c.to_le_bytes());
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad() -> RawMesh {
        // Two triangles forming the unit square in the z = 2 plane.
        RawMesh {
            positions: vec![
                Vec3::new(0.0, 0.0, 2.0),
                Vec3::new(1.0, 0.0, 2.0),
                Vec3::new(1.0, 1.0, 2.0),
                Vec3::new(0.0, 1.0, 2.0),
            ],
            indices: vec![0, 1, 2, 0, 2, 3],
        }
    }

    #[test]
    fn round_trip_and_exact_bytes() {
        let m = quad();
        let b = encode_mesh(&m);
        assert_eq!(b.len(), 8 + 4 * 12 + 6 * 4);
        assert_eq!(&b[..8], &[4, 0, 0, 0, 2, 0, 0, 0]);
        // 1.0f32 little-endian at vertex 1's x.
        assert_eq!(&b[8 + 12..8 + 16], &[0x00, 0x00, 0x80, 0x3f]);
        assert_eq!(parse_mesh(Path::new("q.mesh"), &b).unwrap(), m);
        let r = RawRays {
            origins: vec![Vec3::ZERO, Vec3::ONE],
            directions: vec![Vec3::Z, -Vec3::X],
        };
        let rb = encode_rays(&r);
        assert_eq!(rb.len(), 4 + 2 * 24);
        assert_eq!(parse_rays(Path::new("r.rays"), &rb).unwrap(), r);
    }

    fn mesh_err(b: &[u8]) -> String {
        parse_mesh(Path::new("bad.mesh"), b)
            .unwrap_err()
            .to_string()
    }
    fn rays_err(b: &[u8]) -> String {
        parse_rays(Path::new("bad.rays"), b)
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn truncated_and_overlong_files_are_errors() {
        let b = encode_mesh(&quad());
        for cut in [0, 3, 7, 8, 20, b.len() - 1] {
            let e = mesh_err(&b[..cut]);
            assert!(e.starts_with("bad.mesh: truncated"), "{cut}: {e}");
        }
        let mut long = b.clone();
        long.push(0);
        assert!(mesh_err(&long).contains("1 unexpected bytes"));
        let r = encode_rays(&RawRays {
            origins: vec![Vec3::ZERO],
            directions: vec![Vec3::Z],
        });
        for cut in [0, 2, 4, 27] {
            let e = rays_err(&r[..cut]);
            assert!(e.starts_with("bad.rays: truncated"), "{cut}: {e}");
        }
    }

    #[test]
    fn huge_counts_do_not_allocate_or_panic() {
        let mut b = vec![0xff; 8];
        b.extend([0; 16]);
        let e = mesh_err(&b);
        assert!(e.contains("truncated"), "{e}");
        let e = rays_err(&[0xff, 0xff, 0xff, 0xff, 1, 2, 3]);
        assert!(e.contains("truncated"), "{e}");
    }

    #[test]
    fn bad_indices_and_values_are_errors() {
        let mut m = quad();
        m.indices[4] = 4;
        let e = mesh_err(&encode_mesh(&m));
        assert!(
            e.contains("triangle 1 has vertex index 4, out of range"),
            "{e}"
        );
        let mut m = quad();
        m.positions[2].y = f32::NAN;
        let e = mesh_err(&encode_mesh(&m));
        assert!(e.contains("vertex 2") && e.contains("not finite"), "{e}");
        let e = rays_err(&encode_rays(&RawRays {
            origins: vec![Vec3::ZERO, Vec3::new(0.0, f32::INFINITY, 0.0)],
            directions: vec![Vec3::Z, Vec3::Z],
        }));
        assert!(e.contains("ray origin 1"), "{e}");
        let e = rays_err(&encode_rays(&RawRays {
            origins: vec![Vec3::ZERO],
            directions: vec![Vec3::ZERO],
        }));
        assert!(e.contains("ray 0 has a zero direction"), "{e}");
    }

    #[test]
    fn missing_file_names_it() {
        let e = read_mesh(Path::new("/nonexistent/x.mesh"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("/nonexistent/x.mesh: cannot read"), "{e}");
    }
}
