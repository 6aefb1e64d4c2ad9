//! The pose of a glTF file at a given time: its animations sampled as the spec defines
//! (STEP holds, LINEAR interpolates with rotations by slerp, CUBICSPLINE is the Hermite
//! spline of the keyframes' in- and out-tangents; times outside a sampler's range clamp
//! to its ends), each node's local transform and morph weights, and the skins' joint
//! matrices. Without a time the file's static pose (the nodes' TRS, `node.weights` over
//! `mesh.weights`) is used, as before.
//!
//! Morph targets and skins are applied on the CPU at load (mesh.rs), so the frame,
//! its bounds and everything built from the scene see the posed geometry; a file loaded
//! to be played (animate.rs) is posed here each frame and skinned on the GPU.

use super::Data;
use crate::scene::Result;
use glam::{Mat4, Quat, Vec3};
use gltf::accessor::Dimensions;
use gltf::animation::{Interpolation, Property};

/// Which animations `--animation` plays.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum AnimationChoice {
    /// Every animation of the file, at the same time.
    #[default]
    All,
    Index(usize),
    Name(String),
}

impl std::str::FromStr for AnimationChoice {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "" => Err("--animation needs an index, a name or `all`".into()),
            "all" => Ok(AnimationChoice::All),
            _ => Ok(s.parse::<usize>().map(AnimationChoice::Index).unwrap_or_else(|_| AnimationChoice::Name(s.to_string()))),
        }
    }
}

/// What pose to load a file in.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PoseOptions {
    /// Seconds into the animations; None: the static pose.
    pub time: Option<f32>,
    pub animation: AnimationChoice,
}

/// One node's local transform as the spec composes it: T · R · S.
#[derive(Clone, Copy, Debug)]
struct Trs {
    t: Vec3,
    r: Quat,
    s: Vec3,
    /// The node gave a matrix: it cannot be animated (the spec requires TRS there).
    matrix: Option<Mat4>,
}

impl Trs {
    fn local(&self) -> Mat4 {
        self.matrix.unwrap_or_else(|| Mat4::from_scale_rotation_translation(self.s, self.r, self.t))
    }
}

/// Every node's local transform and morph weights in the pose.
pub(super) struct Pose {
    pub locals: Vec<Mat4>,
    /// The morph weights of each node's mesh (empty where it has no targets).
    pub weights: Vec<Vec<f32>>,
}

impl Pose {
    /// The pose of `data`'s file under `opts`; problems that leave a channel out are
    /// warned about through `warn`.
    pub fn new(data: &Data, opts: &PoseOptions, warn: &mut dyn FnMut(String)) -> Result<Pose> {
        let doc = data.doc;
        let mut trs: Vec<Trs> = doc
            .nodes()
            .map(|n| match n.transform() {
                gltf::scene::Transform::Matrix { matrix } => Trs { t: Vec3::ZERO, r: Quat::IDENTITY, s: Vec3::ONE, matrix: Some(Mat4::from_cols_array_2d(&matrix)) },
                gltf::scene::Transform::Decomposed { translation, rotation, scale } => {
                    Trs { t: Vec3::from(translation), r: Quat::from_array(rotation), s: Vec3::from(scale), matrix: None }
                }
            })
            .collect();
        let mut weights: Vec<Vec<f32>> = doc
            .nodes()
            .map(|n| {
                let targets = n.mesh().and_then(|m| m.primitives().map(|p| p.morph_targets().len()).max()).unwrap_or(0);
                let given = n.weights().or_else(|| n.mesh().and_then(|m| m.weights())).map(<[f32]>::to_vec).unwrap_or_default();
                let mut w = given;
                w.resize(targets, 0.0);
                w
            })
            .collect();
        if let Some(time) = opts.time {
            let animations = chosen(data, &opts.animation)?;
            if animations.is_empty() {
                warn(format!("{}: --time {time}: the file has no animations; its static pose is drawn", data.cx.model));
            }
            for anim in &animations {
                for channel in anim.channels() {
                    let node = channel.target().node().index();
                    let who = format!("animation {} channel {}", anim.index(), channel.index());
                    let property = channel.target().property();
                    if trs[node].matrix.is_some() && property != Property::MorphTargetWeights {
                        warn(format!("{}: {who}: node {node} has a matrix, which cannot be animated (glTF requires TRS); channel ignored", data.cx.model));
                        continue;
                    }
                    let width = match property {
                        Property::Translation | Property::Scale => 3,
                        Property::Rotation => 4,
                        Property::MorphTargetWeights => weights[node].len(),
                    };
                    let Some(value) = sample(data, &channel.sampler(), width, time, &who, warn)? else { continue };
                    let n = &mut trs[node];
                    match property {
                        Property::Translation => n.t = Vec3::from_slice(&value),
                        Property::Scale => n.s = Vec3::from_slice(&value),
                        Property::Rotation => {
                            let q = Quat::from_slice(&value);
                            if q.length_squared() > 0.0 {
                                n.r = q.normalize();
                            }
                        }
                        Property::MorphTargetWeights => weights[node] = value,
                    }
                }
            }
        }
        Ok(Pose { locals: trs.iter().map(Trs::local).collect(), weights })
    }

    /// Every node's world transform (parent × local, roots from the identity); a node
    /// reached through a cycle keeps its local transform.
    pub fn globals(&self, doc: &gltf::Document) -> Vec<Mat4> {
        let mut parent = vec![None; doc.nodes().len()];
        for n in doc.nodes() {
            for c in n.children() {
                parent[c.index()].get_or_insert(n.index());
            }
        }
        let mut out: Vec<Option<Mat4>> = vec![None; parent.len()];
        for start in 0..parent.len() {
            // Up to the first node whose world is known (or a root), then down again.
            let mut chain = vec![start];
            while let Some(p) = parent[*chain.last().unwrap_or(&start)] {
                if out[p].is_some() || chain.contains(&p) || chain.len() > parent.len() {
                    break;
                }
                chain.push(p);
            }
            for &i in chain.iter().rev() {
                if out[i].is_none() {
                    let up = parent[i].and_then(|p| out[p]).unwrap_or(Mat4::IDENTITY);
                    out[i] = Some(up * self.locals[i]);
                }
            }
        }
        out.into_iter().map(|m| m.unwrap_or(Mat4::IDENTITY)).collect()
    }
}

/// The animations `choice` plays; an index or name the file lacks is an error.
pub(super) fn chosen<'a>(data: &Data<'a>, choice: &AnimationChoice) -> Result<Vec<gltf::Animation<'a>>> {
    let doc = data.doc;
    Ok(match choice {
        AnimationChoice::All => doc.animations().collect(),
        AnimationChoice::Index(i) => vec![doc.animations().nth(*i).ok_or_else(|| {
            data.cx.invalid(format!("--animation {i}: the file has {} animation(s) (`kagami inspect` lists them)", doc.animations().len()))
        })?],
        AnimationChoice::Name(name) => {
            let found: Vec<gltf::Animation> = doc.animations().filter(|a| a.name() == Some(name.as_str())).collect();
            if found.is_empty() {
                let names: Vec<String> = doc.animations().map(|a| a.name().map_or(format!("{}", a.index()), str::to_string)).collect();
                return Err(data.cx.invalid(format!("--animation {name}: no animation has that name (the file's: {})", names.join(", "))));
            }
            found
        }
    })
}

/// A sampler's value at `time` (`width` floats: 3, 4, or the number of morph targets);
/// None (with a warning) when its keyframes cannot be used.
fn sample(data: &Data, sampler: &gltf::animation::Sampler, width: usize, time: f32, who: &str, warn: &mut dyn FnMut(String)) -> Result<Option<Vec<f32>>> {
    let input = sampler.input();
    let times = data.floats(&input, Dimensions::Scalar, &format!("{who} input (accessor {})", input.index()))?;
    let output = sampler.output();
    let dims = match width {
        3 => Dimensions::Vec3,
        4 => Dimensions::Vec4,
        _ => Dimensions::Scalar,
    };
    let values = data.floats(&output, dims, &format!("{who} output (accessor {})", output.index()))?;
    let cubic = sampler.interpolation() == Interpolation::CubicSpline;
    let per_key = width * if cubic { 3 } else { 1 };
    if times.is_empty() || width == 0 {
        warn(format!("{}: {who}: no keyframes (or no morph targets to weigh); channel ignored", data.cx.model));
        return Ok(None);
    }
    if values.len() != times.len() * per_key {
        return Err(data.cx.invalid(format!(
            "{who}: {} keyframe times but {} output values ({per_key} per keyframe expected{})",
            times.len(),
            values.len(),
            if cubic { ": in-tangent, value, out-tangent" } else { "" }
        )));
    }
    if times.iter().chain(&values).any(|v| !v.is_finite()) {
        warn(format!("{}: {who}: a keyframe time or value is not finite; channel ignored", data.cx.model));
        return Ok(None);
    }
    if times.windows(2).any(|w| w[1] <= w[0]) {
        warn(format!("{}: {who}: keyframe times do not increase; channel ignored", data.cx.model));
        return Ok(None);
    }
    let key = |k: usize, part: usize| -> &[f32] {
        let at = k * per_key + if cubic { part * width } else { 0 };
        &values[at..at + width]
    };
    // Cubic keyframes are (in-tangent, value, out-tangent): the value is part 1.
    let value_part = usize::from(cubic);
    let last = times.len() - 1;
    if time <= times[0] {
        return Ok(Some(key(0, value_part).to_vec()));
    }
    if time >= times[last] {
        return Ok(Some(key(last, value_part).to_vec()));
    }
    let k = times.partition_point(|&t| t <= time) - 1;
    let (t0, t1) = (times[k], times[k + 1]);
    let dt = t1 - t0;
    let u = (time - t0) / dt;
    let out = match sampler.interpolation() {
        Interpolation::Step => key(k, 0).to_vec(),
        Interpolation::Linear if width == 4 && dims == Dimensions::Vec4 => {
            let (a, b) = (Quat::from_slice(key(k, 0)).normalize(), Quat::from_slice(key(k + 1, 0)).normalize());
            a.slerp(b, u).to_array().to_vec()
        }
        Interpolation::Linear => key(k, 0).iter().zip(key(k + 1, 0)).map(|(a, b)| a + (b - a) * u).collect(),
        Interpolation::CubicSpline => {
            // The spec's Hermite form: p(u) = (2u³ − 3u² + 1) v_k + (u³ − 2u² + u) dt·b_k
            // + (−2u³ + 3u²) v_{k+1} + (u³ − u²) dt·a_{k+1}, with b_k the out-tangent of
            // keyframe k and a_{k+1} the in-tangent of k + 1.
            let (u2, u3) = (u * u, u * u * u);
            let (h00, h10, h01, h11) = (2.0 * u3 - 3.0 * u2 + 1.0, u3 - 2.0 * u2 + u, -2.0 * u3 + 3.0 * u2, u3 - u2);
            let (v0, b0, v1, a1) = (key(k, 1), key(k, 2), key(k + 1, 1), key(k + 1, 0));
            (0..width).map(|c| h00 * v0[c] + h10 * dt * b0[c] + h01 * v1[c] + h11 * dt * a1[c]).collect()
        }
    };
    Ok(Some(out))
}

/// The matrices that take a skinned primitive's vertices to world space: for joint j,
/// world(joint j) × inverseBindMatrix j. The skinned mesh node's own transform is not
/// applied (the spec: only the joints place a skinned mesh).
pub(super) fn joint_matrices(data: &Data, skin: &gltf::Skin, globals: &[Mat4]) -> Result<Vec<Mat4>> {
    let joints: Vec<usize> = skin.joints().map(|j| j.index()).collect();
    let ibm = match skin.inverse_bind_matrices() {
        Some(acc) => {
            let m = data.floats(&acc, Dimensions::Mat4, &format!("skin {} inverseBindMatrices (accessor {})", skin.index(), acc.index()))?;
            if m.len() != joints.len() * 16 {
                return Err(data.cx.invalid(format!("skin {}: {} joints but {} inverse bind matrices", skin.index(), joints.len(), m.len() / 16)));
            }
            m.chunks_exact(16).map(Mat4::from_cols_slice).collect()
        }
        None => vec![Mat4::IDENTITY; joints.len()],
    };
    Ok(joints.iter().zip(ibm).map(|(&j, b)| globals[j] * b).collect())
}
