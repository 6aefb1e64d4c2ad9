//! The shadow pass (the rasterizer's half, and the frame's choice between it and the
//! compute rasterizer, raster.rs): which instances cast, and the depth-only draws of
//! them into every used layer of the frame's maps.

use super::{box_reaches, lod, raster, CasterKey, ShadowLayer, SHADOW_BLEND_CUTOFF, UNUSED_LAYER_DEPTH};
use crate::render::{forward, gpu, graph, variant, FrameInputs, Use};
use crate::vk::{self, Buffer};
use ash::vk as raw;

/// The instances that cast shadows: every drawn one (opaque, masked, and blended ones
/// where their alpha reaches SHADOW_BLEND_CUTOFF), in draw order, except transmissive
/// ones (KHR_materials_transmission): light passes through glass, and a depth map can
/// only block it wholly; a clear pane or a glass cube casting a black shadow is further
/// from what it casts (a lighter, focused one: the path tracer's reference) than none.
fn casters(inp: &FrameInputs) -> Vec<usize> {
    let transmits = |i: usize| inp.scene.materials.get(inp.scene.instances[i].material).is_some_and(|m| m.has_transmission());
    forward::draw_order(inp.key, inp.scene, inp.res).into_iter().filter(|&i| !transmits(i)).collect()
}

/// Appends the shadow pass: every caster drawn into every layer of the frame's maps, by
/// the rasterizer or, when the maps are rasterized by compute, the opaque ones by
/// compute (raster.rs) and the cut-out ones by the rasterizer after them.
pub fn pass<'a>(g: &mut graph::Frame<'a>, inp: FrameInputs<'a>) {
    let maps = &inp.frame.data.shadows;
    if maps.plan.layers == 0 {
        return;
    }
    let order = casters(&inp);
    let Some(cm) = maps.compute.as_ref() else {
        draw_casters(g, inp, order, false);
        return;
    };
    let (cut, opaque): (Vec<usize>, Vec<usize>) = order.into_iter().partition(|&i| CasterKey::of(inp.scene, &inp.scene.instances[i]).cutout);
    raster::passes(g, inp, maps, cm, &opaque);
    if !cut.is_empty() {
        draw_casters(g, inp, cut, true);
    }
}

/// Appends the rasterizer's pass of the casters `order` into every used layer: cleared
/// first, or with `load` drawn over what the compute rasterizer left there.
fn draw_casters<'a>(g: &mut graph::Frame<'a>, inp: FrameInputs<'a>, order: Vec<usize>, load: bool) {
    let maps = &inp.frame.data.shadows;
    let mut uses = vec![if load { Use::keep(&maps.image, vk::Access::DepthAttachment) } else { Use::overwrite(&maps.image, vk::Access::DepthAttachment) }];
    uses.extend(inp.posed(vk::Access::VertexInput));
    g.pass("shadows", uses, move |rec| {
        let r = inp.renderer;
        let frame = &inp.frame.data;
        let clear_unused = !load && maps.clear_unused.swap(false, std::sync::atomic::Ordering::Relaxed);
        for layer in 0..maps.plan.layers {
            // A cascade this frame does not need (cascade_count): never read, not drawn
            // (cleared on the maps' first frame alone: ShadowMaps::clear_unused).
            if maps.layers.get(layer as usize).is_some_and(|(l, _)| l.params[1] == UNUSED_LAYER_DEPTH) {
                if clear_unused {
                    rec.begin_rendering_depth_layer(&maps.image, layer, false);
                    rec.end_rendering();
                }
                continue;
            }
            rec.begin_rendering_depth_layer(&maps.image, layer, load);
            let mut bound: Option<CasterKey> = None;
            let culling = maps.layers.get(layer as usize);
            for &i in &order {
                let inst = &inp.scene.instances[i];
                let bounds = frame.instance_bounds.get(i).copied().flatten();
                if let (Some((l, reach)), Some(b)) = (culling, bounds) {
                    if !box_reaches(l, reach, b) {
                        continue;
                    }
                }
                let (Some(mesh), Some(&set), Some(m)) = (inp.res.meshes.get(inst.mesh), inp.res.material_sets.get(inst.material), inp.scene.materials.get(inst.material)) else {
                    continue;
                };
                let key = CasterKey::of(inp.scene, inst);
                let Some(pipeline) = r.shadow_pipelines.get(&key) else { continue };
                if bound != Some(key) {
                    rec.bind_graphics_pipeline(pipeline);
                    bound = Some(key);
                }
                let mut pc = gpu::MaterialPc { shadow_layer: layer, ..forward::material_pc(m) };
                if variant::MaterialState::of(m, None).alpha_mode == gpu::ALPHA_BLEND {
                    pc.alpha_cutoff = SHADOW_BLEND_CUTOFF;
                }
                let offset = (i as u64 * frame.stride) as u32;
                rec.bind_descriptor_set(raw::PipelineBindPoint::GRAPHICS, &r.shadow_layout, gpu::SET_FRAME, frame.set, &[offset]);
                if key.cutout {
                    rec.bind_descriptor_set(raw::PipelineBindPoint::GRAPHICS, &r.shadow_layout, gpu::SET_MATERIAL, set, &[]);
                }
                rec.push_constants(&r.shadow_layout, SHADOW_PUSH_STAGES, bytemuck::bytes_of(&pc));
                rec.bind_vertex_buffer(&mesh.vertices);
                let (indices, first, count) = caster_indices(mesh, culling.map(|(l, _)| l), inst, key);
                rec.bind_index_buffer(indices);
                rec.draw_indexed(count, first);
            }
            rec.end_rendering();
        }
        Ok(())
    });
}

/// The indices a caster of `key` is drawn with into `layer`: (buffer, first, count). An
/// orthographic layer (a cascade) of an opaque caster takes the coarsest level within
/// SHADOW_LOD_TEXELS of its texel (a cut-out one needs its texture coordinates, which
/// the levels' welding drops); anything else the mesh's own triangles.
pub fn caster_indices<'m>(mesh: &'m crate::render::resources::GpuMesh, layer: Option<&ShadowLayer>, inst: &crate::scene::Instance, key: CasterKey) -> (&'m Buffer, u32, u32) {
    let level = match (&mesh.shadow_indices, layer) {
        (Some(b), Some(l)) if !key.cutout && l.params[2] == 0.0 => lod::choose(&mesh.shadow_lods, l.params[0], inst.model_to_world).map(|lv| (b, lv)),
        _ => None,
    };
    match level {
        Some((b, lv)) => (b, lv.first, lv.count),
        None => (&mesh.indices, 0, mesh.index_count),
    }
}

/// The shadow pass's push constants (MaterialPc) reach both stages: the layer the
/// vertex stage projects into, the cutoff the fragment stage tests.
pub const SHADOW_PUSH_STAGES: raw::ShaderStageFlags = raw::ShaderStageFlags::from_raw(raw::ShaderStageFlags::VERTEX.as_raw() | raw::ShaderStageFlags::FRAGMENT.as_raw());

