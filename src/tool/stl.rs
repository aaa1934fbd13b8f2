//! STL tool meshes through stl_io.

use super::mesh::TriMesh;
use glam::DVec3;
use std::collections::HashMap;
use std::path::Path;

/// Read an STL file (ASCII or binary), scale its coordinates to metres and weld duplicate vertices.
pub fn load_stl(path: &Path, scale: f64, query_radius: f64) -> Result<TriMesh, String> {
    let mut f =
        std::fs::File::open(path).map_err(|e| format!("{}: cannot open: {e}", path.display()))?;
    let mesh = stl_io::read_stl(&mut f)
        .map_err(|e| format!("{}: not a readable STL file: {e}", path.display()))?;
    let mut index: HashMap<[u64; 3], u32> = HashMap::new();
    let mut vertices = Vec::new();
    let mut remap = Vec::with_capacity(mesh.vertices.len());
    for v in &mesh.vertices {
        let p = DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64) * scale;
        let key = [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
        let id = *index.entry(key).or_insert_with(|| {
            vertices.push(p);
            (vertices.len() - 1) as u32
        });
        remap.push(id);
    }
    let triangles: Vec<[u32; 3]> = mesh
        .faces
        .iter()
        .map(|f| {
            [
                remap[f.vertices[0]],
                remap[f.vertices[1]],
                remap[f.vertices[2]],
            ]
        })
        .collect();
    TriMesh::new(vertices, triangles, query_radius)
        .map_err(|e| format!("{}: unusable as a tool: {e}", path.display()))
}

/// Write a triangle mesh as binary STL (coordinates in metres), atomically: a temporary name,
/// then a rename.
pub fn write_stl(path: &Path, vertices: &[DVec3], triangles: &[[u32; 3]]) -> Result<(), String> {
    let tris: Vec<stl_io::Triangle> = triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|k| vertices[k as usize]);
            let n = (b - a).cross(c - a).normalize_or_zero().as_vec3();
            let v = |p: DVec3| stl_io::Vertex::new(p.as_vec3().to_array());
            stl_io::Triangle {
                normal: stl_io::Normal::new(n.to_array()),
                vertices: [v(a), v(b), v(c)],
            }
        })
        .collect();
    let tmp = path.with_extension("stl.partial");
    let mut f = std::fs::File::create(&tmp).map_err(|e| format!("{}: {e}", tmp.display()))?;
    stl_io::write_stl(&mut f, tris.iter()).map_err(|e| format!("{}: {e}", path.display()))?;
    drop(f);
    std::fs::rename(&tmp, path).map_err(|e| format!("{}: {e}", path.display()))
}
