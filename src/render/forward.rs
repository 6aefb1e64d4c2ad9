//! The forward pass: the scene's draws in order (`draw_order`), each with its
//! specialized pipeline (`record_draws`, which the G-buffer and visibility passes share),
//! shading every fragment into the colour target (resolved under MSAA).

use super::{gpu, graph, ibl, variant, Error, FrameData, FrameInputs, PipelineKey, Renderer, Result, SceneResources, TargetImages, Use, VariantKey};
use crate::scene::Scene;
use crate::vk;
use ash::vk as raw;

/// The instances a frame draws, in the order drawn: opaque and masked ones in scene order,
/// then the late ones (`draw_lists`). The visibility buffer's draw table
/// (render/compute/visbuf.rs) lists the same draws in this order.
pub fn draw_order(key: VariantKey, scene: &Scene, res: &SceneResources) -> Vec<usize> {
    let (mut order, late) = draw_lists(key, scene, res);
    order.extend(late);
    order
}

/// The instances a frame draws, in two lists: opaque and masked ones in scene order, then
/// the late ones (`MaterialState::late`: glTF alphaMode BLEND, and on the forward path
/// transmissive ones) back to front: by the view depth of their bounding box centre,
/// farthest first, the usual per-object approximation of the order "over" needs.
/// Instances without a mesh, material or triangles are left out.
pub fn draw_lists(key: VariantKey, scene: &Scene, res: &SceneResources) -> (Vec<usize>, Vec<usize>) {
    let late = |inst: &crate::scene::Instance| scene.materials.get(inst.material).is_some_and(|m| variant::MaterialState::of(m, None).late(key.path));
    let drawn = |i: &usize| {
        let inst = &scene.instances[*i];
        res.meshes.get(inst.mesh).is_some_and(|m| m.index_count > 0) && res.material_sets.get(inst.material).is_some() && scene.materials.get(inst.material).is_some()
    };
    let order: Vec<usize> = (0..scene.instances.len()).filter(drawn).filter(|&i| !late(&scene.instances[i])).collect();
    let mut sorted: Vec<(f32, usize)> = (0..scene.instances.len())
        .filter(drawn)
        .filter(|&i| late(&scene.instances[i]))
        .map(|i| {
            let inst = &scene.instances[i];
            let centre = res.meshes.get(inst.mesh).map_or(glam::Vec3::ZERO, |m| m.centre);
            let view = scene.camera.world_to_view().transform_point3(inst.model_to_world.transform_point3(centre));
            // Right-handed view space looks down -Z: the farthest has the most negative z.
            (view.z, i)
        })
        .collect();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    (order, sorted.into_iter().map(|(_, i)| i).collect())
}

/// Records the forward pass of `scene` into the current rendering scope (or the
/// G-buffer or visibility pass: the same draws). Each instance is drawn with its
/// specialized pipeline when one was prepared, else the all-features one.
pub fn record_draws(rec: &mut vk::CommandRecorder, renderer: &Renderer, key: VariantKey, frame: &FrameData, scene: &Scene, res: &SceneResources, env: &ibl::GpuEnvironment) -> Result<()> {
    record_draw_list(rec, renderer, key, frame, scene, res, env, &draw_order(key, scene, res))
}

/// `record_draws` of the instances `order` lists, in that order.
#[allow(clippy::too_many_arguments)] // the draw's whole context, as record_draws has it
pub fn record_draw_list(rec: &mut vk::CommandRecorder, renderer: &Renderer, key: VariantKey, frame: &FrameData, scene: &Scene, res: &SceneResources, env: &ibl::GpuEnvironment, order: &[usize]) -> Result<()> {
    rec.bind_descriptor_set(raw::PipelineBindPoint::GRAPHICS, &renderer.pipeline_layout, gpu::SET_ENV, env.set, &[]);
    let mut bound: Option<PipelineKey> = None;
    // Global triangle ids: each draw's first is the triangles of the draws before it.
    let mut triangle_base = 0u32;
    for &i in order {
        let inst = &scene.instances[i];
        let (Some(mesh), Some(&set), Some(m)) = (res.meshes.get(inst.mesh), res.material_sets.get(inst.material), scene.materials.get(inst.material)) else {
            continue;
        };
        if mesh.index_count == 0 {
            continue;
        }
        let Some(special) = Renderer::specialized_key(key, scene, inst) else { continue };
        let (pk, pipeline) = match renderer.pipelines.get(&special) {
            Some(p) => (special, p),
            None => {
                let generic = Renderer::generic_key(key, scene, inst);
                (generic, renderer.pipelines.get(&generic).ok_or_else(|| Error::Unsupported(format!("no pipeline prepared for {}", special.describe())))?)
            }
        };
        if bound != Some(pk) {
            rec.bind_graphics_pipeline(pipeline);
            bound = Some(pk);
        }
        let pc = gpu::MaterialPc { triangle_base, material_index: inst.material as u32, ..material_pc(m) };
        triangle_base = triangle_base.wrapping_add(mesh.index_count / 3);
        let offset = (i as u64 * frame.stride) as u32;
        rec.bind_descriptor_set(raw::PipelineBindPoint::GRAPHICS, &renderer.pipeline_layout, gpu::SET_FRAME, frame.set, &[offset]);
        rec.bind_descriptor_set(raw::PipelineBindPoint::GRAPHICS, &renderer.pipeline_layout, gpu::SET_MATERIAL, set, &[]);
        rec.push_constants(&renderer.pipeline_layout, gpu::PUSH_STAGES, bytemuck::bytes_of(&pc));
        rec.bind_vertex_buffer(&mesh.vertices);
        if pk.material.state.vertex_color {
            if let Some(colors) = &mesh.colors {
                rec.bind_vertex_buffer_at(gpu::VERTEX_COLOR_BINDING, colors);
            }
        }
        if pk.material.state.uv1 {
            if let Some(uv1) = &mesh.uv1 {
                rec.bind_vertex_buffer_at(gpu::UV1_BINDING, uv1);
            }
        }
        rec.bind_index_buffer(&mesh.indices);
        rec.draw_indexed(mesh.index_count, 0);
    }
    Ok(())
}

/// The push constants of material `m` (the draw's triangle base and the material's index
/// left 0 for the caller).
pub fn material_pc(m: &crate::scene::Material) -> gpu::MaterialPc {
    let e = m.emissive_factor;
    let cutoff = match m.alpha_mode {
        crate::scene::AlphaMode::Mask { cutoff } => cutoff,
        _ => 0.0,
    };
    gpu::MaterialPc {
        albedo_factor: m.albedo_factor,
        emissive_occlusion: [e[0], e[1], e[2], m.occlusion_strength],
        metallic_factor: m.metallic_factor,
        smoothness_factor: m.smoothness_factor,
        normal_scale: m.normal_scale,
        flags: if m.normal.is_some() { gpu::MATERIAL_HAS_NORMAL_MAP } else { 0 },
        alpha_cutoff: cutoff,
        triangle_base: 0,
        material_index: 0,
        shadow_layer: 0,
    }
}

/// Background colour of every frame (linear, alpha 0 marks uncovered pixels).
pub const CLEAR_COLOR: [f32; 4] = [0.0, 0.0, 0.0, 0.0];

/// Appends the forward pass: the scene drawn and shaded into `targets`. With transmissive
/// surfaces to draw (and the frame's screen copy made for them), two passes: the opaque
/// and masked draws, the copy of their frame (render/transmission.rs), then the late
/// draws over it.
pub fn pass<'a>(graph: &mut graph::Frame<'a>, inp: FrameInputs<'a>, targets: TargetImages<'a>) {
    let reads = |uses: &mut Vec<Use<'a>>| {
        uses.extend(inp.env.images().map(|i| Use::keep(i, vk::Access::FragmentSampled)));
        uses.extend(inp.frame.data.clusters_read(vk::Access::FragmentStorageRead));
        uses.extend(inp.frame.data.shadows.read(vk::Access::FragmentSampled));
        uses.push(inp.frame.data.ao.read(vk::Access::FragmentSampled));
        // mesh.frag names the copy whether or not a pipeline transmits (the validation
        // layer asks for its layout at every draw): the stand-in, or in the opaque half the
        // last frame's copy, is declared read too.
        uses.push(inp.frame.data.screen.read(vk::Access::FragmentSampled));
    };
    let mut uses = vec![Use::overwrite(targets.depth, vk::Access::DepthAttachment), Use::overwrite(targets.color, vk::Access::ColorAttachment)];
    if let Some(ms) = targets.color_ms {
        uses.push(Use::overwrite(ms, vk::Access::ColorAttachment));
    }
    reads(&mut uses);
    uses.extend(inp.posed(vk::Access::VertexInput));
    let screen = &inp.frame.data.screen;
    let (opaque, late) = draw_lists(inp.key, inp.scene, inp.res);
    let transmits = |&i: &usize| inp.scene.materials.get(inp.scene.instances[i].material).is_some_and(|m| m.has_transmission());
    if !(screen.active() && late.iter().any(transmits)) {
        graph.pass("forward", uses, move |rec| {
            match targets.color_ms {
                None => rec.begin_rendering(targets.color, CLEAR_COLOR, Some(targets.depth)),
                // The resolve writes `color` at COLOR_ATTACHMENT_OUTPUT, as a plain pass would.
                Some(ms) => rec.begin_rendering_resolved(ms, Some(targets.color), CLEAR_COLOR, Some(targets.depth)),
            }
            record_draws(rec, inp.renderer, inp.key, &inp.frame.data, inp.scene, inp.res, inp.env)?;
            rec.end_rendering();
            Ok(())
        });
        return;
    }
    let (attachment, resolve) = match targets.color_ms {
        None => (targets.color, None),
        Some(ms) => (ms, Some(targets.color)),
    };
    graph.pass("forward opaque", uses, move |rec| {
        rec.begin_rendering_part(attachment, resolve, CLEAR_COLOR, targets.depth, true);
        record_draw_list(rec, inp.renderer, inp.key, &inp.frame.data, inp.scene, inp.res, inp.env, &opaque)?;
        rec.end_rendering();
        Ok(())
    });
    screen.passes(graph, targets.color);
    let mut uses = vec![Use::keep(targets.depth, vk::Access::DepthAttachment), Use::keep(targets.color, vk::Access::ColorAttachment)];
    if let Some(ms) = targets.color_ms {
        uses.push(Use::keep(ms, vk::Access::ColorAttachment));
    }
    reads(&mut uses);
    uses.extend(inp.posed(vk::Access::VertexInput));
    graph.pass("forward transmissive", uses, move |rec| {
        rec.begin_rendering_part(attachment, resolve, CLEAR_COLOR, targets.depth, false);
        record_draw_list(rec, inp.renderer, inp.key, &inp.frame.data, inp.scene, inp.res, inp.env, &late)?;
        rec.end_rendering();
        Ok(())
    });
}
