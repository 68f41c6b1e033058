//! PLY mesh reader (ASCII, binary little and big endian, optionally gzip-compressed as
//! `.ply.gz`) producing triangles and quads.
//!
//! Vertex `x y z` are required; `nx ny nz` and one of `u v` / `s t` / `texture_u texture_v` /
//! `texture_s texture_t` are optional (all-or-nothing per set). Faces come from the list
//! `vertex_indices` (or `vertex_index`). [`read_ply_mesh`] keeps quads as bilinear patches
//! like pbrt-v4's `TriQuadMesh::ReadPLY` (a quad v0 v1 v2 v3 becomes the patch p00 = v0,
//! p10 = v1, p01 = v3, p11 = v2); [`read_ply`] splits them into two triangles as pbrt-v4's
//! `ConvertToOnlyTriangles` (`v0 v1 v2`, `v0 v2 v3`). Larger polygons are fan-triangulated.
//! Other properties and elements are ignored. Malformed input gives an error naming the file.

use crate::error::SceneError;
use glam::{Vec2, Vec3};
use glint::desc::TriangleMeshDesc;
use ply_rs_bw::parser::{Parser, Reader};
use ply_rs_bw::ply::{BeginList, Property, PropertyAccess, PropertyAccessResult};
use std::io::BufReader;
use std::path::Path;

#[derive(Default)]
struct Vertex {
    p: [f32; 3],
    n: [f32; 3],
    uv: [f32; 2],
}

impl Vertex {
    fn set(&mut self, name: &str, v: f32) -> PropertyAccessResult {
        match name {
            "x" => self.p[0] = v,
            "y" => self.p[1] = v,
            "z" => self.p[2] = v,
            "nx" => self.n[0] = v,
            "ny" => self.n[1] = v,
            "nz" => self.n[2] = v,
            "u" | "s" | "texture_u" | "texture_s" => self.uv[0] = v,
            "v" | "t" | "texture_v" | "texture_t" => self.uv[1] = v,
            _ => return PropertyAccessResult::Ignored,
        }
        PropertyAccessResult::Set
    }
}

impl PropertyAccess for Vertex {
    fn new() -> Self {
        Vertex::default()
    }
    fn set_property(&mut self, name: &str, property: Property) -> PropertyAccessResult {
        match property.to_f32_lossy() {
            Some(v) => self.set(name, v),
            None => PropertyAccessResult::Ignored,
        }
    }
    fn set_float(&mut self, name: &str, v: f32) -> PropertyAccessResult {
        self.set(name, v)
    }
    fn set_double(&mut self, name: &str, v: f64) -> PropertyAccessResult {
        self.set(name, v as f32)
    }
}

#[derive(Default)]
struct Face {
    i32s: Vec<i32>,
    u32s: Vec<u32>,
    other: Vec<i64>,
    /// 0: none, 1: i32s, 2: u32s, 3: other.
    which: u8,
}

fn is_index_list(name: &str) -> bool {
    name == "vertex_indices" || name == "vertex_index"
}

impl Face {
    fn indices(&self) -> Vec<i64> {
        match self.which {
            1 => self.i32s.iter().map(|&i| i as i64).collect(),
            2 => self.u32s.iter().map(|&i| i as i64).collect(),
            3 => self.other.clone(),
            _ => Vec::new(),
        }
    }
}

impl PropertyAccess for Face {
    fn new() -> Self {
        Face::default()
    }
    fn set_property(&mut self, name: &str, property: Property) -> PropertyAccessResult {
        if !is_index_list(name) {
            return PropertyAccessResult::Ignored;
        }
        let v: Vec<i64> = match property {
            Property::ListChar(v) => v.into_iter().map(i64::from).collect(),
            Property::ListUChar(v) => v.into_iter().map(i64::from).collect(),
            Property::ListShort(v) => v.into_iter().map(i64::from).collect(),
            Property::ListUShort(v) => v.into_iter().map(i64::from).collect(),
            Property::ListInt(v) => v.into_iter().map(i64::from).collect(),
            Property::ListUInt(v) => v.into_iter().map(i64::from).collect(),
            _ => return PropertyAccessResult::UnsupportedType,
        };
        self.other = v;
        self.which = 3;
        PropertyAccessResult::Set
    }
    fn begin_list_int(&mut self, name: &str, _len: usize) -> BeginList<'_, i32> {
        if is_index_list(name) {
            self.which = 1;
            BeginList::Fill(&mut self.i32s)
        } else {
            BeginList::UseSetter
        }
    }
    fn begin_list_uint(&mut self, name: &str, _len: usize) -> BeginList<'_, u32> {
        if is_index_list(name) {
            self.which = 2;
            BeginList::Fill(&mut self.u32s)
        } else {
            BeginList::UseSetter
        }
    }
}

/// Any other element: read and dropped.
struct Ignored;

impl PropertyAccess for Ignored {
    fn new() -> Self {
        Ignored
    }
}

/// A PLY mesh with its triangles and its quads (as bilinear patches, p00 p10 p01 p11).
#[derive(Clone, Debug, Default)]
pub struct PlyMesh {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub uvs: Vec<Vec2>,
    pub tri_indices: Vec<u32>,
    pub quad_indices: Vec<u32>,
}

impl PlyMesh {
    /// The triangles, with every quad split in two (pbrt-v4 `ConvertToOnlyTriangles`).
    pub fn into_triangles(self) -> TriangleMeshDesc {
        let mut indices = self.tri_indices;
        for q in self.quad_indices.chunks_exact(4) {
            indices.extend_from_slice(&[q[0], q[1], q[3], q[0], q[3], q[2]]);
        }
        TriangleMeshDesc {
            tangents: Vec::new(),
            positions: self.positions,
            normals: self.normals,
            uvs: self.uvs,
            indices,
        }
    }
}

/// Reads a PLY file into an indexed triangle mesh (quads split into triangles).
pub fn read_ply(path: &Path) -> Result<TriangleMeshDesc, SceneError> {
    read_ply_mesh(path).map(PlyMesh::into_triangles)
}

/// Reads a PLY file (or a gzip-compressed one) keeping its quads.
pub fn read_ply_mesh(path: &Path) -> Result<PlyMesh, SceneError> {
    let fail = |msg: String| SceneError::file(path, msg);
    let mut bytes = std::fs::read(path).map_err(|e| fail(format!("cannot open PLY file: {e}")))?;
    if bytes.starts_with(&[0x1f, 0x8b]) {
        let mut out = Vec::new();
        std::io::Read::read_to_end(&mut flate2::read::GzDecoder::new(&bytes[..]), &mut out)
            .map_err(|e| {
                fail(format!(
                    "cannot decompress the gzip-compressed PLY file: {e}"
                ))
            })?;
        bytes = out;
    }
    let mut reader = Reader::new(BufReader::new(std::io::Cursor::new(bytes)));
    // ply-rs-bw should not panic, but user input must never take the renderer down.
    let result =
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| read_ply_from(&mut reader)));
    match result {
        Ok(r) => r.map_err(fail),
        Err(_) => Err(fail("malformed PLY file (the PLY parser panicked)".into())),
    }
}

fn read_ply_from<R: std::io::BufRead>(reader: &mut Reader<R>) -> Result<PlyMesh, String> {
    let vparser = Parser::<Vertex>::new();
    let fparser = Parser::<Face>::new();
    let iparser = Parser::<Ignored>::new();
    let header = vparser
        .read_header(reader)
        .map_err(|e| format!("malformed PLY header: {e}"))?;

    let mut vertices: Option<Vec<Vertex>> = None;
    let mut faces: Option<Vec<Face>> = None;
    let mut has = [false; 3]; // position, normal, uv
    for (_, element) in &header.elements {
        let ctx = |e: ply_rs_bw::parser::ParseError| {
            format!("malformed PLY data in element \"{}\": {e}", element.name)
        };
        match element.name.as_str() {
            "vertex" if vertices.is_none() => {
                let names: Vec<&str> = element.properties.iter().map(|(k, _)| k.as_str()).collect();
                let all = |ns: &[&str]| ns.iter().all(|n| names.contains(n));
                if !all(&["x", "y", "z"]) {
                    return Err("PLY vertex element lacks x, y and z properties".into());
                }
                has[0] = true;
                has[1] = all(&["nx", "ny", "nz"]);
                has[2] = all(&["u", "v"])
                    || all(&["s", "t"])
                    || all(&["texture_u", "texture_v"])
                    || all(&["texture_s", "texture_t"]);
                vertices = Some(
                    vparser
                        .read_payload_for_element(reader, element, &header)
                        .map_err(ctx)?,
                );
            }
            "face" if faces.is_none() => {
                faces = Some(
                    fparser
                        .read_payload_for_element(reader, element, &header)
                        .map_err(ctx)?,
                );
            }
            _ => {
                iparser
                    .read_payload_for_element(reader, element, &header)
                    .map_err(ctx)?;
            }
        }
    }
    let vertices = vertices.ok_or("PLY file has no vertex element")?;
    let faces = faces.ok_or("PLY file has no face element")?;
    let n = vertices.len();
    if n > u32::MAX as usize {
        return Err(format!("PLY file has too many vertices ({n})"));
    }

    let mut mesh = PlyMesh {
        positions: Vec::with_capacity(n),
        normals: Vec::with_capacity(if has[1] { n } else { 0 }),
        uvs: Vec::with_capacity(if has[2] { n } else { 0 }),
        tri_indices: Vec::with_capacity(faces.len().min(1 << 24) * 3),
        quad_indices: Vec::new(),
    };
    for (i, v) in vertices.iter().enumerate() {
        let p = Vec3::from_array(v.p);
        if !p.is_finite() {
            return Err(format!("vertex {i} has a non-finite position {p}"));
        }
        mesh.positions.push(p);
        if has[1] {
            mesh.normals.push(Vec3::from_array(v.n));
        }
        if has[2] {
            mesh.uvs.push(Vec2::from_array(v.uv));
        }
    }
    for (fi, f) in faces.iter().enumerate() {
        let idx = f.indices();
        if idx.is_empty() {
            if f.which == 0 {
                return Err(format!(
                    "face {fi} has no \"vertex_indices\" (or \"vertex_index\") list"
                ));
            }
            continue;
        }
        if idx.len() < 3 {
            return Err(format!("face {fi} has only {} vertices", idx.len()));
        }
        for &i in &idx {
            if i < 0 || i as usize >= n {
                return Err(format!(
                    "face {fi} has vertex index {i} out of range (the file has {n} vertices)"
                ));
            }
        }
        if idx.len() == 4 {
            let q = [idx[0], idx[1], idx[3], idx[2]].map(|i| i as u32);
            mesh.quad_indices.extend_from_slice(&q);
            continue;
        }
        for k in 1..idx.len() - 1 {
            mesh.tri_indices.push(idx[0] as u32);
            mesh.tri_indices.push(idx[k] as u32);
            mesh.tri_indices.push(idx[k + 1] as u32);
        }
    }
    Ok(mesh)
}
