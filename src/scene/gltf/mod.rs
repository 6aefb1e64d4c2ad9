//! glTF 2.0 (`.gltf` with external or `data:` buffers, `.glb`) into kagami's scene types.
//!
//! The `gltf` crate parses and validates the JSON (every index in range, enums known);
//! everything that touches bytes is done here, so that each range is checked with a
//! message naming the accessor, the buffer view and the sizes. Images are decoded with
//! `image`, not through the crate's `import` (it would bring a second `image`).
//!
//! World. glTF is right-handed, +Y up, metres, counter-clockwise front faces: kagami's
//! own convention, so nothing is converted. UV (0, 0) is the image's top-left corner in
//! both.
//!
//! Materials map onto the t0–t2 convention (see `material.rs`); what kagami does
//! not shade yet (occlusion, emissive, samplers, normal scale) is kept in
//! `GltfScene::extras`, one entry per material.

use super::{Camera, Error, Instance, Light, LightKind, Material, Mesh, Result};
use glam::{Mat4, Vec3};
use gltf::accessor::{DataType, Dimensions};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

mod animate;
mod images;
mod material;
mod mesh;
mod pose;
mod meshopt;
mod checks;
mod draco;
mod uri;
mod variants;
mod walk;
pub use variants::names as variant_names;
use walk::Walk;
pub use walk::FAR_OVER_NEAR_WHEN_INFINITE;
use uri::{decode_data_uri, resolve_uri};
#[doc(hidden)]
pub mod testgen;

pub use material::{Filter, MaterialExtras, SamplerDesc, Wrap, MAX_IMAGE_SIDE};
pub use animate::{Animator, Posed};
pub use pose::{AnimationChoice, PoseOptions};
pub use checks::{supported_extensions, FORWARD_ONLY_EXTENSIONS};
use checks::{check_crate_assumptions, check_extensions, parse_message, validated, CRATE_EXTENSIONS};

/// How a file is loaded: which of its scenes, in which pose.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LoadOptions {
    /// `--scene N`; None: the default scene, else scene 0.
    pub scene: Option<usize>,
    /// `--variant NAME|INDEX` (KHR_materials_variants); None: each primitive's own material.
    pub variant: Option<String>,
    pub pose: PoseOptions,
    /// Load to be played (`view`, `--skinning gpu`): skinned and morphed meshes keep
    /// their rest state, and `GltfScene::animator` samples the animations per frame.
    pub animate: bool,
}

/// An accessor without a buffer view reads as zeros; past this many elements it is
/// refused, since nothing in the file bounds the allocation it asks for.
pub const MAX_ELEMENTS_WITHOUT_DATA: usize = 1 << 20;

/// What a glTF file's default scene contains, in kagami's types.
#[derive(Clone, Debug)]
pub struct GltfScene {
    /// One per drawn primitive (shared by every node that uses the glTF mesh).
    pub meshes: Vec<Mesh>,
    /// One per glTF material, in file order, then one for primitives without a material.
    pub materials: Vec<Material>,
    /// `extras[i]` is what `materials[i]` does not hold yet.
    pub extras: Vec<MaterialExtras>,
    pub instances: Vec<Instance>,
    /// The glTF node each instance was made for.
    pub instance_nodes: Vec<usize>,
    pub cameras: Vec<Camera>,
    pub lights: Vec<Light>,
    pub warnings: Vec<String>,
    /// World-space (min, max) of every drawn vertex; both zero when nothing is drawn.
    pub bounds: (Vec3, Vec3),
    /// With LoadOptions::animate: the file's animations and deformations, to be played.
    pub animator: Option<std::sync::Arc<Animator>>,
}

/// Reads and loads a `.gltf` or `.glb` file; relative URIs resolve against its folder.
pub fn load_gltf(path: &Path) -> Result<GltfScene> {
    load_gltf_with(path, &LoadOptions::default())
}

/// `load_gltf` with a scene and a pose (`--scene`, `--time`, `--animation`).
pub fn load_gltf_with(path: &Path, opts: &LoadOptions) -> Result<GltfScene> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io { path: path.to_path_buf(), source })?;
    let base = path.parent().unwrap_or(Path::new(""));
    load_gltf_slice_with(&bytes, base, path, opts)
}

/// A `.gltf`'s JSON or a `.glb`'s JSON chunk, as the file writes it (for `inspect`).
pub fn document_json(path: &Path) -> Result<serde_json::Value> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io { path: path.to_path_buf(), source })?;
    let invalid = |msg: String| Error::Invalid { path: path.to_path_buf(), msg };
    serde_json::from_slice(json_text(&bytes).map_err(invalid)?).map_err(|e| invalid(format!("malformed glTF JSON: {e}")))
}

/// The JSON of a `.gltf`'s bytes or a `.glb`'s JSON chunk.
fn json_text(bytes: &[u8]) -> std::result::Result<&[u8], String> {
    match bytes.strip_prefix(b"glTF") {
        Some(_) => {
            let word = |at: usize| bytes.get(at..at + 4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize);
            let len = word(12).ok_or("GLB header is truncated")?;
            if bytes.get(16..20) != Some(b"JSON") {
                return Err("GLB's first chunk is not JSON".into());
            }
            Ok(bytes.get(20..20usize.saturating_add(len)).ok_or("GLB's JSON chunk is truncated")?)
        }
        None => Ok(bytes),
    }
}

/// Morph targets' TEXCOORD_0 and COLOR_0 accessors, which the `gltf` crate's targets do
/// not hold: per (mesh, primitive), per target. Empty when no target has them.
fn extra_targets(bytes: &[u8]) -> HashMap<(usize, usize), Vec<[Option<usize>; 2]>> {
    let mut out = HashMap::new();
    let Ok(text) = json_text(bytes) else { return out };
    // Cheap first: most files have no target with either attribute.
    if !text.windows(9).any(|w| w == b"\"targets\"") {
        return out;
    }
    let Ok(json) = serde_json::from_slice::<serde_json::Value>(text) else { return out };
    let meshes = json.get("meshes").and_then(|m| m.as_array()).map_or(&[][..], |v| v.as_slice());
    for (m, mesh) in meshes.iter().enumerate() {
        let prims = mesh.get("primitives").and_then(|p| p.as_array()).map_or(&[][..], |v| v.as_slice());
        for (p, prim) in prims.iter().enumerate() {
            let targets = prim.get("targets").and_then(|t| t.as_array()).map_or(&[][..], |v| v.as_slice());
            let extra: Vec<[Option<usize>; 2]> = targets.iter().map(|t| ["TEXCOORD_0", "COLOR_0"].map(|k| t.get(k).and_then(|v| v.as_u64()).map(|v| v as usize))).collect();
            if extra.iter().flatten().any(Option::is_some) {
                out.insert((m, p), extra);
            }
        }
    }
    out
}

/// Loads glTF JSON or GLB bytes. Relative URIs resolve against `base`;
/// `path_for_messages` names the file in errors and warnings.
pub fn load_gltf_slice(bytes: &[u8], base: &Path, path_for_messages: &Path) -> Result<GltfScene> {
    load_gltf_slice_with(bytes, base, path_for_messages, &LoadOptions::default())
}

/// `load_gltf_slice` with a scene and a pose.
pub fn load_gltf_slice_with(bytes: &[u8], base: &Path, path_for_messages: &Path, opts: &LoadOptions) -> Result<GltfScene> {
    let cx = Cx {
        path: path_for_messages.to_path_buf(),
        base: base.to_path_buf(),
        model: path_for_messages.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(),
    };
    let parsed = gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| cx.invalid(parse_message(&e)))?;
    let mut json = parsed.document.into_json();
    check_extensions(&cx, &json)?;
    // Extensions kagami reads itself, which the crate's validation does not know: checked
    // above, so the crate sees only its own required.
    json.extensions_required.retain(|e| CRATE_EXTENSIONS.contains(&e.as_str()));
    check_crate_assumptions(&cx, &json)?;
    let doc = validated(json).map_err(|e| cx.invalid(parse_message(&e)))?;
    let buffers = load_buffers(&cx, &doc, parsed.blob)?;
    let decoded = meshopt::decode_views(&cx, &doc, &buffers)?;
    let draco = draco::decode_primitives(&cx, &doc, &buffers)?;
    let mut warnings = Vec::new();
    let supported = supported_extensions();
    for ext in doc.extensions_used() {
        if !supported.contains(&ext) {
            warnings.push(format!("{}: extension {ext} is used but not supported; ignored", cx.model));
        }
    }
    let extra_targets = extra_targets(bytes);
    let data = Data { cx: &cx, doc: &doc, buffers: &buffers, decoded: &decoded, draco: &draco, extra_targets: &extra_targets };
    let (materials, extras, material_warnings) = material::load_all(&data, &doc);
    warnings.extend(material_warnings);
    let pose = pose::Pose::new(&data, &opts.pose, &mut |w| warnings.push(w))?;
    let globals = pose.globals(&doc);
    let variant = variants::resolve(&cx, &doc, opts.variant.as_deref())?;
    warnings.extend(variants::check(&doc).into_iter().map(|w| format!("{}: {w}", cx.model)));
    let mut walk = Walk {
        variant,
        data: &data,
        pose,
        globals,
        // Those that need the tangent frame of their UVs (the table of material features
        // says which: a normal map, a clearcoat normal map, KHR_materials_anisotropy).
        materials_needing_tangents: doc.as_json().materials.iter().map(walk::needs_tangents).collect(),
        default_material: materials.len() - 1,
        meshes: Vec::new(),
        primitive_meshes: HashMap::new(),
        instances: Vec::new(),
        instance_nodes: Vec::new(),
        animate: opts.animate,
        instance_locals: Vec::new(),
        deformed: Vec::new(),
        cameras: Vec::new(),
        lights: Vec::new(),
        warnings,
    };
    walk.scene(&doc, opts.scene)?;
    if !super::load::has_visible_triangle(&walk.meshes, &walk.instances) {
        return Err(cx.invalid(nothing_drawn(&doc, &walk)));
    }
    let bounds = world_bounds(&walk.meshes, &walk.instances);
    let Walk { meshes, instances, instance_nodes, instance_locals, deformed, cameras, lights, warnings, .. } = walk;
    let animator = match opts.animate {
        false => None,
        true => Some(std::sync::Arc::new(Animator::new(animate::Parts {
            cx,
            doc,
            buffers,
            decoded,
            choice: opts.pose.animation.clone(),
            instances: instance_nodes.iter().copied().zip(instance_locals).collect(),
            deformed,
        })?)),
    };
    Ok(GltfScene {
        meshes,
        materials,
        extras,
        instances,
        instance_nodes,
        cameras,
        lights,
        warnings,
        bounds,
        animator,
    })
}

/// Why a file that loaded draws nothing: no nodes, a scene without nodes, no node with
/// a drawn mesh (with the warnings that say why primitives were skipped), or only
/// zero-area triangles. Rendering it would give a background frame and exit 0.
fn nothing_drawn(doc: &gltf::Document, walk: &Walk) -> String {
    let why = if doc.nodes().len() == 0 {
        "the file has no nodes".to_string()
    } else if let Some(scene) = doc.default_scene().or_else(|| doc.scenes().next()).filter(|s| s.nodes().len() == 0) {
        format!("scene {} (the one drawn) has no nodes", scene.index())
    } else if walk.instances.is_empty() {
        let which = if doc.scenes().len() == 0 { "the file has no scene, and none of its root nodes" } else { "no node of the scene" };
        let skipped: Vec<&str> = walk.warnings.iter().map(String::as_str).take(3).collect();
        let skipped = if skipped.is_empty() { String::new() } else { format!(" ({})", skipped.join("; ")) };
        format!("{which} has a mesh that kagami draws{skipped}")
    } else {
        format!("every triangle of the {} drawn primitive(s) has zero area", walk.instances.len())
    };
    format!("nothing to draw: {why}")
}

/// The file being loaded, for messages and relative URIs.
struct Cx {
    path: PathBuf,
    base: PathBuf,
    model: String,
}

impl Cx {
    fn invalid(&self, msg: String) -> Error {
        Error::Invalid { path: self.path.clone(), msg }
    }
}

/// Every buffer's bytes, at least `byteLength` long each.
fn load_buffers(cx: &Cx, doc: &gltf::Document, mut blob: Option<Vec<u8>>) -> Result<Vec<Vec<u8>>> {
    let mut out = Vec::with_capacity(doc.buffers().len());
    for buffer in doc.buffers() {
        let i = buffer.index();
        if meshopt::is_fallback(&buffer) {
            // No bytes of its own: EXT_meshopt_compression decodes every view into it.
            out.push(Vec::new());
            continue;
        }
        let (bytes, name) = match buffer.source() {
            gltf::buffer::Source::Bin => match blob.take() {
                Some(b) => (b, "the GLB binary chunk".to_string()),
                None => {
                    return Err(cx.invalid(format!("buffer {i} refers to a GLB binary chunk, which this file lacks")))
                }
            },
            gltf::buffer::Source::Uri(uri) => match uri.strip_prefix("data:") {
                Some(data) => {
                    let bytes =
                        decode_data_uri(data).map_err(|why| cx.invalid(format!("buffer {i}: data URI {why}")))?;
                    (bytes, "its data URI".to_string())
                }
                None => {
                    let file = resolve_uri(&cx.base, uri);
                    // Named with the glTF that refers to it: the .bin alone says nothing.
                    let bytes = std::fs::read(&file).map_err(|e| cx.invalid(format!("buffer {i}: {}: {e}", file.display())))?;
                    (bytes, file.display().to_string())
                }
            },
        };
        if bytes.len() < buffer.length() {
            return Err(cx.invalid(format!(
                "buffer {i}: byteLength is {} but {name} holds only {} bytes (truncated?)",
                buffer.length(),
                bytes.len()
            )));
        }
        out.push(bytes);
    }
    Ok(out)
}

/// Checked access to the file's bytes.
struct Data<'a> {
    cx: &'a Cx,
    doc: &'a gltf::Document,
    buffers: &'a [Vec<u8>],
    /// The bytes of EXT_meshopt_compression views, decoded, by view index.
    decoded: &'a HashMap<usize, Vec<u8>>,
    /// The accessors KHR_draco_mesh_compression primitives name, decoded, by accessor index.
    draco: &'a HashMap<usize, Vec<u8>>,
    /// Morph targets' TEXCOORD_0 and COLOR_0 accessors (extra_targets).
    extra_targets: &'a HashMap<(usize, usize), Vec<[Option<usize>; 2]>>,
}

impl Data<'_> {
    fn view_bytes(&self, view: &gltf::buffer::View, what: &str) -> Result<&[u8]> {
        if let Some(d) = self.decoded.get(&view.index()) {
            return Ok(&d[..view.length().min(d.len())]);
        }
        let data = &self.buffers[view.buffer().index()];
        match view.offset().checked_add(view.length()) {
            Some(end) if end <= data.len() => Ok(&data[view.offset()..end]),
            _ => Err(self.cx.invalid(format!(
                "{what}: buffer view {} (bytes {}.., {} long) runs past the end of buffer {} ({} bytes)",
                view.index(),
                view.offset(),
                view.length(),
                view.buffer().index(),
                data.len()
            ))),
        }
    }

    /// `count` elements of `elem` bytes, `stride` apart from `offset`, tightly packed.
    fn strided(
        &self,
        bytes: &[u8],
        offset: usize,
        stride: usize,
        elem: usize,
        count: usize,
        what: &str,
    ) -> Result<Vec<u8>> {
        if count == 0 {
            return Ok(Vec::new());
        }
        let need =
            (count - 1).checked_mul(stride).and_then(|n| n.checked_add(elem)).and_then(|n| n.checked_add(offset));
        if need.is_none_or(|n| n > bytes.len()) {
            let need = need.map_or("more than 2^64".to_string(), |n| n.to_string());
            return Err(self.cx.invalid(format!(
                "{what}: {count} elements of {elem} bytes, {stride} apart from offset {offset}, need {need} bytes but the buffer view has {}",
                bytes.len()
            )));
        }
        let mut out = Vec::with_capacity(count * elem);
        for i in 0..count {
            out.extend_from_slice(&bytes[offset + i * stride..][..elem]);
        }
        Ok(out)
    }

    /// An accessor's elements, tightly packed, sparse substitution applied.
    fn packed(&self, acc: &gltf::Accessor, what: &str) -> Result<Vec<u8>> {
        if let Some(d) = self.draco.get(&acc.index()) {
            return Ok(d.clone());
        }
        let (elem, count) = (acc.size(), acc.count());
        let mut out = match acc.view() {
            None if count > MAX_ELEMENTS_WITHOUT_DATA => {
                return Err(self.cx.invalid(format!(
                    "{what}: has no buffer view and claims {count} elements; at most {MAX_ELEMENTS_WITHOUT_DATA} are accepted without data"
                )))
            }
            None => vec![0u8; count * elem],
            Some(view) => {
                let stride = view.stride().unwrap_or(elem);
                if stride < elem {
                    return Err(self.cx.invalid(format!(
                        "{what}: byteStride {stride} of buffer view {} is less than the element size {elem}",
                        view.index()
                    )));
                }
                self.strided(self.view_bytes(&view, what)?, acc.offset(), stride, elem, count, what)?
            }
        };
        if let Some(sparse) = acc.sparse() {
            let n = sparse.count();
            let (ind, val) = (sparse.indices(), sparse.values());
            let isize = match ind.index_type() {
                gltf::accessor::sparse::IndexType::U8 => 1,
                gltf::accessor::sparse::IndexType::U16 => 2,
                gltf::accessor::sparse::IndexType::U32 => 4,
            };
            let what_i = format!("{what} sparse indices");
            let ib = self.strided(self.view_bytes(&ind.view(), &what_i)?, ind.offset(), isize, isize, n, &what_i)?;
            let what_v = format!("{what} sparse values");
            let vb = self.strided(self.view_bytes(&val.view(), &what_v)?, val.offset(), elem, elem, n, &what_v)?;
            for (k, target) in ib.chunks_exact(isize).enumerate() {
                let mut le = [0u8; 4];
                le[..isize].copy_from_slice(target);
                let t = u32::from_le_bytes(le) as usize;
                if t >= count {
                    return Err(self
                        .cx
                        .invalid(format!("{what}: sparse index {t} is past the accessor's {count} elements")));
                }
                out[t * elem..][..elem].copy_from_slice(&vb[k * elem..][..elem]);
            }
        }
        Ok(out)
    }

    fn check_dims(&self, acc: &gltf::Accessor, dims: Dimensions, what: &str) -> Result<()> {
        if acc.dimensions() != dims {
            return Err(self.cx.invalid(format!("{what}: is {:?}, expected {dims:?}", acc.dimensions())));
        }
        Ok(())
    }

    /// Float components of a `dims` accessor, normalized integers scaled as glTF says.
    fn floats(&self, acc: &gltf::Accessor, dims: Dimensions, what: &str) -> Result<Vec<f32>> {
        self.check_dims(acc, dims, what)?;
        let (ty, norm) = (acc.data_type(), acc.normalized());
        let bytes = self.packed(acc, what)?;
        Ok(bytes.chunks_exact(ty.size()).map(|c| component_f32(c, ty, norm)).collect())
    }

    fn indices(&self, acc: &gltf::Accessor, what: &str) -> Result<Vec<u32>> {
        self.check_dims(acc, Dimensions::Scalar, what)?;
        let ty = acc.data_type();
        if !matches!(ty, DataType::U8 | DataType::U16 | DataType::U32) {
            return Err(self.cx.invalid(format!("{what}: component type {ty:?}, expected an unsigned integer")));
        }
        let bytes = self.packed(acc, what)?;
        Ok(bytes.chunks_exact(ty.size()).map(|c| c.iter().rev().fold(0u32, |v, &b| (v << 8) | b as u32)).collect())
    }
}

fn component_f32(c: &[u8], ty: DataType, normalized: bool) -> f32 {
    let scale = |v: f32, max: f32| if normalized { (v / max).max(-1.0) } else { v };
    match (ty, c) {
        (DataType::F32, &[a, b, c, d]) => f32::from_le_bytes([a, b, c, d]),
        (DataType::U32, &[a, b, c, d]) => u32::from_le_bytes([a, b, c, d]) as f32,
        (DataType::U16, &[a, b]) => scale(u16::from_le_bytes([a, b]) as f32, 65535.0),
        (DataType::I16, &[a, b]) => scale(i16::from_le_bytes([a, b]) as f32, 32767.0),
        (DataType::U8, &[a]) => scale(a as f32, 255.0),
        (DataType::I8, &[a]) => scale(a as i8 as f32, 127.0),
        _ => 0.0,
    }
}

fn world_bounds(meshes: &[Mesh], instances: &[Instance]) -> (Vec3, Vec3) {
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for inst in instances {
        for v in &meshes[inst.mesh].vertices {
            let p = inst.model_to_world.transform_point3(v.position);
            lo = lo.min(p);
            hi = hi.max(p);
        }
    }
    if lo.x > hi.x {
        (Vec3::ZERO, Vec3::ZERO)
    } else {
        (lo, hi)
    }
}

#[cfg(test)]
mod tests;
