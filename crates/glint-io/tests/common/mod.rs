//! Helpers shared by several integration tests (each test file that needs them declares
//! `mod common;`; not every file uses every item).
#![allow(dead_code)]

/// Marsaglia's xorshift64: a tiny deterministic generator for mutation-based fuzzing.
pub struct XorShift(pub u64);

impl XorShift {
    pub fn next(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// An ASCII PLY with one quad (v0 v1 v2 v3) and one triangle (v1 v4 v2).
pub const QUAD_AND_TRIANGLE_PLY: &str = "ply
format ascii 1.0
element vertex 5
property float x
property float y
property float z
element face 2
property list uchar int vertex_indices
end_header
0 0 0
1 0 0
1 1 0
0 1 0
2 0 0
4 0 1 2 3
3 1 4 2
";

/// The binary buffer of a unit quad in z = 0 facing +z, as glTF accessors read it:
/// positions (0, 0, 0) (1, 0, 0) (1, 1, 0) (0, 1, 0) at byte 0, normals +z at 48, uvs
/// (x, 1 − y) in glTF's convention (v down the image) at 96, u16 indices [0 1 2 0 2 3] at
/// 128; 140 bytes.
pub fn quad_gltf_buffer() -> Vec<u8> {
    let pos: [[f32; 3]; 4] = [[0., 0., 0.], [1., 0., 0.], [1., 1., 0.], [0., 1., 0.]];
    let uv: [[f32; 2]; 4] = [[0., 1.], [1., 1.], [1., 0.], [0., 0.]];
    let idx: [u16; 6] = [0, 1, 2, 0, 2, 3];
    let mut bin = Vec::new();
    for p in pos {
        for c in p {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    for _ in 0..4 {
        for c in [0f32, 0., 1.] {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    for t in uv {
        for c in t {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    for i in idx {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    assert_eq!(bin.len(), 140);
    bin
}
