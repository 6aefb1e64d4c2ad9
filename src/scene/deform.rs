//! A skinned or morphed mesh's deformation data (rest vertices, joint influences, morph
//! targets) and its CPU mirror of glsl/skin.comp: the vertices and their box in a pose.

use super::Vertex;
use glam::{Mat4, Vec2, Vec3};

/// A skinned or morphed mesh's rest state, vertex for vertex with `Mesh::vertices`.
#[derive(Clone, Debug, Default)]
pub struct MeshDeform {
    /// The vertices before morphing and skinning, in the mesh's own space.
    pub rest: Vec<Vertex>,
    /// Per vertex: up to eight joints (JOINTS_0, JOINTS_1) with weights summing to 1;
    /// empty when the mesh is not skinned.
    pub influences: Vec<Influence>,
    /// How many joint matrices the influences index.
    pub joint_count: usize,
    /// Per morph target, per vertex: its displacements.
    pub targets: Vec<Vec<MorphDelta>>,
}

/// Eight (joint, weight) pairs; unused ones have weight 0.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Influence {
    pub joints: [u32; 8],
    pub weights: [f32; 8],
}

/// One vertex's displacement by one morph target (std430 vec4s: xyz used).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct MorphDelta {
    pub position: [f32; 4],
    pub normal: [f32; 4],
    pub tangent: [f32; 4],
    /// TEXCOORD_0 in xy.
    pub uv: [f32; 4],
}

/// The pose of one deformed mesh for this frame: what the GPU skins it with.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshPose {
    pub mesh: usize,
    /// World(joint) × inverse bind matrix per joint (empty when not skinned).
    pub joints: Vec<Mat4>,
    /// One weight per morph target.
    pub weights: Vec<f32>,
}

impl MeshDeform {
    /// The vertices in a pose, on the CPU: the mirror of glsl/skin.comp (morph, then
    /// linear blend skinning; normals by the inverse transpose, renormalized; the
    /// binormal rebuilt from the normal and tangent with its handedness kept).
    pub fn pose(&self, joints: &[Mat4], weights: &[f32]) -> Vec<Vertex> {
        let mut out = Vec::with_capacity(self.rest.len());
        for (i, r) in self.rest.iter().enumerate() {
            let (mut p, mut n, mut t, mut uv) = (r.position, r.normal, r.tangent, r.uv);
            for (k, target) in self.targets.iter().enumerate() {
                let w = weights.get(k).copied().unwrap_or(0.0);
                if w != 0.0 && w.is_finite() {
                    let d = &target[i];
                    p += w * Vec3::from_slice(&d.position[..3]);
                    n += w * Vec3::from_slice(&d.normal[..3]);
                    t += w * Vec3::from_slice(&d.tangent[..3]);
                    uv += w * Vec2::from_slice(&d.uv[..2]);
                }
            }
            let handed = if r.normal.cross(r.tangent).dot(r.binormal) < 0.0 { -1.0 } else { 1.0 };
            if let Some(m) = self.skin_matrix(i, joints) {
                p = m.transform_point3(p);
                let linear = glam::Mat3::from_mat4(m);
                // det < 0 (a mirroring joint): the cofactor is det × inverse transpose.
                n = cofactor(linear) * n * linear.determinant().signum();
                t = linear * t;
            }
            let n = n.normalize_or(r.normal);
            let t = (t - n * t.dot(n)).normalize_or(n.any_orthonormal_vector());
            out.push(Vertex { position: p, normal: n, uv, tangent: t, binormal: n.cross(t) * handed });
        }
        out
    }

    /// Vertex `i`'s linear blend of its joints' matrices (None: the mesh is not skinned):
    /// what glsl/skin.comp multiplies it by.
    fn skin_matrix(&self, i: usize, joints: &[Mat4]) -> Option<Mat4> {
        let inf = self.influences.get(i)?;
        Some(inf.joints.iter().zip(inf.weights).filter(|(_, w)| *w != 0.0).fold(Mat4::ZERO, |acc, (&j, w)| acc + joints.get(j as usize).copied().unwrap_or(Mat4::IDENTITY) * w))
    }

    /// The box of the vertices' positions in a pose (the mesh's space; world space when
    /// skinned), exactly as `pose` places them but computing the positions alone: what
    /// the shadow maps fit a played mesh to, the same box a mesh posed at load gets (a
    /// looser box would fit the cascades to another depth range than `render --time`'s
    /// frame of the same instant). None for a mesh without vertices.
    pub fn bounds(&self, joints: &[Mat4], weights: &[f32]) -> Option<(Vec3, Vec3)> {
        let active: Vec<(usize, f32)> = weights.iter().copied().enumerate().take(self.targets.len()).filter(|(_, w)| *w != 0.0 && w.is_finite()).collect();
        let (mut lo, mut hi) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
        for (i, r) in self.rest.iter().enumerate() {
            let mut p = r.position;
            for &(k, w) in &active {
                p += w * Vec3::from_slice(&self.targets[k][i].position[..3]);
            }
            if let Some(m) = self.skin_matrix(i, joints) {
                p = m.transform_point3(p);
            }
            lo = lo.min(p);
            hi = hi.max(p);
        }
        (lo.x <= hi.x && lo.is_finite() && hi.is_finite()).then_some((lo, hi))
    }
}

/// The cofactor matrix: the inverse transpose times the determinant, which takes normals
/// as the inverse transpose does (up to a length the normalization removes) and stays
/// finite where the matrix is singular.
pub fn cofactor(m: glam::Mat3) -> glam::Mat3 {
    glam::Mat3::from_cols(m.y_axis.cross(m.z_axis), m.z_axis.cross(m.x_axis), m.x_axis.cross(m.y_axis))
}

#[cfg(test)]
mod deform_tests {
    use super::*;
    use glam::{Mat4, Vec2, Vec3};

    #[test]
    fn a_poses_bounds_are_the_box_of_its_posed_vertices() {
        // Two joints (one turned a quarter about Z and moved, one scaled) blending four
        // vertices unevenly, and a morph target that lifts one of them: the box must be
        // that of `pose`'s positions exactly, not a conservative one around it.
        let v = |x: f32, y: f32| Vertex { position: Vec3::new(x, y, 0.0), normal: Vec3::Z, uv: Vec2::ZERO, tangent: Vec3::X, binormal: Vec3::Y };
        let rest = vec![v(0.0, 0.0), v(1.0, 0.0), v(1.0, 1.0), v(0.0, 1.0)];
        let inf = |a: f32| Influence { joints: [0, 1, 0, 0, 0, 0, 0, 0], weights: [a, 1.0 - a, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0] };
        let mut lift = vec![MorphDelta::default(); 4];
        lift[2].position = [0.0, 0.0, 2.0, 0.0];
        let d = MeshDeform { rest, influences: vec![inf(1.0), inf(0.25), inf(0.5), inf(0.0)], joint_count: 2, targets: vec![lift] };
        let joints = [Mat4::from_rotation_translation(glam::Quat::from_rotation_z(std::f32::consts::FRAC_PI_2), Vec3::new(3.0, 0.0, 0.0)), Mat4::from_scale(Vec3::splat(2.0))];
        let weights = [0.5];
        let posed = d.pose(&joints, &weights);
        let lo = posed.iter().fold(Vec3::INFINITY, |a, v| a.min(v.position));
        let hi = posed.iter().fold(Vec3::NEG_INFINITY, |a, v| a.max(v.position));
        let (blo, bhi) = d.bounds(&joints, &weights).expect("vertices");
        assert_eq!((blo, bhi), (lo, hi));
        assert!(hi.z > 0.5, "the morph target lifts a vertex: {hi}");
        assert!(MeshDeform::default().bounds(&joints, &weights).is_none());
    }
}
