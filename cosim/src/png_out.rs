//! Writing RGB pixel buffers as PNG files, shared by every chart of the workspace.
//!
//! The fast path deflates the image in horizontal parts on several threads, as pigz
//! does: every part is a raw deflate stream ended by a sync flush (a byte-aligned, non-final
//! block end), the last one by the final block; the parts are joined behind one zlib
//! header and followed by the Adler-32 of the whole image data, combined from the parts'
//! checksums. A decoder sees one ordinary zlib stream. Each part starts with an empty
//! dictionary, which costs a few hundred bytes per part.

use std::path::Path;

use anyhow::{Context, Result};
use flate2::{Compress, FlushCompress, Status};

/// How hard to compress a PNG.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Compression {
    /// Fast deflate: the plot of a run, written while the user waits.
    Fast,
    /// Best deflate: figures committed to the repository (several times slower).
    Small,
}

/// zlib level of [`Compression::Fast`]: on the run plot (1400×950, flat colours and
/// anti-aliased text) unfiltered rows at level 2 take 3–4 ms on one core and 141 kB,
/// against 3.4 ms and 180 kB at level 1, 5.0 ms and 134 kB at level 3, 5.6 ms and 280 kB
/// for the RLE strategy, 20+ ms and 127 kB for adaptive filters at level 6, and 730 kB for
/// the png crate's own fast mode (fdeflate).
const FAST_LEVEL: u32 = 2;

/// The zlib header zlib itself writes for levels 2–5 (deflate, 32 kB window, FLEVEL 1;
/// the header is a multiple of 31, as RFC 1950 requires).
const ZLIB_HEADER: [u8; 2] = [0x78, 0x5e];

/// One part of the image data, deflated: the raw deflate bytes, the Adler-32 of the
/// part's uncompressed bytes (row filter bytes included) and their number.
struct Part {
    deflated: Vec<u8>,
    adler: u32,
    len: u64,
}

/// Deflate `rows` (whole rows of `row_bytes` bytes each) as PNG image data with filter
/// type 0 (None) on every row; `last` ends the stream, otherwise the part ends with a sync
/// flush so that the next part can follow it.
fn deflate_rows(rows: &[u8], row_bytes: usize, last: bool) -> std::io::Result<Part> {
    let row_bytes = row_bytes.max(1);
    let mut c = Compress::new(flate2::Compression::new(FAST_LEVEL), false);
    let mut out = Vec::with_capacity(rows.len() / 16 + 64);
    let mut adler = 1;
    for row in rows.chunks(row_bytes) {
        feed(&mut c, &[0], &mut out, FlushCompress::None)?;
        feed(&mut c, row, &mut out, FlushCompress::None)?;
        adler = zlib_rs::adler32::adler32(zlib_rs::adler32::adler32(adler, &[0]), row);
    }
    let flush = if last {
        FlushCompress::Finish
    } else {
        FlushCompress::Sync
    };
    feed(&mut c, &[], &mut out, flush)?;
    Ok(Part {
        deflated: out,
        adler,
        len: (rows.len() + rows.len().div_ceil(row_bytes)) as u64,
    })
}

/// Compress all of `input` into `out` (growing it as needed); with a flush, until the
/// compressor has emitted everything (zlib's rule: the call returned with output room to
/// spare).
fn feed(
    c: &mut Compress,
    input: &[u8],
    out: &mut Vec<u8>,
    flush: FlushCompress,
) -> std::io::Result<()> {
    let mut at = 0;
    loop {
        if out.capacity() - out.len() < 64 {
            out.reserve(out.capacity().max(4096));
        }
        let before = c.total_in();
        let status = c
            .compress_vec(&input[at..], out, flush)
            .map_err(std::io::Error::other)?;
        at += (c.total_in() - before) as usize;
        let drained = at == input.len() && out.len() < out.capacity();
        match (flush, status) {
            (FlushCompress::Finish, Status::StreamEnd) => return Ok(()),
            (FlushCompress::Finish, _) => {}
            // No progress possible: nothing is pending.
            (_, Status::BufError) if at == input.len() => return Ok(()),
            _ if drained => return Ok(()),
            _ => {}
        }
    }
}

/// The zlib stream of `parts` in order (the last one made with `last`).
fn zlib_join(parts: &[Part]) -> Vec<u8> {
    let n: usize = parts.iter().map(|p| p.deflated.len()).sum();
    let mut z = Vec::with_capacity(n + 6);
    z.extend_from_slice(&ZLIB_HEADER);
    let mut adler: u32 = 1;
    for p in parts {
        z.extend_from_slice(&p.deflated);
        adler = zlib_rs::adler32::adler32_combine(adler, p.adler, p.len);
    }
    z.extend_from_slice(&adler.to_be_bytes());
    z
}

/// The zlib stream of the unfiltered image data of `buf`, deflated in up to `parts`
/// horizontal parts by `workers` threads, each taking the next part when it is done with
/// one (so a thread on a busier or slower core simply does fewer).
fn zlib_unfiltered_rows(
    buf: &[u8],
    row_bytes: usize,
    parts: usize,
    workers: usize,
) -> std::io::Result<Vec<u8>> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let row_bytes = row_bytes.max(1);
    let rows = buf.len().div_ceil(row_bytes);
    let per = rows.div_ceil(parts.clamp(1, rows.max(1))).max(1);
    let chunks: Vec<&[u8]> = buf.chunks(per * row_bytes).collect();
    let last = chunks.len().saturating_sub(1);
    let next = AtomicUsize::new(0);
    let work = || {
        let mut done = Vec::new();
        loop {
            let i = next.fetch_add(1, Ordering::Relaxed);
            let Some(c) = chunks.get(i) else {
                return done;
            };
            done.push((i, deflate_rows(c, row_bytes, i == last)));
        }
    };
    let mut done = std::thread::scope(|s| {
        let handles: Vec<_> = (1..workers.clamp(1, chunks.len().max(1)))
            .map(|_| s.spawn(work))
            .collect();
        let mut done = work();
        for h in handles {
            match h.join() {
                Ok(d) => done.extend(d),
                Err(_) => return Err(std::io::Error::other("a deflate thread panicked")),
            }
        }
        Ok(done)
    })?;
    if chunks.is_empty() {
        done.push((0, deflate_rows(&[], row_bytes, true)));
    }
    done.sort_by_key(|(i, _)| *i);
    let parts = done
        .into_iter()
        .map(|(_, p)| p)
        .collect::<std::io::Result<Vec<Part>>>()?;
    Ok(zlib_join(&parts))
}

/// How many threads the fast deflate of a whole buffer uses.
fn threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get().min(4))
}

/// Write an RGB buffer as a PNG, creating the directory. [`Compression::Small`] uses the
/// png crate's adaptive filters and best deflate; [`Compression::Fast`] writes unfiltered
/// rows through fast zlib (`FAST_LEVEL`), deflated on one thread per core (at most four). Both are
/// lossless: the pixels are the same.
pub fn save_png(
    path: &Path,
    buf: &[u8],
    width: u32,
    height: u32,
    compression: Compression,
) -> Result<()> {
    match compression {
        Compression::Small => write_png(path, width, height, |mut enc| {
            enc.set_compression(png::Compression::Best);
            enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
            enc.write_header().and_then(|mut w| {
                w.write_image_data(buf)?;
                w.finish()
            })
        }),
        Compression::Fast => {
            // Four parts per thread: taken as threads come free, they even out cores of
            // unequal speed (a sync flush per part costs < 1 % in size).
            let idat = zlib_unfiltered_rows(buf, width as usize * 3, 4 * threads(), threads())
                .with_context(|| format!("cannot compress {}", path.display()))?;
            save_png_idat(path, width, height, &idat)
        }
    }
}

/// Write a PNG whose image data is the zlib stream `idat` (unfiltered or filtered rows
/// of 8-bit RGB), as one IDAT chunk.
fn save_png_idat(path: &Path, width: u32, height: u32, idat: &[u8]) -> Result<()> {
    write_png(path, width, height, |mut enc| {
        enc.validate_sequence(false);
        enc.write_header().and_then(|mut w| {
            w.write_chunk(png::chunk::IDAT, idat)?;
            w.finish()
        })
    })
}

type Encoder<'a> = png::Encoder<'a, std::io::BufWriter<std::fs::File>>;

fn write_png(
    path: &Path,
    width: u32,
    height: u32,
    body: impl FnOnce(Encoder<'_>) -> std::result::Result<(), png::EncodingError>,
) -> Result<()> {
    if let Some(dir) = path.parent()
        && !dir.as_os_str().is_empty()
    {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let file =
        std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), width, height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    body(enc).with_context(|| format!("cannot write {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    /// An RGB test picture like a plot: white, flat bands, lines and a gradient.
    fn picture(width: u32, height: u32) -> Vec<u8> {
        let mut buf = vec![255u8; (width * height * 3) as usize];
        for y in 0..height {
            for x in 0..width {
                let i = ((y * width + x) * 3) as usize;
                let px: [u8; 3] = if y % 37 == 0 || x == (y * 3) % width {
                    [0, 0, 0]
                } else if (100..140).contains(&y) {
                    [200, 30, 40]
                } else if x < 64 {
                    [(x * 4) as u8, (y % 256) as u8, 128]
                } else {
                    continue;
                };
                buf[i..i + 3].copy_from_slice(&px);
            }
        }
        buf
    }

    fn decode(path: &Path) -> (png::OutputInfo, Vec<u8>) {
        let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
        let mut reader = decoder.read_info().unwrap();
        let mut out = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut out).unwrap();
        out.truncate(info.buffer_size());
        (info, out)
    }

    /// Both compressions decode (with the png crate's decoder) to the very pixels drawn.
    #[test]
    fn png_round_trips_the_pixels() {
        let (width, height) = (301, 203);
        let buf = picture(width, height);
        let dir = tempfile::tempdir().unwrap();
        for compression in [Compression::Fast, Compression::Small] {
            let path = dir.path().join(format!("{compression:?}.png"));
            save_png(&path, &buf, width, height, compression).unwrap();
            let (info, out) = decode(&path);
            assert_eq!((info.width, info.height), (width, height));
            assert_eq!(info.color_type, png::ColorType::Rgb);
            assert_eq!(out, buf, "{compression:?}");
        }
    }

    /// The image data deflated in 1 to 7 parts (one row a part, and parts of unequal
    /// length) by 1 to 3 threads is one valid zlib stream: zlib's own decoder (which checks the Adler-32
    /// trailer) inflates it to the filter-0 rows built here byte by byte.
    #[test]
    fn parts_join_into_one_zlib_stream() {
        let (width, height) = (97u32, 7u32);
        let buf = picture(width, height);
        let row_bytes = width as usize * 3;
        let mut want = Vec::new();
        for row in buf.chunks(row_bytes) {
            want.push(0);
            want.extend_from_slice(row);
        }
        for (parts, workers) in (1..=7).flat_map(|p| [(p, 1), (p, 2), (p, 3)]) {
            let z = zlib_unfiltered_rows(&buf, row_bytes, parts, workers).unwrap();
            let mut got = Vec::new();
            flate2::read::ZlibDecoder::new(&z[..])
                .read_to_end(&mut got)
                .unwrap_or_else(|e| panic!("{parts} parts, {workers} workers: {e}"));
            assert_eq!(got, want, "{parts} parts, {workers} workers");
            // A wrong checksum is refused: the trailer is checked, not ignored.
            let mut bad = z.clone();
            *bad.last_mut().unwrap() ^= 1;
            assert!(
                flate2::read::ZlibDecoder::new(&bad[..])
                    .read_to_end(&mut Vec::new())
                    .is_err()
            );
        }
    }
}
