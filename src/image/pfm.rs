//! The portable float map: `PF`, width and height, a scale whose sign gives the byte order
//! (negative: little-endian), then float RGB rows from the bottom up. Small enough to
//! write by hand; the reader checks the header against the data before allocating.

use std::io::Write;

use super::Image;
use crate::scene::MAX_PIXELS;

pub fn write(image: &Image, out: &mut dyn Write) -> std::io::Result<()> {
    write!(out, "PF\n{} {}\n-1.0\n", image.width, image.height)?;
    let width = image.width as usize;
    for row in image.pixels.chunks(width.max(1)).rev() {
        for value in row.iter().flatten() {
            out.write_all(&value.to_le_bytes())?;
        }
    }
    Ok(())
}

/// The next whitespace-separated header token and the rest.
fn token(bytes: &[u8]) -> Option<(&str, &[u8])> {
    let start = bytes.iter().position(|b| !b.is_ascii_whitespace())?;
    let rest = &bytes[start..];
    let end = rest
        .iter()
        .position(|b| b.is_ascii_whitespace())
        .unwrap_or(rest.len());
    Some((std::str::from_utf8(&rest[..end]).ok()?, &rest[end..]))
}

fn whole<'a>(rest: &'a [u8], what: &str) -> Result<(u32, &'a [u8]), String> {
    let (t, rest) = token(rest).ok_or(format!("missing {what}"))?;
    let v = t
        .parse::<u32>()
        .map_err(|_| format!("{what} `{t}` is not a whole number"))?;
    Ok((v, rest))
}

pub fn read(bytes: &[u8]) -> Result<Image, String> {
    let (magic, rest) = token(bytes).ok_or("empty file")?;
    match magic {
        "PF" => {}
        "Pf" => return Err("greyscale PFM (`Pf`) is not supported; expected colour (`PF`)".into()),
        _ => return Err(format!("expected `PF`, found `{magic}`")),
    }
    let (width, rest) = whole(rest, "width")?;
    let (height, rest) = whole(rest, "height")?;
    let (scale, rest) = token(rest).ok_or("missing scale")?;
    let scale: f32 = scale
        .parse()
        .map_err(|_| format!("scale `{scale}` is not a number"))?;
    if scale == 0.0 || !scale.is_finite() {
        return Err("the scale must be a non-zero number".into());
    }
    // Exactly one whitespace byte separates the header from the data.
    let data = rest.get(1..).ok_or("no pixel data")?;
    let pixels = u64::from(width) * u64::from(height);
    if width == 0 || height == 0 || pixels > MAX_PIXELS {
        return Err(format!(
            "{width}x{height}: at least 1 and at most {MAX_PIXELS} pixels"
        ));
    }
    // The size is checked against the data before anything is allocated from it.
    let expected = pixels as usize * 12;
    if data.len() != expected {
        return Err(format!(
            "{width}x{height} needs {expected} bytes of pixels, the file has {}",
            data.len()
        ));
    }
    let little = scale < 0.0;
    let value = |b: &[u8]| {
        let b = [b[0], b[1], b[2], b[3]];
        if little {
            f32::from_le_bytes(b)
        } else {
            f32::from_be_bytes(b)
        }
    };
    // Stored bottom row first.
    let pixels = data
        .chunks_exact(width as usize * 12)
        .rev()
        .flat_map(|row| row.chunks_exact(12))
        .map(|p| [value(&p[0..4]), value(&p[4..8]), value(&p[8..12])])
        .collect();
    Ok(Image {
        width,
        height,
        pixels,
    })
}
