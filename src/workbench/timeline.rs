//! Frames kept as a run goes, for scrubbing without re-simulating: the newest frames stay in
//! memory within a budget, older ones spill to a snapshot-store file on disk and are read back
//! when the slider reaches them.

use crate::io::{Frame, SnapshotReader, SnapshotWriter};
use crate::sim::Particles;
use std::path::{Path, PathBuf};

enum Slot {
    Memory(Frame),
    /// Index of the frame in the spill file.
    Disk(usize),
}

pub struct Timeline {
    budget: usize,
    slots: Vec<Slot>,
    in_memory: usize,
    spill_path: PathBuf,
    writer: Option<SnapshotWriter>,
    reader: Option<SnapshotReader>,
    spilled: usize,
    particles: usize,
}

impl Timeline {
    /// `budget` bytes of frames in memory; spilled frames go to `spill_path`.
    pub fn new(budget: usize, spill_path: &Path) -> Self {
        Timeline {
            budget,
            slots: Vec::new(),
            in_memory: 0,
            spill_path: spill_path.to_path_buf(),
            writer: None,
            reader: None,
            spilled: 0,
            particles: 0,
        }
    }

    pub fn len(&self) -> usize {
        self.slots.len()
    }

    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// The memory budget for frames (bytes).
    pub fn budget(&self) -> usize {
        self.budget
    }

    /// Change the memory budget; frames beyond it spill at the next push.
    pub fn set_budget(&mut self, bytes: usize) {
        self.budget = bytes;
    }

    /// Bytes of frames held in memory now.
    pub fn memory_bytes(&self) -> usize {
        self.in_memory
    }

    /// Frames spilled to disk so far.
    pub fn spilled(&self) -> usize {
        self.spilled
    }

    /// Keep the current state as the next frame.
    pub fn push(&mut self, p: &Particles, time: f64, step: u64) -> std::io::Result<()> {
        self.push_frame(Frame::from_particles(p, time, step))
    }

    /// Keep a frame (the workbench's worker sends them ready-made).
    pub fn push_frame(&mut self, frame: Frame) -> std::io::Result<()> {
        self.particles = frame.positions.len();
        self.in_memory += frame.bytes();
        self.slots.push(Slot::Memory(frame));
        // Spill the oldest frames in memory until the budget holds (the newest always stays).
        let mut k = 0;
        while self.in_memory > self.budget && k + 1 < self.slots.len() {
            if let Slot::Memory(_) = self.slots[k] {
                let Slot::Memory(f) =
                    std::mem::replace(&mut self.slots[k], Slot::Disk(self.spilled))
                else {
                    unreachable!()
                };
                if self.writer.is_none() {
                    self.writer = Some(SnapshotWriter::create(&self.spill_path, self.particles)?);
                }
                self.writer.as_mut().unwrap().write_frame(&f)?;
                self.in_memory -= f.bytes();
                self.spilled += 1;
            }
            k += 1;
        }
        Ok(())
    }

    /// Frame `k` (0 = first kept), from memory or from the spill file.
    pub fn frame(&mut self, k: usize) -> Result<Frame, String> {
        match self.slots.get(k) {
            None => Err(format!("frame {k} out of range (0..{})", self.slots.len())),
            Some(Slot::Memory(f)) => Ok(f.clone()),
            Some(Slot::Disk(d)) => {
                let d = *d;
                if self.reader.as_ref().is_none_or(|r| d >= r.frames) {
                    self.reader = Some(SnapshotReader::open(&self.spill_path)?);
                }
                self.reader.as_mut().unwrap().read(d)
            }
        }
    }

    /// Index of the last frame at or before time `t` (s).
    pub fn index_at(&mut self, t: f64) -> Option<usize> {
        let mut best = None;
        for k in 0..self.slots.len() {
            let time = match &self.slots[k] {
                Slot::Memory(f) => f.time,
                Slot::Disk(_) => self.frame(k).ok()?.time,
            };
            if time <= t {
                best = Some(k);
            } else {
                break;
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::flags;
    use glam::DVec3;

    fn state(n: usize, shift: f64) -> Particles {
        let mut p = Particles::default();
        for i in 0..n {
            p.push(
                0,
                DVec3::new(i as f64 + shift, 0.0, 0.0),
                DVec3::ZERO,
                1.0,
                1.0,
                300.0 + shift,
                flags::FIX_Z,
            );
        }
        p
    }

    #[test]
    fn frames_spill_to_disk_within_the_budget_and_read_back() {
        let dir = crate::io::scratch_dir::ScratchDir::new("timeline");
        let frame_bytes = Frame::from_particles(&state(100, 0.0), 0.0, 0).bytes();
        let mut tl = Timeline::new(3 * frame_bytes, &dir.join("spill.swarfsnap"));
        for k in 0..10 {
            tl.push(&state(100, k as f64), k as f64 * 1e-9, k).unwrap();
            assert!(
                tl.memory_bytes() <= 3 * frame_bytes,
                "budget exceeded at frame {k}"
            );
        }
        assert_eq!(tl.len(), 10);
        assert_eq!(tl.spilled(), 7);
        for k in [0usize, 4, 9, 2] {
            let f = tl.frame(k).unwrap();
            assert_eq!(f.step, k as u64);
            assert_eq!(f.positions[5][0], 5.0 + k as f32);
            assert_eq!(f.values[3][0], 300.0 + k as f32, "temperature field");
        }
        assert_eq!(tl.index_at(4.5e-9), Some(4));
        assert!(tl.frame(10).is_err());
    }
}
