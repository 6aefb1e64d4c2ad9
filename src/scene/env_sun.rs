//! The environment's sun: a compact region that carries much of a sky's light (on the
//! shared afternoon sky, 15 texels of 1024×512 carry 79% of its flux) is what a
//! prefiltered cube samples worst (blotches on rough metals, no clean glint on a mirror).
//! `split_sun` moves it into a directional light of the same irradiance and direction,
//! fills its texels from the ring around it, and leaves the rest to be prefiltered; the
//! sun is then lit (and, once shadows exist, shadowed) like any directional light.
//!
//! Bookkeeping is exact: the sun's irradiance is Σ (L − L_fill)·dω over the region, so the
//! remainder's flux plus the sun's equals the original's.

use super::env::{equirect_to_dir, EnvImage};
use glam::Vec3;

/// A texel belongs to the sun when its luminance is at least this fraction of the peak's
/// (connected to the peak): on the shared sky 1e-3 takes 15 texels and 78.6% of the flux;
/// 1e-4 takes 66 texels for 0.3% more, a glow the prefilter handles well.
pub const SUN_REGION_FRACTION: f64 = 1e-3;
/// Larger than this (sr) and the bright region is no sun but a soft box or an overcast
/// patch (the studio's boxes are 0.1 sr and more): a cone of about 3.2° half-angle, 150
/// times the real sun's 6.8e-5 sr, room for a blurred sun in a low-resolution map.
pub const SUN_MAX_SOLID_ANGLE: f64 = 0.01;
/// `--env-sun auto` splits when the region carries at least this share of the map's
/// flux (Σ L·dω over the sphere, by luminance): below it the sun is not what the prefilter
/// gets wrong. The shared sky's is 0.79; a hazy sky's sun some 0.1-0.3.
pub const SUN_MIN_SHARE: f64 = 0.2;

/// The sun found in an equirectangular map, in the map's own frame (before
/// `--env-rotation`).
#[derive(Clone, Debug, PartialEq)]
pub struct Sun {
    /// Unit direction from the scene toward the sun.
    pub direction: Vec3,
    /// Irradiance on a surface facing it, per channel (what a directional light's colour is).
    pub irradiance: [f32; 3],
    /// Of the region taken out.
    pub solid_angle: f64,
    pub texels: usize,
    /// Its share of the map's flux (luminance).
    pub share: f64,
}

/// The map with its sun split out, and the map as loaded (the background shows the sun).
#[derive(Clone, Debug, PartialEq)]
pub struct SunSplit {
    pub original: EnvImage,
    pub remainder: EnvImage,
    pub sun: Sun,
}

fn luminance(p: &[f32]) -> f64 {
    0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64
}

/// Solid angle of a texel of row `y` in a `w`×`h` equirectangular map.
fn texel_solid_angle(y: u32, w: u32, h: u32) -> f64 {
    let theta = std::f64::consts::PI * (y as f64 + 0.5) / h as f64;
    (2.0 * std::f64::consts::PI / w as f64) * (std::f64::consts::PI / h as f64) * theta.sin()
}

/// Splits the sun out of `img` when it is compact and carries at least `min_share` of the
/// flux; None otherwise (no peak, a region too large, too little of the light).
pub fn split_sun(img: &EnvImage, min_share: f64) -> Option<SunSplit> {
    let (w, h) = (img.width, img.height);
    if w < 4 || h < 2 {
        return None;
    }
    let texel = |x: u32, y: u32| &img.rgba[((y * w + x) * 4) as usize..][..4];
    let (mut peak, mut at, mut total) = (0.0f64, (0, 0), 0.0f64);
    for y in 0..h {
        let dw = texel_solid_angle(y, w, h);
        for x in 0..w {
            let l = luminance(texel(x, y));
            total += l * dw;
            if l > peak {
                (peak, at) = (l, (x, y));
            }
        }
    }
    if peak <= 0.0 || total <= 0.0 {
        return None;
    }
    // The region: texels at least SUN_REGION_FRACTION of the peak, 4-connected to it
    // (wrapping in x), grown until it is larger than a sun can be.
    let threshold = peak * SUN_REGION_FRACTION;
    let mut inside = vec![false; (w * h) as usize];
    let mut stack = vec![at];
    inside[(at.1 * w + at.0) as usize] = true;
    let mut region = Vec::new();
    let mut solid_angle = 0.0;
    while let Some((x, y)) = stack.pop() {
        region.push((x, y));
        solid_angle += texel_solid_angle(y, w, h);
        if solid_angle > SUN_MAX_SOLID_ANGLE {
            return None;
        }
        let mut next = vec![((x + 1) % w, y), ((x + w - 1) % w, y)];
        if y > 0 {
            next.push((x, y - 1));
        }
        if y + 1 < h {
            next.push((x, y + 1));
        }
        for (nx, ny) in next {
            let i = (ny * w + nx) as usize;
            if !inside[i] && luminance(texel(nx, ny)) >= threshold {
                inside[i] = true;
                stack.push((nx, ny));
            }
        }
    }
    // The fill: the mean radiance of the ring of texels around the region.
    let (mut ring, mut ring_n) = ([0.0f64; 3], 0usize);
    let mut counted = vec![false; (w * h) as usize];
    for &(x, y) in &region {
        for (nx, ny) in [((x + 1) % w, y as i64), ((x + w - 1) % w, y as i64), (x, y as i64 - 1), (x, y as i64 + 1)] {
            if ny < 0 || ny >= h as i64 {
                continue;
            }
            let i = (ny as u32 * w + nx) as usize;
            if !inside[i] && !std::mem::replace(&mut counted[i], true) {
                let p = texel(nx, ny as u32);
                (0..3).for_each(|c| ring[c] += p[c] as f64);
                ring_n += 1;
            }
        }
    }
    let fill = ring.map(|v| (v / ring_n.max(1) as f64) as f32);
    let mut remainder = img.clone();
    let (mut e, mut dir) = ([0.0f64; 3], [0.0f64; 3]);
    for &(x, y) in &region {
        let dw = texel_solid_angle(y, w, h);
        let i = ((y * w + x) * 4) as usize;
        let p = &mut remainder.rgba[i..i + 4];
        // A channel below the fill keeps its value: the split never adds light.
        let taken: [f64; 3] = std::array::from_fn(|c| (p[c] - fill[c].min(p[c])) as f64);
        for c in 0..3 {
            p[c] -= taken[c] as f32;
            e[c] += taken[c] * dw;
        }
        let d = equirect_to_dir((x as f64 + 0.5) / w as f64, (y as f64 + 0.5) / h as f64);
        let weight = luminance(&[taken[0] as f32, taken[1] as f32, taken[2] as f32]) * dw;
        (0..3).for_each(|k| dir[k] += d[k] * weight);
    }
    let share = luminance(&[e[0] as f32, e[1] as f32, e[2] as f32]) / total;
    let direction = Vec3::new(dir[0] as f32, dir[1] as f32, dir[2] as f32).normalize_or_zero();
    if share < min_share || direction == Vec3::ZERO {
        return None;
    }
    remainder.name = format!("{} (its sun split out)", img.name);
    let sun = Sun { direction, irradiance: e.map(|v| v as f32), solid_angle, texels: region.len(), share };
    Some(SunSplit { original: img.clone(), remainder, sun })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Σ L·dω per channel.
    fn flux(img: &EnvImage) -> [f64; 3] {
        let mut f = [0.0; 3];
        for y in 0..img.height {
            let dw = texel_solid_angle(y, img.width, img.height);
            for x in 0..img.width {
                let p = &img.rgba[((y * img.width + x) * 4) as usize..];
                (0..3).for_each(|c| f[c] += p[c] as f64 * dw);
            }
        }
        f
    }

    /// A dim sky with a small, very bright disc at a known direction.
    fn sky_with_sun(sun_dir: [f64; 3], radiance: f32) -> EnvImage {
        let (w, h) = (256u32, 128u32);
        let mut rgba = Vec::with_capacity((w * h * 4) as usize);
        for y in 0..h {
            for x in 0..w {
                let d = equirect_to_dir((x as f64 + 0.5) / w as f64, (y as f64 + 0.5) / h as f64);
                let cos = d[0] * sun_dir[0] + d[1] * sun_dir[1] + d[2] * sun_dir[2];
                let v = if cos > (2.0f64).to_radians().cos() { radiance } else { 0.3 + 0.2 * d[1].max(0.0) as f32 };
                rgba.extend([v, v * 0.9, v * 0.8, 1.0]);
            }
        }
        EnvImage::from_rgba("test sky", w, h, rgba).unwrap()
    }

    #[test]
    fn the_sun_and_the_remainder_carry_the_original_flux() {
        let s = [0.3f64, 0.8, -0.52];
        let n = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
        let s = [s[0] / n, s[1] / n, s[2] / n];
        let img = sky_with_sun(s, 5000.0);
        let split = split_sun(&img, SUN_MIN_SHARE).expect("a compact bright sun is split");
        let (before, after) = (flux(&img), flux(&split.remainder));
        for c in 0..3 {
            let sum = after[c] + split.sun.irradiance[c] as f64;
            assert!((sum - before[c]).abs() <= 1e-5 * before[c], "channel {c}: {sum} against {}", before[c]);
        }
        let got = split.sun.direction;
        let cos = got.x as f64 * s[0] + got.y as f64 * s[1] + got.z as f64 * s[2];
        // The disc's 2° radius spans a few texels: its centroid is within a texel's angle.
        assert!(cos > (1.5f64).to_radians().cos(), "sun direction {got:?} against {s:?}");
        assert!(split.sun.share > 0.5, "{}", split.sun.share);
        // Nothing of the disc is left brighter than the sky around it.
        assert!(split.remainder.rgba.chunks_exact(4).all(|p| p[0] < 1.0), "a sun texel was left");
        assert_eq!(split.original, img);
    }

    #[test]
    fn no_split_without_a_compact_dominant_sun() {
        // A dim disc: too little of the light.
        assert!(split_sun(&sky_with_sun([0.0, 1.0, 0.0], 2.0), SUN_MIN_SHARE).is_none());
        // The studio's soft boxes: bright, but large.
        let studio = EnvImage::load(&super::super::env::EnvSource::Studio, 16384).unwrap();
        assert!(split_sun(&studio, SUN_MIN_SHARE).is_none(), "the studio's boxes were taken for a sun");
        // A uniform map: no region stands out (it would be the whole sphere).
        let uniform = EnvImage::load(&super::super::env::EnvSource::Uniform([1.0; 3]), 16384).unwrap();
        assert!(split_sun(&uniform, SUN_MIN_SHARE).is_none());
    }
}
