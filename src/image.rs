//! The image every renderer produces, how it is written out whole or not at all, and how
//! images are read back for comparison.

mod pfm;

use std::io::{BufWriter, Cursor, Write};
use std::path::Path;

use crate::{Error, Result};

/// Linear RGB, one `[r, g, b]` per pixel, rows from the top. Values are what the shading
/// formulas give (docs/shading.md); they are clamped only when quantised for a PNG.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<[f32; 3]>,
}

/// File formats an image can be written in or read from, chosen by the file extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImageFormat {
    /// 8-bit RGB, clamped to [0, 1], no gamma curve.
    Png,
    /// OpenEXR, 32-bit float RGB: the linear values exactly.
    Exr,
    /// Portable float map, 32-bit float RGB: the linear values exactly.
    Pfm,
}

impl ImageFormat {
    /// The format for `path`'s extension, or a clear error naming the ones there are.
    pub fn from_path(path: &Path) -> Result<ImageFormat> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("png") => Ok(ImageFormat::Png),
            Some("exr") => Ok(ImageFormat::Exr),
            Some("pfm") => Ok(ImageFormat::Pfm),
            _ => Err(Error::Invalid(format!(
                "{}: unknown image format; the name must end in .png, .exr or .pfm",
                path.display()
            ))),
        }
    }

    pub fn describe(self) -> &'static str {
        match self {
            ImageFormat::Png => "8-bit PNG",
            ImageFormat::Exr => "float EXR",
            ImageFormat::Pfm => "float PFM",
        }
    }
}

impl Image {
    /// A black image.
    pub fn new(width: u32, height: u32) -> Image {
        Image {
            width,
            height,
            pixels: vec![[0.0; 3]; width as usize * height as usize],
        }
    }

    pub fn pixel(&self, x: u32, y: u32) -> [f32; 3] {
        self.pixels[y as usize * self.width as usize + x as usize]
    }

    /// How many channel values are NaN or infinite, read from the bit pattern (all
    /// exponent bits set), so no float comparison can hide one. Always 0 for a correct
    /// render.
    pub fn non_finite_count(&self) -> usize {
        self.pixels
            .iter()
            .flatten()
            .filter(|v| is_non_finite_bits(**v))
            .count()
    }

    /// 8-bit RGB: each channel clamped to [0, 1] and rounded to the nearest of 256 levels,
    /// with no gamma curve (docs/shading.md, "Output").
    pub fn to_rgb8(&self) -> Vec<u8> {
        self.pixels.iter().flatten().map(|&v| quantize(v)).collect()
    }

    /// Writes the image to `path` in the format its extension names. The image goes to a
    /// temporary file beside `path` that is renamed over it once complete, so a failure
    /// leaves `path` as it was. An image with NaN or Inf values is refused.
    pub fn save(&self, path: &Path) -> Result<()> {
        let format = ImageFormat::from_path(path)?;
        self.refuse_non_finite()?;
        write_atomically(path, |out| self.encode(format, out))
    }

    /// Writes the image as a PNG to standard output (for `-o -`), whole: it is encoded in
    /// memory first, so a failure writes nothing.
    pub fn write_png_to_stdout(&self) -> Result<()> {
        self.refuse_non_finite()?;
        write_to_stdout(|out| self.encode(ImageFormat::Png, out))
    }

    fn refuse_non_finite(&self) -> Result<()> {
        match self.non_finite_count() {
            0 => Ok(()),
            count => Err(Error::NonFinite { count }),
        }
    }

    /// The image in `format`, written to `out`.
    fn encode(&self, format: ImageFormat, out: &mut dyn Write) -> std::result::Result<(), String> {
        match format {
            ImageFormat::Png => encode_png(&self.to_rgb8(), self.width, self.height, out),
            ImageFormat::Exr => {
                // The EXR encoder seeks, so the file is built in memory first.
                let float = self.to_rgb32f();
                let mut bytes = Cursor::new(Vec::new());
                float
                    .write_to(&mut bytes, image::ImageFormat::OpenExr)
                    .map_err(|e| e.to_string())?;
                out.write_all(bytes.get_ref()).map_err(|e| e.to_string())
            }
            ImageFormat::Pfm => pfm::write(self, out).map_err(|e| e.to_string()),
        }
    }

    fn to_rgb32f(&self) -> image::Rgb32FImage {
        let data: Vec<f32> = self.pixels.iter().flatten().copied().collect();
        image::Rgb32FImage::from_raw(self.width, self.height, data)
            .expect("the pixel count matches the size")
    }

    /// Reads a PNG (8- or 16-bit, to values k/255 or k/65535), EXR or PFM (float) image.
    pub fn load(path: &Path) -> Result<Image> {
        Image::load_described(path).map(|(image, _)| image)
    }

    /// As [`Image::load`], with what the file held in words ("16-bit PNG", "float EXR").
    pub fn load_described(path: &Path) -> Result<(Image, String)> {
        let format = ImageFormat::from_path(path)?;
        let unreadable = |reason: String| {
            Error::Invalid(format!(
                "{}: not a readable {}: {reason}",
                path.display(),
                format.describe()
            ))
        };
        let bytes = std::fs::read(path).map_err(|source| Error::Read {
            path: path.to_owned(),
            source,
        })?;
        if format == ImageFormat::Pfm {
            let image = pfm::read(&bytes).map_err(unreadable)?;
            return Ok((image, format.describe().to_owned()));
        }
        let kind = match format {
            ImageFormat::Png => image::ImageFormat::Png,
            _ => image::ImageFormat::OpenExr,
        };
        let dynamic = image::load_from_memory_with_format(&bytes, kind)
            .map_err(|e| unreadable(e.to_string()))?;
        let description = match format {
            ImageFormat::Png => {
                let color = dynamic.color();
                let bits = 8 * color.bytes_per_pixel() / color.channel_count().max(1);
                format!("{bits}-bit PNG")
            }
            _ => format.describe().to_owned(),
        };
        let decoded = dynamic.to_rgb32f();
        Ok((
            Image {
                width: decoded.width(),
                height: decoded.height(),
                pixels: decoded.pixels().map(|p| p.0).collect(),
            },
            description,
        ))
    }
}

/// An image already quantized to 8-bit RGB, three bytes a pixel, rows from the top: what a
/// PNG holds. The GPU makes one for a PNG output, so that a quarter of the float frame's
/// bytes come back to the host; [`Image::to_rgb8`] of the float frame gives the same bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rgb8Image {
    pub width: u32,
    pub height: u32,
    pub bytes: Vec<u8>,
}

impl Rgb8Image {
    /// Writes the image to `path`, whose name must end in .png, as [`Image::save`] writes
    /// one: to a temporary file renamed over `path` once complete.
    pub fn save(&self, path: &Path) -> Result<()> {
        match ImageFormat::from_path(path)? {
            ImageFormat::Png => write_atomically(path, |out| {
                encode_png(&self.bytes, self.width, self.height, out)
            }),
            other => Err(Error::Invalid(format!(
                "{}: an 8-bit image is written as a PNG, not as a {}",
                path.display(),
                other.describe()
            ))),
        }
    }

    /// Writes the image as a PNG to standard output, whole, as
    /// [`Image::write_png_to_stdout`] does.
    pub fn write_png_to_stdout(&self) -> Result<()> {
        write_to_stdout(|out| encode_png(&self.bytes, self.width, self.height, out))
    }
}

/// 8-bit RGB bytes as a PNG, written to `out`.
fn encode_png(
    rgb: &[u8],
    width: u32,
    height: u32,
    out: &mut dyn Write,
) -> std::result::Result<(), String> {
    use image::ImageEncoder;
    image::codecs::png::PngEncoder::new(out)
        .write_image(rgb, width, height, image::ExtendedColorType::Rgb8)
        .map_err(|e| e.to_string())
}

/// What `encode` writes, to standard output, whole: it is encoded in memory first, so a
/// failure writes nothing.
fn write_to_stdout(
    encode: impl FnOnce(&mut dyn Write) -> std::result::Result<(), String>,
) -> Result<()> {
    let mut bytes = Vec::new();
    let fail = |reason: String| Error::Write {
        path: "<stdout>".into(),
        reason,
    };
    encode(&mut bytes).map_err(fail)?;
    let _writing = WRITING
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    let mut stdout = std::io::stdout().lock();
    stdout
        .write_all(&bytes)
        .and_then(|()| stdout.flush())
        .map_err(|e| fail(e.to_string()))
}

/// True for NaN and both infinities: an f32 whose 8 exponent bits are all set.
pub fn is_non_finite_bits(v: f32) -> bool {
    const EXPONENT: u32 = 0x7f80_0000;
    v.to_bits() & EXPONENT == EXPONENT
}

/// One channel to 8 bits.
pub fn quantize(v: f32) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// The folder `path` is written into ("." for a bare file name).
fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// An I/O error's kind in words, without the temporary file's path that tempfile adds.
fn reason(e: &std::io::Error) -> String {
    std::io::Error::from(e.kind()).to_string()
}

/// Checks, before any work is done, that `path` can be written: its folder exists, a file
/// can be made in it, and `path` is not a folder. The error ([`Error::Unwritable`], bad
/// input) names `path` and says what is wrong with it.
pub fn check_output_path(path: &Path) -> Result<()> {
    let fail = |reason: String| {
        Err(Error::Unwritable {
            path: path.to_owned(),
            reason,
        })
    };
    let dir = folder_of(path);
    match std::fs::metadata(dir) {
        Err(_) => return fail(format!("the folder {} does not exist", dir.display())),
        Ok(m) if !m.is_dir() => return fail(format!("{} is not a folder", dir.display())),
        Ok(_) => {}
    }
    if path.is_dir() {
        return fail("it is a folder".into());
    }
    match tempfile::Builder::new()
        .prefix(".paprsek-check-")
        .tempfile_in(dir)
    {
        Ok(_probe) => Ok(()),
        Err(e) => fail(format!(
            "the folder {} is not writable ({})",
            dir.display(),
            reason(&e)
        )),
    }
}

/// Held through every [`write_atomically`], and forever by [`forbid_writes`].
static WRITING: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Waits for a file being written to be complete, then keeps any other from starting: a
/// process about to end abruptly (at its `--timeout`) calls it so that it leaves every
/// output whole or untouched, and no temporary file behind.
pub fn forbid_writes() {
    let guard = WRITING
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    std::mem::forget(guard);
}

/// Runs `fill` on a temporary file in `path`'s folder, then renames it to `path`. On any
/// failure the temporary file is removed and `path` is untouched.
pub fn write_atomically(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::result::Result<(), String>,
) -> Result<()> {
    let _writing = WRITING
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    let fail = |reason: String| Error::Write {
        path: path.to_owned(),
        reason,
    };
    let dir = folder_of(path);
    let mut builder = tempfile::Builder::new();
    builder.prefix(".paprsek-").suffix(".partial");
    // Temporary files are private (0600) by default; the output should get the ordinary
    // permissions a new file gets (0666 less the umask).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let temp = builder.tempfile_in(dir).map_err(|e| fail(reason(&e)))?;
    // Written through the plain file: the temporary file's own writer adds its path to
    // every error, and that file is gone by the time the message is read.
    let mut out = BufWriter::new(temp.as_file());
    fill(&mut out).map_err(fail)?;
    out.into_inner().map_err(|e| fail(reason(e.error())))?;
    temp.as_file().sync_all().map_err(|e| fail(reason(&e)))?;
    temp.persist(path).map_err(|e| fail(reason(&e.error)))?;
    Ok(())
}
