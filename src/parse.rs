//! Small value parsers shared by the command line (cli/) and the window's scripts (app/),
//! kept below both so that neither imports the other.

/// `WxH`, each side 1 to 16384 (Vulkan's common maxImageDimension2D).
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(|| format!("'{s}' is not WxH"))?;
    let w: u32 = w.trim().parse().map_err(|_| format!("width '{w}' is not a whole number"))?;
    let h: u32 = h.trim().parse().map_err(|_| format!("height '{h}' is not a whole number"))?;
    if w == 0 || h == 0 || w > 16384 || h > 16384 {
        return Err(format!("size {w}x{h} is outside 1..=16384"));
    }
    Ok((w, h))
}

/// A colour target precision: `f16` or `f32`.
pub fn parse_target(s: &str) -> Result<crate::vk::ColorFormat, String> {
    match s {
        "f16" => Ok(crate::vk::ColorFormat::Rgba16f),
        "f32" => Ok(crate::vk::ColorFormat::Rgba32f),
        _ => Err(format!("'{s}' is not f16 or f32")),
    }
}
