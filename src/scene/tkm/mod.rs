//! The book's TKM model format, version 100 (layout in `book-assets/README.md`).
//!
//! `parse_tkm` reads the bytes and nothing else. `load_tkm` then does what the book's
//! loader does after reading (normals and tangents rebuilt, see `tangents.rs`), converts
//! to kagami's world and attaches the DDS textures.
//!
//! World conversion. The book's world is left-handed (Direct3D, +Y up) and its model files
//! are Z-up (the engine applies a -90° X bias rotation when it draws them); kagami is
//! right-handed (+Y up, glTF). `model_to_world` maps a file point (x, y, z) to (x, z, y)
//! (bias, then the mirror `lh_to_rh`, which alone applies to the samples' cameras and
//! lights). The map has determinant -1: positions are mapped and triangles reversed, (a, b, c)
//! becoming (a, c, b), so that a front face stays a front face (counter-clockwise in
//! kagami). Normal, tangent and binormal are then rebuilt from the converted data with
//! the book's own formulas, which gives exactly the mirror of the book's vectors:
//! normal' = M normal, tangent' = M tangent (= dP'/du), binormal' = M binormal (= dP'/dv),
//! M the (orthogonal, determinant -1) map. The book's shader perturbs with `T*x + B*y + N*z`; applied to the
//! mirrored vectors it gives M times the book's perturbed normal, which is the right
//! answer in the mirrored world. So use the stored binormal as it is. Note the sign this
//! leaves: tangent × binormal = -normal in kagami's world for an unmirrored UV layout
//! (the book's normal maps have green along +v, i.e. down the image). A shader that
//! rebuilds the binormal must use `cross(T, N)` (glTF tangent.w = -1), not `cross(N, T)`.

use super::{dds, Error, Material, Mesh, Result, Texture, TextureUsage, Vertex};
use glam::{Vec2, Vec3};
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::Arc;

pub mod tangents;

pub const TKM_VERSION: u8 = 100;
const VERTEX_BYTES: u64 = 56;
const PART_HEADER_BYTES: u64 = 12;
/// The least a material takes: five empty names plus its index block's polygon count.
const MIN_MATERIAL_BYTES: u64 = 5 * 4 + 4;

/// Mirrors Z: the book's left-handed world to kagami's right-handed one. Use it for
/// cameras and light directions of the book's samples too.
pub fn lh_to_rh(v: Vec3) -> Vec3 {
    Vec3::new(v.x, v.y, -v.z)
}

/// A model vertex of the file to kagami's world. The book's engine draws its (Z-up)
/// models with a bias rotation of -90° about X (its default model up axis is Z), so in
/// the book's left-handed Y-up world a file point (x, y, z) lands at (x, z, -y); the
/// mirror to kagami's right-handed world then gives (x, z, y). Like `lh_to_rh` this has
/// determinant -1, so triangles are reversed to keep their front faces.
pub fn model_to_world(v: Vec3) -> Vec3 {
    Vec3::new(v.x, v.z, v.y)
}

/// A TKM file as stored: left-handed, stored normals, 0-based indices, file winding.
#[derive(Clone, Debug, Default)]
pub struct RawTkm {
    pub flat_shading: bool,
    pub parts: Vec<RawPart>,
    /// Bytes after the last mesh part (the book's files have none).
    pub trailing_bytes: usize,
}

#[derive(Clone, Debug, Default)]
pub struct RawPart {
    pub materials: Vec<RawMaterial>,
    pub vertices: Vec<RawVertex>,
    pub index_size: u8,
    /// One triangle list per material, indices already made 0-based and checked.
    pub triangles: Vec<Vec<[u32; 3]>>,
}

/// Texture names as stored (empty: none). The renderer uses the first three.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RawMaterial {
    pub albedo: String,
    pub normal: String,
    pub specular: String,
    pub reflection: String,
    pub refraction: String,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RawVertex {
    pub position: Vec3,
    pub normal: Vec3,
    pub uv: Vec2,
    pub skin_weights: [f32; 4],
    pub skin_indices: [i16; 4],
}

/// A loaded model: `parts[i] = (mesh, material)` draws `meshes[mesh]` with `materials[material]`.
#[derive(Clone, Debug, Default)]
pub struct TkmModel {
    pub meshes: Vec<Mesh>,
    pub materials: Vec<Material>,
    pub parts: Vec<(usize, usize)>,
    pub warnings: Vec<String>,
    pub flat_shading: bool,
    /// Texture files the model names but that could not be loaded: (material index,
    /// slot, the name as the file gives it), for `kagami inspect`.
    pub missing_textures: Vec<(usize, &'static str, String)>,
}

struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
    path: &'a Path,
}

impl<'a> Reader<'a> {
    fn remaining(&self) -> u64 {
        (self.bytes.len() - self.pos) as u64
    }

    fn error(&self, msg: String) -> Error {
        Error::Invalid { path: self.path.to_path_buf(), msg }
    }

    fn take(&mut self, n: u64, what: &dyn Fn() -> String) -> Result<&'a [u8]> {
        if n > self.remaining() {
            let msg =
                format!("{}: needs {n} bytes at offset {} but only {} remain", what(), self.pos, self.remaining());
            return Err(self.error(msg));
        }
        let start = self.pos;
        self.pos += n as usize;
        Ok(&self.bytes[start..self.pos])
    }

    fn array<const N: usize>(&mut self, what: &dyn Fn() -> String) -> Result<[u8; N]> {
        let mut out = [0u8; N];
        out.copy_from_slice(self.take(N as u64, what)?);
        Ok(out)
    }

    fn u32(&mut self, what: &dyn Fn() -> String) -> Result<u32> {
        Ok(u32::from_le_bytes(self.array(what)?))
    }

    /// Fails unless `count` items of at least `each` bytes can still follow.
    fn check_count(&self, count: u64, each: u64, what: &dyn Fn() -> String) -> Result<()> {
        let need = count.saturating_mul(each);
        if need > self.remaining() {
            let msg = format!("{}: need {need} bytes but only {} remain", what(), self.remaining());
            return Err(self.error(msg));
        }
        Ok(())
    }
}

fn f32_at(b: &[u8], i: usize) -> f32 {
    let mut a = [0u8; 4];
    if let Some(s) = b.get(i * 4..i * 4 + 4) {
        a.copy_from_slice(s);
    }
    f32::from_le_bytes(a)
}

/// Parses TKM bytes; `path` only names the file in errors. Every count is checked against
/// the bytes left before anything is allocated for it.
pub fn parse_tkm(bytes: &[u8], path: &Path) -> Result<RawTkm> {
    let mut r = Reader { bytes, pos: 0, path };
    let [version, flat, p0, p1] = r.array::<4>(&|| "header".into())?;
    if version != TKM_VERSION {
        return Err(r.error(format!("TKM version {version}, expected {TKM_VERSION}")));
    }
    let num_parts = u16::from_le_bytes([p0, p1]) as u64;
    r.check_count(num_parts, PART_HEADER_BYTES, &|| format!("header says {num_parts} mesh parts, which"))?;
    let mut parts = Vec::with_capacity(num_parts as usize);
    for p in 0..num_parts as usize {
        parts.push(parse_part(&mut r, p)?);
    }
    Ok(RawTkm { flat_shading: flat != 0, parts, trailing_bytes: r.remaining() as usize })
}

fn parse_part(r: &mut Reader, p: usize) -> Result<RawPart> {
    let num_materials = r.u32(&|| format!("mesh part {p} header"))? as u64;
    let num_vertices = r.u32(&|| format!("mesh part {p} header"))? as u64;
    let [index_size, _, _, _] = r.array::<4>(&|| format!("mesh part {p} header"))?;
    if index_size != 2 && index_size != 4 {
        return Err(r.error(format!("mesh part {p}: index size {index_size}, expected 2 or 4")));
    }
    r.check_count(num_materials, MIN_MATERIAL_BYTES, &|| format!("mesh part {p}: {num_materials} materials"))?;
    let mut materials = Vec::with_capacity(num_materials as usize);
    for m in 0..num_materials as usize {
        let mut name = |slot: &str| parse_name(r, &|| format!("mesh part {p} material {m} {slot} name"));
        materials.push(RawMaterial {
            albedo: name("albedo")?,
            normal: name("normal")?,
            specular: name("specular")?,
            reflection: name("reflection")?,
            refraction: name("refraction")?,
        });
    }

    let vertex_bytes = r.take(num_vertices.saturating_mul(VERTEX_BYTES), &|| {
        format!("mesh part {p}: {num_vertices} vertices of {VERTEX_BYTES} bytes")
    })?;
    let mut vertices = Vec::with_capacity(num_vertices as usize);
    for (v, b) in vertex_bytes.chunks_exact(VERTEX_BYTES as usize).enumerate() {
        let f = |i: usize| f32_at(b, i);
        let vertex = RawVertex {
            position: Vec3::new(f(0), f(1), f(2)),
            normal: Vec3::new(f(3), f(4), f(5)),
            uv: Vec2::new(f(6), f(7)),
            skin_weights: [f(8), f(9), f(10), f(11)],
            skin_indices: std::array::from_fn(|k| i16::from_le_bytes([b[48 + 2 * k], b[49 + 2 * k]])),
        };
        if !vertex.position.is_finite() {
            return Err(r.error(format!("mesh part {p} vertex {v}: position {} is not finite", vertex.position)));
        }
        if !vertex.uv.is_finite() {
            return Err(r.error(format!("mesh part {p} vertex {v}: UV {} is not finite", vertex.uv)));
        }
        vertices.push(vertex);
    }

    let mut triangles = Vec::with_capacity(materials.len());
    for m in 0..materials.len() {
        let count = i32::from_le_bytes(r.array(&|| format!("mesh part {p} material {m} polygon count"))?);
        if count < 0 {
            return Err(r.error(format!("mesh part {p} material {m}: polygon count {count} is negative")));
        }
        let what = || format!("mesh part {p} material {m}: {count} triangles of {index_size}-byte indices");
        let data = r.take(count as u64 * 3 * index_size as u64, &what)?;
        let mut list = Vec::with_capacity(count as usize);
        let mut corners = data.chunks_exact(index_size as usize).map(|c| match *c {
            [a, b] => u16::from_le_bytes([a, b]) as u32,
            [a, b, c, d] => u32::from_le_bytes([a, b, c, d]),
            _ => 0,
        });
        for t in 0..count as usize {
            let mut tri = [0u32; 3];
            for corner in tri.iter_mut() {
                let stored = corners.next().unwrap_or(0);
                if stored == 0 || stored as u64 > num_vertices {
                    return Err(r.error(format!(
                        "mesh part {p} material {m} triangle {t}: index {stored} is outside 1..={num_vertices} (indices are 1-based)"
                    )));
                }
                *corner = stored - 1;
            }
            list.push(tri);
        }
        triangles.push(list);
    }
    Ok(RawPart { materials, vertices, index_size, triangles })
}

/// `u32 len`, then if len > 0 the name and a NUL byte. A NUL inside the name ends it, as
/// in the book's C string.
fn parse_name(r: &mut Reader, what: &dyn Fn() -> String) -> Result<String> {
    let len = r.u32(what)? as u64;
    if len == 0 {
        return Ok(String::new());
    }
    let bytes = r.take(len + 1, what)?;
    let (name, terminator) = bytes.split_at(len as usize);
    if terminator != [0] {
        return Err(r.error(format!("{}: not NUL-terminated (byte {:#04x} after {len} bytes)", what(), terminator[0])));
    }
    let end = name.iter().position(|&c| c == 0).unwrap_or(name.len());
    Ok(String::from_utf8_lossy(&name[..end]).into_owned())
}

/// One mesh per (part, material) triangle list, in kagami's world, with the book's
/// normals and tangents. Returns the meshes, each mesh's (part, material-in-part), and
/// warnings. Empty triangle lists give no mesh. A part with one material keeps all its
/// vertices; with several, each mesh keeps only the vertices its triangles use.
pub fn build_meshes(raw: &RawTkm, model: &str) -> (Vec<Mesh>, Vec<(usize, usize)>, Vec<String>) {
    let (mut meshes, mut owners, mut warnings) = (Vec::new(), Vec::new(), Vec::new());
    for (p, part) in raw.parts.iter().enumerate() {
        let positions: Vec<Vec3> = part.vertices.iter().map(|v| model_to_world(v.position)).collect();
        let uvs: Vec<Vec2> = part.vertices.iter().map(|v| v.uv).collect();
        let stored: Vec<Vec3> = part.vertices.iter().map(|v| model_to_world(v.normal)).collect();
        let reversed: Vec<Vec<[u32; 3]>> =
            part.triangles.iter().map(|list| list.iter().map(|&[a, b, c]| [a, c, b]).collect()).collect();
        let all: Vec<[u32; 3]> = reversed.iter().flatten().copied().collect();
        let (frames, fb) = tangents::rebuild(&positions, &uvs, &stored, &all, !raw.flat_shading);
        if fb.unsmoothed_groups > 0 {
            warnings.push(format!(
                "{model}: mesh part {p}: {} groups of more than {} vertices at one position were not smoothed",
                fb.unsmoothed_groups,
                tangents::MAX_SMOOTH_GROUP
            ));
        }
        let vertices: Vec<Vertex> = (0..positions.len())
            .map(|i| Vertex {
                position: positions[i],
                normal: frames[i].normal,
                uv: uvs[i],
                tangent: frames[i].tangent,
                binormal: frames[i].binormal,
            })
            .collect();
        for (m, list) in reversed.iter().enumerate() {
            if list.is_empty() {
                warnings.push(format!("{model}: mesh part {p} material {m} has no triangles; skipped"));
                continue;
            }
            let name = format!("{model} part {p} material {m}");
            let mesh = if reversed.len() == 1 {
                Mesh { name, vertices: vertices.clone(), indices: list.iter().flatten().copied().collect(), colors: None, uv1: None, deform: None }
            } else {
                compact(name, &vertices, list)
            };
            meshes.push(mesh);
            owners.push((p, m));
        }
    }
    (meshes, owners, warnings)
}

fn compact(name: String, vertices: &[Vertex], triangles: &[[u32; 3]]) -> Mesh {
    let mut remap: HashMap<u32, u32> = HashMap::new();
    let mut mesh = Mesh { name, vertices: Vec::new(), indices: Vec::with_capacity(triangles.len() * 3), colors: None, uv1: None, deform: None };
    for &i in triangles.iter().flatten() {
        let next = mesh.vertices.len() as u32;
        let j = *remap.entry(i).or_insert_with(|| {
            mesh.vertices.push(vertices.get(i as usize).copied().unwrap_or_default());
            next
        });
        mesh.indices.push(j);
    }
    mesh
}

/// Reads, parses and converts a TKM model and loads its textures (see module docs).
pub fn load_tkm(path: &Path) -> Result<TkmModel> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io { path: path.to_path_buf(), source })?;
    let raw = parse_tkm(&bytes, path)?;
    let model = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let (meshes, owners, mut warnings) = build_meshes(&raw, &model);
    if raw.trailing_bytes > 0 {
        warnings.push(format!("{model}: {} bytes after the last mesh part were ignored", raw.trailing_bytes));
    }
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut textures = TextureSet::new(dir);
    let mut materials = Vec::with_capacity(owners.len());
    let mut missing_textures = Vec::new();
    for &(p, m) in &owners {
        let raw_mat = &raw.parts[p].materials[m];
        let who = format!("mesh part {p} material {m}");
        let index = materials.len();
        let mut slot = |name: &str, slot: &'static str, what: &str, usage| {
            let t = textures.get(name, &format!("{who} {what}"), usage);
            if t.is_none() && !name.is_empty() {
                missing_textures.push((index, slot, name.to_string()));
            }
            t
        };
        let metallic_smooth = slot(&raw_mat.specular, "metallic-smooth", "specular (metallic-smooth) map", TextureUsage::Data);
        // The book's factors are 1: the map gives the values. Without a map the book's
        // black default map gave metallic 0, smoothness 0, which the factors now carry.
        let (metallic_factor, smoothness_factor) = if metallic_smooth.is_some() { (1.0, 1.0) } else { (0.0, 0.0) };
        materials.push(Material {
            name: format!("{model} part {p} material {m}"),
            albedo: slot(&raw_mat.albedo, "albedo", "albedo", TextureUsage::Color),
            normal: slot(&raw_mat.normal, "normal", "normal map", TextureUsage::Data),
            metallic_smooth,
            metallic_factor,
            smoothness_factor,
            ..Material::default()
        });
    }
    warnings.extend(textures.warnings(&model));
    let parts = (0..meshes.len()).map(|i| (i, i)).collect();
    Ok(TkmModel { meshes, materials, parts, warnings, flat_shading: raw.flat_shading, missing_textures })
}

/// Textures of one model, each file loaded once per usage; failures remembered and
/// reported once per file.
struct TextureSet {
    dir: PathBuf,
    listings: HashMap<PathBuf, Vec<PathBuf>>,
    loaded: HashMap<(PathBuf, TextureUsage), Arc<Texture>>,
    /// Wanted file → (why it failed, first slot that wanted it, number of slots).
    failed: BTreeMap<PathBuf, (String, String, usize)>,
}

impl TextureSet {
    fn new(dir: PathBuf) -> TextureSet {
        TextureSet { dir, listings: HashMap::new(), loaded: HashMap::new(), failed: BTreeMap::new() }
    }

    /// The book's rule: the name relative to the model's folder, extension replaced by
    /// `dds`. Both separators are accepted (the files come from Windows).
    fn wanted_path(&self, name: &str) -> PathBuf {
        let mut path = self.dir.clone();
        let parts: Vec<&str> = name.split(['/', '\\']).filter(|s| !s.is_empty() && *s != ".").collect();
        for (i, part) in parts.iter().enumerate() {
            if i + 1 == parts.len() {
                let stem = part.rsplit_once('.').map_or(*part, |(stem, _)| stem);
                path.push(format!("{stem}.dds"));
            } else {
                path.push(part);
            }
        }
        path
    }

    /// The file on disk, matching the file name case-insensitively.
    fn find(&mut self, wanted: &Path) -> Option<PathBuf> {
        if wanted.is_file() {
            return Some(wanted.to_path_buf());
        }
        let (dir, file) = (wanted.parent()?, wanted.file_name()?.to_str()?);
        let listing = self.listings.entry(dir.to_path_buf()).or_insert_with(|| {
            std::fs::read_dir(dir)
                .map(|entries| entries.filter_map(|e| e.ok().map(|e| e.path())).collect())
                .unwrap_or_default()
        });
        listing
            .iter()
            .find(|p| p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.eq_ignore_ascii_case(file)))
            .cloned()
    }

    fn get(&mut self, name: &str, slot: &str, usage: TextureUsage) -> Option<Arc<Texture>> {
        if name.is_empty() {
            return None;
        }
        let wanted = self.wanted_path(name);
        if let Some(entry) = self.failed.get_mut(&wanted) {
            entry.2 += 1;
            return None;
        }
        let result = match self.find(&wanted) {
            None => Err(format!("not found (named '{name}')")),
            Some(found) => match self.loaded.get(&(found.clone(), usage)) {
                Some(t) => return Some(t.clone()),
                None => dds::load_dds(&found, usage)
                    .map(|t| (found, Arc::new(t)))
                    .map_err(|e| format!("could not be loaded: {e}")),
            },
        };
        match result {
            Ok((found, texture)) => {
                self.loaded.insert((found, usage), texture.clone());
                Some(texture)
            }
            Err(why) => {
                self.failed.insert(wanted, (why, slot.to_string(), 1));
                None
            }
        }
    }

    fn warnings(&self, model: &str) -> Vec<String> {
        self.failed
            .iter()
            .map(|(file, (why, slot, uses))| {
                let others = if *uses > 1 { format!(" (and {} more slots)", uses - 1) } else { String::new() };
                format!(
                    "{model}: texture {} {why}; using the renderer's default (albedo white, normal flat, metallic-smooth zero) for {slot}{others}",
                    file.display()
                )
            })
            .collect()
    }
}

#[cfg(test)]
mod tests;

#[cfg(test)]
mod fuzz_tests;
