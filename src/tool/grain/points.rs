//! Point clouds: ASCII `x y z` (`.xyz`, `.txt`, `.csv`; separated by spaces, tabs, commas or
//! semicolons; `#` comments; one header line allowed) and PLY (ASCII, binary little- and
//! big-endian; the `x`, `y`, `z` properties of the `vertex` element, any numeric type). `unit`
//! is metres per file unit (1e-6 for a file in micrometres).

use std::path::Path;

fn check_unit(unit: f64, file: &str) -> Result<(), String> {
    if unit.is_finite() && unit > 0.0 {
        Ok(())
    } else {
        Err(format!("{file}: unit {unit} m per file unit: must be > 0"))
    }
}

pub fn parse_xyz(text: &str, unit: f64, file: &str) -> Result<Vec<[f64; 3]>, String> {
    check_unit(unit, file)?;
    let mut pts = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line
            .split(|c: char| c.is_whitespace() || c == ',' || c == ';')
            .filter(|s| !s.is_empty())
            .collect();
        let nums: Option<Vec<f64>> = fields.iter().take(3).map(|s| s.parse().ok()).collect();
        match nums {
            Some(v) if v.len() == 3 && v.iter().all(|x| x.is_finite()) => {
                pts.push([v[0] * unit, v[1] * unit, v[2] * unit]);
            }
            // A header line before any data.
            _ if pts.is_empty() && fields.iter().any(|f| f.parse::<f64>().is_err()) && n < 1 => {}
            _ => {
                return Err(format!(
                    "{file}: line {}: expected three finite numbers `x y z`, found `{line}`",
                    n + 1
                ))
            }
        }
    }
    if pts.is_empty() {
        return Err(format!("{file}: no points"));
    }
    Ok(pts)
}

pub fn read_xyz(path: &Path, unit: f64) -> Result<Vec<[f64; 3]>, String> {
    let file = path.display().to_string();
    let text = crate::io::read_text(path)?;
    parse_xyz(&text, unit, &file)
}

#[derive(Clone, Copy, PartialEq)]
enum Format {
    Ascii,
    Little,
    Big,
}

/// Bytes of a PLY scalar type, or None for an unknown type.
fn type_size(t: &str) -> Option<usize> {
    Some(match t {
        "char" | "uchar" | "int8" | "uint8" => 1,
        "short" | "ushort" | "int16" | "uint16" => 2,
        "int" | "uint" | "int32" | "uint32" | "float" | "float32" => 4,
        "double" | "float64" => 8,
        _ => return None,
    })
}

fn decode(t: &str, b: &[u8], f: Format) -> f64 {
    macro_rules! get {
        ($ty:ty) => {{
            let a = b.try_into().unwrap();
            (if f == Format::Big {
                <$ty>::from_be_bytes(a)
            } else {
                <$ty>::from_le_bytes(a)
            }) as f64
        }};
    }
    match t {
        "char" | "int8" => b[0] as i8 as f64,
        "uchar" | "uint8" => b[0] as f64,
        "short" | "int16" => get!(i16),
        "ushort" | "uint16" => get!(u16),
        "int" | "int32" => get!(i32),
        "uint" | "uint32" => get!(u32),
        "float" | "float32" => get!(f32),
        _ => get!(f64),
    }
}

struct Element {
    name: String,
    count: usize,
    /// (name, type) of scalar properties; lists are (name, "list:COUNT_TYPE:ITEM_TYPE").
    props: Vec<(String, String)>,
}

pub fn parse_ply(data: &[u8], unit: f64, file: &str) -> Result<Vec<[f64; 3]>, String> {
    check_unit(unit, file)?;
    if !data.starts_with(b"ply\n") && !data.starts_with(b"ply\r\n") {
        return Err(format!(
            "{file}: not a PLY file (it does not start with `ply`)"
        ));
    }
    let end = data
        .windows(10)
        .position(|w| w == b"end_header")
        .ok_or_else(|| format!("{file}: no `end_header` line"))?;
    let header =
        std::str::from_utf8(&data[..end]).map_err(|_| format!("{file}: the header is not text"))?;
    let mut body = end + 10;
    while body < data.len() && (data[body] == b'\r' || data[body] == b' ') {
        body += 1;
    }
    if body < data.len() && data[body] == b'\n' {
        body += 1;
    }
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    for line in header.lines().skip(1) {
        let w: Vec<&str> = line.split_whitespace().collect();
        match w.as_slice() {
            ["format", f, _] => {
                format = Some(match *f {
                    "ascii" => Format::Ascii,
                    "binary_little_endian" => Format::Little,
                    "binary_big_endian" => Format::Big,
                    _ => return Err(format!("{file}: unknown PLY format `{f}`")),
                })
            }
            ["element", name, count] => elements.push(Element {
                name: name.to_string(),
                count: count.parse().map_err(|_| {
                    format!("{file}: element `{name}` count `{count}` is not a number")
                })?,
                props: Vec::new(),
            }),
            ["property", "list", ct, it, name] => {
                let e = elements
                    .last_mut()
                    .ok_or_else(|| format!("{file}: property before any element"))?;
                if type_size(ct).is_none() || type_size(it).is_none() {
                    return Err(format!(
                        "{file}: list property `{name}` has an unknown type"
                    ));
                }
                e.props.push((name.to_string(), format!("list:{ct}:{it}")));
            }
            ["property", t, name] => {
                let e = elements
                    .last_mut()
                    .ok_or_else(|| format!("{file}: property before any element"))?;
                if type_size(t).is_none() {
                    return Err(format!("{file}: property `{name}` has unknown type `{t}`"));
                }
                e.props.push((name.to_string(), t.to_string()));
            }
            _ => {}
        }
    }
    let format = format.ok_or_else(|| format!("{file}: no `format` line"))?;
    let vi = elements
        .iter()
        .position(|e| e.name == "vertex")
        .ok_or_else(|| format!("{file}: no `vertex` element"))?;
    let axis = |a: &str| {
        elements[vi]
            .props
            .iter()
            .position(|p| p.0 == a && !p.1.starts_with("list"))
            .ok_or_else(|| format!("{file}: the vertex element has no scalar `{a}` property"))
    };
    let (ix, iy, iz) = (axis("x")?, axis("y")?, axis("z")?);
    let mut pts = Vec::new();
    if format == Format::Ascii {
        let text = String::from_utf8_lossy(&data[body.min(data.len())..]);
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        for e in &elements[..vi] {
            for _ in 0..e.count {
                lines
                    .next()
                    .ok_or_else(|| format!("{file}: the file ends inside element `{}`", e.name))?;
            }
        }
        for k in 0..elements[vi].count {
            let line = lines.next().ok_or_else(|| {
                format!(
                    "{file}: the file ends at vertex {k} of {}",
                    elements[vi].count
                )
            })?;
            let v: Vec<&str> = line.split_whitespace().collect();
            let get = |i: usize| -> Result<f64, String> {
                v.get(i)
                    .and_then(|s| s.parse::<f64>().ok())
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| {
                        format!(
                            "{file}: vertex {k}: `{line}` has no finite value in column {}",
                            i + 1
                        )
                    })
            };
            pts.push([get(ix)? * unit, get(iy)? * unit, get(iz)? * unit]);
        }
    } else {
        let mut o = body;
        let take = |o: &mut usize, n: usize| -> Result<&[u8], String> {
            let s = data
                .get(*o..o.checked_add(n).ok_or("overflow")?)
                .ok_or_else(|| format!("{file}: the binary body ends early at byte {o}"))?;
            *o += n;
            Ok(s)
        };
        for (ei, e) in elements.iter().enumerate().take(vi + 1) {
            for k in 0..e.count {
                let mut xyz = [0.0; 3];
                for (pi, (_, t)) in e.props.iter().enumerate() {
                    if let Some(rest) = t.strip_prefix("list:") {
                        let (ct, it) = rest.split_once(':').unwrap();
                        let n = decode(ct, take(&mut o, type_size(ct).unwrap())?, format);
                        if !(0.0..=1e6).contains(&n) {
                            return Err(format!(
                                "{file}: element `{}` {k}: list length {n} out of range",
                                e.name
                            ));
                        }
                        take(&mut o, n as usize * type_size(it).unwrap())?;
                        continue;
                    }
                    let v = decode(t, take(&mut o, type_size(t).unwrap())?, format);
                    if ei == vi {
                        if pi == ix {
                            xyz[0] = v;
                        } else if pi == iy {
                            xyz[1] = v;
                        } else if pi == iz {
                            xyz[2] = v;
                        }
                    }
                }
                if ei == vi {
                    if !xyz.iter().all(|x| x.is_finite()) {
                        return Err(format!("{file}: vertex {k} has a non-finite coordinate"));
                    }
                    pts.push(xyz.map(|x| x * unit));
                }
            }
        }
    }
    if pts.is_empty() {
        return Err(format!("{file}: no vertices"));
    }
    Ok(pts)
}

pub fn read_ply(path: &Path, unit: f64) -> Result<Vec<[f64; 3]>, String> {
    let file = path.display().to_string();
    let data = std::fs::read(path).map_err(|e| format!("{file}: cannot read: {e}"))?;
    parse_ply(&data, unit, &file)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xyz_with_separators_header_and_units() {
        let p = parse_xyz("x,y,z\n1,2,3\n# c\n4;5;6\n7\t8 9\n", 1e-6, "a.csv").unwrap();
        assert_eq!(p.len(), 3);
        assert!((p[1][2] - 6e-6).abs() < 1e-18);
        let e = parse_xyz("1 2 3\n4 5\n", 1.0, "b.xyz").unwrap_err();
        assert!(e.contains("line 2"), "{e}");
        assert!(parse_xyz("1 2 3", 0.0, "c.xyz")
            .unwrap_err()
            .contains("unit"));
    }

    fn ply_header(format: &str, n: usize) -> String {
        format!(
            "ply\nformat {format} 1.0\ncomment test\nelement vertex {n}\nproperty float x\nproperty float y\nproperty double z\nproperty uchar red\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
        )
    }

    #[test]
    fn ply_ascii_and_binary_read_the_same_points() {
        let pts = [[1.0f32, 2.0, 3.0], [-1.5, 0.25, 8.0]];
        let mut ascii = ply_header("ascii", 2).into_bytes();
        ascii.extend_from_slice(b"1 2 3 255\n-1.5 0.25 8 0\n3 0 1 1\n");
        let a = parse_ply(&ascii, 1.0, "a.ply").unwrap();
        for (le, name) in [(true, "binary_little_endian"), (false, "binary_big_endian")] {
            let mut b = ply_header(name, 2).into_bytes();
            for p in pts {
                for (k, v) in p.iter().enumerate() {
                    if k < 2 {
                        b.extend_from_slice(&if le { v.to_le_bytes() } else { v.to_be_bytes() });
                    } else {
                        let d = *v as f64;
                        b.extend_from_slice(&if le { d.to_le_bytes() } else { d.to_be_bytes() });
                    }
                }
                b.push(7);
            }
            b.push(3);
            for i in [0i32, 1, 1] {
                b.extend_from_slice(&if le { i.to_le_bytes() } else { i.to_be_bytes() });
            }
            assert_eq!(parse_ply(&b, 1.0, "b.ply").unwrap(), a, "{name}");
            // Truncated: a message, not a panic.
            let e = parse_ply(&b[..b.len() - 20], 1.0, "t.ply").unwrap_err();
            assert!(e.contains("ends early"), "{e}");
        }
        assert_eq!(a[1], [-1.5, 0.25, 8.0]);
        assert!(parse_ply(b"plx\n", 1.0, "x")
            .unwrap_err()
            .contains("not a PLY"));
    }
}
