//! Writing frames: EXR holds the linear value the shader wrote; PNG what a person sees
//! (book colour: the clamped UNORM value; linear colour: tonemapped, sRGB-encoded).

use crate::render::ColorMode;
use crate::vk::Readback;
use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{path}: {msg}")]
    Write { path: String, msg: String },
    #[error("{path}: {msg}")]
    Read { path: String, msg: String },
}

pub type Result<V, E = Error> = std::result::Result<V, E>;

/// Khronos PBR Neutral tone mapping (Khronos 3D Commerce working group, 2024): leaves
/// colours below ~0.76 untouched apart from a small toe, compresses highlights.
pub fn pbr_neutral(c: [f32; 3]) -> [f32; 3] {
    const START_COMPRESSION: f32 = 0.8 - 0.04; // where highlight compression begins
    const DESATURATION: f32 = 0.15; // how fast compressed highlights go to white
    let x = c[0].min(c[1]).min(c[2]);
    // The toe removes a small offset from dark colours (at most 0.04).
    let offset = if x < 0.08 { x - 6.25 * x * x } else { 0.04 };
    let mut col = [c[0] - offset, c[1] - offset, c[2] - offset];
    let peak = col[0].max(col[1]).max(col[2]);
    if peak < START_COMPRESSION {
        return col;
    }
    let d = 1.0 - START_COMPRESSION;
    let new_peak = 1.0 - d * d / (peak + d - START_COMPRESSION);
    for v in &mut col {
        *v *= new_peak / peak;
    }
    let g = 1.0 - 1.0 / (DESATURATION * (peak - new_peak) + 1.0);
    col.map(|v| v * (1.0 - g) + new_peak * g)
}

/// sRGB encoding (IEC 61966-2-1) of a linear value in [0,1].
pub fn srgb_encode(v: f32) -> f32 {
    if v <= 0.0031308 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

fn to_u8(v: f32) -> u8 {
    // NaN becomes 0, like Direct3D's saturate.
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    (v * 255.0 + 0.5) as u8
}

/// The colour handling a frame gets when none is asked for (`--color`): the book's
/// presets and models are shown as the samples showed them (UNORM, no tonemap), the
/// corrected `standard` model in linear colour. The one rule render, view, report and
/// batch apply.
pub fn default_color(preset: bool, shading: crate::brdf::ShadingModel) -> ColorMode {
    match (preset, shading) {
        (true, _) => ColorMode::Book,
        (false, m) if m.is_gltf() => ColorMode::Linear,
        (false, _) => ColorMode::Book,
    }
}

/// One pixel as a person sees it, before 8-bit rounding: book colour as computed (the
/// PNG clamps it), linear colour tonemapped and sRGB-encoded.
pub fn display_value(rgb: [f32; 3], color: ColorMode) -> [f32; 3] {
    match color {
        ColorMode::Book => rgb,
        ColorMode::Linear => pbr_neutral(rgb).map(srgb_encode),
    }
}

/// The displayed value of every pixel, clamped to [0, 1] as the PNG clamps it (NaN as 0),
/// unrounded: packed RGB.
pub fn display_rgb_f32(frame: &Readback, color: ColorMode) -> Vec<f32> {
    frame
        .rgba
        .chunks_exact(4)
        .flat_map(|px| display_value([px[0], px[1], px[2]], color).map(|v| if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) }))
        .collect()
}

/// The 8-bit image a person sees.
pub fn display_rgba8(frame: &Readback, color: ColorMode) -> Vec<u8> {
    let mut out = Vec::with_capacity(frame.rgba.len());
    for px in frame.rgba.chunks_exact(4) {
        let rgb = display_value([px[0], px[1], px[2]], color);
        out.extend_from_slice(&[to_u8(rgb[0]), to_u8(rgb[1]), to_u8(rgb[2]), 255]);
    }
    out
}

pub fn write_png(path: &Path, frame: &Readback, color: ColorMode) -> Result<()> {
    let rgba = display_rgba8(frame, color);
    image::save_buffer(path, &rgba, frame.width, frame.height, image::ColorType::Rgba8)
        .map_err(|e| Error::Write { path: path.display().to_string(), msg: e.to_string() })
}

/// Writes the frame's linear RGBA (alpha: 1 where covered, 0 where background) as a
/// 32-bit float EXR.
pub fn write_exr(path: &Path, frame: &Readback) -> Result<()> {
    let img = image::Rgba32FImage::from_raw(frame.width, frame.height, frame.rgba.clone())
        .ok_or_else(|| Error::Write { path: path.display().to_string(), msg: "frame size does not match its pixels".into() })?;
    image::DynamicImage::ImageRgba32F(img)
        .save_with_format(path, image::ImageFormat::OpenExr)
        .map_err(|e| Error::Write { path: path.display().to_string(), msg: e.to_string() })
}

/// Reads an EXR back as linear RGBA f32 (for tests and error measurements).
pub fn read_exr(path: &Path) -> Result<Readback> {
    let img = image::open(path).map_err(|e| Error::Read { path: path.display().to_string(), msg: e.to_string() })?;
    let img = img.to_rgba32f();
    Ok(Readback { width: img.width(), height: img.height(), rgba: img.into_raw() })
}
