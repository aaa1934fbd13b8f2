//! VTK XML unstructured grids (.vtu) of particles as vertex cells, through vtkio, and the
//! ParaView collection (.pvd) that strings them into a time series.

use crate::sim::Particles;
use std::path::Path;
use vtkio::model::*;

/// Write the particles as a .vtu file (atomically: temporary name, then rename).
pub fn write_vtu(path: &Path, p: &Particles, time: f64) -> Result<(), String> {
    let n = p.len();
    let order = p.index_of_ids();
    let idx = |k: usize| order[k] as usize;
    let mut points = Vec::with_capacity(3 * n);
    for k in 0..n {
        let x = p.x[idx(k)];
        points.extend_from_slice(&[x.x, x.y, x.z]);
    }
    let scalar = |name: &str, f: &dyn Fn(usize) -> f64| {
        Attribute::scalars(name, 1).with_data((0..n).map(|k| f(idx(k))).collect::<Vec<f64>>())
    };
    let vector = |name: &str, f: &dyn Fn(usize) -> glam::DVec3| {
        let mut v = Vec::with_capacity(3 * n);
        for k in 0..n {
            let a = f(idx(k));
            v.extend_from_slice(&[a.x, a.y, a.z]);
        }
        Attribute::vectors(name).with_data(v)
    };
    let attrs = vec![
        vector("velocity_m_s", &|i| p.v[i]),
        scalar("density_kg_m3", &|i| p.rho[i]),
        scalar("pressure_Pa", &|i| p.p[i]),
        scalar("von_mises_Pa", &|i| p.von_mises(i)),
        scalar("plastic_strain", &|i| p.eps_p[i]),
        scalar("plastic_strain_rate_1_s", &|i| p.eps_p_rate[i]),
        scalar("temperature_K", &|i| p.temp[i]),
        scalar("damage", &|i| p.damage[i]),
        scalar("id", &|i| p.id[i] as f64),
    ];
    write_points(path, points, attrs, time)
}

/// Write a kept frame (the workbench's timeline) as a .vtu: its positions and fields.
pub fn write_frame_vtu(path: &Path, f: &crate::io::Frame) -> Result<(), String> {
    let points = f
        .positions
        .iter()
        .flat_map(|x| x.map(|c| c as f64))
        .collect();
    let attrs = crate::io::FIELDS
        .iter()
        .zip(&f.values)
        .map(|(name, v)| {
            Attribute::scalars(*name, 1)
                .with_data(v.iter().map(|&x| x as f64).collect::<Vec<f64>>())
        })
        .collect();
    write_points(path, points, attrs, f.time)
}

fn write_points(
    path: &Path,
    points: Vec<f64>,
    attrs: Vec<Attribute>,
    time: f64,
) -> Result<(), String> {
    let n = points.len() / 3;
    let vtk = Vtk {
        version: Version::new((1, 0)),
        title: format!("swarf particles t = {time:e} s"),
        byte_order: ByteOrder::LittleEndian,
        file_path: None,
        data: DataSet::inline(UnstructuredGridPiece {
            points: IOBuffer::F64(points),
            cells: Cells {
                cell_verts: VertexNumbers::XML {
                    connectivity: (0..n as u64).collect(),
                    offsets: (1..=n as u64).collect(),
                },
                types: vec![CellType::Vertex; n],
            },
            data: Attributes {
                point: attrs,
                cell: Vec::new(),
            },
        }),
    };
    // Encode in memory, then write atomically: a full disk is an I/O error with its own
    // words, and no temporary file is left behind.
    let mut xml = Vec::new();
    vtk.write_xml(&mut xml)
        .map_err(|e| format!("{}: cannot encode VTK: {e}", path.display()))?;
    crate::io::RunDir::write_atomic(path, &xml).map_err(|e| {
        format!(
            "{}: cannot write: {}",
            path.display(),
            crate::io::io_message(&e)
        )
    })
}

/// Write a ParaView .pvd collection listing (time, file) pairs.
pub fn write_pvd(path: &Path, entries: &[(f64, String)]) -> std::io::Result<()> {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for (t, f) in entries {
        s.push_str(&format!(
            "    <DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{f}\"/>\n"
        ));
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    crate::io::RunDir::write_atomic(path, s.as_bytes())
}
