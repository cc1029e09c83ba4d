//! PNG output, written whole or not at all: the image goes to a temporary file in the target's
//! folder, which is renamed over the target only once fully written and flushed.

use super::deflate::zlib_paeth;
use crate::{Error, Image};
use std::fs::{self, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::Path;

/// Encodes `image` as 8-bit RGB PNG into memory: rows Paeth-filtered and compressed in
/// parallel (see [`super::deflate`]), the same bytes as the `image` crate's PNG encoder
/// with fast compression and the Paeth filter, which did it on one thread.
pub fn encode_png(image: &Image) -> Result<Vec<u8>, Error> {
    let encode = |e: ::png::EncodingError| Error::Encode(e.to_string());
    let io = |e: std::io::Error| Error::Encode(e.to_string());
    let row = image.width as usize * 3;
    let (mut zlib, filtered) = zlib_paeth(&image.data, row, 3);
    if zlib.len() > fdeflate::StoredOnlyCompressor::<()>::compressed_size(filtered) {
        // As the png crate: stored blocks of the unfiltered rows where compressing did not
        // pay (noise).
        let mut stored =
            fdeflate::StoredOnlyCompressor::new(std::io::Cursor::new(Vec::new())).map_err(io)?;
        for line in image.data.chunks(row.max(1)) {
            stored.write_data(&[0]).map_err(io)?;
            stored.write_data(line).map_err(io)?;
        }
        zlib = stored.finish().map_err(io)?.into_inner();
    }
    let mut out = Vec::with_capacity(zlib.len() + 64);
    let mut encoder = ::png::Encoder::new(&mut out, image.width, image.height);
    encoder.set_color(::png::ColorType::Rgb);
    encoder.set_depth(::png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(encode)?;
    // The png crate's own IDAT chunk limit.
    for chunk in zlib.chunks(i32::MAX as usize) {
        writer
            .write_chunk(::png::chunk::IDAT, chunk)
            .map_err(encode)?;
    }
    writer.finish().map_err(encode)?;
    Ok(out)
}

/// Writes `bytes` to `path` atomically (temporary file in the same folder, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let name = path
        .file_name()
        .ok_or_else(|| Error::Invalid(format!("{}: not a file name", path.display())))?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => Path::new(".").to_path_buf(),
    };
    if path.is_dir() {
        return Err(Error::Invalid(format!(
            "{}: is a directory",
            path.display()
        )));
    }
    let tmp = dir.join(format!(
        ".{}.tmp-{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let file = OpenOptions::new().write(true).create_new(true).open(&tmp)?;
        let mut w = BufWriter::new(file);
        w.write_all(bytes)?;
        w.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(io(e));
    }
    Ok(())
}

/// Encodes and writes a PNG atomically.
pub fn write_png(path: &Path, image: &Image) -> Result<(), Error> {
    write_atomic(path, &encode_png(image)?)
}
