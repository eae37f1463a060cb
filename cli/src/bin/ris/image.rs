//! The PNG files of `ris render`: 8-bit tone-mapped images, and 16-bit
//! linear references that a later run reads back.

use std::fs::File;
use std::path::Path;

use ris_cli::lighting::{Image, luminance};

use crate::error::CliError;

/// The exposure that maps an image's median lit luminance to mid-grey:
/// the median of the pixels with a positive luminance, so that a few
/// pixels that show a light (radiance in the hundreds) do not darken the
/// surfaces, as a mean would.
pub fn exposure_of(image: &Image) -> f64 {
    let mut lit: Vec<f64> = (image.pixels.iter())
        .map(|&p| luminance(p))
        .filter(|&l| l > 0.0 && l.is_finite())
        .collect();
    if lit.is_empty() {
        return 1.0;
    }
    let middle = lit.len() / 2;
    let (_, median, _) = lit.select_nth_unstable_by(middle, f64::total_cmp);
    0.5 / *median
}

/// 8-bit sRGB-ish PNG: Reinhard tone mapping of the exposed radiance.
pub fn encode_8bit(image: &Image, exposure: f64) -> Result<Vec<u8>, CliError> {
    let data: Vec<u8> = image
        .pixels
        .iter()
        .flat_map(|p| {
            p.map(|c| {
                let v = c * exposure;
                ((v / (1.0 + v)).max(0.0).powf(1.0 / 2.2) * 255.0 + 0.5) as u8
            })
        })
        .collect();
    encode(image.width, image.height, png::BitDepth::Eight, &data, None)
}

/// 8-bit RGB PNG of ready-made colours, three bytes a pixel, row by row:
/// the false-colour error images.
pub fn encode_rgb8(width: usize, height: usize, data: &[u8]) -> Result<Vec<u8>, CliError> {
    encode(width, height, png::BitDepth::Eight, data, None)
}

/// 16-bit linear PNG with its scale and its scene in text chunks: a
/// reference that can be read back to 1/65535 of its brightest pixel.
pub fn encode_16bit(image: &Image, scene: &str) -> Result<Vec<u8>, CliError> {
    let top = image
        .pixels
        .iter()
        .flat_map(|p| p.iter().copied())
        .fold(0.0f64, f64::max)
        .max(1e-300);
    let data: Vec<u8> = image
        .pixels
        .iter()
        .flat_map(|p| p.map(|c| ((c / top).clamp(0.0, 1.0) * 65535.0).round() as u16))
        .flat_map(u16::to_be_bytes)
        .collect();
    encode(
        image.width,
        image.height,
        png::BitDepth::Sixteen,
        &data,
        Some((top, scene)),
    )
}

fn encode(
    width: usize,
    height: usize,
    depth: png::BitDepth,
    data: &[u8],
    reference: Option<(f64, &str)>,
) -> Result<Vec<u8>, CliError> {
    let error = |e: png::EncodingError| CliError::failed(format!("encoding the PNG: {e}"));
    let mut bytes = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut bytes, width as u32, height as u32);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(depth);
        if let Some((top, scene)) = reference {
            encoder
                .add_text_chunk("ris-scale".into(), format!("{top:e}"))
                .map_err(error)?;
            encoder
                .add_text_chunk("ris-scene".into(), scene.into())
                .map_err(error)?;
        }
        let mut writer = encoder.write_header().map_err(error)?;
        writer.write_image_data(data).map_err(error)?;
    }
    Ok(bytes)
}

/// A reference of `size` and the scene it was made for. A file that is not
/// one is the flag's fault: a usage error, in one line. The size is
/// checked from the header, before the pixels are read, so that a header
/// that claims a huge image allocates nothing.
pub fn decode_16bit(path: &Path, size: (usize, usize)) -> Result<(Image, String), CliError> {
    let error =
        |e: &dyn std::fmt::Display| CliError::usage(format!("--reference {}: {e}", path.display()));
    let file = File::open(path).map_err(|e| error(&e))?;
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .map_err(|e| error(&png_reason(e)))?;
    let info = reader.info();
    if (info.bit_depth, info.color_type) != (png::BitDepth::Sixteen, png::ColorType::Rgb) {
        return Err(error(&"not a reference written by ris render"));
    }
    let (width, height) = (info.width as usize, info.height as usize);
    if (width, height) != size {
        return Err(error(&"its size differs from --size"));
    }
    let top: f64 = info
        .uncompressed_latin1_text
        .iter()
        .find(|t| t.keyword == "ris-scale")
        .and_then(|t| t.text.parse().ok())
        .ok_or_else(|| error(&"not a reference written by ris render"))?;
    let scene = info
        .uncompressed_latin1_text
        .iter()
        .find(|t| t.keyword == "ris-scene")
        .map(|t| t.text.clone())
        .ok_or_else(|| error(&"a reference without its scene: delete it to render it anew"))?;
    // 16-bit RGB: 6 bytes a pixel, within --size's 8192².
    let mut data = vec![0; width * height * 6];
    reader
        .next_frame(&mut data)
        .map_err(|e| error(&png_reason(e)))?;
    let pixels = data
        .chunks_exact(6)
        .map(|px| {
            let c =
                |i: usize| u16::from_be_bytes([px[2 * i], px[2 * i + 1]]) as f64 / 65535.0 * top;
            [c(0), c(1), c(2)]
        })
        .collect();
    Ok((
        Image {
            width,
            height,
            pixels,
            shadow_rays: 0,
            target_evaluations: 0,
        },
        scene,
    ))
}

/// Why a PNG could not be read, in words: the decoder's own text for a
/// corrupt file names its internal types.
fn png_reason(err: png::DecodingError) -> String {
    match err {
        png::DecodingError::IoError(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => {
            "not a whole PNG image: the file ends early".into()
        }
        png::DecodingError::IoError(e) => format!("reading it: {e}"),
        png::DecodingError::Format(_) => {
            "not a PNG image that can be read: its data is corrupt".into()
        }
        png::DecodingError::Parameter(_) => "not a PNG image that can be read".into(),
        png::DecodingError::LimitsExceeded => "an image too large to read".into(),
    }
}

/// A one-row grey image of `values`, for the unit tests of the images.
#[cfg(test)]
pub fn grey(values: &[f64]) -> Image {
    Image {
        width: values.len(),
        height: 1,
        pixels: values.iter().map(|&v| [v; 3]).collect(),
        shadow_rays: 0,
        target_evaluations: 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bright light pixel does not move the exposure; black pixels do
    /// not count; an all-black image keeps exposure 1.
    #[test]
    fn exposure_follows_the_median_lit_pixel() {
        let e = exposure_of(&grey(&[0.0, 1.0, 2.0, 4.0, 500.0]));
        assert!((e - 0.5 / 4.0).abs() < 1e-12, "{e}");
        let e = exposure_of(&grey(&[0.0, 1.0, 2.0, 4.0]));
        assert!((e - 0.5 / 2.0).abs() < 1e-12, "{e}");
        assert_eq!(exposure_of(&grey(&[0.0, 0.0])), 1.0);
    }
}
