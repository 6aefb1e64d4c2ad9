//! glTF scenes built in code for the feature tests: meshes from positions, normals and
//! UVs (plus any extra attributes), materials and extensions as JSON, images as PNG
//! bytes, all in one `.gltf` with `data:` URIs, so that each test states its scene
//! beside the pixels it expects.
#![allow(dead_code)]

use kagami::scene::gltf::testgen::base64;
use serde_json::{json, Value};
use std::path::Path;

#[derive(Default)]
pub struct Gltf {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
    pub images: Vec<Value>,
    pub samplers: Vec<Value>,
    pub textures: Vec<Value>,
    pub materials: Vec<Value>,
    meshes: Vec<Value>,
    pub nodes: Vec<Value>,
    pub extensions: Value,
    pub extensions_used: Vec<String>,
    pub extensions_required: Vec<String>,
}

impl Gltf {
    fn view(&mut self, data: &[u8]) -> usize {
        while self.bin.len() % 4 != 0 {
            self.bin.push(0);
        }
        self.views.push(json!({"buffer": 0, "byteOffset": self.bin.len(), "byteLength": data.len()}));
        self.bin.extend_from_slice(data);
        self.views.len() - 1
    }

    /// A float accessor of `comps` components (min/max for positions).
    pub fn floats(&mut self, data: &[f32], ty: &str, comps: usize) -> usize {
        let view = self.view(bytemuck::cast_slice(data));
        let mut acc = json!({"bufferView": view, "componentType": 5126, "count": data.len() / comps, "type": ty});
        if ty == "VEC3" {
            let axis = |k: usize| data.iter().skip(k).step_by(3).copied();
            acc["min"] = json!((0..3).map(|k| axis(k).fold(f32::INFINITY, f32::min)).collect::<Vec<_>>());
            acc["max"] = json!((0..3).map(|k| axis(k).fold(f32::NEG_INFINITY, f32::max)).collect::<Vec<_>>());
        }
        self.accessors.push(acc);
        self.accessors.len() - 1
    }

    /// An accessor of raw bytes with a component type (5121 u8, 5123 u16), normalized.
    pub fn normalized(&mut self, data: &[u8], component_type: u32, ty: &str, count: usize) -> usize {
        let view = self.view(data);
        self.accessors.push(json!({"bufferView": view, "componentType": component_type, "normalized": true, "count": count, "type": ty}));
        self.accessors.len() - 1
    }

    fn indices(&mut self, data: &[u32]) -> usize {
        let view = self.view(bytemuck::cast_slice(data));
        self.accessors.push(json!({"bufferView": view, "componentType": 5125, "count": data.len(), "type": "SCALAR"}));
        self.accessors.len() - 1
    }

    /// An axis-aligned quad in the plane z = `z`, from (x0, y0) to (x1, y1), facing +Z,
    /// UV (0,0) at (x0, y1) and (1,1) at (x1, y0) (glTF's UV origin is top left), with
    /// `extra` attributes (name, accessor) added.
    pub fn quad(&mut self, rect: (f32, f32, f32, f32), z: f32, material: usize, extra: &[(&str, usize)]) -> usize {
        self.quad_facing(rect, z, material, extra, false)
    }

    /// `quad`, or with `back` its mirror facing −Z (reversed winding, normal −Z): seen
    /// from +Z it shows its back face.
    pub fn quad_facing(&mut self, (x0, y0, x1, y1): (f32, f32, f32, f32), z: f32, material: usize, extra: &[(&str, usize)], back: bool) -> usize {
        let pos = [x0, y0, z, x1, y0, z, x1, y1, z, x0, y1, z];
        let nz = if back { -1.0 } else { 1.0 };
        let nrm = [0.0, 0.0, nz].repeat(4);
        let uv = [0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0f32];
        let (p, n, t) = (self.floats(&pos, "VEC3", 3), self.floats(&nrm, "VEC3", 3), self.floats(&uv, "VEC2", 2));
        let i = self.indices(if back { &[0, 2, 1, 0, 3, 2] } else { &[0, 1, 2, 0, 2, 3] });
        let mut attrs = json!({"POSITION": p, "NORMAL": n, "TEXCOORD_0": t});
        for (name, acc) in extra {
            attrs[*name] = json!(acc);
        }
        self.meshes.push(json!({"primitives": [{"attributes": attrs, "indices": i, "material": material}]}));
        self.nodes.push(json!({"mesh": self.meshes.len() - 1}));
        self.meshes.len() - 1
    }

    /// A mesh of one primitive from positions, normals, UVs and indices, drawn by a node of
    /// its own (returned: the node, for transforms).
    pub fn mesh(
        &mut self,
        pos: &[f32],
        nrm: &[f32],
        uv: &[f32],
        idx: &[u32],
        material: usize,
    ) -> usize {
        let (p, n, t) = (
            self.floats(pos, "VEC3", 3),
            self.floats(nrm, "VEC3", 3),
            self.floats(uv, "VEC2", 2),
        );
        let i = self.indices(idx);
        self.meshes.push(json!({"primitives": [{"attributes": {"POSITION": p, "NORMAL": n, "TEXCOORD_0": t}, "indices": i, "material": material}]}));
        self.nodes.push(json!({"mesh": self.meshes.len() - 1}));
        self.nodes.len() - 1
    }

    /// A UV sphere of `radius` at `centre` (`segments` around, `rings` pole to pole),
    /// normals outward, counter-clockwise seen from outside.
    pub fn sphere(
        &mut self,
        centre: [f32; 3],
        radius: f32,
        segments: u32,
        rings: u32,
        material: usize,
    ) -> usize {
        let (mut pos, mut nrm, mut uv, mut idx) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for r in 0..=rings {
            let theta = std::f32::consts::PI * r as f32 / rings as f32;
            for s in 0..=segments {
                let phi = 2.0 * std::f32::consts::PI * s as f32 / segments as f32;
                let n = [
                    theta.sin() * phi.cos(),
                    theta.cos(),
                    -theta.sin() * phi.sin(),
                ];
                pos.extend_from_slice(&[
                    centre[0] + radius * n[0],
                    centre[1] + radius * n[1],
                    centre[2] + radius * n[2],
                ]);
                nrm.extend_from_slice(&n);
                uv.extend_from_slice(&[s as f32 / segments as f32, r as f32 / rings as f32]);
            }
        }
        let row = segments + 1;
        for r in 0..rings {
            for s in 0..segments {
                let (a, b) = (r * row + s, (r + 1) * row + s);
                idx.extend_from_slice(&[a, b, a + 1, a + 1, b, b + 1]);
            }
        }
        self.mesh(&pos, &nrm, &uv, &idx, material)
    }

    /// A PNG image from RGBA8 pixels, and a texture of it with `sampler` (a glTF sampler
    /// object, added as its own sampler).
    pub fn texture(&mut self, width: u32, height: u32, rgba: Vec<u8>, sampler: Value) -> usize {
        let img = image::RgbaImage::from_raw(width, height, rgba).expect("pixel count");
        let mut png = std::io::Cursor::new(Vec::new());
        img.write_to(&mut png, image::ImageFormat::Png).expect("PNG in memory");
        self.images.push(json!({"uri": format!("data:image/png;base64,{}", base64(&png.into_inner()))}));
        self.samplers.push(sampler);
        self.textures.push(json!({"source": self.images.len() - 1, "sampler": self.samplers.len() - 1}));
        self.textures.len() - 1
    }

    /// Sets extension `name` of the first primitive of node `node`'s mesh to `value`.
    pub fn primitive_extension(&mut self, node: usize, name: &str, value: Value) {
        let mesh = self.nodes[node]["mesh"].as_u64().expect("a mesh node") as usize;
        self.meshes[mesh]["primitives"][0]["extensions"][name] = value;
    }

    pub fn material(&mut self, m: Value) -> usize {
        self.materials.push(m);
        self.materials.len() - 1
    }

    pub fn write(&self, path: &Path) {
        let nodes: Vec<usize> = (0..self.nodes.len()).collect();
        let mut doc = json!({
            "asset": {"version": "2.0", "generator": "kagami tests"},
            "scene": 0,
            "scenes": [{"nodes": nodes}],
            "nodes": self.nodes,
            "meshes": self.meshes,
            "materials": self.materials,
            "accessors": self.accessors,
            "bufferViews": self.views,
            "buffers": [{"byteLength": self.bin.len(), "uri": format!("data:application/octet-stream;base64,{}", base64(&self.bin))}],
        });
        for (key, v) in [("images", &self.images), ("samplers", &self.samplers), ("textures", &self.textures)] {
            if !v.is_empty() {
                doc[key] = json!(v);
            }
        }
        if !self.extensions_used.is_empty() {
            doc["extensionsUsed"] = json!(self.extensions_used);
        }
        if !self.extensions_required.is_empty() {
            doc["extensionsRequired"] = json!(self.extensions_required);
        }
        if !self.extensions.is_null() {
            doc["extensions"] = self.extensions.clone();
        }
        std::fs::write(path, serde_json::to_vec_pretty(&doc).expect("JSON")).expect("write glTF");
    }
}
