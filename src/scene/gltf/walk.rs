//! The scene graph walk of a glTF file: every node's world transform in the pose, the
//! instances of its meshes (skinned, morphed, GPU-instanced), its cameras and lights.

use super::*;

/// The scene graph walk: instances, cameras and lights with world transforms.
pub(super) struct Walk<'a> {
    pub(super) data: &'a Data<'a>,
    /// Each node's local transform and morph weights (the static pose or the one at --time).
    pub(super) pose: pose::Pose,
    /// Each node's world transform in that pose (for the skins' joints).
    pub(super) globals: Vec<Mat4>,
    pub(super) materials_needing_tangents: Vec<bool>,
    /// KHR_materials_variants: the variant drawn (None: each primitive's own material).
    pub(super) variant: Option<usize>,
    pub(super) default_material: usize,
    pub(super) meshes: Vec<Mesh>,
    /// (glTF mesh, primitive, the node when its pose deforms the mesh) → kagami mesh;
    /// `None` when the primitive was skipped.
    pub(super) primitive_meshes: HashMap<(usize, usize, Option<usize>), Option<usize>>,
    pub(super) instances: Vec<Instance>,
    pub(super) instance_nodes: Vec<usize>,
    /// Load for playback (LoadOptions::animate): deformable meshes carry their rest
    /// state, and what the animator needs is kept below.
    pub(super) animate: bool,
    /// Per instance: its placement below its node (EXT_mesh_gpu_instancing's TRS, else
    /// the identity), or None when a skin places it.
    pub(super) instance_locals: Vec<Option<Mat4>>,
    /// Per deformable mesh (when animate): (kagami mesh, node, skin).
    pub(super) deformed: Vec<(usize, usize, Option<usize>)>,
    pub(super) cameras: Vec<Camera>,
    pub(super) lights: Vec<Light>,
    pub(super) warnings: Vec<String>,
}

impl Walk<'_> {
    fn warn(&mut self, msg: String) {
        self.warnings.push(format!("{}: {msg}", self.data.cx.model));
    }

    /// Scene `index` (`--scene`), else the default scene, else scene 0, else every node
    /// that is no node's child.
    pub(super) fn scene(&mut self, doc: &gltf::Document, index: Option<usize>) -> Result<()> {
        let chosen = match index {
            Some(i) => Some(doc.scenes().nth(i).ok_or_else(|| self.data.cx.invalid(format!("--scene {i}: the file has {} scene(s)", doc.scenes().len())))?),
            None => doc.default_scene().or_else(|| doc.scenes().next()),
        };
        let roots: Vec<gltf::Node> = match chosen {
            Some(scene) => scene.nodes().collect(),
            None => {
                let mut child = vec![false; doc.nodes().len()];
                doc.nodes().flat_map(|n| n.children()).for_each(|c| child[c.index()] = true);
                doc.nodes().filter(|n| !child[n.index()]).collect()
            }
        };
        // Iterative, with a visited mark: a cyclic or shared hierarchy (both invalid
        // glTF that the crate does not reject) can neither recurse forever nor blow up.
        let mut visited = vec![false; doc.nodes().len()];
        let mut stack: Vec<(gltf::Node, Mat4)> = roots.into_iter().rev().map(|n| (n, Mat4::IDENTITY)).collect();
        while let Some((node, parent)) = stack.pop() {
            let i = node.index();
            if std::mem::replace(&mut visited[i], true) {
                self.warn(format!(
                    "node {i} is reached twice in the scene graph (cycle or shared child); skipped the second time"
                ));
                continue;
            }
            let world = parent * self.pose.locals[i];
            if !world.is_finite() {
                self.warn(format!("node {i}: world transform is not finite; node and children skipped"));
                continue;
            }
            self.node(&node, world)?;
            let children: Vec<gltf::Node> = node.children().collect();
            stack.extend(children.into_iter().rev().map(|c| (c, world)));
        }
        Ok(())
    }

    fn node(&mut self, node: &gltf::Node, world: Mat4) -> Result<()> {
        let i = node.index();
        if let Some(gmesh) = node.mesh() {
            // A skin places the vertices in world space by its joints (the node's own
            // transform is not applied); morph weights make the mesh this node's own.
            let joints = match node.skin() {
                Some(skin) => Some(pose::joint_matrices(self.data, &skin, &self.globals)?),
                None => None,
            };
            let weights = self.pose.weights[i].clone();
            // Played, a mesh with morph targets is its node's own whatever its weights now.
            let deformed = joints.is_some() || weights.iter().any(|w| *w != 0.0) || (self.animate && !weights.is_empty());
            let locals: Vec<Option<Mat4>> = match &joints {
                Some(_) => vec![None],
                None => self.instancing(node)?.into_iter().map(Some).collect(),
            };
            for prim in gmesh.primitives() {
                let key = (gmesh.index(), prim.index(), deformed.then_some(i));
                let material = super::variants::material(&prim, self.variant, self.materials_needing_tangents.len());
                let mesh = match self.primitive_meshes.get(&key) {
                    Some(&m) => m,
                    None => {
                        let normal_mapped = material.is_some_and(|m| self.materials_needing_tangents[m]);
                        let played = self.animate && deformed;
                        // Played: built at rest, posed from its deformation data (what the
                        // GPU poses it by each frame), so both see one vertex order.
                        let deform = if played { mesh::Deform::default() } else { mesh::Deform { weights: &weights, joints: joints.as_deref() } };
                        let built = mesh::build(self.data, &prim, gmesh.index(), gmesh.name(), normal_mapped, deform)?;
                        self.warnings.extend(built.warnings);
                        let mut built_mesh = built.mesh;
                        if let (true, Some(m)) = (played, built_mesh.as_mut()) {
                            let d = mesh::deform_data(self.data, &prim, gmesh.index(), std::mem::take(&mut m.vertices), &built.source, joints.as_ref().map(Vec::len))?;
                            m.vertices = d.pose(joints.as_deref().unwrap_or(&[]), &weights);
                            m.deform = Some(std::sync::Arc::new(d));
                            if mesh::has_color_targets(self.data, &prim, gmesh.index()) {
                                self.warn(format!("mesh {} primitive {}: COLOR_0 morph targets are not played (the skinning pass poses positions, normals, tangents and TEXCOORD_0); its colours stay as at load", gmesh.index(), prim.index()));
                            }
                        }
                        let index = built_mesh.map(|m| {
                            self.meshes.push(m);
                            self.meshes.len() - 1
                        });
                        if let (true, Some(m)) = (played, index) {
                            self.deformed.push((m, i, node.skin().map(|s| s.index())));
                        }
                        self.primitive_meshes.insert(key, index);
                        index
                    }
                };
                if let Some(mesh) = mesh {
                    let material = material.unwrap_or(self.default_material);
                    for &local in &locals {
                        let model_to_world = local.map_or(Mat4::IDENTITY, |l| world * l);
                        self.instances.push(Instance { mesh, material, model_to_world });
                        self.instance_nodes.push(i);
                        self.instance_locals.push(local);
                    }
                }
            }
        }
        if let Some(camera) = node.camera() {
            match camera.projection() {
                gltf::camera::Projection::Perspective(p) => {
                    match perspective_camera(world, p.yfov(), p.znear(), p.zfar()) {
                        Some(c) => self.cameras.push(c),
                        None => self.warn(format!(
                            "camera {} on node {i}: degenerate (yfov {}, znear {}, or axes); skipped",
                            camera.index(),
                            p.yfov(),
                            p.znear()
                        )),
                    }
                }
                gltf::camera::Projection::Orthographic(_) => self.warn(format!(
                    "camera {} on node {i}: orthographic cameras are not supported; skipped",
                    camera.index()
                )),
            }
        }
        if let Some(light) = node.light() {
            use gltf::khr_lights_punctual::Kind;
            match light.kind() {
                Kind::Directional => {
                    // glTF lights shine along the node's -Z; intensity (lux) times colour
                    // gives the radiance scale kagami multiplies its BRDF by, unconverted.
                    let direction = world.transform_vector3(Vec3::NEG_Z).normalize_or_zero();
                    let color = Vec3::from(light.color()) * light.intensity();
                    if direction == Vec3::ZERO || !color.is_finite() {
                        self.warn(format!(
                            "light {} on node {i}: degenerate direction or colour; skipped",
                            light.index()
                        ));
                    } else {
                        self.lights.push(Light::directional(direction, color));
                    }
                }
                Kind::Point | Kind::Spot { .. } => {
                    // Candela times colour; at the node's origin, a spot shining along -Z.
                    let position = world.transform_point3(Vec3::ZERO);
                    let direction = world.transform_vector3(Vec3::NEG_Z).normalize_or_zero();
                    let color = Vec3::from(light.color()) * light.intensity();
                    // The spec: range > 0 when present; infinite when absent.
                    let range = light.range().filter(|r| *r > 0.0 && r.is_finite());
                    let kind = match light.kind() {
                        Kind::Spot { inner_cone_angle, outer_cone_angle } => {
                            LightKind::Spot { inner_cone: inner_cone_angle, outer_cone: outer_cone_angle }
                        }
                        _ => LightKind::Point,
                    };
                    let cone_ok = match kind {
                        LightKind::Spot { inner_cone, outer_cone } => {
                            0.0 <= inner_cone && inner_cone < outer_cone && outer_cone <= std::f32::consts::FRAC_PI_2
                        }
                        _ => true,
                    };
                    if !position.is_finite() || !color.is_finite() || (light.range().is_some() && range.is_none()) || !cone_ok || (direction == Vec3::ZERO && kind != LightKind::Point) {
                        self.warn(format!(
                            "light {} on node {i}: degenerate position, colour, range or cone; skipped",
                            light.index()
                        ));
                    } else {
                        self.lights.push(Light { kind, direction, color, position, range, shadows: true });
                    }
                }
            }
        }
        Ok(())
    }
}

impl Walk<'_> {
    /// Where a node's mesh is drawn below the node: at its origin, or with
    /// EXT_mesh_gpu_instancing at T · R · S of each instance (its TRANSLATION, ROTATION
    /// and SCALE accessors, each optional, all of one count).
    fn instancing(&mut self, node: &gltf::Node) -> Result<Vec<Mat4>> {
        let Some(ext) = node.extension_value("EXT_mesh_gpu_instancing") else { return Ok(vec![Mat4::IDENTITY]) };
        let who = format!("node {} EXT_mesh_gpu_instancing", node.index());
        let attrs = ext.get("attributes").and_then(|a| a.as_object()).ok_or_else(|| self.data.cx.invalid(format!("{who}: has no attributes")))?;
        let read = |name: &str, dims: Dimensions| -> Result<Option<Vec<f32>>> {
            let Some(index) = attrs.get(name) else { return Ok(None) };
            let acc = index
                .as_u64()
                .and_then(|i| self.data.doc.accessors().nth(i as usize))
                .ok_or_else(|| self.data.cx.invalid(format!("{who}: {name} names no accessor ({index})")))?;
            self.data.floats(&acc, dims, &format!("{who} {name} (accessor {})", acc.index())).map(Some)
        };
        let t = read("TRANSLATION", Dimensions::Vec3)?;
        let r = read("ROTATION", Dimensions::Vec4)?;
        let s = read("SCALE", Dimensions::Vec3)?;
        let counts: Vec<usize> = [(&t, 3), (&r, 4), (&s, 3)].iter().filter_map(|(v, k)| v.as_ref().map(|v| v.len() / k)).collect();
        let Some(&count) = counts.first() else { return Ok(vec![Mat4::IDENTITY]) };
        if counts.iter().any(|&c| c != count) {
            return Err(self.data.cx.invalid(format!("{who}: its attributes have different counts ({counts:?})")));
        }
        let mut out = Vec::with_capacity(count);
        let mut skipped = 0;
        for k in 0..count {
            let tr = t.as_ref().map_or(Vec3::ZERO, |v| Vec3::from_slice(&v[3 * k..]));
            let ro = r.as_ref().map_or(glam::Quat::IDENTITY, |v| glam::Quat::from_slice(&v[4 * k..]));
            let sc = s.as_ref().map_or(Vec3::ONE, |v| Vec3::from_slice(&v[3 * k..]));
            let m = Mat4::from_scale_rotation_translation(sc, ro.normalize(), tr);
            if m.is_finite() {
                out.push(m);
            } else {
                skipped += 1;
            }
        }
        if skipped > 0 {
            self.warn(format!("{who}: {skipped} instance(s) with a non-finite transform skipped"));
        }
        Ok(out)
    }
}

/// Far plane used when the file gives none (glTF's infinite projection), as a multiple of near.
pub const FAR_OVER_NEAR_WHEN_INFINITE: f32 = 1.0e5;

fn perspective_camera(world: Mat4, yfov: f32, znear: f32, zfar: Option<f32>) -> Option<Camera> {
    let eye = world.transform_point3(Vec3::ZERO);
    let forward = world.transform_vector3(Vec3::NEG_Z).normalize_or_zero();
    let up = world.transform_vector3(Vec3::Y).normalize_or_zero();
    let far = zfar.unwrap_or(znear * FAR_OVER_NEAR_WHEN_INFINITE);
    let ok = yfov > 0.0 && yfov < std::f32::consts::PI && znear > 0.0 && far > znear && far.is_finite();
    let axes = forward != Vec3::ZERO && up != Vec3::ZERO && forward.cross(up).length() > 1e-4;
    (ok && axes && eye.is_finite()).then(|| Camera {
        eye,
        target: eye + forward,
        up,
        fov_y_deg: yfov.to_degrees(),
        near: znear,
        far,
    })
}

/// Whether a glTF material needs its mesh's tangent frame: a texture of a slot that says
/// so (src/features.rs `TextureSlot::tangents`), or an extension of a feature that does.
pub(super) fn needs_tangents(m: &gltf::json::Material) -> bool {
    let Ok(json) = serde_json::to_value(m) else { return false };
    let at = |path: &[&str]| path.iter().try_fold(&json, |v, k| v.get(*k)).is_some();
    crate::features::SLOTS.iter().any(|slot| slot.tangents && at(slot.gltf.1))
        || crate::features::FEATURES.iter().filter(|f| f.tangents).flat_map(|f| f.extension.unwrap_or("").split_whitespace()).any(|e| at(&["extensions", e]))
}
