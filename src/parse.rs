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

/// A value of one of the command line's enums (clap::ValueEnum: one table of names and
/// aliases per enum, which `--help` lists), for the places that parse the same words
/// outside clap (scenario files, the window's scripts): `'x' is not a, b or c`.
pub fn value_enum<T: clap::ValueEnum>(s: &str) -> Result<T, String> {
    T::from_str(s, false).map_err(|_| {
        let names: Vec<String> = T::value_variants().iter().filter_map(|v| v.to_possible_value()).filter(|p| !p.is_hide_set()).map(|p| p.get_name().to_string()).collect();
        let list = match names.split_last() {
            Some((last, [])) => last.clone(),
            Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
            None => String::new(),
        };
        format!("'{s}' is not {list}")
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn enum_values_parse_by_name_and_alias_and_name_the_choices_otherwise() {
        assert_eq!(value_enum::<crate::render::RenderPath>("compute"), Ok(crate::render::RenderPath::Compute));
        assert_eq!(value_enum::<crate::render::Precision>("fp16"), Ok(crate::render::Precision::F16));
        assert_eq!(value_enum::<crate::brdf::ShadingModel>("07_03"), Ok(crate::brdf::ShadingModel::Disney));
        assert_eq!(value_enum::<crate::render::RenderPath>("deferred"), Err("'deferred' is not forward, compute or gbuffer".to_string()));
        assert_eq!(value_enum::<crate::output::ColorMode>("srgb"), Err("'srgb' is not book or linear".to_string()));
    }
}
