//! Text files as instruments and spreadsheets write them: UTF-8 with or without a byte-order
//! mark, UTF-16 with one (a spreadsheet's "Unicode text" export), and otherwise Windows-1252
//! (a Windows instrument export with `µm` or `±` in its header lines, which is not UTF-8).

use std::path::Path;

/// The text of `path`, decoded as the file's byte-order mark says, else as UTF-8 where it is
/// valid, else as Windows-1252 (which gives every byte a character). A file with NUL bytes and
/// no UTF-16 mark is binary, not text: refused naming the file and where.
pub fn read_text(path: &Path) -> Result<String, String> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| format!("{file}: cannot read: {e}"))?;
    decode(&bytes).map_err(|e| format!("{file}: {e}"))
}

/// [`read_text`]'s decoding of bytes already read.
pub fn decode(bytes: &[u8]) -> Result<String, String> {
    if let Some((encoding, bom)) = encoding_rs::Encoding::for_bom(bytes) {
        let (text, had_errors) = encoding.decode_without_bom_handling(&bytes[bom..]);
        if had_errors {
            return Err(format!(
                "not valid {} text after its byte-order mark",
                encoding.name()
            ));
        }
        return Ok(text.into_owned());
    }
    if let Some(at) = bytes.iter().position(|&b| b == 0) {
        return Err(format!(
            "not a text file (a NUL byte at byte {at}): a binary or corrupt file, or UTF-16 \
             text without a byte-order mark (save it as UTF-8)"
        ));
    }
    match std::str::from_utf8(bytes) {
        Ok(t) => Ok(t.to_string()),
        Err(_) => Ok(encoding_rs::WINDOWS_1252
            .decode_without_bom_handling(bytes)
            .0
            .into_owned()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utf8_utf16_and_windows_exports_read_alike_and_binary_is_refused() {
        let want = "Zeit [ms]\tFx [µN] ±\r\n0,02\t1,5\r\n";
        assert_eq!(decode(want.as_bytes()).unwrap(), want);
        let mut bom = vec![0xEF, 0xBB, 0xBF];
        bom.extend_from_slice(want.as_bytes());
        assert_eq!(decode(&bom).unwrap(), want, "UTF-8 with a byte-order mark");
        let mut le = vec![0xFF, 0xFE];
        le.extend(want.encode_utf16().flat_map(|u| u.to_le_bytes()));
        assert_eq!(decode(&le).unwrap(), want, "UTF-16LE");
        let mut be = vec![0xFE, 0xFF];
        be.extend(want.encode_utf16().flat_map(|u| u.to_be_bytes()));
        assert_eq!(decode(&be).unwrap(), want, "UTF-16BE");
        // Windows-1252: µ is 0xB5, ± 0xB1.
        let cp1252 = encoding_rs::WINDOWS_1252.encode(want).0.into_owned();
        assert_eq!(decode(&cp1252).unwrap(), want, "Windows-1252");
        let e = decode(b"PK\x03\x04\x00\x00junk").unwrap_err();
        assert!(e.contains("NUL byte at byte 4"), "{e}");
    }
}
