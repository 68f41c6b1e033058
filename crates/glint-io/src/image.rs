//! Image readers and writers: OpenEXR, PNG and PFM.
//!
//! An [`Image`] is linear RGB, three `f32` per pixel, row-major with the top row first.
//! The format is chosen by the file extension (case-insensitive):
//!
//! | ext    | write                                      | read                                          |
//! |--------|--------------------------------------------|-----------------------------------------------|
//! | `.exr` | float32 R, G, B, ZIP (16 lines) scanlines  | any compression the `exr` crate knows (PIZ, ZIP, RLE, …), half/float/uint, R,G,B or Y |
//! | `.png` | 8-bit sRGB (transfer function, then clamp) | 8/16-bit grey, grey+alpha, RGB, RGBA; sRGB → linear, alpha dropped (kept, linear, by [`read_texture_image_with_alpha`]) |
//! | `.pfm` | "PF", little endian, bottom row first      | "PF" (RGB) and "Pf" (grey), either endianness |
//!
//! Every write is atomic: the bytes go to a temporary file `.<name>.tmp-<pid>` in the same
//! directory, which is then renamed over the destination, so a reader (or a crash) never sees a
//! half-written image. Malformed input gives an [`ImageError`] naming the file; decoding never
//! panics (the third-party decoders are additionally run under `catch_unwind`).

use std::fs;
use std::io::{Cursor, Write};
use std::path::{Path, PathBuf};

/// Linear RGB image: `data[3 * (y * width + x) + c]`, top row first.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub data: Vec<f32>,
}

impl Image {
    /// A black image.
    pub fn new(width: u32, height: u32) -> Image {
        Image {
            width,
            height,
            data: vec![0.0; width as usize * height as usize * 3],
        }
    }

    /// Wraps `data`; `None` if its length is not `3 * width * height`.
    pub fn from_data(width: u32, height: u32, data: Vec<f32>) -> Option<Image> {
        (data.len() == width as usize * height as usize * 3).then_some(Image {
            width,
            height,
            data,
        })
    }

    pub fn pixel_count(&self) -> usize {
        self.width as usize * self.height as usize
    }

    #[inline]
    pub fn get(&self, x: u32, y: u32) -> [f32; 3] {
        let i = 3 * (y as usize * self.width as usize + x as usize);
        [self.data[i], self.data[i + 1], self.data[i + 2]]
    }

    #[inline]
    pub fn set(&mut self, x: u32, y: u32, rgb: [f32; 3]) {
        let i = 3 * (y as usize * self.width as usize + x as usize);
        self.data[i..i + 3].copy_from_slice(&rgb);
    }

    /// Whether `data` has the length the dimensions call for.
    pub fn is_consistent(&self) -> bool {
        self.data.len() == self.pixel_count() * 3
    }
}

/// The extensions [`write_image`] and [`read_image`] understand.
pub const SUPPORTED_EXTENSIONS: &str = ".exr, .png, .pfm";

#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: OpenEXR: {source}")]
    Exr {
        path: PathBuf,
        #[source]
        source: exr::error::Error,
    },
    #[error("{path}: PNG: {source}")]
    Png {
        path: PathBuf,
        #[source]
        source: ::image::ImageError,
    },
    #[error("{path}: unsupported image format {ext:?} (supported: {SUPPORTED_EXTENSIONS})")]
    UnsupportedFormat { path: PathBuf, ext: String },
    #[error("{path}: {msg}")]
    Malformed { path: PathBuf, msg: String },
    #[error("{path}: invalid image to write: {msg}")]
    Invalid { path: PathBuf, msg: String },
}

impl ImageError {
    fn malformed(path: &Path, msg: impl Into<String>) -> ImageError {
        ImageError::Malformed {
            path: path.to_path_buf(),
            msg: msg.into(),
        }
    }
    fn io(path: &Path, source: std::io::Error) -> ImageError {
        ImageError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Exr,
    Png,
    Pfm,
}

fn format_of(path: &Path) -> Result<Format, ImageError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "exr" => Ok(Format::Exr),
        "png" => Ok(Format::Png),
        "pfm" => Ok(Format::Pfm),
        _ => Err(ImageError::UnsupportedFormat {
            path: path.to_path_buf(),
            ext: if ext.is_empty() {
                "(none)".into()
            } else {
                format!(".{ext}")
            },
        }),
    }
}

// ---------------------------------------------------------------------------------------------
// sRGB

/// The sRGB transfer function (linear → encoded), unclamped: values outside [0, 1] map
/// through the same pieces (negative values stay on the linear segment).
#[inline]
pub fn srgb_encode(linear: f32) -> f32 {
    if linear <= 0.003_130_8 {
        12.92 * linear
    } else {
        1.055 * linear.powf(1.0 / 2.4) - 0.055
    }
}

/// The inverse sRGB transfer function (encoded → linear).
#[inline]
pub fn srgb_decode(encoded: f32) -> f32 {
    if encoded <= 0.040_45 {
        encoded / 12.92
    } else {
        ((encoded + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear value → 8-bit sRGB: transfer function first, clamp to [0, 1] only at the end,
/// round to nearest. NaN becomes 0.
#[inline]
pub fn linear_to_srgb8(linear: f32) -> u8 {
    let s = srgb_encode(linear);
    if s.is_nan() {
        return 0;
    }
    (s.clamp(0.0, 1.0) * 255.0).round() as u8
}

fn srgb8_to_linear_table() -> [f32; 256] {
    let mut t = [0.0f32; 256];
    for (i, v) in t.iter_mut().enumerate() {
        *v = srgb_decode(i as f32 / 255.0);
    }
    t
}

// ---------------------------------------------------------------------------------------------
// Atomic writes

fn temp_path_for(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "image".into());
    let tmp = format!(".{}.tmp-{}", name, std::process::id());
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.join(tmp),
        _ => PathBuf::from(tmp),
    }
}

/// Writes `bytes` to `path` through a temporary file in the same directory and a rename.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ImageError> {
    let tmp = temp_path_for(path);
    let result = (|| {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(ImageError::io(path, e));
    }
    Ok(())
}

fn check_image(path: &Path, img: &Image) -> Result<(), ImageError> {
    if !img.is_consistent() {
        return Err(ImageError::Invalid {
            path: path.to_path_buf(),
            msg: format!(
                "{}x{} image has {} floats, expected {}",
                img.width,
                img.height,
                img.data.len(),
                img.pixel_count() * 3
            ),
        });
    }
    if img.width == 0 || img.height == 0 {
        return Err(ImageError::Invalid {
            path: path.to_path_buf(),
            msg: format!("empty image ({}x{})", img.width, img.height),
        });
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Writers

/// Writes `img` to `path`, choosing the format by extension (`.exr`, `.png`, `.pfm`).
pub fn write_image(path: &Path, img: &Image) -> Result<(), ImageError> {
    let fmt = format_of(path)?;
    check_image(path, img)?;
    let bytes = match fmt {
        Format::Exr => encode_exr(path, &[("", img)])?,
        Format::Png => encode_png(path, img)?,
        Format::Pfm => encode_pfm(img),
    };
    write_atomic(path, &bytes)
}

/// Writes an EXR with several RGB layers in one part: the layer named `""` becomes the
/// channels `R`, `G`, `B`, any other layer `name` becomes `name.R`, `name.G`, `name.B`
/// (the OpenEXR layer naming convention pbrt-v4 and Mitsuba use for AOVs). All layers must
/// have the same size. Float32, ZIP compression, atomic.
pub fn write_exr_layers(path: &Path, layers: &[(&str, &Image)]) -> Result<(), ImageError> {
    if layers.is_empty() {
        return Err(ImageError::Invalid {
            path: path.to_path_buf(),
            msg: "no layers to write".into(),
        });
    }
    for (i, (name, img)) in layers.iter().enumerate() {
        check_image(path, img)?;
        if (img.width, img.height) != (layers[0].1.width, layers[0].1.height) {
            return Err(ImageError::Invalid {
                path: path.to_path_buf(),
                msg: format!(
                    "layer {name:?} is {}x{}, layer {:?} is {}x{}",
                    img.width, img.height, layers[0].0, layers[0].1.width, layers[0].1.height
                ),
            });
        }
        if layers[..i].iter().any(|(n, _)| n == name) {
            return Err(ImageError::Invalid {
                path: path.to_path_buf(),
                msg: format!("layer name {name:?} given twice"),
            });
        }
    }
    let bytes = encode_exr(path, layers)?;
    write_atomic(path, &bytes)
}

fn encode_exr(path: &Path, layers: &[(&str, &Image)]) -> Result<Vec<u8>, ImageError> {
    use exr::prelude::*;
    let (w, h) = (layers[0].1.width as usize, layers[0].1.height as usize);
    let mut channels: SmallVec<[AnyChannel<FlatSamples>; 4]> = SmallVec::new();
    for (name, img) in layers {
        for (c, cname) in ["R", "G", "B"].iter().enumerate() {
            let full = if name.is_empty() {
                cname.to_string()
            } else {
                format!("{name}.{cname}")
            };
            let samples: Vec<f32> = img.data.iter().skip(c).step_by(3).copied().collect();
            channels.push(AnyChannel::new(full.as_str(), FlatSamples::F32(samples)));
        }
    }
    let layer = Layer::new(
        (w, h),
        LayerAttributes::default(),
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(channels),
    );
    let image = exr::prelude::Image::from_layer(layer);
    let mut buf = Cursor::new(Vec::new());
    image
        .write()
        .non_parallel()
        .to_buffered(&mut buf)
        .map_err(|source| ImageError::Exr {
            path: path.to_path_buf(),
            source,
        })?;
    Ok(buf.into_inner())
}

fn encode_png(path: &Path, img: &Image) -> Result<Vec<u8>, ImageError> {
    use ::image::ImageEncoder;
    let bytes: Vec<u8> = img.data.iter().map(|&v| linear_to_srgb8(v)).collect();
    let mut buf = Vec::new();
    ::image::codecs::png::PngEncoder::new(&mut buf)
        .write_image(
            &bytes,
            img.width,
            img.height,
            ::image::ExtendedColorType::Rgb8,
        )
        .map_err(|source| ImageError::Png {
            path: path.to_path_buf(),
            source,
        })?;
    Ok(buf)
}

fn encode_pfm(img: &Image) -> Vec<u8> {
    let (w, h) = (img.width as usize, img.height as usize);
    let header = format!("PF\n{} {}\n-1.0\n", w, h);
    let mut out = Vec::with_capacity(header.len() + w * h * 12);
    out.extend_from_slice(header.as_bytes());
    for y in (0..h).rev() {
        for v in &img.data[3 * y * w..3 * (y + 1) * w] {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    out
}

// ---------------------------------------------------------------------------------------------
// Readers

/// Reads an image, choosing the format by extension (`.exr`, `.png`, `.pfm`).
pub fn read_image(path: &Path) -> Result<Image, ImageError> {
    match format_of(path)? {
        Format::Exr => read_exr_layer(path, ""),
        Format::Png => {
            let bytes = fs::read(path).map_err(|e| ImageError::io(path, e))?;
            decode_png(path, &bytes)
        }
        Format::Pfm => {
            let bytes = fs::read(path).map_err(|e| ImageError::io(path, e))?;
            decode_pfm(path, &bytes)
        }
    }
}

/// Reads one RGB layer of an EXR: `layer = ""` the main channels `R`, `G`, `B` (or a single
/// `Y` channel, replicated), any other name the channels `layer.R`, `layer.G`, `layer.B`
/// (or `layer.Y`). All parts of a multi-part file are searched, the first match wins; the
/// size is that part's data window.
pub fn read_exr_layer(path: &Path, layer: &str) -> Result<Image, ImageError> {
    let bytes = fs::read(path).map_err(|e| ImageError::io(path, e))?;
    decode_exr_layer(path, &bytes, layer)
}

fn decode_exr_layer(path: &Path, bytes: &[u8], layer: &str) -> Result<Image, ImageError> {
    decode_exr_layer_alpha(path, bytes, layer, false).map(|(img, _)| img)
}

/// [`decode_exr_layer`], plus the layer's `A` (or `layer.A`) channel when `want_alpha`
/// and the part has one.
fn decode_exr_layer_alpha(
    path: &Path,
    bytes: &[u8],
    layer: &str,
    want_alpha: bool,
) -> Result<(Image, Option<Vec<f32>>), ImageError> {
    use exr::prelude::*;
    let decoded = std::panic::catch_unwind(|| {
        read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .all_layers()
            .all_attributes()
            .non_parallel()
            .from_buffered(Cursor::new(bytes))
    });
    let image = match decoded {
        Ok(Ok(img)) => img,
        Ok(Err(source)) => {
            return Err(ImageError::Exr {
                path: path.to_path_buf(),
                source,
            })
        }
        Err(_) => {
            return Err(ImageError::malformed(
                path,
                "OpenEXR decoder failed (malformed file)",
            ))
        }
    };
    let full = |c: &str| {
        if layer.is_empty() {
            c.to_string()
        } else {
            format!("{layer}.{c}")
        }
    };
    let mut found_names = Vec::new();
    for part in &image.layer_data {
        // A part with a layer name prefixes its channels with it (multi-part convention).
        let prefix = part
            .attributes
            .layer_name
            .as_ref()
            .map(|n| format!("{n}."))
            .unwrap_or_default();
        let find = |name: &str| {
            part.channel_data.list.iter().find(|ch| {
                let n = ch.name.to_string();
                n == name || (!prefix.is_empty() && format!("{prefix}{n}") == name)
            })
        };
        for ch in &part.channel_data.list {
            found_names.push(format!("{prefix}{}", ch.name));
        }
        let (w, h) = (part.size.0, part.size.1);
        let rgb = [find(&full("R")), find(&full("G")), find(&full("B"))];
        let chans: [&AnyChannel<FlatSamples>; 3] = match rgb {
            [Some(r), Some(g), Some(b)] => [r, g, b],
            _ => match find(&full("Y")) {
                Some(y) => [y, y, y],
                None => continue,
            },
        };
        if chans.iter().any(|c| c.sampling != Vec2(1, 1)) {
            return Err(ImageError::malformed(
                path,
                "subsampled channels are not supported",
            ));
        }
        let n = w * h;
        if chans.iter().any(|c| c.sample_data.len() != n) {
            return Err(ImageError::malformed(
                path,
                "channel sample count does not match the data window",
            ));
        }
        let (width, height) = (
            u32::try_from(w).map_err(|_| ImageError::malformed(path, "image too wide"))?,
            u32::try_from(h).map_err(|_| ImageError::malformed(path, "image too tall"))?,
        );
        let mut data = vec![0.0f32; n * 3];
        for (c, ch) in chans.iter().enumerate() {
            for (i, v) in ch.sample_data.values_as_f32().enumerate() {
                data[3 * i + c] = v;
            }
        }
        let alpha = match find(&full("A")) {
            Some(a) if want_alpha && a.sampling == Vec2(1, 1) && a.sample_data.len() == n => {
                Some(a.sample_data.values_as_f32().collect::<Vec<f32>>())
            }
            _ => None,
        };
        return Ok((
            crate::image::Image {
                width,
                height,
                data,
            },
            alpha,
        ));
    }
    let wanted = if layer.is_empty() {
        "R, G, B (or Y)".to_string()
    } else {
        format!("{layer}.R, {layer}.G, {layer}.B (or {layer}.Y)")
    };
    Err(ImageError::malformed(
        path,
        format!(
            "no channels {wanted}; the file has: {}",
            if found_names.is_empty() {
                "none".to_string()
            } else {
                found_names.join(", ")
            }
        ),
    ))
}

fn decode_dynamic(path: &Path, bytes: &[u8]) -> Result<::image::DynamicImage, ImageError> {
    let decoded = std::panic::catch_unwind(|| {
        ::image::load_from_memory_with_format(bytes, ::image::ImageFormat::Png)
    });
    match decoded {
        Ok(Ok(img)) => Ok(img),
        Ok(Err(source)) => Err(ImageError::Png {
            path: path.to_path_buf(),
            source,
        }),
        Err(_) => Err(ImageError::malformed(
            path,
            "PNG decoder failed (malformed file)",
        )),
    }
}

fn decode_png(path: &Path, bytes: &[u8]) -> Result<Image, ImageError> {
    use ::image::DynamicImage as D;
    let img = decode_dynamic(path, bytes)?;
    let (width, height) = (img.width(), img.height());
    let data: Vec<f32> = match &img {
        D::ImageLuma8(_) | D::ImageLumaA8(_) | D::ImageRgb8(_) | D::ImageRgba8(_) => {
            let table = srgb8_to_linear_table();
            img.to_rgb8()
                .as_raw()
                .iter()
                .map(|&v| table[v as usize])
                .collect()
        }
        _ => img
            .to_rgb16()
            .as_raw()
            .iter()
            .map(|&v| srgb_decode(v as f32 / 65535.0))
            .collect(),
    };
    Ok(Image {
        width,
        height,
        data,
    })
}

/// Reads an 8-bit PNG as raw bytes of one channel (label masks): `(width, height, data)`,
/// row-major, top row first. Grey PNGs give their values; for grey+alpha, RGB or RGBA PNGs the
/// first channel is returned (as numpy's `mask[..., 0]`). 16-bit PNGs are an error.
pub fn read_png_u8_gray(path: &Path) -> Result<(u32, u32, Vec<u8>), ImageError> {
    use ::image::DynamicImage as D;
    let bytes = fs::read(path).map_err(|e| ImageError::io(path, e))?;
    let img = decode_dynamic(path, &bytes)?;
    let (w, h) = (img.width(), img.height());
    let first = |raw: &[u8], n: usize| raw.iter().step_by(n).copied().collect::<Vec<u8>>();
    let data = match img {
        D::ImageLuma8(b) => b.into_raw(),
        D::ImageLumaA8(b) => first(b.as_raw(), 2),
        D::ImageRgb8(b) => first(b.as_raw(), 3),
        D::ImageRgba8(b) => first(b.as_raw(), 4),
        other => {
            return Err(ImageError::malformed(
                path,
                format!("expected an 8-bit PNG, found {:?}", other.color()),
            ))
        }
    };
    Ok((w, h, data))
}

fn decode_pfm(path: &Path, bytes: &[u8]) -> Result<Image, ImageError> {
    // Header: three whitespace-separated tokens after the magic, then exactly one whitespace
    // byte, then the raster.
    let mut pos = 0usize;
    let mut token = |what: &str| -> Result<String, ImageError> {
        while pos < bytes.len() && bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        let start = pos;
        while pos < bytes.len() && !bytes[pos].is_ascii_whitespace() && pos - start < 64 {
            pos += 1;
        }
        if start == pos {
            return Err(ImageError::malformed(
                path,
                format!("PFM header: missing {what}"),
            ));
        }
        Ok(String::from_utf8_lossy(&bytes[start..pos]).into_owned())
    };
    let magic = token("magic")?;
    let channels = match magic.as_str() {
        "PF" => 3usize,
        "Pf" => 1usize,
        _ => {
            return Err(ImageError::malformed(
                path,
                format!("not a PFM file (magic {magic:?}, expected \"PF\" or \"Pf\")"),
            ))
        }
    };
    let parse_dim = |s: String, what: &str| -> Result<u32, ImageError> {
        s.parse::<u32>()
            .ok()
            .filter(|&v| v > 0)
            .ok_or_else(|| ImageError::malformed(path, format!("PFM header: bad {what} {s:?}")))
    };
    let w_tok = token("width")?;
    let h_tok = token("height")?;
    let s_tok = token("scale")?;
    let width = parse_dim(w_tok, "width")?;
    let height = parse_dim(h_tok, "height")?;
    let scale: f32 = s_tok
        .parse()
        .ok()
        .filter(|s: &f32| s.is_finite() && *s != 0.0)
        .ok_or_else(|| ImageError::malformed(path, format!("PFM header: bad scale {s_tok:?}")))?;
    let little = scale < 0.0;
    if pos >= bytes.len() || !bytes[pos].is_ascii_whitespace() {
        return Err(ImageError::malformed(
            path,
            "PFM header: no whitespace after the scale",
        ));
    }
    pos += 1;
    let (w, h) = (width as usize, height as usize);
    let need = w
        .checked_mul(h)
        .and_then(|n| n.checked_mul(channels * 4))
        .ok_or_else(|| ImageError::malformed(path, "PFM: image too large"))?;
    let raster = &bytes[pos..];
    if raster.len() < need {
        return Err(ImageError::malformed(
            path,
            format!(
                "PFM: truncated raster ({} bytes, {}x{}x{} floats need {})",
                raster.len(),
                w,
                h,
                channels,
                need
            ),
        ));
    }
    let mut data = vec![0.0f32; w * h * 3];
    for (i, chunk) in raster[..need].chunks_exact(4).enumerate() {
        let b = [chunk[0], chunk[1], chunk[2], chunk[3]];
        let v = if little {
            f32::from_le_bytes(b)
        } else {
            f32::from_be_bytes(b)
        };
        let pix = i / channels;
        let (row_from_bottom, x) = (pix / w, pix % w);
        let y = h - 1 - row_from_bottom;
        let dst = 3 * (y * w + x);
        if channels == 3 {
            data[dst + i % 3] = v;
        } else {
            data[dst..dst + 3].fill(v);
        }
    }
    Ok(Image {
        width,
        height,
        data,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_roundtrip_and_known_values() {
        for i in 0..=1000 {
            let x = i as f32 / 1000.0;
            assert!((srgb_decode(srgb_encode(x)) - x).abs() < 1e-5, "{x}");
        }
        assert_eq!(linear_to_srgb8(0.0), 0);
        assert_eq!(linear_to_srgb8(1.0), 255);
        assert_eq!(linear_to_srgb8(4.0), 255);
        assert_eq!(linear_to_srgb8(-1.0), 0);
        assert_eq!(linear_to_srgb8(f32::NAN), 0);
        // 0.5 linear is 0.7354 encoded → 187.5…, rounds to 188.
        assert_eq!(linear_to_srgb8(0.5), 188);
        assert_eq!(linear_to_srgb8(0.214_041_14), 128);
    }

    #[test]
    fn unknown_extension_names_path_and_formats() {
        let e = write_image(Path::new("/tmp/x.tga"), &Image::new(1, 1)).unwrap_err();
        let s = e.to_string();
        assert!(
            s.contains("/tmp/x.tga") && s.contains(".exr") && s.contains(".pfm"),
            "{s}"
        );
        let e = read_image(Path::new("/tmp/noext")).unwrap_err();
        assert!(e.to_string().contains("(none)"));
    }

    #[test]
    fn malformed_pfm_is_an_error() {
        let p = Path::new("bad.pfm");
        for bytes in [
            &b""[..],
            b"P6\n1 1\n255\n",
            b"PF\n2 2\n-1.0\n\0\0\0\0",
            b"PF\n0 2\n-1.0\n",
            b"PF\n99999999999 99999999999\n-1.0\n",
            b"PF\n1 1\nnan\n\0\0\0\0\0\0\0\0\0\0\0\0",
            b"PF\n1 1\n-1.0",
        ] {
            assert!(
                decode_pfm(p, bytes).is_err(),
                "{:?}",
                String::from_utf8_lossy(bytes)
            );
        }
    }

    #[test]
    fn pfm_big_endian_grey() {
        let mut b = b"Pf\n2 1\n1.0\n".to_vec();
        b.extend_from_slice(&1.5f32.to_be_bytes());
        b.extend_from_slice(&(-2.0f32).to_be_bytes());
        let img = decode_pfm(Path::new("g.pfm"), &b).unwrap();
        assert_eq!(img.data, vec![1.5, 1.5, 1.5, -2.0, -2.0, -2.0]);
    }
}

// ---------------------------------------------------------------------------------------------
// Texture images

/// How 8- and 16-bit pixel values map to linear values (pbrt-v4 `ColorEncoding`, the
/// "encoding" parameter of image textures): "sRGB", "linear" or "gamma g". Floating-point
/// images (EXR, PFM, HDR) are linear whatever the encoding says, as in pbrt-v4.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ColorEncoding {
    Linear,
    Srgb,
    Gamma(f32),
}

impl ColorEncoding {
    pub fn parse(s: &str) -> Option<ColorEncoding> {
        match s {
            "linear" => Some(ColorEncoding::Linear),
            "sRGB" | "srgb" => Some(ColorEncoding::Srgb),
            _ => {
                let g = s.strip_prefix("gamma ")?.trim().parse::<f32>().ok()?;
                (g.is_finite() && g > 0.0).then_some(ColorEncoding::Gamma(g))
            }
        }
    }

    /// Encoded value in [0, 1] → linear.
    #[inline]
    pub fn to_linear(self, v: f32) -> f32 {
        match self {
            ColorEncoding::Linear => v,
            ColorEncoding::Srgb => srgb_decode(v),
            ColorEncoding::Gamma(g) => v.max(0.0).powf(g),
        }
    }
}

/// The extensions [`read_texture_image`] understands.
pub const TEXTURE_EXTENSIONS: &str = ".png, .tga, .hdr, .exr, .pfm";

/// Reads an image for a texture as linear RGB (grey images replicated), top row first:
/// PNG and TGA through `encoding`, HDR (Radiance RGBE), EXR and PFM as stored. Any alpha
/// channel is dropped (pbrt-v4's image textures never read it); see
/// [`read_texture_image_with_alpha`].
pub fn read_texture_image(path: &Path, encoding: ColorEncoding) -> Result<Image, ImageError> {
    read_texture(path, encoding, false).map(|(img, _)| img)
}

/// [`read_texture_image`] and the file's alpha channel, `alpha[y * width + x]`: PNG
/// grey+alpha and RGBA (8 and 16 bit, and palettes with transparency), 32-bit TGA, EXR `A`.
/// Alpha is coverage, not colour: it is never passed through `encoding` (8-bit a/255,
/// 16-bit a/65535, floats as stored). `None` when the file has no alpha channel; an
/// all-ones alpha is returned as read (see [`is_opaque`]).
pub fn read_texture_image_with_alpha(
    path: &Path,
    encoding: ColorEncoding,
) -> Result<(Image, Option<Vec<f32>>), ImageError> {
    read_texture(path, encoding, true)
}

fn read_texture(
    path: &Path,
    encoding: ColorEncoding,
    want_alpha: bool,
) -> Result<(Image, Option<Vec<f32>>), ImageError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .unwrap_or_default();
    let fmt = match ext.as_str() {
        "png" => ::image::ImageFormat::Png,
        "tga" => ::image::ImageFormat::Tga,
        "hdr" => ::image::ImageFormat::Hdr,
        "exr" => {
            let bytes = fs::read(path).map_err(|e| ImageError::io(path, e))?;
            return decode_exr_layer_alpha(path, &bytes, "", want_alpha);
        }
        "pfm" => return read_image(path).map(|img| (img, None)),
        _ => {
            return Err(ImageError::Malformed {
                path: path.to_path_buf(),
                msg: format!(
                    "unsupported texture image format {:?} (supported: {TEXTURE_EXTENSIONS})",
                    if ext.is_empty() {
                        "(none)".to_string()
                    } else {
                        format!(".{ext}")
                    }
                ),
            })
        }
    };
    let bytes = fs::read(path).map_err(|e| ImageError::io(path, e))?;
    let decoded = std::panic::catch_unwind(|| ::image::load_from_memory_with_format(&bytes, fmt));
    let img = match decoded {
        Ok(Ok(img)) => img,
        Ok(Err(source)) => {
            return Err(ImageError::Png {
                path: path.to_path_buf(),
                source,
            })
        }
        Err(_) => {
            return Err(ImageError::malformed(
                path,
                "decoder failed (malformed file)",
            ))
        }
    };
    use ::image::DynamicImage as D;
    let (width, height) = (img.width(), img.height());
    let data: Vec<f32> = match &img {
        D::ImageRgb32F(_) | D::ImageRgba32F(_) => img.to_rgb32f().into_raw(),
        D::ImageLuma8(_) | D::ImageLumaA8(_) | D::ImageRgb8(_) | D::ImageRgba8(_) => {
            let table: Vec<f32> = (0..256)
                .map(|i| encoding.to_linear(i as f32 / 255.0))
                .collect();
            img.to_rgb8()
                .as_raw()
                .iter()
                .map(|&v| table[v as usize])
                .collect()
        }
        _ => img
            .to_rgb16()
            .as_raw()
            .iter()
            .map(|&v| encoding.to_linear(v as f32 / 65535.0))
            .collect(),
    };
    let alpha = if want_alpha && img.color().has_alpha() {
        let every = |raw: &[u8], n: usize| -> Vec<f32> {
            raw.iter()
                .skip(n - 1)
                .step_by(n)
                .map(|&v| v as f32 / 255.0)
                .collect()
        };
        let every16 = |raw: &[u16], n: usize| -> Vec<f32> {
            raw.iter()
                .skip(n - 1)
                .step_by(n)
                .map(|&v| v as f32 / 65535.0)
                .collect()
        };
        let a = match &img {
            D::ImageLumaA8(b) => every(b.as_raw(), 2),
            D::ImageRgba8(b) => every(b.as_raw(), 4),
            D::ImageLumaA16(b) => every16(b.as_raw(), 2),
            D::ImageRgba16(b) => every16(b.as_raw(), 4),
            _ => img
                .to_rgba32f()
                .into_raw()
                .into_iter()
                .skip(3)
                .step_by(4)
                .collect(),
        };
        Some(a)
    } else {
        None
    };
    Ok((
        Image {
            width,
            height,
            data,
        },
        alpha,
    ))
}

/// Whether every alpha value is exactly 1: pbrt-v4's `MIPMap::CreateFromFile` drops such
/// an alpha channel, and glint keeps no alpha plane for it.
pub fn is_opaque(a: &[f32]) -> bool {
    a.iter().all(|&v| v == 1.0)
}
