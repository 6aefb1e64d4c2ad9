// The shading inputs of one fragment: the material's maps sampled at the interpolants,
// the normal map applied, the view vector, emission and ambient occlusion — all that
// shading needs before the light loop. Shared by the forward pass (mesh.frag, which
// shades them at once) and the compute path's G-buffer pass (gbuffer.frag, which stores
// them for shade.glsl), so both paths start from the same fp32 values.
#ifndef KAGAMI_SURFACE_GLSL
#define KAGAMI_SURFACE_GLSL

#include "bindings.glsl"
#include "brdf.glsl"
#include "layers.glsl"
#include "specialization.glsl"

// Every texture and sampler of the material set (g_albedo with g_sampler, g_normalMap
// with g_normalSampler, ...), declared from the table of material features.
#include "material_textures.glsl"

#ifndef KAGAMI_SURFACE_COMPUTE
// centroid: under MSAA a pixel on a silhouette is shaded once, at its centre even when
// only other samples are covered; centroid moves that point inside the triangle, so the
// normal is not extrapolated past the silhouette (grazing N·V < 0). Without MSAA the
// one sample is the centre and nothing changes.
layout(location = 0) centroid in vec3 inWorldPos;
layout(location = 1) centroid in vec3 inNormal;
layout(location = 2) centroid in vec2 inUv;
layout(location = 3) centroid in vec3 inTangent;
layout(location = 4) centroid in vec3 inBinormal;
#ifdef KAGAMI_VERTEX_COLOR
layout(location = 5) centroid in vec4 inColor;
#endif
#ifdef KAGAMI_TEXCOORD1
layout(location = 6) centroid in vec2 inUv1;
#endif
#endif

// What mesh.vert hands on, at the shaded point: the rasterizer's interpolants in a
// fragment stage (fragment_interpolants), or the visibility buffer's reconstruction
// from the triangle's vertices in its compute shading pass (visbuf.glsl), which defines
// KAGAMI_SURFACE_COMPUTE and fills the UV derivatives that a compute stage has no
// implicit form of.
struct Interpolants {
    vec3 worldPos;
    vec3 normal;
    vec2 uv;
    vec3 tangent;
    vec3 binormal;
    // glTF COLOR_0 (read only where the mesh has one: the .vcolor shaders, or the
    // visibility buffer's draws with a colour stream; else white).
    vec4 color;
    // TEXCOORD_1 (the .uv1 shaders, or the visibility buffer's draws with the stream;
    // else TEXCOORD_0, which a texture of texCoord 1 then reads as forward's uv does).
    vec2 uv1;
    bool frontFacing;
#ifdef KAGAMI_SURFACE_COMPUTE
    // d/dx and d/dy (one pixel) of uv and uv1: textureGrad's arguments.
    vec2 uvDx;
    vec2 uvDy;
    vec2 uv1Dx;
    vec2 uv1Dy;
#endif
};

// Whether shading reads Interpolants.color and .uv1: always in the compute pass (their
// stand-ins white and TEXCOORD_0 leave the result exactly as without), in a fragment
// stage only in the variants that have the interpolant.
#if defined(KAGAMI_VERTEX_COLOR) || defined(KAGAMI_SURFACE_COMPUTE)
#define SURFACE_HAS_COLOR 1
#endif
#if defined(KAGAMI_TEXCOORD1) || defined(KAGAMI_SURFACE_COMPUTE)
#define SURFACE_HAS_UV1 1
#endif

#ifndef KAGAMI_SURFACE_COMPUTE
Interpolants fragment_interpolants() {
    Interpolants v;
    v.worldPos = inWorldPos;
    v.normal = inNormal;
    v.uv = inUv;
    v.tangent = inTangent;
    v.binormal = inBinormal;
#ifdef KAGAMI_VERTEX_COLOR
    v.color = inColor;
#else
    v.color = vec4(1.0);
#endif
#ifdef KAGAMI_TEXCOORD1
    v.uv1 = inUv1;
#else
    v.uv1 = inUv;
#endif
    v.frontFacing = gl_FrontFacing;
    return v;
}
#endif

// Squared length under which a vector counts as zero and cannot be normalized: far
// below any real interpolated normal (|n|^2 ~ 1), far above fp32 denormals.
const float MIN_LENGTH_SQ = 1e-12;

vec3 safe_normalize(vec3 v, vec3 fallback) {
    float l2 = dot(v, v);
    return l2 > MIN_LENGTH_SQ ? v * inversesqrt(l2) : fallback;
}

// What the light loop shades, and the two terms added after it.
struct ShadingInputs {
    Surface s;
    // Emission (standard and frostbite only; zero for the book's models, which have none).
    vec3 emissive;
    // Factor on the ambient term: glTF occlusion blended by its strength (standard/frostbite with
    // an occlusion map only; exactly 1 otherwise, which leaves the ambient unchanged).
    float occlusion;
    // The base colour's alpha (factor x texture x vertex colour): glTF alphaMode's input.
    float alpha;
    // KHR_materials_clearcoat (HAS_CLEARCOAT): intensity, perceptual roughness, and the
    // coat's normal (its own map, else the geometric normal: the base's map does not
    // reach the coat).
    float clearcoat;
    float clearcoatRoughness;
    vec3 clearcoatN;
    // KHR_materials_sheen (HAS_SHEEN): colour and perceptual roughness.
    vec3 sheenColor;
    float sheenRoughness;
    // KHR_materials_transmission (HAS_TRANSMISSION): the factor times the texture's R;
    // KHR_materials_volume's thickness, its factor times the texture's G (model units;
    // 0: thin-walled).
    float transmission;
    float thickness;
    // KHR_materials_anisotropy (HAS_ANISOTROPY): the strength (0: isotropic) and the unit
    // direction the lobe stretches along, in the plane of N.
    float anisotropy;
    vec3 anisotropyT;
    // KHR_materials_iridescence (HAS_IRIDESCENCE): the film's weight and thickness (nm).
    float iridescence;
    float iridescenceThickness;
    // KHR_materials_diffuse_transmission (HAS_DIFFUSE_TRANSMISSION): the factor times the
    // texture's A, and the colour factor times the texture's RGB.
    float diffuseTransmission;
    vec3 diffuseTransmissionColor;
};

// Whether texture `k` (TEX_*) reads TEXCOORD_1.
bool tex_reads_uv1(int k) {
#ifdef SURFACE_HAS_UV1
    return (materialUb.texCoord.x & (1u << uint(k))) != 0u;
#else
    return false;
#endif
}

// The UV texture `k` is read at: its texCoord set, through its transform.
vec2 tex_uv(int k, Interpolants v) {
    vec2 uv = v.uv;
    if (tex_reads_uv1(k)) {
        uv = v.uv1;
    }
    if (HAS_TEXTURE_TRANSFORM) {
        vec3 h = vec3(uv, 1.0);
        uv = vec2(dot(materialUb.uvTransform[2 * k].xyz, h), dot(materialUb.uvTransform[2 * k + 1].xyz, h));
    }
    return uv;
}

#ifdef KAGAMI_SURFACE_COMPUTE
// tex_uv's derivative along x (`alongX`) or y: the UV set's, through the transform's
// linear part (its offset does not move with the pixel).
vec2 tex_duv(int k, Interpolants v, bool alongX) {
    vec2 d = tex_reads_uv1(k) ? (alongX ? v.uv1Dx : v.uv1Dy) : (alongX ? v.uvDx : v.uvDy);
    if (HAS_TEXTURE_TRANSFORM) {
        d = vec2(dot(materialUb.uvTransform[2 * k].xy, d), dot(materialUb.uvTransform[2 * k + 1].xy, d));
    }
    return d;
}
// Texture `k` through `t` and `s` at Interpolants `v` (in scope where it is used): with
// the analytic derivatives in the compute pass, the implicit ones in a fragment stage.
#define SAMPLE_MAP(t, s, k) textureGrad(sampler2D(t, s), tex_uv(k, v), tex_duv(k, v, true), tex_duv(k, v, false))
#else
#define SAMPLE_MAP(t, s, k) texture(sampler2D(t, s), tex_uv(k, v))
#endif

ShadingInputs shading_inputs(Interpolants v) {
    vec3 geomN = safe_normalize(v.normal, vec3(0.0, 0.0, 1.0));
    vec3 tangent = v.tangent;
    vec3 binormal = v.binormal;
    // glTF doubleSided: a back face is shaded as the front of a surface facing the other
    // way, its whole normal frame flipped (so a normal map bumps the same way on both).
    if (DOUBLE_SIDED && !v.frontFacing) {
        geomN = -geomN;
        tangent = -tangent;
        binormal = -binormal;
    }
    vec4 albedo = materialPc.albedoFactor;
    if (HAS_ALBEDO_MAP) {
        albedo *= SAMPLE_MAP(g_albedo, g_sampler, TEX_ALBEDO);
    }
#ifdef SURFACE_HAS_COLOR
    // glTF COLOR_0 multiplies the base colour (and its alpha).
    albedo *= v.color;
#endif

    vec3 N = geomN;
    float metallic = 0.0;
    float smoothness = 0.0;
    if (SHADING_MODEL != SHADING_LAMBERT) {
        // The samples' tangent-space normal map: (tex - 0.5) * 2 in the tangent frame.
        if (HAS_NORMAL_MAP && (materialPc.flags & MATERIAL_HAS_NORMAL_MAP) != 0u) {
            vec3 t = SAMPLE_MAP(g_normalMap, g_normalSampler, TEX_NORMAL).xyz;
            vec3 local = (t - 0.5) * 2.0;
            local.xy *= materialPc.normalScale;
            N = safe_normalize(tangent * local.x + binormal * local.y + geomN * local.z, geomN);
        }
        if (HAS_METALLIC_SMOOTH_MAP) {
            vec4 ms = SAMPLE_MAP(g_metallicSmoothMap, g_metallicSmoothSampler, TEX_METALLIC_SMOOTH);
            metallic = ms.r * materialPc.metallicFactor;
            smoothness = ms.a * materialPc.smoothnessFactor;
        } else {
            // No map: the factors are the values (glTF's factors without a texture,
            // exactly; 0 and 0 for a book material without a specular map).
            metallic = materialPc.metallicFactor;
            smoothness = materialPc.smoothnessFactor;
        }
    }

    ShadingInputs si;
    // real3/real: the shading precision's types (brdf.glsl); a no-op in fp32.
    si.s.N = real3(N);
    si.s.V = real3(safe_normalize(lightCb.eyePosition.xyz - v.worldPos, N));
    si.s.albedo = real3(albedo.rgb);
    si.s.metallic = real(metallic);
    si.s.smoothness = real(smoothness);
    si.emissive = vec3(0.0);
    si.occlusion = 1.0;
    si.alpha = albedo.a;
    si.clearcoat = 0.0;
    si.clearcoatRoughness = 0.0;
    si.clearcoatN = geomN;
    si.sheenColor = vec3(0.0);
    si.sheenRoughness = 0.0;
    if (HAS_SHEEN) {
        si.sheenColor = MATERIAL_SHEEN.rgb * SAMPLE_MAP(g_sheenColorMap, g_sheenColorSampler, TEX_SHEEN_COLOR).rgb;
        si.sheenRoughness = MATERIAL_SHEEN.a * SAMPLE_MAP(g_sheenRoughnessMap, g_sheenRoughnessSampler, TEX_SHEEN_ROUGHNESS).a;
    }
    si.anisotropy = 0.0;
    si.anisotropyT = tangent;
    if (HAS_ANISOTROPY) {
        // The direction and strength (layers.glsl anisotropy_direction); the texture is
        // read only when the material has one (MATERIAL_ANISOTROPY.w).
        bool textured = MATERIAL_ANISOTROPY.w > 0.0;
        vec3 texel = vec3(0.0);
        if (textured) {
            texel = SAMPLE_MAP(g_anisotropyMap, g_anisotropySampler, TEX_ANISOTROPY).rgb;
        }
        si.anisotropy = anisotropy_direction(MATERIAL_ANISOTROPY, textured, texel, N, tangent, binormal, si.anisotropyT);
    }
    si.iridescence = 0.0;
    si.iridescenceThickness = 0.0;
    if (HAS_IRIDESCENCE) {
        si.iridescence = clamp(MATERIAL_IRIDESCENCE.x * SAMPLE_MAP(g_iridescenceMap, g_iridescenceSampler, TEX_IRIDESCENCE).r, 0.0, 1.0);
        // A negative maximum: no thickness texture, the maximum is the thickness.
        float hi = abs(MATERIAL_IRIDESCENCE.w);
        si.iridescenceThickness = hi;
        if (MATERIAL_IRIDESCENCE.w > 0.0) {
            si.iridescenceThickness = mix(MATERIAL_IRIDESCENCE.z, hi, SAMPLE_MAP(g_iridescenceThicknessMap, g_iridescenceThicknessSampler, TEX_IRIDESCENCE_THICKNESS).g);
        }
    }
    si.diffuseTransmission = 0.0;
    si.diffuseTransmissionColor = vec3(1.0);
    if (HAS_DIFFUSE_TRANSMISSION) {
        si.diffuseTransmission = clamp(MATERIAL_DIFFUSE_TRANSMISSION.x * SAMPLE_MAP(g_diffuseTransmissionMap, g_diffuseTransmissionSampler, TEX_DIFFUSE_TRANSMISSION).a, 0.0, 1.0);
        si.diffuseTransmissionColor = clamp(MATERIAL_DIFFUSE_TRANSMISSION.yzw * SAMPLE_MAP(g_diffuseTransmissionColorMap, g_diffuseTransmissionColorSampler, TEX_DIFFUSE_TRANSMISSION_COLOR).rgb, vec3(0.0), vec3(1.0));
    }
    si.transmission = 0.0;
    si.thickness = 0.0;
    if (HAS_TRANSMISSION) {
        si.transmission = clamp(MATERIAL_TRANSMISSION.x * SAMPLE_MAP(g_transmissionMap, g_transmissionSampler, TEX_TRANSMISSION).r, 0.0, 1.0);
        si.thickness = MATERIAL_TRANSMISSION.y * SAMPLE_MAP(g_thicknessMap, g_thicknessSampler, TEX_THICKNESS).g;
    }
    if (HAS_CLEARCOAT) {
        si.clearcoat = MATERIAL_CLEARCOAT.x * SAMPLE_MAP(g_clearcoatMap, g_clearcoatSampler, TEX_CLEARCOAT).r;
        si.clearcoatRoughness = MATERIAL_CLEARCOAT.y * SAMPLE_MAP(g_clearcoatRoughnessMap, g_clearcoatRoughnessSampler, TEX_CLEARCOAT_ROUGHNESS).g;
        if (MATERIAL_CLEARCOAT.w > 0.0) {
            vec3 local = (SAMPLE_MAP(g_clearcoatNormalMap, g_clearcoatNormalSampler, TEX_CLEARCOAT_NORMAL).xyz - 0.5) * 2.0;
            local.xy *= MATERIAL_CLEARCOAT.z;
            si.clearcoatN = safe_normalize(tangent * local.x + binormal * local.y + geomN * local.z, geomN);
        }
    }
    if (SHADING_IS_GLTF(SHADING_MODEL)) {
        // glTF occlusion darkens the ambient (indirect) light only, blended by strength;
        // emission is added as is. The book's models have neither.
        float strength = materialPc.emissiveOcclusion.a;
        if (HAS_OCCLUSION_MAP) {
            float ao = SAMPLE_MAP(g_occlusionMap, g_occlusionSampler, TEX_OCCLUSION).r;
            si.occlusion = 1.0 + strength * (ao - 1.0);
        }
        si.emissive = materialPc.emissiveOcclusion.rgb;
        if (HAS_EMISSIVE_MAP) {
            si.emissive *= SAMPLE_MAP(g_emissiveMap, g_emissiveSampler, TEX_EMISSIVE).rgb;
        }
    }
    return si;
}

#endif
