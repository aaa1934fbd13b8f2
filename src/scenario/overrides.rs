//! `--set key.path=value` overrides applied to the parsed TOML table.

/// Apply one `a.b.c=value` assignment. The value is parsed as a TOML value
/// (number, boolean, array, quoted string); anything else is taken as a bare string.
pub fn apply_override(table: &mut toml::Table, assignment: &str) -> Result<(), String> {
    let (path, raw) = assignment
        .split_once('=')
        .ok_or_else(|| "expected KEY=VALUE, e.g. material.cs.p=7".to_string())?;
    let path = path.trim();
    if path.is_empty() || path.split('.').any(str::is_empty) {
        return Err(format!("`{path}` is not a dotted key path"));
    }
    let value = parse_value(raw.trim());
    let keys: Vec<&str> = path.split('.').collect();
    let mut node = table;
    for key in &keys[..keys.len() - 1] {
        let entry = node
            .entry(key.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        node = match entry {
            toml::Value::Table(t) => t,
            _ => return Err(format!("`{key}` in `{path}` is a value, not a table")),
        };
    }
    node.insert(keys[keys.len() - 1].to_string(), value);
    Ok(())
}

fn parse_value(raw: &str) -> toml::Value {
    let wrapped = format!("v = {raw}");
    match toml::from_str::<toml::Table>(&wrapped) {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or(toml::Value::String(raw.to_string())),
        Err(_) => toml::Value::String(raw.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_nested_values_and_types() {
        let mut t: toml::Table = toml::from_str("[a]\nb = 1").unwrap();
        apply_override(&mut t, "a.b=2.5").unwrap();
        apply_override(&mut t, "a.c.d=true").unwrap();
        apply_override(&mut t, "law=johnson-cook").unwrap();
        assert_eq!(t["a"]["b"].as_float(), Some(2.5));
        assert_eq!(t["a"]["c"]["d"].as_bool(), Some(true));
        assert_eq!(t["law"].as_str(), Some("johnson-cook"));
        assert!(apply_override(&mut t, "nothing").is_err());
        assert!(apply_override(&mut t, "a.b.x=1").is_err());
    }
}
