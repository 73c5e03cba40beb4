//! The deflate of PNG image data in parts, as pigz does: every part is a raw deflate
//! stream ended by a sync flush (a byte-aligned, non-final block end), the last one by the
//! final block; the parts are joined behind one zlib header and followed by the Adler-32
//! of the whole image data, combined from the parts' checksums. A decoder sees one
//! ordinary zlib stream. Each part starts with an empty dictionary, which costs a few
//! hundred bytes per part.

use flate2::{Compress, FlushCompress, Status};

/// zlib level of [`super::Compression::Fast`]: on the run plot (1400×950, flat colours and
/// anti-aliased text, unfiltered rows) level 1 takes 2.4 ms on one core and 194 kB,
/// against 3.1 ms and 152 kB at level 2, 4.2 ms and 144 kB at level 3 (Up or Sub filters:
/// no faster, larger), 5.6 ms and 280 kB for the RLE strategy, 20+ ms and 127 kB for
/// adaptive filters at level 6, 2.7–3.6 ms and 1–2.4 MB for fdeflate. In the hour's run
/// level 1 makes the PNG phase 6.7 → 6.1 ms (25 interleaved runs) for 40 kB more.
const FAST_LEVEL: u32 = 1;

/// The zlib header zlib itself writes for levels 0–1 (deflate, 32 kB window, FLEVEL 0,
/// "fastest"; the header is a multiple of 31, as RFC 1950 requires).
const ZLIB_HEADER: [u8; 2] = [0x78, 0x01];

/// One part of the image data, deflated: the raw deflate bytes, the Adler-32 of the
/// part's uncompressed bytes (row filter bytes included) and their number.
pub(super) struct Part {
    deflated: Vec<u8>,
    adler: u32,
    len: u64,
}

/// A compressor at the fast level, kept for several parts: making one allocates and
/// zeroes some 300 kB (about 0.1 ms with its page faults on this machine, where a figure
/// has eleven parts), resetting it for the next part only clears its hash table.
pub(crate) struct Deflater(Compress);

impl Default for Deflater {
    fn default() -> Deflater {
        Deflater::new()
    }
}

impl Deflater {
    /// A compressor at [`FAST_LEVEL`], raw deflate (the zlib framing is [`zlib_join`]'s).
    pub(crate) fn new() -> Deflater {
        Deflater(Compress::new(flate2::Compression::new(FAST_LEVEL), false))
    }

    /// Deflate image rows (RGB bytes each) as PNG image data with filter type 0 (None)
    /// on every row; `last` ends the stream, otherwise the part ends with a sync flush so
    /// that the next part can follow it. The compressor starts afresh (reset), so a part's
    /// bytes do not depend on what it deflated before.
    pub(super) fn part<'a>(
        &mut self,
        rows: impl Iterator<Item = &'a [u8]>,
        last: bool,
    ) -> std::io::Result<Part> {
        let c = &mut self.0;
        c.reset();
        let mut out = Vec::with_capacity(1 << 16);
        let mut adler = 1;
        let mut len = 0u64;
        for row in rows {
            feed(c, &[0], &mut out, FlushCompress::None)?;
            adler = zlib_rs::adler32::adler32(adler, &[0]);
            len += 1;
            feed(c, row, &mut out, FlushCompress::None)?;
            adler = zlib_rs::adler32::adler32(adler, row);
            len += row.len() as u64;
        }
        let flush = if last {
            FlushCompress::Finish
        } else {
            FlushCompress::Sync
        };
        feed(c, &[], &mut out, flush)?;
        Ok(Part {
            deflated: out,
            adler,
            len,
        })
    }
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
pub(super) fn zlib_join(parts: &[Part]) -> Vec<u8> {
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
