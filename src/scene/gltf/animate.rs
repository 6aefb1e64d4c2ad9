//! Playing a glTF file's animations after load (`view`, `--skinning gpu`): the file's
//! parsed document and buffers are kept, and each frame's pose is sampled from them
//! (pose.rs, the same sampling `--time` uses at load) into what changes per frame: the
//! instances' transforms and the deformed meshes' joint matrices and morph weights. The
//! vertices themselves are posed on the GPU (render/skin.rs) from the rest state that
//! the load kept (scene::MeshDeform).

use super::pose::{self, AnimationChoice, PoseOptions};
use super::{Cx, Data};
use crate::scene::{MeshPose, Result};
use glam::Mat4;
use std::collections::HashMap;

/// A file's animations, ready to be sampled at any time.
pub struct Animator {
    cx: Cx,
    doc: gltf::Document,
    buffers: Vec<Vec<u8>>,
    decoded: HashMap<usize, Vec<u8>>,
    choice: AnimationChoice,
    /// The last keyframe time of the chosen animations (0 when there is none).
    duration: f32,
    /// Per scene instance: its node and its placement below it (None: a skin places it).
    instances: Vec<(usize, Option<Mat4>)>,
    /// Per deformed mesh: (scene mesh, node, skin).
    deformed: Vec<(usize, usize, Option<usize>)>,
}

impl std::fmt::Debug for Animator {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "Animator({}, {:.3} s, {} deformed meshes)", self.cx.model, self.duration, self.deformed.len())
    }
}

/// What one frame's pose changes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Posed {
    /// Every instance's model-to-world transform, in the scene's instance order.
    pub instances: Vec<Mat4>,
    pub meshes: Vec<MeshPose>,
}

pub(super) struct Parts {
    pub cx: Cx,
    pub doc: gltf::Document,
    pub buffers: Vec<Vec<u8>>,
    pub decoded: HashMap<usize, Vec<u8>>,
    pub choice: AnimationChoice,
    pub instances: Vec<(usize, Option<Mat4>)>,
    pub deformed: Vec<(usize, usize, Option<usize>)>,
}

impl Animator {
    pub(super) fn new(p: Parts) -> Result<Animator> {
        let mut a = Animator { cx: p.cx, doc: p.doc, buffers: p.buffers, decoded: p.decoded, choice: p.choice, duration: 0.0, instances: p.instances, deformed: p.deformed };
        let mut duration = 0.0f32;
        {
            let empty = HashMap::new();
            let data = a.data(&empty);
            for anim in pose::chosen(&data, &a.choice)? {
                for channel in anim.channels() {
                    let input = channel.sampler().input();
                    let times = data.floats(&input, gltf::accessor::Dimensions::Scalar, &format!("animation {} sampler input (accessor {})", anim.index(), input.index()))?;
                    duration = times.iter().copied().filter(|t| t.is_finite()).fold(duration, f32::max);
                }
            }
        }
        a.duration = duration;
        Ok(a)
    }

    fn data<'a>(&'a self, draco: &'a HashMap<usize, Vec<u8>>) -> Data<'a> {
        // Animation accessors are never Draco-compressed, nor morph targets' texture
        // coordinates: neither is kept.
        Data { cx: &self.cx, doc: &self.doc, buffers: &self.buffers, decoded: &self.decoded, draco, extra_targets: no_extra_targets() }
    }

    /// Seconds from 0 to the last keyframe of the animations played.
    pub fn duration(&self) -> f32 {
        self.duration
    }

    /// Whether anything moves at all (an animation with keyframes, or a deformed mesh).
    pub fn moves(&self) -> bool {
        self.duration > 0.0 || !self.deformed.is_empty()
    }

    /// The pose at `time` seconds (clamped to each sampler's range, as at load).
    pub fn pose(&self, time: f32) -> Result<Posed> {
        let empty = HashMap::new();
        let data = self.data(&empty);
        // Warnings about unusable channels were given at load; they would repeat per frame.
        let p = pose::Pose::new(&data, &PoseOptions { time: Some(time), animation: self.choice.clone() }, &mut |_| {})?;
        let globals = p.globals(&self.doc);
        let instances = self.instances.iter().map(|&(node, local)| local.map_or(Mat4::IDENTITY, |l| globals[node] * l)).collect();
        let mut meshes = Vec::with_capacity(self.deformed.len());
        for &(mesh, node, skin) in &self.deformed {
            let joints = match skin.and_then(|s| self.doc.skins().nth(s)) {
                Some(skin) => pose::joint_matrices(&data, &skin, &globals)?,
                None => Vec::new(),
            };
            meshes.push(MeshPose { mesh, joints, weights: p.weights[node].clone() });
        }
        Ok(Posed { instances, meshes })
    }
}

/// An empty map of extra morph target attributes, for the animator's Data.
fn no_extra_targets() -> &'static HashMap<(usize, usize), Vec<[Option<usize>; 2]>> {
    static EMPTY: std::sync::OnceLock<HashMap<(usize, usize), Vec<[Option<usize>; 2]>>> = std::sync::OnceLock::new();
    EMPTY.get_or_init(HashMap::new)
}
