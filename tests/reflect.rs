//! Habit 7: bindings.glsl and src/render/gpu.rs each define the binding numbers and the
//! uniform structs once; this test reads the embedded SPIR-V (a small reader of the
//! binary below, no reflection crate) and checks that both sides agree: set, binding,
//! descriptor type, block size, member names, offsets, sizes, strides, vertex inputs.
//! The last tests feed the checks wrong input to prove that they can fail.

use ash::vk;
use kagami::render::gpu::{self, GpuLight, LightCb, MaterialPc, MaterialUb, ModelCb, PunctualLights, VisDraw, VisDrawsHeader};
use std::collections::HashMap;
use std::mem::{offset_of, size_of};

// ---------------------------------------------------------------------------------------
// SPIR-V reader: the header, then instructions `(word_count << 16) | opcode`.
// Numbers are from the SPIR-V specification, section 3 (binary form) and 3.x (enums).

const MAGIC: u32 = 0x0723_0203;
const HEADER_WORDS: usize = 5;

mod op {
    pub const NAME: u32 = 5;
    pub const MEMBER_NAME: u32 = 6;
    pub const ENTRY_POINT: u32 = 15;
    pub const EXECUTION_MODE: u32 = 16;
    pub const EXECUTION_MODE_ID: u32 = 331;
    pub const SPEC_CONSTANT_TRUE: u32 = 48;
    pub const SPEC_CONSTANT_FALSE: u32 = 49;
    pub const TYPE_BOOL: u32 = 20;
    pub const TYPE_INT: u32 = 21;
    pub const TYPE_FLOAT: u32 = 22;
    pub const TYPE_VECTOR: u32 = 23;
    pub const TYPE_MATRIX: u32 = 24;
    pub const TYPE_IMAGE: u32 = 25;
    pub const TYPE_SAMPLER: u32 = 26;
    pub const TYPE_ARRAY: u32 = 28;
    pub const TYPE_RUNTIME_ARRAY: u32 = 29;
    pub const TYPE_STRUCT: u32 = 30;
    pub const TYPE_POINTER: u32 = 32;
    pub const CONSTANT: u32 = 43;
    pub const SPEC_CONSTANT: u32 = 50;
    pub const VARIABLE: u32 = 59;
    pub const DECORATE: u32 = 71;
    pub const MEMBER_DECORATE: u32 = 72;
}

mod deco {
    pub const SPEC_ID: u32 = 1;
    pub const BLOCK: u32 = 2;
    pub const ROW_MAJOR: u32 = 4;
    pub const ARRAY_STRIDE: u32 = 6;
    pub const MATRIX_STRIDE: u32 = 7;
    pub const BUILT_IN: u32 = 11;
    pub const LOCATION: u32 = 30;
    pub const BINDING: u32 = 33;
    pub const DESCRIPTOR_SET: u32 = 34;
    pub const OFFSET: u32 = 35;
}

/// Execution modes: LocalSize (literal sizes, OpExecutionMode) and LocalSizeId (ids of
/// constants, OpExecutionModeId, which glslang emits for SPIR-V 1.6).
const MODE_LOCAL_SIZE: u32 = 17;
const MODE_LOCAL_SIZE_ID: u32 = 38;
/// Execution models (OpEntryPoint).
const MODEL_VERTEX: u32 = 0;
const MODEL_FRAGMENT: u32 = 4;
const MODEL_GL_COMPUTE: u32 = 5;

mod storage {
    pub const UNIFORM_CONSTANT: u32 = 0;
    pub const INPUT: u32 = 1;
    pub const UNIFORM: u32 = 2;
    pub const OUTPUT: u32 = 3;
    pub const PUSH_CONSTANT: u32 = 9;
    pub const STORAGE_BUFFER: u32 = 12;
    pub const PHYSICAL_STORAGE_BUFFER: u32 = 5349;
}

const DIM_2D: u32 = 1;
const SAMPLED_WITH_SAMPLER: u32 = 1;
/// OpTypeImage's Sampled operand of a storage image (read and written without a sampler).
const SAMPLED_STORAGE: u32 = 2;
/// OpTypeImage's Image Format operand (SPIR-V 3.11).
const FORMAT_RGBA32F: u32 = 1;
const FORMAT_RGBA16F: u32 = 2;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Scalar {
    Bool,
    Float,
    UInt,
    SInt,
}

#[derive(Clone, Debug, PartialEq)]
enum Type {
    Scalar { kind: Scalar, width: u32 },
    Vector { elem: u32, count: u32 },
    Matrix { column: u32, columns: u32 },
    Array { elem: u32, length: u32 }, // length: id of an OpConstant
    RuntimeArray { elem: u32 },
    Struct { members: Vec<u32> },
    Image { dim: u32, depth: u32, arrayed: u32, ms: u32, sampled: u32, format: u32 },
    Sampler,
    Pointer { storage: u32, pointee: u32 },
}

#[derive(Clone, Debug)]
struct Variable {
    id: u32,
    pointee: u32,
    storage: u32,
}

type Decorations = Vec<(u32, Vec<u32>)>;

#[derive(Default, Debug)]
struct Module {
    execution_models: Vec<u32>,
    execution_modes: Vec<(u32, Vec<u32>)>, // (mode, literals or ids)
    names: HashMap<u32, String>,
    member_names: HashMap<(u32, u32), String>,
    decorations: HashMap<u32, Decorations>,
    member_decorations: HashMap<(u32, u32), Decorations>,
    types: HashMap<u32, Type>,
    constants: HashMap<u32, u32>, // first (low) word of the value
    constant_types: HashMap<u32, u32>,
    variables: Vec<Variable>,
}

fn words_of(bytes: &[u8]) -> Vec<u32> {
    assert_eq!(bytes.len() % 4, 0, "SPIR-V is a whole number of 32-bit words");
    bytes.chunks_exact(4).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()
}

/// A literal string: UTF-8, NUL-terminated, packed little-endian into words.
fn literal_string(words: &[u32]) -> String {
    let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).take_while(|&b| b != 0).collect();
    String::from_utf8_lossy(&bytes).into_owned()
}

impl Module {
    fn parse(words: &[u32]) -> Result<Module, String> {
        if words.len() < HEADER_WORDS || words[0] != MAGIC {
            return Err(format!("not SPIR-V: {} words, magic {:#x?}", words.len(), words.first()));
        }
        let mut m = Module::default();
        let mut at = HEADER_WORDS;
        while at < words.len() {
            let (count, opcode) = ((words[at] >> 16) as usize, words[at] & 0xffff);
            if count == 0 || at + count > words.len() {
                return Err(format!("bad instruction at word {at}: count {count}, opcode {opcode}"));
            }
            let o = &words[at + 1..at + count];
            at += count;
            let need = |n: usize| if o.len() < n { Err(format!("opcode {opcode} with {} operands", o.len())) } else { Ok(()) };
            match opcode {
                op::NAME => { need(1)?; m.names.insert(o[0], literal_string(&o[1..])); }
                op::MEMBER_NAME => { need(2)?; m.member_names.insert((o[0], o[1]), literal_string(&o[2..])); }
                op::ENTRY_POINT => { need(1)?; m.execution_models.push(o[0]); }
                op::EXECUTION_MODE | op::EXECUTION_MODE_ID => { need(2)?; m.execution_modes.push((o[1], o[2..].to_vec())); }
                op::SPEC_CONSTANT_TRUE | op::SPEC_CONSTANT_FALSE => {
                    need(2)?;
                    m.constants.insert(o[1], (opcode == op::SPEC_CONSTANT_TRUE) as u32);
                    m.constant_types.insert(o[1], o[0]);
                }
                op::TYPE_BOOL => { need(1)?; m.types.insert(o[0], Type::Scalar { kind: Scalar::Bool, width: 32 }); }
                op::TYPE_INT => {
                    need(3)?;
                    let kind = if o[2] == 1 { Scalar::SInt } else { Scalar::UInt };
                    m.types.insert(o[0], Type::Scalar { kind, width: o[1] });
                }
                op::TYPE_FLOAT => { need(2)?; m.types.insert(o[0], Type::Scalar { kind: Scalar::Float, width: o[1] }); }
                op::TYPE_VECTOR => { need(3)?; m.types.insert(o[0], Type::Vector { elem: o[1], count: o[2] }); }
                op::TYPE_MATRIX => { need(3)?; m.types.insert(o[0], Type::Matrix { column: o[1], columns: o[2] }); }
                op::TYPE_IMAGE => {
                    need(8)?;
                    m.types.insert(o[0], Type::Image { dim: o[2], depth: o[3], arrayed: o[4], ms: o[5], sampled: o[6], format: o[7] });
                }
                op::TYPE_SAMPLER => { need(1)?; m.types.insert(o[0], Type::Sampler); }
                op::TYPE_ARRAY => { need(3)?; m.types.insert(o[0], Type::Array { elem: o[1], length: o[2] }); }
                op::TYPE_RUNTIME_ARRAY => { need(2)?; m.types.insert(o[0], Type::RuntimeArray { elem: o[1] }); }
                op::TYPE_STRUCT => { need(1)?; m.types.insert(o[0], Type::Struct { members: o[1..].to_vec() }); }
                op::TYPE_POINTER => { need(3)?; m.types.insert(o[0], Type::Pointer { storage: o[1], pointee: o[2] }); }
                op::CONSTANT | op::SPEC_CONSTANT => {
                    need(3)?;
                    m.constants.insert(o[1], o[2]);
                    m.constant_types.insert(o[1], o[0]);
                }
                op::VARIABLE => {
                    need(3)?;
                    let pointee = match m.types.get(&o[0]) {
                        Some(Type::Pointer { pointee, .. }) => *pointee,
                        other => return Err(format!("variable %{} of non-pointer type {other:?}", o[1])),
                    };
                    m.variables.push(Variable { id: o[1], pointee, storage: o[2] });
                }
                op::DECORATE => { need(2)?; m.decorations.entry(o[0]).or_default().push((o[1], o[2..].to_vec())); }
                op::MEMBER_DECORATE => {
                    need(3)?;
                    m.member_decorations.entry((o[0], o[1])).or_default().push((o[2], o[3..].to_vec()));
                }
                _ => {}
            }
        }
        Ok(m)
    }

    fn find(list: Option<&Decorations>, d: u32) -> Option<&[u32]> {
        list?.iter().find(|(k, _)| *k == d).map(|(_, v)| v.as_slice())
    }
    fn decoration(&self, id: u32, d: u32) -> Option<u32> {
        Self::find(self.decorations.get(&id), d).map(|v| v.first().copied().unwrap_or(0))
    }
    fn has_decoration(&self, id: u32, d: u32) -> bool {
        Self::find(self.decorations.get(&id), d).is_some()
    }
    fn member_decoration(&self, st: u32, member: u32, d: u32) -> Option<u32> {
        Self::find(self.member_decorations.get(&(st, member)), d).map(|v| v.first().copied().unwrap_or(0))
    }
    fn name(&self, id: u32) -> String {
        self.names.get(&id).cloned().unwrap_or_else(|| format!("%{id}"))
    }
    fn ty(&self, id: u32) -> Result<&Type, String> {
        self.types.get(&id).ok_or_else(|| format!("%{id} is not a type this reader knows"))
    }

    /// Bytes a value of `ty` takes. Matrices and arrays take their strides from the
    /// decorations (`matrix` carries the member's MatrixStride and RowMajor).
    fn size_of(&self, ty: u32, matrix: Option<(u32, bool)>) -> Result<u32, String> {
        Ok(match self.ty(ty)? {
            Type::Scalar { width, .. } => width / 8,
            Type::Vector { elem, count } => count * self.size_of(*elem, None)?,
            Type::Matrix { column, columns } => {
                let rows = match self.ty(*column)? { Type::Vector { count, .. } => *count, t => return Err(format!("matrix of {t:?}")) };
                match matrix {
                    Some((stride, false)) => columns * stride,
                    Some((stride, true)) => rows * stride,
                    None => columns * self.size_of(*column, None)?,
                }
            }
            Type::Array { elem, length } => {
                let n = *self.constants.get(length).ok_or_else(|| format!("array length %{length} is not a constant"))?;
                let stride = match self.decoration(ty, deco::ARRAY_STRIDE) { Some(s) => s, None => self.size_of(*elem, matrix)? };
                n * stride
            }
            Type::Struct { .. } => self.block(ty)?.size,
            // A runtime array takes the rest of its buffer: nothing of the block's header.
            Type::RuntimeArray { .. } => 0,
            // GL_EXT_buffer_reference's pointers are 64-bit device addresses.
            Type::Pointer { storage: storage::PHYSICAL_STORAGE_BUFFER, .. } => 8,
            t => return Err(format!("{t:?} has no size")),
        })
    }

    /// The layout of struct `st` as the SPIR-V decorations give it.
    fn block(&self, st: u32) -> Result<Block, String> {
        let Type::Struct { members } = self.ty(st)? else { return Err(format!("%{st} is not a struct")) };
        let mut out = Block { name: self.name(st), size: 0, members: Vec::new() };
        for (i, &ty) in members.iter().enumerate() {
            let i = i as u32;
            let name = self.member_names.get(&(st, i)).cloned().unwrap_or_else(|| format!("member{i}"));
            let offset = self.member_decoration(st, i, deco::OFFSET).ok_or_else(|| format!("{}.{name} has no Offset", out.name))?;
            let matrix_stride = self.member_decoration(st, i, deco::MATRIX_STRIDE);
            let row_major = self.member_decoration(st, i, deco::ROW_MAJOR).is_some();
            let size = self.size_of(ty, matrix_stride.map(|s| (s, row_major)))?;
            // The block ends where its furthest member ends (for GLSL's increasing
            // offsets, the last member's offset plus its size).
            out.size = out.size.max(offset + size);
            out.members.push(Member { name, ty, offset, size, matrix_stride, row_major });
        }
        Ok(out)
    }

    fn scalar_of(&self, ty: u32) -> Option<(Scalar, u32)> {
        match self.types.get(&ty)? {
            Type::Scalar { kind, width } => Some((*kind, *width)),
            Type::Vector { elem, .. } | Type::Array { elem, .. } => self.scalar_of(*elem),
            Type::Matrix { column, .. } => self.scalar_of(*column),
            _ => None,
        }
    }

    fn descriptor(&self, set: u32, binding: u32) -> Option<&Variable> {
        self.variables.iter().find(|v| {
            self.decoration(v.id, deco::DESCRIPTOR_SET) == Some(set) && self.decoration(v.id, deco::BINDING) == Some(binding)
        })
    }
}

#[derive(Clone, Debug, PartialEq)]
struct Member {
    name: String,
    ty: u32,
    offset: u32,
    size: u32,
    matrix_stride: Option<u32>,
    row_major: bool,
}

#[derive(Clone, Debug, PartialEq)]
struct Block {
    name: String,
    size: u32,
    members: Vec<Member>,
}

// ---------------------------------------------------------------------------------------
// The Rust side, described field by field.

struct RustField {
    name: &'static str,
    offset: usize,
    size: usize,
    ty: &'static str,
}

fn field_info<T, F>(_: impl Fn(&T) -> &F) -> (usize, &'static str) {
    (size_of::<F>(), std::any::type_name::<F>())
}

/// Every field of a `#[repr(C)]` struct, in declaration order.
macro_rules! fields {
    ($t:ty { $($f:ident),* $(,)? }) => {
        vec![$({
            let (size, ty) = field_info(|s: &$t| &s.$f);
            RustField { name: stringify!($f), offset: offset_of!($t, $f), size, ty }
        }),*]
    };
}

/// `modelToWorld` -> `model_to_world`.
fn snake_case(glsl: &str) -> String {
    let mut s = String::new();
    for c in glsl.chars() {
        if c.is_ascii_uppercase() {
            s.push('_');
            s.push(c.to_ascii_lowercase());
        } else {
            s.push(c);
        }
    }
    s
}

/// The innermost element of a Rust type name: `[[f32; 4]; 4]` -> `f32`.
fn rust_scalar(type_name: &str) -> &str {
    type_name.rsplit('[').next().unwrap_or(type_name).split(';').next().unwrap_or(type_name).trim()
}

fn spirv_scalar_name(s: (Scalar, u32)) -> String {
    match s {
        (Scalar::Float, w) => format!("f{w}"),
        (Scalar::UInt, w) => format!("u{w}"),
        (Scalar::SInt, w) => format!("i{w}"),
        (Scalar::Bool, _) => "bool".into(),
    }
}

/// Every way `block` (from SPIR-V) and the Rust struct disagree; empty when they agree.
/// Rust may end with `_`-named padding fields past the block's end (std140 rounds a
/// struct up to 16 bytes; a buffer larger than the block is legal).
fn compare_block(m: &Module, block: &Block, rust_name: &str, rust_size: usize, rust: &[RustField]) -> Vec<String> {
    let mut bad = Vec::new();
    let (real, padding): (Vec<&RustField>, Vec<&RustField>) = rust.iter().partition(|f| !f.name.starts_with('_'));
    if block.members.len() != real.len() {
        bad.push(format!("{}: {} members in GLSL, {} fields in {rust_name}", block.name, block.members.len(), real.len()));
    }
    for (g, r) in block.members.iter().zip(&real) {
        let here = format!("{}.{} vs {rust_name}::{}", block.name, g.name, r.name);
        if snake_case(&g.name) != r.name {
            bad.push(format!("{here}: names differ (expected Rust field {})", snake_case(&g.name)));
        }
        if g.offset as usize != r.offset {
            bad.push(format!("{here}: offset {} in SPIR-V, {} in Rust", g.offset, r.offset));
        }
        if g.size as usize != r.size {
            bad.push(format!("{here}: size {} in SPIR-V, {} in Rust", g.size, r.size));
        }
        if let Some(s) = m.scalar_of(g.ty) {
            if spirv_scalar_name(s) != rust_scalar(r.ty) {
                bad.push(format!("{here}: scalar {} in SPIR-V, {} in Rust ({})", spirv_scalar_name(s), rust_scalar(r.ty), r.ty));
            }
        }
    }
    if rust_size < block.size as usize {
        bad.push(format!("{}: {} bytes in SPIR-V, size_of::<{rust_name}>() = {rust_size}", block.name, block.size));
    }
    let real_end = real.iter().map(|f| f.offset + f.size).max().unwrap_or(0);
    if real_end != block.size as usize {
        bad.push(format!("{}: block ends at {} in SPIR-V, the last non-padding field of {rust_name} at {real_end}", block.name, block.size));
    }
    if let Some(p) = padding.iter().find(|p| p.offset < block.size as usize) {
        bad.push(format!("{rust_name}::{} is padding but lies inside the block (offset {})", p.name, p.offset));
    }
    bad
}

// ---------------------------------------------------------------------------------------
// The embedded shaders.

const SHADERS: [&str; 5] = ["mesh.vert", "mesh.frag", "gbuffer.frag", "shade_rgba16f.comp", "shade_rgba32f.comp"];
/// The shaders that sample the material (set 1): the forward pass and the G-buffer pass.
const MATERIAL_SHADERS: [&str; 2] = ["mesh.frag", "gbuffer.frag"];
/// The compute path's shading passes and the target format each writes.
const SHADE_SHADERS: [(&str, u32); 2] = [("shade_rgba16f.comp", FORMAT_RGBA16F), ("shade_rgba32f.comp", FORMAT_RGBA32F)];

fn module(name: &str) -> Module {
    let bytes = kagami::shaders::get(name).unwrap_or_else(|| panic!("{name} is not embedded"));
    Module::parse(&words_of(bytes)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn modules() -> Vec<(&'static str, Module)> {
    SHADERS.iter().map(|&n| (n, module(n))).collect()
}

/// The uniform block at (set, binding) in every shader that keeps it (the optimizer drops
/// unused ones); all of them must agree. Panics if no shader declares it.
fn uniform_block(mods: &[(&str, Module)], set: u32, binding: u32) -> (usize, Block) {
    buffer_block(mods, set, binding, storage::UNIFORM)
}

/// The same for a storage buffer (StorageBuffer storage, Block).
fn storage_block(mods: &[(&str, Module)], set: u32, binding: u32) -> (usize, Block) {
    buffer_block(mods, set, binding, storage::STORAGE_BUFFER)
}

fn buffer_block(mods: &[(&str, Module)], set: u32, binding: u32, class: u32) -> (usize, Block) {
    let mut found: Vec<(usize, Block)> = Vec::new();
    for (i, (name, m)) in mods.iter().enumerate() {
        let Some(v) = m.descriptor(set, binding) else { continue };
        assert_eq!(v.storage, class, "{name}: set {set} binding {binding} is not in storage class {class}");
        assert!(m.has_decoration(v.pointee, deco::BLOCK), "{name}: set {set} binding {binding} is not a Block");
        found.push((i, m.block(v.pointee).unwrap_or_else(|e| panic!("{name}: {e}"))));
    }
    assert!(!found.is_empty(), "no shader declares a buffer block at set {set} binding {binding}");
    // Type ids are local to a module: compare what the layout is made of.
    let layout = |b: &Block| (b.name.clone(), b.size, b.members.iter().map(|m| (m.name.clone(), m.offset, m.size, m.matrix_stride, m.row_major)).collect::<Vec<_>>());
    for (i, b) in &found[1..] {
        assert_eq!(layout(b), layout(&found[0].1), "{} and {} disagree on set {set} binding {binding}", mods[found[0].0].0, mods[*i].0);
    }
    found.swap_remove(0)
}

fn assert_agree(bad: Vec<String>) {
    assert!(bad.is_empty(), "GLSL and Rust disagree:\n  {}", bad.join("\n  "));
}

#[test]
fn model_cb_matches_gpu_rs() {
    let mods = modules();
    let (i, block) = uniform_block(&mods, gpu::SET_FRAME, gpu::BINDING_MODEL_CB);
    let m = &mods[i].1;
    assert_eq!(block.name, "ModelCb");
    for member in &block.members {
        assert_eq!(member.matrix_stride, Some(16), "ModelCb.{}: column-major mat4, 16-byte columns", member.name);
        assert!(!member.row_major, "ModelCb.{}: glam and bindings.glsl are column-major", member.name);
    }
    let rust = fields!(ModelCb { model_to_world, normal_to_world, world_to_view, view_to_clip });
    assert_agree(compare_block(m, &block, "ModelCb", size_of::<ModelCb>(), &rust));
    assert_eq!(block.size as usize, size_of::<ModelCb>());
}

#[test]
fn light_cb_matches_gpu_rs() {
    let mods = modules();
    let (i, block) = uniform_block(&mods, gpu::SET_FRAME, gpu::BINDING_LIGHT_CB);
    let m = &mods[i].1;
    assert_eq!(block.name, "LightCb");
    let rust = fields!(LightCb { lights, eye_position, ambient, num_lights, _pad });
    assert_agree(compare_block(m, &block, "LightCb", size_of::<LightCb>(), &rust));

    let lights = &block.members[0];
    let Ok(Type::Array { elem, length }) = m.ty(lights.ty) else { panic!("LightCb.lights is not an array") };
    assert_eq!(m.constants.get(length).copied(), Some(gpu::MAX_LIGHTS as u32), "MAX_LIGHTS");
    assert_eq!(m.decoration(lights.ty, deco::ARRAY_STRIDE), Some(size_of::<GpuLight>() as u32), "lights stride");
    let light = m.block(*elem).unwrap();
    assert_eq!(light.name, "Light");
    let rust = fields!(GpuLight { direction, color, position, kind, range, spot_scale, spot_offset, shadow });
    assert_agree(compare_block(m, &light, "GpuLight", size_of::<GpuLight>(), &rust));
}

#[test]
fn shadows_match_shadow_rs() {
    use kagami::render::shadow::{ShadowLayer, Shadows, SHADOWS_HEADER};
    let mods = modules();
    let (i, block) = storage_block(&mods, gpu::SET_FRAME, gpu::BINDING_SHADOWS);
    let m = &mods[i].1;
    assert_eq!(block.name, "Shadows");
    let rust = fields!(Shadows { view_axis, cascades, map_size, depths_in_buffer, pad1, layers });
    assert_agree(compare_block(m, &block, "Shadows", size_of::<Shadows>(), &rust));
    assert_eq!(block.members[5].offset as usize, SHADOWS_HEADER, "where the upload puts the first layer");
    let layers = &block.members[5];
    let Ok(Type::Array { elem, length }) = m.ty(layers.ty) else { panic!("Shadows.layers is not an array") };
    assert_eq!(m.constants.get(length).copied(), Some(gpu::MAX_SHADOW_LAYERS as u32), "MAX_SHADOW_LAYERS");
    let layer = m.block(*elem).unwrap();
    assert_eq!(layer.name, "ShadowLayer");
    let rust = fields!(ShadowLayer { world_to_clip, params });
    assert_agree(compare_block(m, &layer, "ShadowLayer", size_of::<ShadowLayer>(), &rust));
}

#[test]
fn punctual_lights_match_gpu_rs() {
    let mods = modules();
    let (i, block) = storage_block(&mods, gpu::SET_FRAME, gpu::BINDING_PUNCTUAL_LIGHTS);
    let m = &mods[i].1;
    assert_eq!(block.name, "PunctualLights");
    let rust = fields!(PunctualLights { count, clustered, pad0, pad1, world_to_view, cluster_projection, cluster_frame, lights });
    assert_agree(compare_block(m, &block, "PunctualLights", size_of::<PunctualLights>(), &rust));
    assert_eq!(block.members[7].offset as usize, gpu::PUNCTUAL_LIGHTS_HEADER, "where the upload puts the first light");

    let lights = &block.members[7];
    let Ok(Type::Array { elem, length }) = m.ty(lights.ty) else { panic!("PunctualLights.lights is not an array") };
    assert_eq!(m.constants.get(length).copied(), Some(gpu::MAX_PUNCTUAL_LIGHTS as u32), "MAX_PUNCTUAL_LIGHTS");
    assert_eq!(m.decoration(lights.ty, deco::ARRAY_STRIDE), Some(size_of::<GpuLight>() as u32), "std430 lights stride");
    let light = m.block(*elem).unwrap();
    assert_eq!(light.name, "Light");
    let rust = fields!(GpuLight { direction, color, position, kind, range, spot_scale, spot_offset, shadow });
    assert_agree(compare_block(m, &light, "GpuLight", size_of::<GpuLight>(), &rust));
}

#[test]
fn material_ub_matches_gpu_rs() {
    let mods = modules();
    let (i, block) = uniform_block(&mods, gpu::SET_MATERIAL, gpu::BINDING_MATERIAL_UB);
    let m = &mods[i].1;
    assert_eq!(block.name, "MaterialUb");
    let rust = fields!(MaterialUb { uv_transform, tex_coord, params });
    assert_agree(compare_block(m, &block, "MaterialUb", size_of::<MaterialUb>(), &rust));
    assert_eq!(block.size as usize, size_of::<MaterialUb>());
}

#[test]
fn material_push_constants_match_gpu_rs() {
    let mods = modules();
    let mut found = Vec::new();
    for (name, m) in &mods {
        for v in m.variables.iter().filter(|v| v.storage == storage::PUSH_CONSTANT) {
            let stage = match m.execution_models[..] {
                [MODEL_VERTEX] => vk::ShaderStageFlags::VERTEX,
                [MODEL_FRAGMENT] => vk::ShaderStageFlags::FRAGMENT,
                [MODEL_GL_COMPUTE] => vk::ShaderStageFlags::COMPUTE,
                ref e => panic!("{name}: execution models {e:?}"),
            };
            assert!(gpu::PUSH_STAGES.contains(stage), "{name} reads push constants but PUSH_STAGES = {:?}", gpu::PUSH_STAGES);
            let block = m.block(v.pointee).unwrap();
            assert_eq!(block.name, "MaterialPc", "{name}");
            let rust = fields!(MaterialPc { albedo_factor, emissive_occlusion, metallic_factor, smoothness_factor, normal_scale, flags, alpha_cutoff, triangle_base, material_index, shadow_layer });
            assert_agree(compare_block(m, &block, "MaterialPc", size_of::<MaterialPc>(), &rust));
            assert_eq!(block.size as usize, size_of::<MaterialPc>());
            // maxPushConstantsSize is at least 128 on every Vulkan device.
            assert!(block.size <= 128, "MaterialPc is {} bytes", block.size);
            found.push(*name);
        }
    }
    for name in MATERIAL_SHADERS {
        assert!(found.contains(&name), "{name} has no push-constant block");
    }
}

#[test]
fn material_textures_and_sampler_match_gpu_rs() {
    for name in MATERIAL_SHADERS {
        material_textures_and_sampler_of(name);
    }
}

fn material_textures_and_sampler_of(shader: &str) {
    let m = module(shader);
    // Every slot of the table of material features (src/features.rs): its image and its
    // sampler where the table says, except on the G-buffer path for the features it does
    // not shade (their reads are dead there).
    for slot in kagami::features::SLOTS {
        let feature = kagami::features::feature(slot.feature).unwrap_or_else(|| panic!("slot {} names no feature", slot.label));
        let what = slot.label;
        if !feature.gbuffer && shader.starts_with("gbuffer") {
            assert!(m.descriptor(gpu::SET_MATERIAL, slot.texture_binding).is_none(), "{shader}: reads the {what} map it cannot store");
            assert!(m.descriptor(gpu::SET_MATERIAL, slot.sampler_binding).is_none(), "{shader}: reads the {what} sampler");
            continue;
        }
        let binding = slot.texture_binding;
        let v = m.descriptor(gpu::SET_MATERIAL, binding).unwrap_or_else(|| panic!("{shader}: no {what} texture at set 1 binding {binding}"));
        assert_eq!(v.storage, storage::UNIFORM_CONSTANT, "{shader}: {what}");
        match m.ty(v.pointee).unwrap() {
            Type::Image { dim: DIM_2D, depth: 0, arrayed: 0, ms: 0, sampled: SAMPLED_WITH_SAMPLER, .. } => {}
            t => panic!("{shader}: {what} (binding {binding}, {}) is {t:?}, not a sampled 2D image", m.name(v.id)),
        }
        let binding = slot.sampler_binding;
        let v = m.descriptor(gpu::SET_MATERIAL, binding).unwrap_or_else(|| panic!("{shader}: no {what} sampler at set 1 binding {binding}"));
        assert_eq!(v.storage, storage::UNIFORM_CONSTANT);
        assert_eq!(m.ty(v.pointee).unwrap(), &Type::Sampler, "{} is not a sampler", m.name(v.id));
    }
    // Nothing else lives in set 1 that gpu.rs does not know about.
    let mut known = gpu::MATERIAL_TEXTURE_BINDINGS.to_vec();
    known.extend(gpu::MATERIAL_SAMPLER_BINDINGS);
    known.push(gpu::BINDING_MATERIAL_UB);
    for v in &m.variables {
        if m.decoration(v.id, deco::DESCRIPTOR_SET) == Some(gpu::SET_MATERIAL) {
            let b = m.decoration(v.id, deco::BINDING).unwrap();
            assert!(known.contains(&b), "{shader}: {} at set 1 binding {b} is unknown to gpu.rs", m.name(v.id));
        }
    }
}

/// The constant named `name` in `shader`: its SpecId and its type's scalar.
fn spec_constant(shader: &str, m: &Module, name: &str) -> (Option<u32>, Option<(Scalar, u32)>) {
    let c = m.names.iter().find(|(_, n)| *n == name).map(|(c, _)| *c).unwrap_or_else(|| panic!("no {name} in {shader}"));
    (m.decoration(c, deco::SPEC_ID), m.constant_types.get(&c).and_then(|t| m.scalar_of(*t)))
}

#[test]
fn specialization_ids_match_gpu_rs() {
    let shading = ("SHADING_MODEL", gpu::SPEC_SHADING_MODEL, Scalar::UInt);
    let output_max = ("OUTPUT_MAX", gpu::SPEC_OUTPUT_MAX, Scalar::Float);
    let light_count = ("LIGHT_COUNT", gpu::SPEC_LIGHT_COUNT, Scalar::SInt);
    // The boolean map switches (OpSpecConstantTrue) and the material features' switches,
    // from the table of material features (src/features.rs).
    let maps: Vec<_> = kagami::features::SLOTS.iter().filter_map(|s| s.has_map).map(|(n, id)| (n, id, Scalar::Bool)).collect();
    let features: Vec<_> = kagami::features::FEATURES.iter().filter_map(|f| f.spec).map(|(n, id)| (n, id, Scalar::Bool)).collect();
    let punctual = ("HAS_PUNCTUAL_LIGHTS", gpu::SPEC_HAS_PUNCTUAL_LIGHTS, Scalar::Bool);
    let gltf = [
        ("DOUBLE_SIDED", gpu::SPEC_DOUBLE_SIDED, Scalar::Bool),
        ("ALPHA_MODE", gpu::SPEC_ALPHA_MODE, Scalar::UInt),
        ("UNLIT", gpu::SPEC_UNLIT, Scalar::Bool),
        ("HAS_TEXTURE_TRANSFORM", gpu::SPEC_HAS_TEXTURE_TRANSFORM, Scalar::Bool),
    ];
    let clear = ["CLEAR_RED", "CLEAR_GREEN", "CLEAR_BLUE", "CLEAR_ALPHA"].into_iter().zip(gpu::SPEC_CLEAR_COLOR).map(|(n, id)| (n, id, Scalar::Float));
    // What each shader must be specialized by: mesh.frag everything but the clear
    // colour; the G-buffer pass the model and the maps; the shading pass the model, the
    // clamp, the loop and the clear colour (it writes uncovered pixels itself).
    let forward: Vec<_> = [shading, output_max, light_count, punctual].into_iter().chain(maps.clone()).chain(features).chain(gltf).collect();
    let gbuffer: Vec<_> = [shading, punctual].into_iter().chain(maps).chain(gltf).collect();
    let shade: Vec<_> = [shading, output_max, light_count, punctual].into_iter().chain(clear).collect();
    let mut expected = vec![("mesh.frag", forward), ("gbuffer.frag", gbuffer)];
    expected.extend(SHADE_SHADERS.iter().map(|(n, _)| (*n, shade.clone())));
    for (shader, constants) in expected {
        let m = module(shader);
        for (name, id, scalar) in constants {
            let (spec_id, ty) = spec_constant(shader, &m, name);
            assert_eq!(spec_id, Some(id), "{shader}: SpecId of {name}");
            assert_eq!(ty, Some((scalar, 32)), "{shader}: type of {name}");
        }
    }
}

/// The lean mesh.frag variants (build.rs's LEAN_VARIANTS): one for every model, with and
/// without the environment, and every vertex-stream subset, as renderer.rs names them;
/// in each, the baked constants are no longer specialization constants, and every other
/// constant keeps mesh.frag's SpecId. (That the frames are the same is tests/variants.rs.)
#[test]
fn lean_variants_exist_and_bake_only_their_constants() {
    // The model, the environment, the Monte Carlo reference and the table's lean_off features.
    let table_off: Vec<u32> = kagami::features::FEATURES.iter().filter(|f| f.lean_off).filter_map(|f| f.spec.map(|s| s.1)).collect();
    let baked: Vec<u32> = [gpu::SPEC_SHADING_MODEL, gpu::SPEC_HAS_ENV, gpu::SPEC_IBL_REFERENCE].into_iter().chain(table_off.iter().copied()).collect();
    let full = module("mesh.frag");
    let kept: Vec<(u32, &String)> = full
        .names
        .iter()
        .filter_map(|(&id, n)| full.decoration(id, deco::SPEC_ID).map(|s| (s, n)))
        .filter(|(s, _)| !baked.contains(s))
        .collect();
    assert!(kept.len() >= 10, "mesh.frag keeps {} specialization constants", kept.len());
    let mut checked = 0;
    for model in 0..kagami::shader_variant::LEAN_MODELS.len() as u32 {
        for env in [0, 1] {
            let spec = kagami::vk::SpecConstants([(gpu::SPEC_SHADING_MODEL, model), (gpu::SPEC_HAS_ENV, env), (gpu::SPEC_IBL_REFERENCE, 0)].into_iter().chain(table_off.iter().map(|&id| (id, 0))).collect());
            let lean = kagami::render::lean_tag(&spec).expect("a lean variant for every model and environment");
            assert_eq!(lean, kagami::shader_variant::Baked { model: model as usize, env: env == 1 });
            let tag = lean.tag();
            for streams in ["", ".vcolor", ".uv1", ".vcolor.uv1"] {
                // Spelled out here (not by ShaderVariant::name): the names build.rs embeds.
                let name = format!("mesh.{tag}{streams}.frag");
                let m = module(&name);
                let ids: Vec<(u32, String)> = m.names.iter().filter_map(|(&id, n)| m.decoration(id, deco::SPEC_ID).map(|s| (s, n.clone()))).collect();
                for (s, n) in &ids {
                    assert!(!baked.contains(s), "{name}: {n} (SpecId {s}) should be baked in");
                }
                for (s, n) in &kept {
                    // The optimizer may drop a constant the baked code no longer reads.
                    if let Some((found, _)) = ids.iter().find(|(_, other)| other == *n) {
                        assert_eq!(found, s, "{name}: SpecId of {n}");
                    }
                }
                checked += 1;
            }
        }
        // A baked-off feature on: no lean variant.
        let all_off: Vec<(u32, u32)> = [(gpu::SPEC_SHADING_MODEL, model), (gpu::SPEC_HAS_ENV, 1), (gpu::SPEC_IBL_REFERENCE, 0)].into_iter().chain(table_off.iter().map(|&id| (id, 0))).collect();
        assert!(kagami::render::lean_tag(&kagami::vk::SpecConstants(all_off.clone())).is_some(), "model {model}: every feature off has a lean variant");
        for &id in std::iter::once(&gpu::SPEC_IBL_REFERENCE).chain(table_off.iter()) {
            let mut spec = all_off.clone();
            spec.iter_mut().find(|(i, _)| *i == id).unwrap().1 = 1;
            assert_eq!(kagami::render::lean_tag(&kagami::vk::SpecConstants(spec)), None, "feature {id} on");
        }
    }
    assert_eq!(checked, 40);
}

#[test]
fn shading_pass_images_and_workgroup_match_gpu_rs() {
    let gbuffer = [gpu::GBUFFER_NORMAL, gpu::GBUFFER_VIEW, gpu::GBUFFER_ALBEDO, gpu::GBUFFER_EMISSIVE];
    assert_eq!(gbuffer.len(), gpu::GBUFFER_TARGETS);
    assert_eq!(format_layout(gpu::GBUFFER_FORMAT), (4, 16), "GBUFFER_FORMAT is not RGBA32F");
    for (shader, target_format) in SHADE_SHADERS {
        let m = module(shader);
        assert_eq!(m.execution_models, [MODEL_GL_COMPUTE], "{shader}");
        let expected: Vec<(u32, u32)> = gbuffer.iter().map(|&b| (b, FORMAT_RGBA32F)).chain([(gpu::BINDING_SHADE_OUTPUT, target_format)]).collect();
        for &(binding, format) in &expected {
            let v = m.descriptor(gpu::SET_GBUFFER, binding).unwrap_or_else(|| panic!("{shader}: nothing at set {} binding {binding}", gpu::SET_GBUFFER));
            assert_eq!(v.storage, storage::UNIFORM_CONSTANT, "{shader}: binding {binding}");
            match m.ty(v.pointee).unwrap() {
                Type::Image { dim: DIM_2D, depth: 0, arrayed: 0, ms: 0, sampled: SAMPLED_STORAGE, format: f } if *f == format => {}
                t => panic!("{shader}: binding {binding} ({}) is {t:?}, not a 2D storage image of format {format}", m.name(v.id)),
            }
        }
        for v in &m.variables {
            if m.decoration(v.id, deco::DESCRIPTOR_SET) == Some(gpu::SET_GBUFFER) {
                let b = m.decoration(v.id, deco::BINDING).unwrap();
                assert!(expected.iter().any(|&(e, _)| e == b), "{shader}: {} at set {} binding {b} is unknown to gpu.rs", m.name(v.id), gpu::SET_GBUFFER);
            }
        }
        let g = gpu::SHADE_GROUP_SIZE;
        assert_eq!(workgroup_size(&m), Some(vec![g, g, 1]), "{shader}: workgroup size against SHADE_GROUP_SIZE (the dispatch divides by it)");
    }
}

/// A compute shader's local size (LocalSize, or LocalSizeId with constant operands).
fn workgroup_size(m: &Module) -> Option<Vec<u32>> {
    m.execution_modes.iter().find_map(|(mode, l)| match *mode {
        MODE_LOCAL_SIZE => Some(l.clone()),
        MODE_LOCAL_SIZE_ID => Some(l.iter().map(|id| m.constants.get(id).copied().unwrap_or(0)).collect()),
        _ => None,
    })
}

/// The visibility buffer's compute shaders: its shading passes (by target format) and its
/// classification passes.
const VISBUF_SHADERS: [(&str, u32); 4] =
    [("visbuf_rgba16f.comp", FORMAT_RGBA16F), ("visbuf_rgba32f.comp", FORMAT_RGBA32F), ("vis_classify_rgba16f.comp", FORMAT_RGBA16F), ("vis_classify_rgba32f.comp", FORMAT_RGBA32F)];

#[test]
fn visibility_buffer_draw_table_images_and_push_constants_match_gpu_rs() {
    let mods: Vec<(&str, Module)> = VISBUF_SHADERS.iter().map(|&(n, _)| (n, module(n))).collect();
    // The draw table: the header as VisDrawsHeader, then VisDraw per draw (std430 stride).
    let (i, block) = storage_block(&mods, gpu::SET_VISBUF, gpu::VISBUF_DRAWS);
    let m = &mods[i].1;
    assert_eq!(block.name, "VisDraws");
    let draws = block.members.last().expect("VisDraws has members");
    assert_eq!(draws.name, "draws");
    assert_eq!(draws.offset as usize, size_of::<VisDrawsHeader>(), "where the first draw starts");
    let Ok(Type::RuntimeArray { elem }) = m.ty(draws.ty) else { panic!("VisDraws.draws is not a runtime array") };
    assert_eq!(m.decoration(draws.ty, deco::ARRAY_STRIDE), Some(size_of::<VisDraw>() as u32), "VisDraw stride");
    let header = Block { name: block.name.clone(), size: draws.offset, members: block.members[..block.members.len() - 1].to_vec() };
    let rust = fields!(VisDrawsHeader { world_to_view, view_to_clip, draw_count, tiles_x, tile_count, pad });
    assert_agree(compare_block(m, &header, "VisDrawsHeader", size_of::<VisDrawsHeader>(), &rust));
    let draw = m.block(*elem).unwrap();
    assert_eq!(draw.name, "VisDraw");
    let rust = fields!(VisDraw { model_to_world, normal_to_world, vertices, indices, colors, uv1, triangle_base, material, flags, pad });
    assert_agree(compare_block(m, &draw, "VisDraw", size_of::<VisDraw>(), &rust));
    // The id image (R32UI) and the colour target at their bindings, 8x8 workgroups.
    const FORMAT_R32UI: u32 = 33;
    for (name, target_format) in VISBUF_SHADERS {
        let m = module(name);
        for (binding, format) in [(gpu::VISBUF_IDS, FORMAT_R32UI), (gpu::VISBUF_OUTPUT, target_format)] {
            let v = m.descriptor(gpu::SET_VISBUF, binding).unwrap_or_else(|| panic!("{name}: nothing at set {} binding {binding}", gpu::SET_VISBUF));
            match m.ty(v.pointee).unwrap() {
                Type::Image { dim: DIM_2D, sampled: SAMPLED_STORAGE, format: f, .. } if *f == format => {}
                t => panic!("{name}: binding {binding} is {t:?}, not a 2D storage image of format {format}"),
            }
        }
        for v in &m.variables {
            if m.decoration(v.id, deco::DESCRIPTOR_SET) == Some(gpu::SET_VISBUF) {
                let b = m.decoration(v.id, deco::BINDING).unwrap();
                assert!([gpu::VISBUF_IDS, gpu::VISBUF_DRAWS, gpu::VISBUF_TILES, gpu::VISBUF_ARGS, gpu::VISBUF_OUTPUT].contains(&b), "{name}: {} at set {} binding {b} is unknown to gpu.rs", m.name(v.id), gpu::SET_VISBUF);
            }
        }
        let g = gpu::SHADE_GROUP_SIZE;
        assert_eq!(workgroup_size(&m), Some(vec![g, g, 1]), "{name}: workgroup size against SHADE_GROUP_SIZE (tiles are that size)");
    }
    // The shading passes read the material's push constants (their layout's range is
    // COMPUTE, render/compute/visbuf.rs) and its set as mesh.frag does.
    for name in ["visbuf_rgba16f.comp", "visbuf_rgba32f.comp"] {
        let m = module(name);
        let v = m.variables.iter().find(|v| v.storage == storage::PUSH_CONSTANT).unwrap_or_else(|| panic!("{name} has no push constants"));
        let block = m.block(v.pointee).unwrap();
        let rust = fields!(MaterialPc { albedo_factor, emissive_occlusion, metallic_factor, smoothness_factor, normal_scale, flags, alpha_cutoff, triangle_base, material_index, shadow_layer });
        assert_agree(compare_block(&m, &block, "MaterialPc", size_of::<MaterialPc>(), &rust));
        assert!(m.descriptor(gpu::SET_MATERIAL, gpu::BINDING_ALBEDO).is_some(), "{name} does not sample the albedo map");
    }
}

#[test]
fn gbuffer_outputs_match_gpu_rs() {
    let m = module("gbuffer.frag");
    let mut locations: Vec<u32> = Vec::new();
    for v in m.variables.iter().filter(|v| v.storage == storage::OUTPUT) {
        let loc = m.decoration(v.id, deco::LOCATION).unwrap_or_else(|| panic!("output {} has no Location", m.name(v.id)));
        assert!(matches!(m.ty(v.pointee), Ok(Type::Vector { count: 4, .. })), "output {} is not a vec4", m.name(v.id));
        assert_eq!(m.scalar_of(v.pointee), Some((Scalar::Float, 32)), "output {}", m.name(v.id));
        locations.push(loc);
    }
    locations.sort();
    let mut expected = vec![gpu::GBUFFER_NORMAL, gpu::GBUFFER_VIEW, gpu::GBUFFER_ALBEDO, gpu::GBUFFER_EMISSIVE];
    expected.sort();
    // The pipeline has GBUFFER_TARGETS attachments, attachment k at location k.
    assert_eq!(locations, expected);
    assert_eq!(expected, (0..gpu::GBUFFER_TARGETS as u32).collect::<Vec<_>>());
}

/// (components, bytes) of the vertex formats gpu.rs uses.
fn format_layout(f: vk::Format) -> (u32, u32) {
    match f {
        vk::Format::R32_SFLOAT => (1, 4),
        vk::Format::R32G32_SFLOAT => (2, 8),
        vk::Format::R32G32B32_SFLOAT => (3, 12),
        vk::Format::R32G32B32A32_SFLOAT => (4, 16),
        f => panic!("format {f:?} unknown to this test"),
    }
}

/// Every way the vertex shader's inputs and `vertex_attributes()` disagree.
fn compare_vertex_inputs(m: &Module, attributes: &[(u32, vk::Format, u32)], stride: u32) -> Vec<String> {
    let mut bad = Vec::new();
    let mut inputs: HashMap<u32, (String, u32, u32)> = HashMap::new(); // location -> (name, components, bytes)
    for v in m.variables.iter().filter(|v| v.storage == storage::INPUT && !m.has_decoration(v.id, deco::BUILT_IN)) {
        let Some(loc) = m.decoration(v.id, deco::LOCATION) else { bad.push(format!("input {} has no Location", m.name(v.id))); continue };
        let components = match m.ty(v.pointee) { Ok(Type::Vector { count, .. }) => *count, _ => 1 };
        if m.scalar_of(v.pointee) != Some((Scalar::Float, 32)) {
            bad.push(format!("input {} is not 32-bit float", m.name(v.id)));
        }
        let bytes = m.size_of(v.pointee, None).unwrap_or(0);
        inputs.insert(loc, (m.name(v.id), components, bytes));
    }
    let mut by_offset: Vec<_> = attributes.to_vec();
    by_offset.sort_by_key(|a| a.2);
    for (k, &(loc, format, offset)) in by_offset.iter().enumerate() {
        let (fc, fb) = format_layout(format);
        let Some((name, ic, ib)) = inputs.remove(&loc) else { bad.push(format!("attribute at location {loc} has no shader input")); continue };
        if (fc, fb) != (ic, ib) {
            bad.push(format!("location {loc} ({name}): {ic} components / {ib} bytes in GLSL, {format:?} in Rust"));
        }
        let next = by_offset.get(k + 1).map_or(stride, |a| a.2);
        if next - offset != ib {
            bad.push(format!("location {loc} ({name}): {ib} bytes in GLSL, but the next attribute starts {} bytes later", next - offset));
        }
    }
    for (loc, (name, ..)) in inputs {
        bad.push(format!("input {name} at location {loc} has no vertex attribute"));
    }
    bad
}

#[test]
fn vertex_inputs_match_gpu_rs() {
    let m = module("mesh.vert");
    assert_agree(compare_vertex_inputs(&m, &gpu::vertex_attributes(), gpu::VERTEX_STRIDE));
}

// ---------------------------------------------------------------------------------------
// The checks must be able to fail.

/// A copy of `words` with the Offset of member `member` of the struct named `st` set to `to`.
fn with_offset(words: &[u32], m: &Module, st: &str, member: u32, to: u32) -> Vec<u32> {
    let id = m.names.iter().find(|(_, n)| *n == st).map(|(id, _)| *id).expect("struct name");
    let mut w = words.to_vec();
    let mut at = HEADER_WORDS;
    while at < w.len() {
        let count = (w[at] >> 16) as usize;
        if w[at] & 0xffff == op::MEMBER_DECORATE && w[at + 1] == id && w[at + 2] == member && w[at + 3] == deco::OFFSET {
            w[at + 4] = to;
            return w;
        }
        at += count;
    }
    panic!("no Offset decoration on {st} member {member}");
}

#[test]
fn a_moved_offset_is_reported() {
    let words = words_of(kagami::shaders::get("mesh.vert").unwrap());
    let real = Module::parse(&words).unwrap();
    let mutated = Module::parse(&with_offset(&words, &real, "ModelCb", 1, 68)).unwrap();
    let (_, block) = uniform_block(&[("mesh.vert (mutated)", mutated)], gpu::SET_FRAME, gpu::BINDING_MODEL_CB);
    let rust = fields!(ModelCb { model_to_world, normal_to_world, world_to_view, view_to_clip });
    let bad = compare_block(&real, &block, "ModelCb", size_of::<ModelCb>(), &rust);
    assert!(bad.iter().any(|b| b.contains("normalToWorld") && b.contains("offset 68")), "{bad:?}");
}

/// Assembles one instruction.
fn inst(opcode: u32, operands: &[u32]) -> Vec<u32> {
    let mut v = vec![((operands.len() as u32 + 1) << 16) | opcode];
    v.extend_from_slice(operands);
    v
}

fn string_words(s: &str) -> Vec<u32> {
    let mut b = s.as_bytes().to_vec();
    b.resize(b.len() / 4 * 4 + 4, 0); // at least one NUL
    b.chunks_exact(4).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()
}

/// `layout(std140, set = 0, binding = 7) uniform Tiny { vec4 colorFactor; uint count; }`
/// plus `layout(location = 0) in vec2 inUv;`, assembled by hand.
fn tiny_module() -> Vec<u32> {
    let named = |id: u32, s: &str| [&[id][..], &string_words(s)].concat();
    let member = |st: u32, i: u32, s: &str| [&[st, i][..], &string_words(s)].concat();
    [
        vec![MAGIC, 0x0001_0000, 0, 20, 0],
        inst(op::NAME, &named(4, "Tiny")),
        inst(op::MEMBER_NAME, &member(4, 0, "colorFactor")),
        inst(op::MEMBER_NAME, &member(4, 1, "count")),
        inst(op::NAME, &named(11, "inUv")),
        inst(op::DECORATE, &[4, deco::BLOCK]),
        inst(op::MEMBER_DECORATE, &[4, 0, deco::OFFSET, 0]),
        inst(op::MEMBER_DECORATE, &[4, 1, deco::OFFSET, 16]),
        inst(op::DECORATE, &[6, deco::DESCRIPTOR_SET, 0]),
        inst(op::DECORATE, &[6, deco::BINDING, 7]),
        inst(op::DECORATE, &[11, deco::LOCATION, 0]),
        inst(op::TYPE_FLOAT, &[1, 32]),
        inst(op::TYPE_VECTOR, &[2, 1, 4]),
        inst(op::TYPE_INT, &[3, 32, 0]),
        inst(op::TYPE_STRUCT, &[4, 2, 3]),
        inst(op::TYPE_POINTER, &[5, storage::UNIFORM, 4]),
        inst(op::VARIABLE, &[5, 6, storage::UNIFORM]),
        inst(op::TYPE_VECTOR, &[9, 1, 2]),
        inst(op::TYPE_POINTER, &[10, storage::INPUT, 9]),
        inst(op::VARIABLE, &[10, 11, storage::INPUT]),
    ]
    .concat()
}

#[repr(C)]
struct TinyRight {
    color_factor: [f32; 4],
    count: u32,
    _pad: [u32; 3],
}

#[repr(C)]
struct TinyWrong {
    color_factor: [f32; 3],
    count: f32,
}

#[test]
fn hand_built_module_is_read_and_mismatches_are_reported() {
    let m = Module::parse(&tiny_module()).unwrap();
    let v = m.descriptor(0, 7).expect("Tiny at set 0 binding 7");
    let block = m.block(v.pointee).unwrap();
    assert_eq!((block.name.as_str(), block.size), ("Tiny", 20));
    assert_eq!(block.members.iter().map(|m| (m.name.as_str(), m.offset, m.size)).collect::<Vec<_>>(), [("colorFactor", 0, 16), ("count", 16, 4)]);

    let right = fields!(TinyRight { color_factor, count, _pad });
    assert_agree(compare_block(&m, &block, "TinyRight", size_of::<TinyRight>(), &right));

    let wrong = fields!(TinyWrong { color_factor, count });
    let bad = compare_block(&m, &block, "TinyWrong", size_of::<TinyWrong>(), &wrong);
    assert!(bad.iter().any(|b| b.contains("colorFactor") && b.contains("size 16 in SPIR-V, 12")), "{bad:?}");
    assert!(bad.iter().any(|b| b.contains("count") && b.contains("offset 16 in SPIR-V, 12")), "{bad:?}");
    assert!(bad.iter().any(|b| b.contains("scalar u32 in SPIR-V, f32")), "{bad:?}");
    assert!(bad.iter().any(|b| b.contains("16 bytes") || b.contains("20 bytes in SPIR-V")), "{bad:?}");

    // Vertex side: a vec2 input against a vec3 attribute, and a missing location.
    assert_agree(compare_vertex_inputs(&m, &[(0, vk::Format::R32G32_SFLOAT, 0)], 8));
    let bad = compare_vertex_inputs(&m, &[(0, vk::Format::R32G32B32_SFLOAT, 0), (1, vk::Format::R32_SFLOAT, 12)], 16);
    assert!(bad.iter().any(|b| b.contains("location 0 (inUv)") && b.contains("R32G32B32_SFLOAT")), "{bad:?}");
    assert!(bad.iter().any(|b| b.contains("location 1 has no shader input")), "{bad:?}");
}

/// Every variable of `m` in descriptor set `set`, as (binding, name).
fn set_members(m: &Module, set: u32) -> Vec<(u32, String)> {
    let mut v: Vec<(u32, String)> = m
        .variables
        .iter()
        .filter(|v| m.decoration(v.id, deco::DESCRIPTOR_SET) == Some(set))
        .map(|v| (m.decoration(v.id, deco::BINDING).unwrap_or(u32::MAX), m.name(v.id)))
        .collect();
    v.sort();
    v
}

/// present.frag samples the HDR frame at the bindings render/present.rs builds its set
/// layout with.
#[test]
fn present_pass_bindings_match_present_rs() {
    use kagami::render::present::{BINDING_HDR_FRAME, BINDING_HDR_SAMPLER};
    let m = module("present.frag");
    let frame = m.descriptor(0, BINDING_HDR_FRAME).unwrap_or_else(|| panic!("present.frag: nothing at set 0 binding {BINDING_HDR_FRAME}"));
    match m.ty(frame.pointee).unwrap() {
        Type::Image { dim: DIM_2D, depth: 0, arrayed: 0, ms: 0, sampled: SAMPLED_WITH_SAMPLER, .. } => {}
        t => panic!("present.frag: binding {BINDING_HDR_FRAME} is {t:?}, not a sampled 2D image"),
    }
    let sampler = m.descriptor(0, BINDING_HDR_SAMPLER).unwrap_or_else(|| panic!("present.frag: nothing at set 0 binding {BINDING_HDR_SAMPLER}"));
    assert_eq!(m.ty(sampler.pointee).unwrap(), &Type::Sampler);
    let bindings: Vec<u32> = set_members(&m, 0).into_iter().map(|(b, _)| b).collect();
    assert_eq!(bindings, [BINDING_HDR_FRAME, BINDING_HDR_SAMPLER], "present.frag's set 0 has bindings present.rs does not create");
}

/// brdf_probe.comp reads and writes the storage buffers at the bindings src/probe.rs
/// binds (both precisions).
#[test]
fn probe_bindings_match_probe_rs() {
    use kagami::probe::{BINDING_PROBE_INPUTS, BINDING_PROBE_OUTPUTS};
    let names: Vec<&str> = kagami::shaders::SHADERS.iter().map(|(n, _)| *n).filter(|n| n.starts_with("brdf_probe")).collect();
    assert!(!names.is_empty(), "no brdf_probe shader embedded");
    for name in names {
        let m = module(name);
        for b in [BINDING_PROBE_INPUTS, BINDING_PROBE_OUTPUTS] {
            let v = m.descriptor(0, b).unwrap_or_else(|| panic!("{name}: nothing at set 0 binding {b}"));
            assert_eq!(v.storage, storage::STORAGE_BUFFER, "{name}: binding {b} is not a storage buffer");
            assert!(m.has_decoration(v.pointee, deco::BLOCK), "{name}: binding {b} is not a Block");
        }
        let bindings: Vec<u32> = set_members(&m, 0).into_iter().map(|(b, _)| b).collect();
        assert_eq!(bindings, [BINDING_PROBE_INPUTS, BINDING_PROBE_OUTPUTS], "{name}: set 0 against probe.rs");
    }
}

#[test]
fn ao_push_constants_match_ao_rs() {
    use kagami::render::ao::{AoPc, AO_GROUP_SIZE};
    for name in ["ao_inputs.comp", "ao.comp", "ao_denoise.comp", "ao_upsample.comp"] {
        let m = module(name);
        let v = m.variables.iter().find(|v| v.storage == storage::PUSH_CONSTANT).unwrap_or_else(|| panic!("{name} has no push constants"));
        let block = m.block(v.pointee).unwrap();
        assert_eq!(block.name, "AoPc", "{name}");
        let rust = fields!(AoPc { ray_origin, ray_step, size, radius, pixels_per_unit, out_size, scale, depth_a, depth_b });
        assert_agree(compare_block(&m, &block, "AoPc", size_of::<AoPc>(), &rust));
        assert_eq!(workgroup_size(&m), Some(vec![AO_GROUP_SIZE, AO_GROUP_SIZE, 1]), "{name}: workgroup size against AO_GROUP_SIZE");
    }
}
