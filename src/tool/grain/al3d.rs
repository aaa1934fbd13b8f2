//! Alicona `.al3d` height maps: the file an Alicona InfiniteFocus microscope writes.
//!
//! Layout (public description of the format, as Gwyddion reads it): the magic
//! `AliconaImaging\0\r\n`; tags of 52 bytes (a 20-byte key and a 30-byte value, both
//! NUL-padded, then CRLF), `Version` and `TagCount` first, then `TagCount` more; a 256-byte
//! comment; the depth image at `DepthImageOffset`: `Rows` rows of `Cols` little-endian f32
//! heights in metres, each row padded to a stride of `(Cols*4+7)/8*8` bytes. Pixels equal to
//! `InvalidPixelValue`, or NaN, are holes. Every offset and size is checked against the file.

use super::HeightMap;
use std::collections::HashMap;
use std::path::Path;

pub const MAGIC: &[u8; 17] = b"AliconaImaging\0\r\n";
const TAG: usize = 52;
const KEY: usize = 20;
const VALUE: usize = 30;
const COMMENT: usize = 256;

/// The tags of a file, and where its header ends.
pub struct Header {
    pub tags: HashMap<String, String>,
    pub header_end: usize,
}

fn text(bytes: &[u8]) -> String {
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    String::from_utf8_lossy(&bytes[..end]).trim().to_string()
}

pub fn read_header(data: &[u8], file: &str) -> Result<Header, String> {
    if data.len() < MAGIC.len() || &data[..MAGIC.len()] != MAGIC {
        return Err(format!(
            "{file}: not an Alicona .al3d file (the first 17 bytes are not `AliconaImaging\\0\\r\\n`)"
        ));
    }
    let tag_at = |k: usize| -> Result<(String, String), String> {
        let o = MAGIC.len() + k * TAG;
        let t = data.get(o..o + TAG).ok_or_else(|| {
            format!(
                "{file}: truncated header: tag {k} at byte {o} runs past the end of the file ({} bytes)",
                data.len()
            )
        })?;
        if &t[KEY + VALUE..] != b"\r\n" {
            return Err(format!(
                "{file}: tag {k} at byte {o} does not end in CRLF; the header is corrupt"
            ));
        }
        Ok((text(&t[..KEY]), text(&t[KEY..KEY + VALUE])))
    };
    let (k0, v0) = tag_at(0)?;
    if k0 != "Version" {
        return Err(format!(
            "{file}: the first tag is `{k0}`, expected `Version`"
        ));
    }
    let (k1, v1) = tag_at(1)?;
    if k1 != "TagCount" {
        return Err(format!(
            "{file}: the second tag is `{k1}`, expected `TagCount`"
        ));
    }
    let count: usize = v1
        .parse()
        .map_err(|_| format!("{file}: TagCount = `{v1}` is not a whole number"))?;
    let header_end = MAGIC.len() + (2 + count) * TAG + COMMENT;
    if header_end > data.len() {
        return Err(format!(
            "{file}: TagCount = {count} puts the header end at byte {header_end}, past the end of the file ({} bytes)",
            data.len()
        ));
    }
    let mut tags = HashMap::new();
    tags.insert(k0, v0);
    tags.insert(k1, v1);
    for k in 0..count {
        let (key, value) = tag_at(2 + k)?;
        tags.insert(key, value);
    }
    Ok(Header { tags, header_end })
}

fn tag<T: std::str::FromStr>(h: &Header, key: &str, file: &str) -> Result<T, String> {
    let v = h
        .tags
        .get(key)
        .ok_or_else(|| format!("{file}: tag `{key}` is missing"))?;
    v.parse()
        .map_err(|_| format!("{file}: tag `{key}` = `{v}` is not a valid number"))
}

/// Read a height map from `.al3d` bytes.
pub fn parse(data: &[u8], file: &str) -> Result<HeightMap, String> {
    let h = read_header(data, file)?;
    let cols: usize = tag(&h, "Cols", file)?;
    let rows: usize = tag(&h, "Rows", file)?;
    if cols == 0 || rows == 0 || cols > 1 << 16 || rows > 1 << 16 {
        return Err(format!(
            "{file}: Cols = {cols}, Rows = {rows}: each must be 1..65536"
        ));
    }
    let pixel = |key: &str| -> Result<f64, String> {
        let v: f64 = tag(&h, key, file)?;
        let a = v.abs();
        if !(a.is_finite() && a > 0.0 && a < 1.0) {
            return Err(format!(
                "{file}: tag `{key}` = {v} m: the pixel size must be non-zero and under 1 m (its sign is ignored)"
            ));
        }
        Ok(a)
    };
    let dx = pixel("PixelSizeXMeter")?;
    let dy = pixel("PixelSizeYMeter")?;
    let invalid: f32 = tag(&h, "InvalidPixelValue", file).unwrap_or(f32::NAN);
    let offset: usize = tag(&h, "DepthImageOffset", file)?;
    let planes: usize = tag(&h, "NumberOfPlanes", file).unwrap_or(0);
    let stride = (cols * 4).div_ceil(8) * 8;
    let size = stride * rows;
    if offset < h.header_end || offset.checked_add(size).is_none_or(|end| end > data.len()) {
        return Err(format!(
            "{file}: DepthImageOffset = {offset} with {rows} rows of {stride} bytes needs bytes {offset}..{}, but the header ends at {} and the file has {} bytes",
            offset.saturating_add(size),
            h.header_end,
            data.len()
        ));
    }
    if planes > 0 {
        let tex: usize = tag(&h, "TextureImageOffset", file)?;
        let tex_size = cols * rows * planes;
        if tex < h.header_end || tex.checked_add(tex_size).is_none_or(|end| end > data.len()) {
            return Err(format!(
                "{file}: TextureImageOffset = {tex} with {planes} plane(s) of {cols}x{rows} bytes lies outside the file ({} bytes)",
                data.len()
            ));
        }
    }
    let mut z = Vec::with_capacity(cols * rows);
    for r in 0..rows {
        let row = &data[offset + r * stride..offset + r * stride + 4 * cols];
        for c in 0..cols {
            let v = f32::from_le_bytes(row[4 * c..4 * c + 4].try_into().unwrap());
            z.push((v.is_finite() && v != invalid).then_some(v as f64));
        }
    }
    Ok(HeightMap {
        cols,
        rows,
        dx,
        dy,
        z,
    })
}

pub fn read(path: &Path) -> Result<HeightMap, String> {
    let file = path.display().to_string();
    let data = std::fs::read(path).map_err(|e| format!("{file}: cannot read: {e}"))?;
    parse(&data, &file)
}

/// Write an `.al3d` file (for tests and for exporting an edited map).
pub fn write(m: &HeightMap, invalid: f32) -> Vec<u8> {
    let mut out = MAGIC.to_vec();
    let stride = (m.cols * 4).div_ceil(8) * 8;
    let mut tags: Vec<(&str, String)> = vec![
        ("Cols", m.cols.to_string()),
        ("Rows", m.rows.to_string()),
        ("PixelSizeXMeter", format!("{:e}", m.dx)),
        ("PixelSizeYMeter", format!("{:e}", m.dy)),
        ("InvalidPixelValue", format!("{invalid:e}")),
        ("NumberOfPlanes", "0".into()),
        ("TextureImageOffset", "0".into()),
    ];
    let header_end = MAGIC.len() + (2 + tags.len() + 1) * TAG + COMMENT;
    let offset = header_end.div_ceil(8) * 8;
    tags.push(("DepthImageOffset", offset.to_string()));
    let push = |k: &str, v: &str, out: &mut Vec<u8>| {
        let mut t = [0u8; TAG];
        t[..k.len()].copy_from_slice(k.as_bytes());
        t[KEY..KEY + v.len()].copy_from_slice(v.as_bytes());
        t[KEY + VALUE..].copy_from_slice(b"\r\n");
        out.extend_from_slice(&t);
    };
    push("Version", "1", &mut out);
    push("TagCount", &tags.len().to_string(), &mut out);
    for (k, v) in &tags {
        push(k, v, &mut out);
    }
    out.resize(offset, 0);
    for r in 0..m.rows {
        let start = out.len();
        for c in 0..m.cols {
            let v = m.z[r * m.cols + c].map_or(invalid, |v| v as f32);
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.resize(start + stride, 0);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixture() -> std::path::PathBuf {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/grains/grain-trapezoid.al3d");
        assert!(p.exists(), "missing fixture {}", p.display());
        p
    }

    #[test]
    fn reads_the_outside_fixture_as_its_readme_describes() {
        let data = std::fs::read(fixture()).unwrap();
        let h = read_header(&data, "fixture").unwrap();
        assert_eq!(h.tags["Version"], "1");
        assert_eq!(h.tags["TagCount"], "11");
        let m = parse(&data, "fixture").unwrap();
        assert_eq!((m.cols, m.rows), (151, 121));
        assert_eq!((m.dx, m.dy), (3.0e-7, 3.0e-7));
        let valid: Vec<f64> = m.z.iter().flatten().copied().collect();
        assert_eq!(valid.len(), 13336);
        assert_eq!(m.z.len() - valid.len(), 4935);
        let hi = valid.iter().cloned().fold(f64::MIN, f64::max);
        let lo = valid.iter().cloned().fold(f64::MAX, f64::min);
        assert!((hi - 1.0467e-5).abs() < 1e-9, "highest {hi}");
        assert!((lo + 1.9989e-6).abs() < 1e-9, "lowest {lo}");
    }

    fn synthetic(cols: usize, rows: usize) -> HeightMap {
        HeightMap {
            cols,
            rows,
            dx: 1e-7,
            dy: 2e-7,
            z: (0..cols * rows)
                .map(|k| (k % 7 != 3).then_some(k as f64 * 1e-9))
                .collect(),
        }
    }

    #[test]
    fn odd_and_even_cols_round_trip_through_the_row_padding() {
        for cols in [1, 2, 7, 8, 151] {
            let m = synthetic(cols, 5);
            let back = parse(&write(&m, 1e10), "x").unwrap();
            assert_eq!(back.cols, cols);
            for (a, b) in m.z.iter().zip(&back.z) {
                match (a, b) {
                    (Some(a), Some(b)) => assert!((a - b).abs() < 1e-12),
                    (None, None) => {}
                    _ => panic!("hole mismatch at cols {cols}"),
                }
            }
        }
    }

    #[test]
    fn all_invalid_rows_and_nan_pixels_are_holes() {
        let mut m = synthetic(4, 3);
        for c in 0..4 {
            m.z[4 + c] = None;
        }
        let mut bytes = write(&m, 1e10);
        let back = parse(&bytes, "x").unwrap();
        assert!(back.z[4..8].iter().all(|v| v.is_none()));
        // A NaN written over a valid pixel is a hole too.
        let offset: usize = read_header(&bytes, "x").unwrap().tags["DepthImageOffset"]
            .parse()
            .unwrap();
        bytes[offset..offset + 4].copy_from_slice(&f32::NAN.to_le_bytes());
        assert!(parse(&bytes, "x").unwrap().z[0].is_none());
    }

    #[test]
    fn bad_files_get_messages_naming_what_is_wrong() {
        let good = write(&synthetic(9, 4), 1e10);
        let err = |b: &[u8]| parse(b, "g.al3d").unwrap_err();
        assert!(err(&good[..good.len() - 10]).contains("DepthImageOffset"));
        let mut magic = good.clone();
        magic[0] = b'X';
        assert!(err(&magic).contains("not an Alicona"));
        assert!(err(&good[..40]).contains("truncated"));
        let set = |key: &str, value: &str| {
            let mut b = good.clone();
            let h = read_header(&b, "x").unwrap();
            let count: usize = h.tags["TagCount"].parse().unwrap();
            for k in 0..count + 2 {
                let o = MAGIC.len() + k * TAG;
                if text(&b[o..o + KEY]) == key {
                    b[o + KEY..o + KEY + VALUE].fill(0);
                    b[o + KEY..o + KEY + value.len()].copy_from_slice(value.as_bytes());
                }
            }
            b
        };
        assert!(err(&set("TagCount", "4000")).contains("past the end"));
        assert!(err(&set("PixelSizeXMeter", "0")).contains("pixel size"));
        assert!(err(&set("PixelSizeYMeter", "-0")).contains("pixel size"));
        assert!(err(&set("DepthImageOffset", "99999999")).contains("DepthImageOffset"));
        assert!(err(&set("DepthImageOffset", "3")).contains("header ends"));
        assert!(err(&set("Cols", "abc")).contains("`Cols`"));
        // A negative pixel size is used by its absolute value.
        let m = parse(&set("PixelSizeXMeter", "-1e-7"), "x").unwrap();
        assert_eq!(m.dx, 1e-7);
    }
}
