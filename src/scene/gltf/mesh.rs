//! One glTF primitive → one kagami `Mesh`: attributes read and checked, normals and
//! tangent frames completed so that no vertex carries a NaN or a zero vector.
//!
//! Tangent frame. kagami's shader perturbs with `N' = T*x + B*y + N*z`, (x, y, z) read
//! from the normal map, so `B` must point where the map's green channel points. glTF
//! normal maps are OpenGL-style: green = +Y = up in the image. Both glTF and kagami put
//! UV (0, 0) at the image's top-left, so "up in the image" is -V, i.e. B ≈ -dP/dv (not
//! the book's +dP/dv: its maps are Direct3D-style, green down). glTF defines exactly
//! that vector as `B = cross(N, T.xyz) * T.w` for stored tangents, so we use it as is.
//! MikkTSpace, given UVs, builds its bitangent along +dP/dv of what it is given; it is
//! fed (u, 1 - v) so that its sign w matches what glTF exporters store (three.js gets
//! the same by negating w), and B is then built with glTF's formula.

use super::Data;
use crate::scene::{Mesh, Result, Vertex};
use glam::{Vec2, Vec3, Vec4};
use gltf::accessor::Dimensions;
use gltf::mesh::{Mode, Semantic};
use std::collections::HashMap;

/// What poses a primitive's vertices (pose.rs): its node's morph weights, and the
/// joint matrices of its node's skin.
#[derive(Clone, Copy, Default)]
pub(super) struct Deform<'a> {
    /// One weight per morph target (missing ones are 0).
    pub weights: &'a [f32],
    /// World(joint) × inverse bind matrix, per joint, when the node is skinned: the
    /// vertices come out in world space.
    pub joints: Option<&'a [glam::Mat4]>,
}

pub(super) struct Built {
    pub mesh: Option<Mesh>,
    /// For each of the mesh's vertices, the glTF vertex it was made from (flat shading
    /// and tangent seams copy vertices): what the deformation data is gathered by.
    pub source: Vec<u32>,
    pub warnings: Vec<String>,
}

/// Cosine above which two MikkTSpace tangents of one vertex count as the same.
const SAME_TANGENT_COS: f32 = 0.999;

pub(super) fn build(
    data: &Data,
    prim: &gltf::Primitive,
    mesh_index: usize,
    mesh_name: Option<&str>,
    normal_mapped: bool,
    deform: Deform,
) -> Result<Built> {
    let who = format!("mesh {mesh_index} primitive {}", prim.index());
    let mut warnings = Vec::new();
    let mut warn = |msg: String| warnings.push(format!("{}: {who}: {msg}", data.cx.model));
    if prim.mode() != Mode::Triangles {
        warn(format!("mode {:?} is not supported (triangles only); skipped", prim.mode()));
        return Ok(Built { mesh: None, source: Vec::new(), warnings });
    }
    let attr = |sem: Semantic, dims: Dimensions, name: &str| -> Result<Option<Vec<f32>>> {
        prim.get(&sem)
            .map(|acc| data.floats(&acc, dims, &format!("{who} {name} (accessor {})", acc.index())))
            .transpose()
    };
    let Some(positions) = attr(Semantic::Positions, Dimensions::Vec3, "POSITION")? else {
        warn("has no POSITION; skipped".into());
        return Ok(Built { mesh: None, source: Vec::new(), warnings });
    };
    let positions: Vec<Vec3> = positions.chunks_exact(3).map(Vec3::from_slice).collect();
    let n = positions.len();
    if let Some(bad) = positions.iter().position(|p| !p.is_finite()) {
        warn(format!("vertex {bad} has a non-finite position {}; primitive skipped", positions[bad]));
        return Ok(Built { mesh: None, source: Vec::new(), warnings });
    }
    let count_check = |len: usize, name: &str| -> Result<()> {
        if len == n {
            return Ok(());
        }
        Err(data.cx.invalid(format!("{who}: {name} has {len} elements but POSITION has {n}")))
    };
    let mut normals = attr(Semantic::Normals, Dimensions::Vec3, "NORMAL")?
        .map(|v| v.chunks_exact(3).map(Vec3::from_slice).collect::<Vec<_>>());
    let mut uvs = attr(Semantic::TexCoords(0), Dimensions::Vec2, "TEXCOORD_0")?
        .map(|v| v.chunks_exact(2).map(Vec2::from_slice).collect::<Vec<_>>());
    let mut tangents = attr(Semantic::Tangents, Dimensions::Vec4, "TANGENT")?
        .map(|v| v.chunks_exact(4).map(Vec4::from_slice).collect::<Vec<_>>());
    // COLOR_0: vec3 or vec4 of float or normalized u8/u16 (floats() scales those), RGB
    // read with alpha 1; non-finite values become white (no tint).
    let colors = match prim.get(&Semantic::Colors(0)) {
        None => None,
        Some(acc) => {
            let what = format!("{who} COLOR_0 (accessor {})", acc.index());
            let (dims, k) = match acc.dimensions() {
                Dimensions::Vec3 => (Dimensions::Vec3, 3),
                _ => (Dimensions::Vec4, 4),
            };
            let v = data.floats(&acc, dims, &what)?;
            let c: Vec<[f32; 4]> = v.chunks_exact(k).map(|c| [c[0], c[1], c[2], if k == 4 { c[3] } else { 1.0 }]).map(|c| if c.iter().all(|x| x.is_finite()) { c } else { [1.0; 4] }).collect();
            count_check(c.len(), "COLOR_0")?;
            Some(c)
        }
    };
    normals.as_ref().map_or(Ok(()), |v| count_check(v.len(), "NORMAL"))?;
    uvs.as_ref().map_or(Ok(()), |v| count_check(v.len(), "TEXCOORD_0"))?;
    tangents.as_ref().map_or(Ok(()), |v| count_check(v.len(), "TANGENT"))?;
    let mut positions = positions;
    morph(data, prim, &who, deform.weights, &mut positions, normals.as_mut(), tangents.as_mut())?;
    let mut colors = colors;
    for (k, [uv_target, color_target]) in extra_target_deltas(data, prim, mesh_index, &who, n)?.into_iter().enumerate() {
        let w = deform.weights.get(k).copied().unwrap_or(0.0);
        if w == 0.0 || !w.is_finite() {
            continue;
        }
        if let (Some(d), Some(uvs)) = (uv_target, uvs.as_mut()) {
            uvs.iter_mut().zip(d).for_each(|(uv, d)| *uv += w * d.truncate().truncate());
        }
        if let (Some(d), Some(cs)) = (color_target, colors.as_mut()) {
            cs.iter_mut().zip(d).for_each(|(c, d)| *c = (Vec4::from(*c) + w * d).to_array());
        }
    }
    if let Some(joints) = deform.joints {
        let skinned = skin(data, prim, &who, joints, &mut positions, normals.as_mut(), tangents.as_mut())?;
        if let Some(w) = skinned {
            warn(w);
        }
    }
    if let Some(uvs) = uvs.as_mut() {
        let bad = uvs.iter_mut().filter(|uv| !uv.is_finite()).map(|uv| *uv = Vec2::ZERO).count();
        if bad > 0 {
            warn(format!("{bad} non-finite TEXCOORD_0 values replaced by (0, 0)"));
        }
    }

    let mut indices = match prim.indices() {
        Some(acc) => {
            let what = format!("{who} indices (accessor {})", acc.index());
            let idx = data.indices(&acc, &what)?;
            if let Some(k) = idx.iter().position(|&i| i as usize >= n) {
                return Err(data.cx.invalid(format!("{what}: index {k} has value {}, past the {n} vertices", idx[k])));
            }
            idx
        }
        None => (0..n as u32).collect(),
    };
    if indices.len() % 3 != 0 {
        warn(format!("{} indices is not a multiple of 3; the last {} ignored", indices.len(), indices.len() % 3));
        indices.truncate(indices.len() / 3 * 3);
    }
    if indices.is_empty() {
        warn("has no triangles; skipped".into());
        return Ok(Built { mesh: None, source: Vec::new(), warnings });
    }

    let mut uv1 = attr(Semantic::TexCoords(1), Dimensions::Vec2, "TEXCOORD_1")?
        .map(|v| v.chunks_exact(2).map(|c| { let p = Vec2::from_slice(c); if p.is_finite() { p } else { Vec2::ZERO } }).collect::<Vec<_>>());
    uv1.as_ref().map_or(Ok(()), |v| count_check(v.len(), "TEXCOORD_1"))?;
    let uv = |i: usize| uvs.as_ref().map_or(Vec2::ZERO, |u| u[i]);
    let mut vertices: Vec<Vertex>;
    let mut source: Vec<u32>;
    let stored_tangents: Option<Vec<Vec4>>;
    match &normals {
        Some(normals) => {
            vertices = (0..n)
                .map(|i| Vertex { position: positions[i], normal: normals[i], uv: uv(i), ..Vertex::default() })
                .collect();
            source = (0..n as u32).collect();
            let fixed = repair_normals(&mut vertices, &indices);
            if fixed > 0 {
                warn(format!("{fixed} zero-length or non-finite normals replaced by the surrounding face normals"));
            }
            stored_tangents = tangents;
        }
        None => {
            // Flat shading: every triangle gets its own three vertices and its face normal.
            vertices = Vec::with_capacity(indices.len());
            for tri in indices.chunks_exact(3) {
                let [a, b, c] = [0, 1, 2].map(|k| positions[tri[k] as usize]);
                let normal = face_normal(a, b, c).unwrap_or(Vec3::Z);
                for &i in tri {
                    vertices.push(Vertex {
                        position: positions[i as usize],
                        normal,
                        uv: uv(i as usize),
                        ..Vertex::default()
                    });
                }
            }
            stored_tangents = tangents.map(|t| indices.iter().map(|&i| t[i as usize]).collect());
            colors = colors.map(|c| indices.iter().map(|&i| c[i as usize]).collect());
            uv1 = uv1.map(|c| indices.iter().map(|&i| c[i as usize]).collect());
            source = indices.clone();
            indices = (0..vertices.len() as u32).collect();
        }
    }

    let mut frames: Vec<Option<Vec4>> = match stored_tangents {
        Some(t) => t.into_iter().map(Some).collect(),
        None if normal_mapped && uvs.is_some() => mikktspace(&mut vertices, &mut indices, &mut source, colors.as_mut(), uv1.as_mut()),
        None if normal_mapped => {
            warn("has a normal map but no TEXCOORD_0; the normal map cannot be oriented".into());
            vec![None; vertices.len()]
        }
        None => vec![None; vertices.len()],
    };
    frames.resize(vertices.len(), None);
    let mut fallbacks = 0;
    for (v, frame) in vertices.iter_mut().zip(frames) {
        let (t, w) = match frame.map(|f| (orthogonal_unit(f.truncate(), v.normal), f.w)) {
            Some((Some(t), w)) if w.is_finite() => (t, if w < 0.0 { -1.0 } else { 1.0 }),
            other => {
                fallbacks += usize::from(normal_mapped || other.is_some());
                (v.normal.any_orthonormal_vector(), 1.0)
            }
        };
        v.tangent = t;
        v.binormal = v.normal.cross(t) * w;
    }
    if fallbacks > 0 {
        warn(format!(
            "{fallbacks} vertices had no usable tangent (degenerate UVs or tangents); an arbitrary frame is used"
        ));
    }
    let name = match mesh_name {
        Some(name) => format!("{name} primitive {}", prim.index()),
        None => who.clone(),
    };
    Ok(Built { mesh: Some(Mesh { name, vertices, indices, colors, uv1, deform: None }), source, warnings })
}

fn face_normal(a: Vec3, b: Vec3, c: Vec3) -> Option<Vec3> {
    let n = (b - a).cross(c - a);
    // Tiny triangles: rescale before normalizing so that the cross product cannot underflow.
    let n = if n.length_squared() < 1e-30 { ((b - a) * 1e10).cross((c - a) * 1e10) } else { n };
    let n = n.normalize_or_zero();
    (n != Vec3::ZERO && n.is_finite()).then_some(n)
}

/// `v` minus its component along `n`, normalized; `None` if nothing is left.
fn orthogonal_unit(v: Vec3, n: Vec3) -> Option<Vec3> {
    let t = (v - n * v.dot(n)).normalize_or_zero();
    (t != Vec3::ZERO && t.is_finite()).then_some(t)
}

/// Normalizes stored normals; unusable ones become the sum of the face normals around
/// the vertex, or +Z for a vertex in no proper triangle. Returns how many were replaced.
fn repair_normals(vertices: &mut [Vertex], indices: &[u32]) -> usize {
    let mut bad: Vec<bool> =
        vertices.iter().map(|v| !v.normal.is_finite() || v.normal.length_squared() < 1e-20).collect();
    let count = bad.iter().filter(|&&b| b).count();
    for v in vertices.iter_mut().zip(&bad).filter(|(_, &b)| !b).map(|(v, _)| v) {
        v.normal = v.normal.normalize();
    }
    if count == 0 {
        return 0;
    }
    let mut sums = vec![Vec3::ZERO; vertices.len()];
    for tri in indices.chunks_exact(3) {
        let [a, b, c] = [0, 1, 2].map(|k| vertices[tri[k] as usize].position);
        if let Some(f) = face_normal(a, b, c) {
            tri.iter().for_each(|&i| sums[i as usize] += f);
        }
    }
    for (i, v) in vertices.iter_mut().enumerate() {
        if std::mem::take(&mut bad[i]) {
            let s = sums[i].normalize_or_zero();
            v.normal = if s == Vec3::ZERO || !s.is_finite() { Vec3::Z } else { s };
        }
    }
    count
}

struct Mikk<'a> {
    vertices: &'a [Vertex],
    indices: &'a [u32],
    corners: Vec<Option<[f32; 4]>>,
}

impl bevy_mikktspace::Geometry for Mikk<'_> {
    fn num_faces(&self) -> usize {
        self.indices.len() / 3
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.vertices[self.indices[face * 3 + vert] as usize].position.into()
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.vertices[self.indices[face * 3 + vert] as usize].normal.into()
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        let uv = self.vertices[self.indices[face * 3 + vert] as usize].uv;
        [uv.x, 1.0 - uv.y] // see the module docs: V flipped so that w follows glTF
    }
    fn set_tangent(&mut self, t: Option<bevy_mikktspace::TangentSpace>, face: usize, vert: usize) {
        self.corners[face * 3 + vert] = t.map(|t| t.tangent_encoded());
    }
}

/// MikkTSpace tangents (xyz, w) per vertex. MikkTSpace answers per triangle corner; a
/// vertex whose corners disagree (a UV seam or mirror) is split into copies.
/// Tangents by MikkTSpace; a vertex whose corners need different tangents is copied (with
/// its colour, when the mesh has colours).
fn mikktspace(vertices: &mut Vec<Vertex>, indices: &mut [u32], source: &mut Vec<u32>, mut colors: Option<&mut Vec<[f32; 4]>>, mut uv1: Option<&mut Vec<Vec2>>) -> Vec<Option<Vec4>> {
    let corners = {
        let mut m = Mikk { vertices, indices, corners: vec![None; indices.len()] };
        // The crate's error type has no variants: this cannot fail.
        let _ = bevy_mikktspace::generate_tangents::<_, bevy_mikktspace::StdOps>(&mut m);
        m.corners
    };
    let mut frames: Vec<Option<Vec4>> = vec![None; vertices.len()];
    let mut copies: HashMap<(u32, [u32; 4]), u32> = HashMap::new();
    for (c, t) in corners.into_iter().enumerate() {
        let Some(t) = t.map(Vec4::from).filter(|t| t.is_finite()) else { continue };
        let v = indices[c] as usize;
        match frames[v] {
            None => frames[v] = Some(t),
            Some(f) if f.w == t.w && f.truncate().dot(t.truncate()) > SAME_TANGENT_COS => {}
            Some(_) => {
                let key = (indices[c], t.to_array().map(f32::to_bits));
                indices[c] = *copies.entry(key).or_insert_with(|| {
                    vertices.push(vertices[v]);
                    source.push(source[v]);
                    if let Some(c) = colors.as_deref_mut() {
                        c.push(c[v]);
                    }
                    if let Some(u) = uv1.as_deref_mut() {
                        u.push(u[v]);
                    }
                    frames.push(Some(t));
                    (vertices.len() - 1) as u32
                });
            }
        }
    }
    frames
}

/// Adds each morph target's POSITION, NORMAL and TANGENT displacements times its weight
/// (the spec's morphing; normals and tangents are renormalized later).
fn morph(data: &Data, prim: &gltf::Primitive, who: &str, weights: &[f32], positions: &mut [Vec3], mut normals: Option<&mut Vec<Vec3>>, mut tangents: Option<&mut Vec<Vec4>>) -> Result<()> {
    let n = positions.len();
    for (k, target) in prim.morph_targets().enumerate() {
        let w = weights.get(k).copied().unwrap_or(0.0);
        if w == 0.0 || !w.is_finite() {
            continue;
        }
        let [dp, dn, dt] = target_deltas(data, who, k, &target, n)?;
        if let Some(d) = dp {
            positions.iter_mut().zip(d).for_each(|(p, d)| *p += w * d);
        }
        if let (Some(d), Some(ns)) = (dn, normals.as_deref_mut()) {
            ns.iter_mut().zip(d).for_each(|(v, d)| *v += w * d);
        }
        if let (Some(d), Some(ts)) = (dt, tangents.as_deref_mut()) {
            ts.iter_mut().zip(d).for_each(|(t, d)| *t += (w * d).extend(0.0));
        }
    }
    Ok(())
}

/// Linear blend skinning of the attributes by JOINTS_n/WEIGHTS_n (n = 0, 1) and the
/// joint matrices: positions by Σ wᵢ Jᵢ, normals by its inverse transpose, tangents by
/// it. Returns a warning when weights had to be renormalized.
fn skin(data: &Data, prim: &gltf::Primitive, who: &str, joints: &[glam::Mat4], positions: &mut [Vec3], normals: Option<&mut Vec<Vec3>>, tangents: Option<&mut Vec<Vec4>>) -> Result<Option<String>> {
    let influences = read_influences(data, prim, who, positions.len(), joints.len())?;
    let mut renormalized = 0;
    let mut normals = normals;
    let mut tangents = tangents;
    for (i, inf) in influences.iter().enumerate() {
        let sum: f32 = inf.iter().map(|(_, w)| w).sum();
        // The spec asks for weights summing to 1; exporters round to 8 or 16 bits.
        const WEIGHT_SUM_SLACK: f32 = 2e-3;
        let m = if sum <= 0.0 {
            renormalized += 1;
            joints.first().copied().unwrap_or(glam::Mat4::IDENTITY)
        } else {
            if (sum - 1.0).abs() > WEIGHT_SUM_SLACK {
                renormalized += 1;
            }
            inf.iter().fold(glam::Mat4::ZERO, |acc, &(j, w)| acc + joints[j] * (w / sum))
        };
        positions[i] = m.transform_point3(positions[i]);
        let linear = glam::Mat3::from_mat4(m);
        if let Some(ns) = normals.as_deref_mut() {
            let inv_t = linear.inverse().transpose();
            let v = inv_t * ns[i];
            ns[i] = if v.is_finite() { v } else { Vec3::ZERO };
        }
        if let Some(ts) = tangents.as_deref_mut() {
            ts[i] = (linear * ts[i].truncate()).extend(ts[i].w);
        }
    }
    Ok((renormalized > 0).then(|| format!("{renormalized} skinned vertices had weights not summing to 1 (or none); renormalized (no weight: the first joint)")))
}

/// JOINTS_n/WEIGHTS_n (n = 0, 1) of each of the `n` vertices: its (joint, weight) pairs
/// with a weight other than 0, each joint checked against the skin's `joint_count`.
fn read_influences(data: &Data, prim: &gltf::Primitive, who: &str, n: usize, joint_count: usize) -> Result<Vec<Vec<(usize, f32)>>> {
    let mut influences: Vec<Vec<(usize, f32)>> = vec![Vec::new(); n];
    for set in 0..2 {
        let (Some(ja), Some(wa)) = (prim.get(&Semantic::Joints(set)), prim.get(&Semantic::Weights(set))) else { continue };
        let jw = format!("{who} JOINTS_{set} (accessor {})", ja.index());
        let ww = format!("{who} WEIGHTS_{set} (accessor {})", wa.index());
        let (j, w) = (data.floats(&ja, Dimensions::Vec4, &jw)?, data.floats(&wa, Dimensions::Vec4, &ww)?);
        if j.len() != n * 4 || w.len() != n * 4 {
            return Err(data.cx.invalid(format!("{jw} / {ww}: {} and {} elements but POSITION has {n}", j.len() / 4, w.len() / 4)));
        }
        for (v, (jv, wv)) in influences.iter_mut().zip(j.chunks_exact(4).zip(w.chunks_exact(4))) {
            for (&joint, &weight) in jv.iter().zip(wv) {
                if weight == 0.0 {
                    continue;
                }
                if !(joint >= 0.0 && (joint as usize) < joint_count) || !weight.is_finite() {
                    return Err(data.cx.invalid(format!("{jw}: joint index {joint} with weight {weight}, but the skin has {joint_count} joints")));
                }
                v.push((joint as usize, weight));
            }
        }
    }
    Ok(influences)
}

/// What the GPU poses a primitive by (scene::MeshDeform): `rest` (the mesh built
/// unposed), the skin's influences gathered by `source` and normalized as `skin` does
/// (no weight: the first joint), and every morph target's displacements.
pub(super) fn deform_data(data: &Data, prim: &gltf::Primitive, mesh_index: usize, rest: Vec<Vertex>, source: &[u32], joint_count: Option<usize>) -> Result<crate::scene::MeshDeform> {
    let who = format!("mesh {mesh_index} primitive {}", prim.index());
    let n = prim.get(&Semantic::Positions).map_or(0, |a| a.count());
    let mut influences = Vec::new();
    if let Some(count) = joint_count {
        let read = read_influences(data, prim, &who, n, count)?;
        influences = source
            .iter()
            .map(|&v| {
                let inf = &read[v as usize];
                let sum: f32 = inf.iter().map(|(_, w)| w).sum();
                let mut out = crate::scene::Influence::default();
                if sum <= 0.0 {
                    out.weights[0] = 1.0;
                } else {
                    for (k, &(j, w)) in inf.iter().take(8).enumerate() {
                        out.joints[k] = j as u32;
                        out.weights[k] = w / sum;
                    }
                }
                out
            })
            .collect();
    }
    let mut targets = Vec::new();
    let extra = extra_target_deltas(data, prim, mesh_index, &who, n)?;
    for (k, target) in prim.morph_targets().enumerate() {
        let [p, nm, t] = target_deltas(data, &who, k, &target, n)?;
        let uv = extra.get(k).and_then(|[uv, _]| uv.as_ref());
        let at = |d: &Option<Vec<Vec3>>, v: u32| d.as_ref().map_or([0.0; 4], |d| d[v as usize].extend(0.0).to_array());
        let uv_at = |v: u32| uv.map_or([0.0; 4], |d| d[v as usize].to_array());
        targets.push(source.iter().map(|&v| crate::scene::MorphDelta { position: at(&p, v), normal: at(&nm, v), tangent: at(&t, v), uv: uv_at(v) }).collect());
    }
    Ok(crate::scene::MeshDeform { rest, influences, joint_count: joint_count.unwrap_or(0), targets })
}

/// Morph target `k`'s POSITION, NORMAL and TANGENT displacements (each optional), `n`
/// of each, non-finite ones read as 0.
fn target_deltas(data: &Data, who: &str, k: usize, target: &gltf::mesh::MorphTarget, n: usize) -> Result<[Option<Vec<Vec3>>; 3]> {
    let read = |acc: Option<gltf::Accessor>, name: &str| -> Result<Option<Vec<Vec3>>> {
        let Some(acc) = acc else { return Ok(None) };
        let what = format!("{who} morph target {k} {name} (accessor {})", acc.index());
        let v: Vec<Vec3> = data.floats(&acc, Dimensions::Vec3, &what)?.chunks_exact(3).map(Vec3::from_slice).collect();
        if v.len() != n {
            return Err(data.cx.invalid(format!("{what}: {} elements but POSITION has {n}", v.len())));
        }
        Ok(Some(v.into_iter().map(|d| if d.is_finite() { d } else { Vec3::ZERO }).collect()))
    };
    Ok([read(target.positions(), "POSITION")?, read(target.normals(), "NORMAL")?, read(target.tangents(), "TANGENT")?])
}

/// Each morph target's TEXCOORD_0 and COLOR_0 displacements (Data::extra_targets), as
/// vec4s (TEXCOORD in xy; COLOR's alpha 0 for a vec3), `n` of each, non-finite ones 0.
fn extra_target_deltas(data: &Data, prim: &gltf::Primitive, mesh_index: usize, who: &str, n: usize) -> Result<Vec<[Option<Vec<Vec4>>; 2]>> {
    let Some(extra) = data.extra_targets.get(&(mesh_index, prim.index())) else { return Ok(Vec::new()) };
    let mut out = Vec::new();
    for (k, accessors) in extra.iter().enumerate() {
        let read = |slot: usize, name: &str| -> Result<Option<Vec<Vec4>>> {
            let Some(index) = accessors[slot] else { return Ok(None) };
            let acc = data.doc.accessors().nth(index).ok_or_else(|| data.cx.invalid(format!("{who} morph target {k} {name}: accessor {index} does not exist")))?;
            let what = format!("{who} morph target {k} {name} (accessor {index})");
            let (dims, width) = match (slot, acc.dimensions()) {
                (0, _) => (Dimensions::Vec2, 2),
                (_, Dimensions::Vec3) => (Dimensions::Vec3, 3),
                _ => (Dimensions::Vec4, 4),
            };
            let v = data.floats(&acc, dims, &what)?;
            if v.len() != n * width {
                return Err(data.cx.invalid(format!("{what}: {} elements but POSITION has {n}", v.len() / width)));
            }
            let d: Vec<Vec4> = v.chunks_exact(width).map(|c| Vec4::new(c[0], c[1], c.get(2).copied().unwrap_or(0.0), c.get(3).copied().unwrap_or(0.0))).map(|d| if d.is_finite() { d } else { Vec4::ZERO }).collect();
            Ok(Some(d))
        };
        out.push([read(0, "TEXCOORD_0")?, read(1, "COLOR_0")?]);
    }
    Ok(out)
}

/// Whether a primitive has COLOR_0 morph targets, which the skinning pass does not pose.
pub(super) fn has_color_targets(data: &Data, prim: &gltf::Primitive, mesh_index: usize) -> bool {
    data.extra_targets.get(&(mesh_index, prim.index())).is_some_and(|t| t.iter().any(|[_, c]| c.is_some()))
}
