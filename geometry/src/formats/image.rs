//! Texture images: PNG and JPEG decoded to RGBA8 [`Texture`]s, and PNG
//! encoded for export.
//!
//! The format is recognised from the bytes, not the name. The size in the
//! header is checked against [`LoadLimits::max_texture_texels`] and
//! [`MAX_TEXTURE_SIDE`] before any texel is allocated. JPEG is decoded with
//! zune-jpeg's portable code path (no CPU-specific intrinsics), so a file
//! gives the same texels on every machine. Basis Universal (KTX2) and WebP
//! images are refused with an error that says how to convert them.

use std::io::Cursor;
use std::string::String;
use std::vec::Vec;

use super::{FormatError, LoadLimits};
use crate::mesh::Rgba;
use crate::texture::{MAX_TEXTURE_SIDE, Texture};

/// The image formats recognised by their first bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Png,
    Jpeg,
    Ktx2,
    Webp,
}

fn sniff(bytes: &[u8]) -> Option<Kind> {
    if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        Some(Kind::Png)
    } else if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
        Some(Kind::Jpeg)
    } else if bytes.starts_with(b"\xABKTX 20\xBB") {
        Some(Kind::Ktx2)
    } else if bytes.len() >= 12 && &bytes[0..4] == b"RIFF" && &bytes[8..12] == b"WEBP" {
        Some(Kind::Webp)
    } else {
        None
    }
}

/// What to do with a Basis Universal texture.
pub(crate) const BASIS_ADVICE: &str = "homeseek does not transcode Basis Universal \
    (KHR_texture_basisu / KTX2). For HM3D, open the scene's `<id>.glb` from the `glb` \
    download (hm3d-<split>-glb-v0.2.tar, JPEG textures) rather than `<id>.basis.glb`; \
    otherwise decode the KTX2 images to PNG first (KTX-Software's `ktx extract`)";

/// Decodes a PNG or JPEG image; `what` names it in errors (for example
/// `image 3 "wall.png"`).
pub fn decode_texture(
    bytes: &[u8],
    what: &str,
    limits: &LoadLimits,
) -> Result<Texture, FormatError> {
    let err = |m: String| FormatError::new(what, m);
    let (w, h, texels) = match sniff(bytes) {
        Some(Kind::Png) => decode_png(bytes, limits).map_err(err)?,
        Some(Kind::Jpeg) => decode_jpeg(bytes, limits).map_err(err)?,
        Some(Kind::Ktx2) => return Err(err(format!("is a KTX2 image: {BASIS_ADVICE}"))),
        Some(Kind::Webp) => {
            return Err(err(
                "is a WebP image, which homeseek does not decode: convert it to PNG or JPEG \
                 (for a glTF file, `npx @gltf-transform/cli png in.glb out.glb`)"
                    .into(),
            ));
        }
        None => return Err(err("is not a PNG or JPEG image".into())),
    };
    Texture::from_rgba8(w, h, texels).map_err(|e| err(e.to_string()))
}

/// Checks a header's size before the texels are allocated.
fn check_size(w: u64, h: u64, limits: &LoadLimits) -> Result<(), String> {
    let side = u64::from(MAX_TEXTURE_SIDE);
    if w == 0 || h == 0 || w > side || h > side {
        return Err(format!(
            "is {w}×{h} texels (each side must be 1 to {MAX_TEXTURE_SIDE})"
        ));
    }
    if w * h > limits.max_texture_texels as u64 {
        return Err(format!(
            "is {w}×{h} texels, over the limit of {} texels per image",
            limits.max_texture_texels
        ));
    }
    Ok(())
}

fn decode_png(bytes: &[u8], limits: &LoadLimits) -> Result<(u32, u32, Vec<Rgba>), String> {
    let bad = |e: png::DecodingError| format!("is not a valid PNG image: {e}");
    let mut decoder = png::Decoder::new(Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::normalize_to_color8());
    {
        let info = decoder.read_header_info().map_err(bad)?;
        check_size(u64::from(info.width), u64::from(info.height), limits)?;
    }
    let mut reader = decoder.read_info().map_err(bad)?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| "PNG image is too large to decode".to_string())?;
    let mut buf = vec![0u8; size];
    let frame = reader.next_frame(&mut buf).map_err(bad)?;
    let (w, h) = (frame.width, frame.height);
    let data = &buf[..frame.buffer_size()];
    let n = w as usize * h as usize;
    let stride = frame.line_size;
    let channels = match frame.color_type {
        png::ColorType::Grayscale => 1,
        png::ColorType::GrayscaleAlpha => 2,
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        png::ColorType::Indexed => return Err("PNG palette was not expanded".into()),
    };
    let mut texels = Vec::with_capacity(n);
    for row in data.chunks(stride).take(h as usize) {
        for px in row.chunks_exact(channels).take(w as usize) {
            texels.push(match *px {
                [g] => [g, g, g, 255],
                [g, a] => [g, g, g, a],
                [r, g, b] => [r, g, b, 255],
                [r, g, b, a] => [r, g, b, a],
                _ => unreachable!("chunks_exact gives `channels` bytes"),
            });
        }
    }
    if texels.len() != n {
        return Err(format!("PNG image has {} of its {n} texels", texels.len()));
    }
    Ok((w, h, texels))
}

fn decode_jpeg(bytes: &[u8], limits: &LoadLimits) -> Result<(u32, u32, Vec<Rgba>), String> {
    use zune_jpeg::zune_core::bytestream::ZCursor;
    use zune_jpeg::zune_core::colorspace::ColorSpace;
    use zune_jpeg::zune_core::options::DecoderOptions;
    let side = MAX_TEXTURE_SIDE as usize;
    let options = DecoderOptions::default()
        .jpeg_set_out_colorspace(ColorSpace::RGBA)
        .set_use_unsafe(false)
        .set_max_width(side)
        .set_max_height(side);
    let mut decoder = zune_jpeg::JpegDecoder::new_with_options(ZCursor::new(bytes), options);
    let bad = |e: zune_jpeg::errors::DecodeErrors| format!("is not a valid JPEG image: {e:?}");
    decoder.decode_headers().map_err(bad)?;
    let info = decoder
        .info()
        .ok_or_else(|| "JPEG image has no frame header".to_string())?;
    check_size(u64::from(info.width), u64::from(info.height), limits)?;
    let (w, h) = (u32::from(info.width), u32::from(info.height));
    let data = decoder.decode().map_err(bad)?;
    let n = w as usize * h as usize;
    if data.len() != n * 4 {
        return Err(format!(
            "JPEG image decoded to {} bytes, not the {} of {w}×{h} RGBA texels",
            data.len(),
            n * 4
        ));
    }
    Ok((
        w,
        h,
        data.chunks_exact(4)
            .map(|p| [p[0], p[1], p[2], p[3]])
            .collect(),
    ))
}

/// Encodes the full-size level of `texture` as an RGBA PNG.
pub fn encode_png(texture: &Texture) -> Vec<u8> {
    let level = &texture.levels()[0];
    let mut out = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut out, level.width, level.height);
        encoder.set_color(png::ColorType::Rgba);
        encoder.set_depth(png::BitDepth::Eight);
        // fdeflate's fast mode: scene files are written once per home and
        // read many times, and the default level spent most of a
        // furnished home's `scene gen` compressing its textures.
        encoder.set_compression(png::Compression::Fast);
        let data: Vec<u8> = level.texels.iter().flatten().copied().collect();
        // Writing to a Vec cannot fail, and the size and data agree.
        let mut writer = encoder
            .write_header()
            .expect("a PNG header for a valid texture");
        writer
            .write_image_data(&data)
            .expect("PNG data of the texture's own size");
    }
    out
}
