//! The GPU probe: runs `glsl/brdf_probe.comp` over a grid of inputs and compares every
//! output with the f64 mirror in `crate::brdf`, function by function.

use crate::brdf::{self, ShadingModel, Surface};
use crate::render::Context;
use crate::vk::{Buffer, ComputePipeline, DescriptorPool, DescriptorSetLayout, LayoutBinding, PipelineLayout, ShaderModule, SpecConstants, Submitter};
use ash::vk as raw;
use glam::{DVec3, Vec3, Vec4};
use gpu_allocator::MemoryLocation;

/// brdf_probe.comp's bindings (set 0): the input records and the outputs, both storage
/// buffers; tests/reflect.rs checks the SPIR-V against them.
pub const BINDING_PROBE_INPUTS: u32 = 0;
pub const BINDING_PROBE_OUTPUTS: u32 = 1;

/// Outputs per record, in the order brdf_probe.comp writes them.
pub const PROBE_OUTPUTS: usize = 50;
/// The first model output: after the eight book/GGX terms and the three glTF parts.
const FIRST_MODEL_OUTPUT: usize = 11;
const WORKGROUP: u32 = 64;

/// One input record (std430, six vec4).
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ProbeIn {
    pub l: Vec4,
    pub v: Vec4,
    pub n: Vec4,
    pub albedo: Vec4,
    pub dots: Vec4,
    pub params: Vec4,
}

/// What each output is, for reports.
pub fn output_names() -> Vec<String> {
    let mut names: Vec<String> = [
        "D_Beckmann",
        "D_GGX",
        "F_Schlick",
        "G_CookTorranceBook",
        "V_SmithGGXCorrelated",
        "Fd_SimpleFresnel",
        "Fd_DisneyFrostbite",
        "CookTorrance_Book",
        "specular_brdf",
        "fresnel_mix.r",
        "conductor_fresnel.r",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for kind in ["shade_light", "shade_ambient"] {
        for m in ShadingModel::ALL {
            for c in ["r", "g", "b"] {
                names.push(format!("{kind}({}).{c}", m.name()));
            }
        }
    }
    for ms in ["multiscatter", "single scatter"] {
        for c in ["r", "g", "b"] {
            names.push(format!("ibl_standard({ms}).{c}"));
        }
    }
    for c in ["r", "g", "b"] {
        names.push(format!("standard_ms_extra.{c}"));
    }
    names
}

fn d(v: Vec3) -> DVec3 {
    v.as_dvec3()
}

/// The mirror's value of every output for one record, from the record's exact fp32 inputs.
pub fn mirror(p: &ProbeIn) -> [f64; PROBE_OUTPUTS] {
    let (nol, nov, noh, voh) = (p.dots.x as f64, p.dots.y as f64, p.dots.z as f64, p.dots.w as f64);
    let (loh, smooth, metallic, r) = (p.params.x as f64, p.params.y as f64, p.params.z as f64, p.params.w as f64);
    let (l, v, n) = (d(p.l.truncate()), d(p.v.truncate()), d(p.n.truncate()));
    let mut out = [0.0; PROBE_OUTPUTS];
    // 1 − N·H² as the shader computes it: in fp32.
    let one_minus = (1.0f32 - p.dots.z * p.dots.z) as f64;
    out[0] = brdf::D_Beckmann(noh, r);
    out[1] = brdf::D_GGX(noh, one_minus, r);
    out[2] = brdf::F_Schlick(smooth, voh);
    out[3] = brdf::G_CookTorranceBook(noh, nov, nol, voh);
    out[4] = brdf::V_SmithGGXCorrelated(nov, nol, r);
    out[5] = brdf::Fd_SimpleFresnel(nol, nov);
    out[6] = brdf::Fd_DisneyFrostbite(nol, nov, loh, r);
    out[7] = brdf::CookTorrance_Book(l, v, n, smooth);
    // As the shader: fp32 D * Vis clamped to fp32's max (never reached in f64).
    out[8] = brdf::specular_brdf(noh, one_minus, nov, nol, r);
    let albedo = d(p.albedo.truncate());
    out[9] = brdf::fresnel_mix(brdf::DIELECTRIC_IOR, albedo, DVec3::splat(smooth), voh).x;
    out[10] = brdf::conductor_fresnel(albedo, DVec3::splat(smooth), voh).x;
    let s = Surface { N: n, V: v, albedo, metallic, smoothness: smooth };
    let models = ShadingModel::ALL.len();
    for (m, model) in ShadingModel::ALL.iter().enumerate() {
        let c = brdf::shade_light(*model, &s, l, DVec3::splat(p.l.w as f64));
        let a = brdf::shade_ambient(*model, &s, DVec3::ONE);
        for k in 0..3 {
            out[FIRST_MODEL_OUTPUT + 3 * m + k] = c[k];
            out[FIRST_MODEL_OUTPUT + 3 * models + 3 * m + k] = a[k];
        }
    }
    let env = FIRST_MODEL_OUTPUT + 6 * models;
    let light = p.l.w as f64;
    // 0.5 * intensity as the shader computes it: in fp32.
    let half = (0.5f32 * p.l.w) as f64;
    for (k, ms) in [true, false].into_iter().enumerate() {
        let e = brdf::ibl::ibl_standard(albedo, metallic, DVec3::splat(light), DVec3::splat(half), (nol, nov), ms);
        for c in 0..3 {
            out[env + 3 * k + c] = e[c];
        }
    }
    // E = 0.5 + 0.5 N.L as the shader computes it: in fp32.
    let ess = (0.5f32 + 0.5f32 * p.dots.x) as f64;
    let ms = brdf::ibl::standard_ms_extra(&s, l, DVec3::splat(0.04), 1.0, ess) * p.l.w as f64;
    for c in 0..3 {
        out[env + 6 + c] = ms[c];
    }
    out
}

/// Dot-product values of the grid: both ends exactly, and points crowding toward 0 and
/// 1, where the models' singularities and cancellations live.
pub const GRID_DOTS: [f32; 11] = [0.0, 1e-3, 0.01, 0.05, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99, 1.0];
pub const GRID_SMOOTHNESS: [f32; 5] = [0.0, 0.25, 0.5, 0.75, 1.0];
pub const GRID_METALLIC: [f32; 3] = [0.0, 0.5, 1.0];
/// Roughness-like parameters: α of GGX, m of Beckmann (0.76 is the book's), r of Disney.
pub const GRID_ROUGHNESS: [f32; 5] = [0.01, 0.1, 0.3, 0.76, 1.0];

fn unit_from(cos: f32, phi: f32) -> Vec3 {
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    Vec3::new(sin * phi.cos(), sin * phi.sin(), cos)
}

/// The dense grid: every (N·L, N·V, N·H, V·H) of GRID_DOTS with each roughness, and the
/// smoothness/metallic values cycled through; vectors consistent with N·L, N·V and an
/// azimuth taken from the V·H index, plus the degenerate configurations.
pub fn grid() -> Vec<ProbeIn> {
    let mut out = Vec::new();
    let mut k = 0usize;
    for &nol in &GRID_DOTS {
        for &nov in &GRID_DOTS {
            for &noh in &GRID_DOTS {
                for (iv, &voh) in GRID_DOTS.iter().enumerate() {
                    for &r in &GRID_ROUGHNESS {
                        let smooth = GRID_SMOOTHNESS[k % GRID_SMOOTHNESS.len()];
                        let metallic = GRID_METALLIC[(k / GRID_SMOOTHNESS.len()) % GRID_METALLIC.len()];
                        k += 1;
                        let phi = iv as f32 * std::f32::consts::PI / 10.0;
                        let l = unit_from(nol, phi);
                        let v = unit_from(nov, 0.0);
                        let h = (l + v).normalize_or_zero();
                        out.push(ProbeIn {
                            l: l.extend(1.0),
                            v: v.extend(0.0),
                            n: Vec3::Z.extend(0.0),
                            albedo: Vec4::new(0.9, 0.5, 0.1, 0.0),
                            dots: Vec4::new(nol, nov, noh, voh),
                            params: Vec4::new(l.dot(h), smooth, metallic, r),
                        });
                    }
                }
            }
        }
    }
    out.extend(degenerate_cases());
    out
}

/// The configurations where a literal port goes wrong: L = −V, L = V = N, grazing eye,
/// light behind, a zero normal, non-unit vectors, material values outside [0,1],
/// extreme intensities.
pub fn degenerate_cases() -> Vec<ProbeIn> {
    let n = Vec3::Z;
    let v45 = Vec3::new(0.7071068, 0.0, 0.7071068);
    let mut cases = vec![
        (Vec3::new(-0.7071068, 0.0, -0.7071068), v45, n), // L = −V
        (n, n, n),                                         // L = V = N
        (v45, Vec3::X, n),                                 // eye on the horizon: N·V = 0
        (Vec3::X, v45, n),                                 // light on the horizon: N·L = 0
        (Vec3::new(0.0, 0.6, -0.8), v45, n),              // light behind the surface
        (v45, v45, Vec3::ZERO),                            // zero normal
        (v45 * 3.0, v45, n * 0.5),                         // non-unit L and N
        (Vec3::new(1.0, 0.0, 1e-5).normalize(), Vec3::new(-1.0, 0.0, 1e-5).normalize(), n), // grazing mirror
    ];
    cases.push((Vec3::new(0.3, 0.2, 0.9).normalize(), Vec3::new(-0.3, 0.1, 0.95).normalize(), n));
    let mut out = Vec::new();
    for (l, v, nn) in cases {
        for &(smooth, metallic) in &[(0.0f32, 0.0f32), (1.0, 1.0), (0.5, 0.5), (-0.5, 1.5), (1.5, -0.5)] {
            for &intensity in &[1e-6f32, 1.0, 1e6] {
                for albedo in [Vec3::ZERO, Vec3::ONE] {
                    let h = (l.normalize_or_zero() + v.normalize_or_zero()).normalize_or_zero();
                    let nu = nn.normalize_or_zero();
                    out.push(ProbeIn {
                        l: l.extend(intensity),
                        v: v.extend(0.0),
                        n: nn.extend(0.0),
                        albedo: albedo.extend(0.0),
                        dots: Vec4::new(nu.dot(l), nu.dot(v), nu.dot(h), v.dot(h)),
                        params: Vec4::new(l.dot(h), smooth, metallic, 0.5),
                    });
                }
            }
        }
    }
    out
}

/// Runs the probe shader over `inputs` and returns PROBE_OUTPUTS floats per record.
/// `precision` picks the probe compiled with fp32 or fp16 shading arithmetic.
pub fn run_gpu(ctx: &Context, inputs: &[ProbeIn], precision: crate::render::Precision) -> Result<Vec<f32>, crate::render::Error> {
    let device = &ctx.device;
    precision.check(&device.info)?;
    let name = precision.shader_name("brdf_probe.comp");
    let spv = crate::shaders::get(&name).ok_or_else(|| crate::render::Error::MissingShader(name.clone()))?;
    let module = ShaderModule::new(device, &name, spv)?;
    let cs = raw::ShaderStageFlags::COMPUTE;
    let set_layout = DescriptorSetLayout::new(
        device,
        &[
            LayoutBinding { binding: BINDING_PROBE_INPUTS, ty: raw::DescriptorType::STORAGE_BUFFER, stages: cs },
            LayoutBinding { binding: BINDING_PROBE_OUTPUTS, ty: raw::DescriptorType::STORAGE_BUFFER, stages: cs },
        ],
    )?;
    let layout = PipelineLayout::new(device, &[&set_layout], 4, cs)?;
    let pipeline = ComputePipeline::new(device, &module, &SpecConstants::default(), &layout)?;
    let input = Buffer::with_data(device, "probe inputs", raw::BufferUsageFlags::STORAGE_BUFFER, bytemuck::cast_slice(inputs))?;
    let out_bytes = (inputs.len() * PROBE_OUTPUTS * 4) as u64;
    let output = Buffer::new(device, "probe outputs", out_bytes, raw::BufferUsageFlags::STORAGE_BUFFER, MemoryLocation::GpuToCpu)?;
    let pool = DescriptorPool::new(device, 1, 2)?;
    let set = pool.allocate(&set_layout)?;
    pool.write_buffer(set, BINDING_PROBE_INPUTS, raw::DescriptorType::STORAGE_BUFFER, &input, input.size);
    pool.write_buffer(set, BINDING_PROBE_OUTPUTS, raw::DescriptorType::STORAGE_BUFFER, &output, out_bytes);
    let mut submitter = Submitter::new(device)?;
    let count = inputs.len() as u32;
    submitter.run(|rec| {
        rec.access_buffer(&output, crate::vk::Access::ComputeStorageWrite);
        rec.bind_compute_pipeline(&pipeline);
        rec.bind_descriptor_set(raw::PipelineBindPoint::COMPUTE, &layout, 0, set, &[]);
        rec.push_constants(&layout, cs, &count.to_ne_bytes());
        rec.dispatch(count.div_ceil(WORKGROUP), 1, 1);
        rec.access_buffer(&output, crate::vk::Access::HostRead);
        Ok(())
    })?;
    let bytes = output.mapped()?;
    Ok(bytemuck::cast_slice::<u8, f32>(&bytes[..out_bytes as usize]).to_vec())
}

/// Error statistics of one output.
#[derive(Clone, Debug, Default)]
pub struct ErrorStats {
    pub name: String,
    pub max_abs: f64,
    pub max_rel: f64,
    /// Records whose GPU value is NaN or infinite.
    pub non_finite: usize,
    /// The record with the largest error among those outside the bound.
    /// Records outside the bound (relative above `REL_FLOOR`, absolute below it).
    pub violations: usize,
    pub worst_record: Option<usize>,
    /// Records where the input-rounding spread exceeds the plain bound (ill-conditioned).
    pub ill_conditioned: usize,
    /// Median and 99th percentile of the relative error over the records judged
    /// relatively (|f64| > REL_FLOOR): the typical error, where max_rel is the worst.
    pub median_rel: f64,
    pub p99_rel: f64,
}

/// Values whose mirror magnitude exceeds this are judged relatively, smaller ones absolutely.
pub const REL_FLOOR: f64 = 1e-3;
/// fp32 has a 2^-24 ≈ 6e-8 unit round-off; a chain of tens of operations with
/// cancellation-free arithmetic stays well inside 1e-4 relative.
pub const MAX_REL: f64 = 1e-4;
/// Below REL_FLOOR: 1e-6 absolute, a thousandth of the floor.
pub const MAX_ABS: f64 = 1e-6;

/// fp32 unit round-off, 2^-24.
pub const UNIT_ROUNDOFF: f64 = f32::EPSILON as f64 / 2.0;
/// The shader normalizes L, V and N in fp32, which moves each by up to about one unit
/// round-off per component: the mirror is re-evaluated with L and V turned by this
/// many round-offs in two perpendicular directions each.
const ROUNDING_TURN_ULPS: f64 = 4.0;
/// The spread of those re-evaluations is a first-order estimate of what fp32 rounding
/// of the inputs can do; this margin covers the curvature it misses.
const ROUNDING_SPREAD_MARGIN: f64 = 2.0;

fn turned(v: Vec4, axis: DVec3, angle: f64) -> Vec4 {
    let dv = d(v.truncate());
    let len = dv.length();
    if len == 0.0 {
        return v;
    }
    let u = dv / len;
    let a = (axis - u * axis.dot(u)).normalize_or_zero();
    ((u * angle.cos() + a * angle.sin()) * len).as_vec3().extend(v.w)
}

/// How much the mirror's outputs move when L and V are turned by a few fp32 round-offs:
/// where the model is ill-conditioned (L ≈ −V makes H = normalize(L+V) lose most of its
/// digits: the grazing mirror configuration) no fp32 evaluation can do better.
pub fn rounding_spread(p: &ProbeIn) -> [f64; PROBE_OUTPUTS] {
    let base = mirror(p);
    let mut spread = [0.0f64; PROBE_OUTPUTS];
    let angle = ROUNDING_TURN_ULPS * UNIT_ROUNDOFF;
    for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
        for which in 0..2 {
            let mut q = *p;
            if which == 0 {
                q.l = turned(p.l, axis, angle);
            } else {
                q.v = turned(p.v, axis, angle);
            }
            // Only the vector inputs move; the scalar terms read `dots` and `params`.
            for (s, (a, b)) in spread.iter_mut().zip(mirror(&q).iter().zip(base.iter())) {
                *s = s.max((a - b).abs());
            }
        }
    }
    // The rounding of normalize() also changes the lengths of l and v by about ε, which
    // moves l + v along l and v themselves: a turn cannot show that, and the mirror's own
    // normalization would undo a scaled input. So the corrected BRDF (which takes l and
    // v as given) is evaluated with each scaled by 1 ± a few round-offs.
    let (n, l, v) = (d(p.n.truncate()).normalize_or_zero(), d(p.l.truncate()).normalize_or_zero(), d(p.v.truncate()).normalize_or_zero());
    let nol = n.dot(l);
    if nol > 0.0 {
        let albedo = d(p.albedo.truncate());
        let (metallic, smooth) = (p.params.z as f64, p.params.y as f64);
        for model in [ShadingModel::Standard, ShadingModel::Frostbite] {
            let eval = |l: DVec3, v: DVec3| brdf::brdf_corrected(model, n, l, v, albedo, metallic, smooth) * nol * p.l.w as f64;
            let centre = eval(l, v);
            let k = FIRST_MODEL_OUTPUT + 3 * model.id() as usize;
            for (sl, sv) in [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
                let f = eval(l * (1.0 + sl * angle), v * (1.0 + sv * angle));
                for c in 0..3 {
                    spread[k + c] = spread[k + c].max((f[c] - centre[c]).abs());
                }
            }
        }
        // The multi-scatter extra takes the same normalized l and v.
        let ess = (0.5f32 + 0.5f32 * p.dots.x) as f64;
        let eval = |l: DVec3, v: DVec3| brdf::ibl::standard_ms_extra_lv(n, l, v, albedo, metallic, smooth, DVec3::splat(0.04), 1.0, ess) * p.l.w as f64;
        let centre = eval(l, v);
        let k = FIRST_MODEL_OUTPUT + 6 * ShadingModel::ALL.len() + 6;
        for (sl, sv) in [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
            let f = eval(l * (1.0 + sl * angle), v * (1.0 + sv * angle));
            for c in 0..3 {
                spread[k + c] = spread[k + c].max((f[c] - centre[c]).abs());
            }
        }
    }
    spread
}

/// Compares GPU outputs with the mirror, per output: an error passes when it is within
/// MAX_REL (or MAX_ABS below REL_FLOOR) plus the input-rounding spread.
pub fn compare(inputs: &[ProbeIn], gpu: &[f32]) -> Vec<ErrorStats> {
    let names = output_names();
    let mut stats: Vec<ErrorStats> = names.into_iter().map(|name| ErrorStats { name, ..Default::default() }).collect();
    let mut rels: Vec<Vec<f64>> = vec![Vec::new(); stats.len()];
    for (i, p) in inputs.iter().enumerate() {
        let want = mirror(p);
        let spread = rounding_spread(p);
        for (k, st) in stats.iter_mut().enumerate() {
            let slack = ROUNDING_SPREAD_MARGIN * spread[k];
            let got = gpu[i * PROBE_OUTPUTS + k] as f64;
            let w = want[k];
            if !got.is_finite() {
                st.non_finite += 1;
                st.worst_record.get_or_insert(i);
                continue;
            }
            let abs = (got - w).abs();
            let (bad, worst) = if w.abs() > REL_FLOOR {
                let rel = abs / w.abs();
                rels[k].push(rel);
                let worst = rel > st.max_rel;
                st.max_rel = st.max_rel.max(rel);
                (abs > MAX_REL * w.abs() + slack, worst)
            } else {
                let worst = abs > st.max_abs;
                st.max_abs = st.max_abs.max(abs);
                (abs > MAX_ABS + slack, worst)
            };
            // Counted in the relative regime only: below REL_FLOOR the absolute bound is
            // not scaled by the light's intensity, so any spread would count there.
            if w.abs() > REL_FLOOR && slack > MAX_REL * w.abs() {
                st.ill_conditioned += 1;
            }
            if bad {
                if worst || st.worst_record.is_none() {
                    st.worst_record = Some(i);
                }
                st.violations += 1;
            }
        }
    }
    for (st, r) in stats.iter_mut().zip(rels.iter_mut()) {
        r.sort_by(f64::total_cmp);
        let at = |q: f64| r.get(((r.len() as f64 - 1.0) * q).round() as usize).copied().unwrap_or(0.0);
        st.median_rel = at(0.5);
        st.p99_rel = at(0.99);
    }
    stats
}
