//! The snapshot store: a compact binary file of frames the workbench scrubs through.
//!
//! Layout (little endian): magic `SWARFSNP`, u32 version, u32 particle count, u32 field
//! count, then each field name as u16 length + UTF-8; then frames, each: f64 time, u64 step,
//! f32 x 3N positions, then f32 x N per field, particles in id order. Every frame has the
//! same size, so frame k sits at a known offset and a reader seeks straight to it.

use crate::sim::Particles;
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::Path;

pub const FIELDS: &[&str] = &[
    "von_mises_Pa",
    "plastic_strain",
    "plastic_strain_rate_1_s",
    "temperature_K",
    "pressure_Pa",
    "damage",
    "speed_m_s",
];

const MAGIC: &[u8; 8] = b"SWARFSNP";

pub struct SnapshotWriter {
    w: std::io::BufWriter<std::fs::File>,
    n: usize,
}

impl SnapshotWriter {
    pub fn create(path: &Path, n: usize) -> std::io::Result<Self> {
        let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
        w.write_all(MAGIC)?;
        w.write_all(&1u32.to_le_bytes())?;
        w.write_all(&(n as u32).to_le_bytes())?;
        w.write_all(&(FIELDS.len() as u32).to_le_bytes())?;
        for f in FIELDS {
            w.write_all(&(f.len() as u16).to_le_bytes())?;
            w.write_all(f.as_bytes())?;
        }
        Ok(SnapshotWriter { w, n })
    }

    /// Flush the last frames, reporting an error that dropping the writer would hide.
    pub fn finish(mut self) -> std::io::Result<()> {
        self.w.flush()
    }

    pub fn frame(&mut self, p: &Particles, time: f64, step: u64) -> std::io::Result<()> {
        self.write_frame(&Frame::from_particles(p, time, step))
    }

    /// Append a frame (positions and every field of [`FIELDS`], particles in id order).
    pub fn write_frame(&mut self, f: &Frame) -> std::io::Result<()> {
        assert_eq!(
            f.positions.len(),
            self.n,
            "particle count is fixed for a run"
        );
        self.w.write_all(&f.time.to_le_bytes())?;
        self.w.write_all(&f.step.to_le_bytes())?;
        let mut buf = Vec::with_capacity(12 * self.n);
        for x in &f.positions {
            for c in x {
                buf.extend_from_slice(&c.to_le_bytes());
            }
        }
        self.w.write_all(&buf)?;
        for values in &f.values {
            buf.clear();
            for v in values {
                buf.extend_from_slice(&v.to_le_bytes());
            }
            self.w.write_all(&buf)?;
        }
        self.w.flush()
    }
}

/// One frame read back.
#[derive(Debug, Clone)]
pub struct Frame {
    pub time: f64,
    pub step: u64,
    pub positions: Vec<[f32; 3]>,
    /// One vector per entry of `fields`.
    pub values: Vec<Vec<f32>>,
}

pub struct SnapshotReader {
    file: std::fs::File,
    pub particles: usize,
    pub fields: Vec<String>,
    header: u64,
    pub frames: usize,
}

/// Field `field` (an index into [`FIELDS`]) of particle `i` (storage index), in SI units.
pub fn field_value(p: &Particles, i: usize, field: usize) -> f64 {
    match field {
        0 => p.von_mises(i),
        1 => p.eps_p[i],
        2 => p.eps_p_rate[i],
        3 => p.temp[i],
        4 => p.p[i],
        5 => p.damage[i],
        _ => p.v[i].length(),
    }
}

impl Frame {
    /// The compact frame of a particle state: f32 positions and fields, in id order.
    pub fn from_particles(p: &Particles, time: f64, step: u64) -> Frame {
        let order = p.index_of_ids();
        let positions = order
            .iter()
            .map(|&i| {
                let x = p.x[i as usize];
                [x.x as f32, x.y as f32, x.z as f32]
            })
            .collect();
        let values = (0..FIELDS.len())
            .map(|f| {
                order
                    .iter()
                    .map(|&i| field_value(p, i as usize, f) as f32)
                    .collect()
            })
            .collect();
        Frame {
            time,
            step,
            positions,
            values,
        }
    }

    /// Bytes this frame holds in memory.
    pub fn bytes(&self) -> usize {
        16 + 12 * self.positions.len() + self.values.iter().map(|v| 4 * v.len()).sum::<usize>()
    }
}

impl SnapshotReader {
    pub fn open(path: &Path) -> Result<Self, String> {
        let err = |m: &str| format!("{}: {m}", path.display());
        let mut file = std::fs::File::open(path).map_err(|e| err(&e.to_string()))?;
        let len = file.metadata().map_err(|e| err(&e.to_string()))?.len();
        let mut head = [0u8; 20];
        file.read_exact(&mut head)
            .map_err(|_| err("too short for a snapshot store"))?;
        if &head[..8] != MAGIC {
            return Err(err("not a swarf snapshot store (bad magic)"));
        }
        let particles = u32::from_le_bytes(head[12..16].try_into().unwrap()) as usize;
        let nf = u32::from_le_bytes(head[16..20].try_into().unwrap()) as usize;
        if nf > 64 {
            return Err(err("corrupt header: field count"));
        }
        let mut fields = Vec::new();
        let mut header = 20u64;
        for _ in 0..nf {
            let mut l = [0u8; 2];
            file.read_exact(&mut l)
                .map_err(|_| err("truncated header"))?;
            let l = u16::from_le_bytes(l) as usize;
            let mut name = vec![0u8; l];
            file.read_exact(&mut name)
                .map_err(|_| err("truncated header"))?;
            fields.push(String::from_utf8(name).map_err(|_| err("corrupt field name"))?);
            header += 2 + l as u64;
        }
        let frame = Self::frame_size(particles, nf);
        let frames = ((len - header) / frame) as usize;
        Ok(SnapshotReader {
            file,
            particles,
            fields,
            header,
            frames,
        })
    }

    fn frame_size(n: usize, nf: usize) -> u64 {
        16 + 12 * n as u64 + 4 * (n * nf) as u64
    }

    pub fn read(&mut self, k: usize) -> Result<Frame, String> {
        if k >= self.frames {
            return Err(format!("frame {k} out of range (0..{})", self.frames));
        }
        let (n, nf) = (self.particles, self.fields.len());
        let off = self.header + k as u64 * Self::frame_size(n, nf);
        self.file
            .seek(SeekFrom::Start(off))
            .map_err(|e| e.to_string())?;
        let mut buf = vec![0u8; Self::frame_size(n, nf) as usize];
        self.file.read_exact(&mut buf).map_err(|e| e.to_string())?;
        let f32s = |b: &[u8]| -> Vec<f32> {
            b.chunks_exact(4)
                .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
                .collect()
        };
        let time = f64::from_le_bytes(buf[0..8].try_into().unwrap());
        let step = u64::from_le_bytes(buf[8..16].try_into().unwrap());
        let pos = f32s(&buf[16..16 + 12 * n]);
        let positions = pos.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        let mut values = Vec::new();
        for f in 0..nf {
            let s = 16 + 12 * n + 4 * n * f;
            values.push(f32s(&buf[s..s + 4 * n]));
        }
        Ok(Frame {
            time,
            step,
            positions,
            values,
        })
    }
}
