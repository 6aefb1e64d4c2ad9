//! Test scenes written in code: a textured, normal-mapped quad and a cube with several
//! materials, as `.gltf` + `.bin` + PNG files, as `.gltf` with `data:` URIs, and as
//! `.glb`. Shared by the loader's tests, the fuzzer's seeds and rendering tests.

use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// How the buffer and the images are stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Form {
    /// `scene.bin` and PNG files beside the `.gltf` (one name percent-encoded).
    External,
    /// Buffer and images as base64 `data:` URIs.
    Embedded,
    /// One `.glb`; images in buffer views.
    Glb,
}

/// Names of the image files of `Form::External`, as stored on disk.
pub const IMAGE_FILES: [&str; 3] = ["albedo.png", "normal map.png", "metal rough.png"];

/// The three images (albedo checker, normal map, metallic-roughness) as PNG bytes.
pub fn images() -> Vec<Vec<u8>> {
    let make = |f: &dyn Fn(u32, u32) -> [u8; 4]| {
        let img = image::RgbaImage::from_fn(4, 4, |x, y| image::Rgba(f(x, y)));
        let mut out = std::io::Cursor::new(Vec::new());
        // Writing a PNG into memory cannot fail.
        let _ = img.write_to(&mut out, image::ImageFormat::Png);
        out.into_inner()
    };
    vec![
        make(&|x, y| if (x + y) % 2 == 0 { [230, 40, 40, 255] } else { [40, 40, 230, 255] }),
        make(&|x, y| [128 + 20 * x as u8, 128 - 20 * y as u8, 240, 255]),
        make(&|x, y| [255, 60 * y as u8, 80 * x as u8, 255]),
    ]
}

#[derive(Default)]
struct Bin {
    bytes: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Bin {
    fn view(&mut self, data: &[u8]) -> usize {
        while !self.bytes.len().is_multiple_of(4) {
            self.bytes.push(0);
        }
        self.views.push(json!({"buffer": 0, "byteOffset": self.bytes.len(), "byteLength": data.len()}));
        self.bytes.extend_from_slice(data);
        self.views.len() - 1
    }

    fn floats(&mut self, data: &[f32], ty: &str, comps: usize) -> usize {
        let view = self.view(bytemuck::cast_slice(data));
        let mut acc = json!({"bufferView": view, "componentType": 5126, "count": data.len() / comps, "type": ty});
        if ty == "VEC3" {
            let axis = |k: usize| data.iter().skip(k).step_by(3).copied();
            let min: Vec<f32> = (0..3).map(|k| axis(k).fold(f32::INFINITY, f32::min)).collect();
            let max: Vec<f32> = (0..3).map(|k| axis(k).fold(f32::NEG_INFINITY, f32::max)).collect();
            acc["min"] = json!(min);
            acc["max"] = json!(max);
        }
        self.accessors.push(acc);
        self.accessors.len() - 1
    }

    /// Indices as u8 (5121), u16 (5123) or u32 (5125).
    fn indices(&mut self, data: &[u32], component_type: u32) -> usize {
        let bytes: Vec<u8> = match component_type {
            5121 => data.iter().map(|&i| i as u8).collect(),
            5123 => data.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect(),
            _ => data.iter().flat_map(|&i| i.to_le_bytes()).collect(),
        };
        let view = self.view(&bytes);
        self.accessors
            .push(json!({"bufferView": view, "componentType": component_type, "count": data.len(), "type": "SCALAR"}));
        self.accessors.len() - 1
    }
}

fn quad_mesh(bin: &mut Bin) -> Value {
    // Image top-left (uv 0, 0) at (-1, 1): u along +X, v along -Y.
    let pos = bin.floats(&[-1., -1., 0., 1., -1., 0., 1., 1., 0., -1., 1., 0.], "VEC3", 3);
    let nrm = bin.floats(&[0., 0., 1., 0., 0., 1., 0., 0., 1., 0., 0., 1.], "VEC3", 3);
    let uv = bin.floats(&[0., 1., 1., 1., 1., 0., 0., 0.], "VEC2", 2);
    let idx = bin.indices(&[0, 1, 2, 0, 2, 3], 5123);
    json!({"name": "quad", "primitives": [{"attributes": {"POSITION": pos, "NORMAL": nrm, "TEXCOORD_0": uv}, "indices": idx, "material": 0}]})
}

fn cube_mesh(bin: &mut Bin) -> Value {
    let c = |i: u32| [(i & 1) as f32 * 2. - 1., (i >> 1 & 1) as f32 * 2. - 1., (i >> 2 & 1) as f32 * 2. - 1.];
    let corners: Vec<f32> = (0..8).flat_map(c).collect();
    let pos = bin.floats(&corners, "VEC3", 3);
    let uvs: Vec<f32> = (0..8u32).flat_map(|i| [(i & 1) as f32, (i >> 1 & 1) as f32]).collect();
    let uv = bin.floats(&uvs, "VEC2", 2);
    // Counter-clockwise seen from outside. ±X as u32 indices, ±Y as u8, ±Z unindexed.
    let x = bin.indices(&[1, 3, 7, 1, 7, 5, 0, 4, 6, 0, 6, 2], 5125);
    let y = bin.indices(&[2, 6, 7, 2, 7, 3, 0, 1, 5, 0, 5, 4], 5121);
    let z_tris = [4u32, 5, 7, 4, 7, 6, 0, 2, 3, 0, 3, 1];
    let z_pos: Vec<f32> = z_tris.iter().flat_map(|&i| c(i)).collect();
    let zp = bin.floats(&z_pos, "VEC3", 3);
    json!({"name": "cube", "primitives": [
        {"attributes": {"POSITION": pos}, "indices": x, "material": 1},
        {"attributes": {"POSITION": pos, "TEXCOORD_0": uv}, "indices": y, "material": 2},
        {"attributes": {"POSITION": zp}}
    ]})
}

/// The scene's JSON and binary buffer (images included for `Form::Glb`).
pub fn build(form: Form) -> (Value, Vec<u8>) {
    let mut bin = Bin::default();
    let meshes = vec![quad_mesh(&mut bin), cube_mesh(&mut bin)];
    let pngs = images();
    let image_json: Vec<Value> = (0..3)
        .map(|i| match form {
            Form::External => json!({"uri": IMAGE_FILES[i].replace(' ', "%20")}),
            Form::Embedded => json!({"uri": format!("data:image/png;base64,{}", base64(&pngs[i]))}),
            Form::Glb => json!({"bufferView": bin.view(&pngs[i]), "mimeType": "image/png"}),
        })
        .collect();
    let buffer = match form {
        Form::External => json!({"byteLength": bin.bytes.len(), "uri": "scene.bin"}),
        Form::Embedded => {
            json!({"byteLength": bin.bytes.len(), "uri": format!("data:application/octet-stream;base64,{}", base64(&bin.bytes))})
        }
        Form::Glb => json!({"byteLength": bin.bytes.len()}),
    };
    let (s, c) = (std::f32::consts::FRAC_PI_8.sin(), std::f32::consts::FRAC_PI_8.cos());
    let doc = json!({
        "asset": {"version": "2.0", "generator": "kagami testgen"},
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [
            {"type": "directional", "color": [1.0, 0.9, 0.8], "intensity": 3.0},
            {"type": "point", "intensity": 10.0}
        ]}},
        "scene": 0,
        "scenes": [{"nodes": [0, 3, 4, 5]}],
        "nodes": [
            {"name": "root", "translation": [0.0, 0.0, -3.0], "children": [1, 2]},
            {"name": "quad", "mesh": 0, "translation": [-1.5, 0.0, 0.0]},
            {"name": "cube", "mesh": 1, "translation": [1.5, 0.0, 0.0], "rotation": [0.0, s, 0.0, c], "scale": [0.5, 0.5, 0.5]},
            {"name": "camera", "camera": 0, "translation": [0.0, 1.0, 5.0]},
            {"name": "sun", "rotation": [-s, 0.0, 0.0, c], "extensions": {"KHR_lights_punctual": {"light": 0}}},
            {"name": "bulb", "translation": [0.0, 2.0, 0.0], "extensions": {"KHR_lights_punctual": {"light": 1}}}
        ],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1, "zfar": 100.0, "aspectRatio": 1.5}}],
        "meshes": meshes,
        "materials": [
            {"name": "quad", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicRoughnessTexture": {"index": 2}, "metallicFactor": 0.8, "roughnessFactor": 0.5},
             "normalTexture": {"index": 1, "scale": 0.5}},
            {"name": "red", "pbrMetallicRoughness": {"baseColorFactor": [0.9, 0.1, 0.1, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.25}},
            {"name": "textured", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 1.0, "roughnessFactor": 0.6},
             "occlusionTexture": {"index": 2, "strength": 0.7}, "emissiveFactor": [0.1, 0.2, 0.3]}
        ],
        "textures": [{"source": 0, "sampler": 0}, {"source": 1}, {"source": 2}],
        "samplers": [{"magFilter": 9728, "minFilter": 9984, "wrapS": 33071, "wrapT": 33648}],
        "images": image_json,
        "buffers": [buffer],
        "bufferViews": bin.views,
        "accessors": bin.accessors,
    });
    (doc, bin.bytes)
}

/// A GLB container of `json` and `bin`.
pub fn glb(json: &Value, bin: &[u8]) -> Vec<u8> {
    let mut j = json.to_string().into_bytes();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let mut b = bin.to_vec();
    while !b.len().is_multiple_of(4) {
        b.push(0);
    }
    let total = 12 + 8 + j.len() + 8 + b.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(j.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&j);
    out.extend_from_slice(&(b.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&b);
    out
}

/// The scene as one `.glb` in memory.
pub fn glb_bytes() -> Vec<u8> {
    let (json, bin) = build(Form::Glb);
    glb(&json, &bin)
}

/// The scene as one self-contained `.gltf` in memory.
pub fn embedded_bytes() -> Vec<u8> {
    build(Form::Embedded).0.to_string().into_bytes()
}

/// Writes `scene.gltf` (+ `scene.bin` and the PNGs), `embedded.gltf` and `scene.glb`
/// into `dir`; returns the three scene paths in that order.
pub fn write_test_scenes(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let (json, bin) = build(Form::External);
    std::fs::write(dir.join("scene.bin"), bin)?;
    for (name, png) in IMAGE_FILES.iter().zip(images()) {
        std::fs::write(dir.join(name), png)?;
    }
    let paths = [dir.join("scene.gltf"), dir.join("embedded.gltf"), dir.join("scene.glb")];
    std::fs::write(&paths[0], serde_json::to_vec_pretty(&json)?)?;
    std::fs::write(&paths[1], embedded_bytes())?;
    std::fs::write(&paths[2], glb_bytes())?;
    Ok(paths.to_vec())
}

/// Standard base64 with padding.
pub fn base64(data: &[u8]) -> String {
    const ABC: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(data.len().div_ceil(3) * 4);
    for chunk in data.chunks(3) {
        let b = [chunk[0], *chunk.get(1).unwrap_or(&0), *chunk.get(2).unwrap_or(&0)];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(ABC[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}
