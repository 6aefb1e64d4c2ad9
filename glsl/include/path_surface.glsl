// The path tracer's surfaces: textures read from the texel buffer, the environment's
// radiance, and a hit's shading inputs (the raster's ShadingInputs for one path vertex).
// Part of glsl/path_trace.comp, included by it after its bindings and random numbers (and
// path_surface.glsl before path_bsdf.glsl); not meant to be included elsewhere.
#ifndef KAGAMI_PATH_SURFACE_GLSL
#define KAGAMI_PATH_SURFACE_GLSL

// ---------------------------------------------------------------- textures

float srgb_to_linear(float c) {
    return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4);
}

vec4 texel_at(PathTexture t, int x, int y) {
    uint w = texels[t.offset + uint(y) * t.width + uint(x)];
    vec4 c = vec4(float(w & 0xffu), float((w >> 8u) & 0xffu), float((w >> 16u) & 0xffu), float(w >> 24u)) * UNORM8;
    if ((t.flags & PTEX_SRGB) != 0u) {
        c.rgb = vec3(srgb_to_linear(c.r), srgb_to_linear(c.g), srgb_to_linear(c.b));
    }
    return c;
}

// Texel coordinate i of n under wrap mode `mode` (0 repeat, 1 mirrored repeat, 2 clamp).
int wrap_index(int i, int n, uint mode) {
    if (mode == 2u) {
        return clamp(i, 0, n - 1);
    }
    if (mode == 1u) {
        int period = 2 * n;
        int m = ((i % period) + period) % period;
        return m < n ? m : period - 1 - m;
    }
    return ((i % n) + n) % n;
}

// Texture `id` at uv, level 0: bilinear (sRGB decoded before the weights, as a sampler
// of an sRGB view filters) or nearest, with the sampler's wrap modes.
vec4 tex_sample(uint id, vec2 uv) {
    PathTexture t = textures[id];
    uint wu = (t.flags >> PTEX_WRAP_U_SHIFT) & 3u;
    uint wv = (t.flags >> PTEX_WRAP_V_SHIFT) & 3u;
    int w = int(t.width);
    int h = int(t.height);
    // Far outside [0, 1] the float texel position loses its fraction: reduce repeating
    // coordinates first (clamped ones need no reduction).
    vec2 st = uv;
    if (wu == 0u) st.x = fract(st.x);
    if (wv == 0u) st.y = fract(st.y);
    if (wu == 1u) st.x = st.x - 2.0 * floor(st.x * 0.5);
    if (wv == 1u) st.y = st.y - 2.0 * floor(st.y * 0.5);
    vec2 p = st * vec2(float(w), float(h));
    if ((t.flags & PTEX_LINEAR) == 0u) {
        int x = wrap_index(int(floor(p.x)), w, wu);
        int y = wrap_index(int(floor(p.y)), h, wv);
        return texel_at(t, x, y);
    }
    p -= 0.5;
    vec2 f = fract(p);
    ivec2 i0 = ivec2(floor(p));
    int x0 = wrap_index(i0.x, w, wu);
    int x1 = wrap_index(i0.x + 1, w, wu);
    int y0 = wrap_index(i0.y, h, wv);
    int y1 = wrap_index(i0.y + 1, h, wv);
    vec4 a = mix(texel_at(t, x0, y0), texel_at(t, x1, y0), f.x);
    vec4 b = mix(texel_at(t, x0, y1), texel_at(t, x1, y1), f.x);
    return mix(a, b, f.y);
}

// ---------------------------------------------------------------- the environment

// The environment's radiance toward world direction d: the texel the distribution's
// pdf reads (nearest, so that sampling density and radiance agree texel for texel).
vec3 env_radiance_at(vec3 d) {
    vec3 e = envFromWorldDir(d);
    float st = sqrt(e.x * e.x + e.z * e.z);
    float u = fract(envAtan2(e.x, -e.z) / (2.0 * ENV_PI) + 0.5);
    float v = envAtan2(st, e.y) / ENV_PI;
    uint w = uint(frame.env.y);
    uint h = uint(frame.env.z);
    uint x = min(uint(u * float(w)), w - 1u);
    uint y = min(uint(v * float(h)), h - 1u);
    return envRadiance[y * w + x].rgb * frame.env.x;
}

// ---------------------------------------------------------------- surfaces

// What a hit point shades with: the raster's ShadingInputs (surface.glsl) for one path
// vertex, with the geometric normal beside them.
struct Hit {
    vec3 pos;
    vec3 ng;          // geometric normal, on the side the ray came from
    Surface s;        // N, V, albedo, metallic, smoothness as the raster shades them
    vec3 emissive;
    float alpha;
    uint material;
    uint flags;       // PathMaterial flags
    float clearcoat;
    float clearcoatRoughness;
    vec3 clearcoatN;
    vec3 sheenColor;
    float sheenRoughness;
    bool passThrough; // a single-sided back face: the ray goes on as if nothing was there
    bool front;       // the ray met the face's front (enters a volume) or back (leaves it)
    float transmission; // KHR_materials_transmission at the point (0: none)
    float diffuseTransmission;     // KHR_materials_diffuse_transmission's factor (0: none)
    vec3 diffuseTransmissionColor; // ... and colour
    float anisotropy;              // KHR_materials_anisotropy's strength (0: isotropic)
    vec3 anisotropyT;              // ... and the unit direction it stretches along, in N's plane
    float iridescence;             // KHR_materials_iridescence's factor (0: none)
    float iridescenceThickness;    // ... and the film's thickness (nm)
};

vec3 pvec3(uint at) {
    return vec3(vertices[at], vertices[at + 1u], vertices[at + 2u]);
}

// Texture slot k's UV: its texCoord set, through its KHR_texture_transform rows.
vec2 slot_uv(PathMaterial m, int k, vec2 uv0, vec2 uv1) {
    vec2 uv = ((m.textures[PMAT_TEXCOORD_WORD] >> uint(k)) & 1u) != 0u ? uv1 : uv0;
    vec3 h = vec3(uv, 1.0);
    return vec2(dot(m.uvTransform[2 * k].xyz, h), dot(m.uvTransform[2 * k + 1].xyz, h));
}

// Slot k's texel, or white where the material has no texture there (the raster's
// default textures are white, and the factor alone is then the value).
vec4 slot_sample(PathMaterial m, int k, vec2 uv0, vec2 uv1) {
    uint id = m.textures[k];
    return (!PT_TEXTURES || id == PATH_NONE) ? vec4(1.0) : tex_sample(id, slot_uv(m, k, uv0, uv1));
}

vec3 path_normalize(vec3 v, vec3 fallback) {
    float l2 = dot(v, v);
    return l2 > 1e-24 ? v * inversesqrt(l2) : fallback;
}

// The surface at hit `h` of a ray along `dir`: interpolated as the raster's vertex stage
// and rasterizer would, then the material read as shading_inputs reads it.
Hit surface_at(TraceHit th, vec3 dir) {
    TraceTriangle tri = bvhTriangles[th.triangle];
    PathInstance inst = instances[tri.instanceIndex];
    PathMaterial m = materials[inst.material];
    Hit h;
    h.material = inst.material;
    h.flags = m.textures[PMAT_FLAGS_WORD];
    vec3 b = vec3(1.0 - th.b1 - th.b2, th.b1, th.b2);
    h.pos = b.x * tri.p0 + b.y * tri.p1 + b.z * tri.p2;
    vec3 faceN = cross(tri.p1 - tri.p0, tri.p2 - tri.p0);
    // A mirroring transform turns the model's counter-clockwise fronts clockwise.
    if ((inst.flags & 1u) != 0u) {
        faceN = -faceN;
    }
    faceN = path_normalize(faceN, -dir);
    bool front = dot(faceN, dir) < 0.0;
    bool doubleSided = (h.flags & PMAT_DOUBLE_SIDED) != 0u;
    // A volume's back faces are its inside's boundary, met by rays leaving it.
    bool volume = (h.flags & PMAT_VOLUME) != 0u;
    h.passThrough = !front && !doubleSided && !volume;
    h.front = front;
    uint idx[3];
    for (int k = 0; k < 3; k++) {
        idx[k] = indices[inst.indexBase + 3u * tri.triangleIndex + uint(k)];
    }
    vec3 n = vec3(0.0);
    vec3 t = vec3(0.0);
    vec3 bn = vec3(0.0);
    vec2 uv = vec2(0.0);
    for (int k = 0; k < 3; k++) {
        uint at = (inst.vertexBase + idx[k]) * PV_FLOATS;
        n += b[k] * pvec3(at + PV_NORMAL);
        t += b[k] * pvec3(at + PV_TANGENT);
        bn += b[k] * pvec3(at + PV_BINORMAL);
        uv += b[k] * vec2(vertices[at + PV_UV], vertices[at + PV_UV + 1u]);
    }
    vec4 color = vec4(1.0);
    if (inst.colorBase != PATH_NONE) {
        color = b.x * colors[inst.colorBase + idx[0]] + b.y * colors[inst.colorBase + idx[1]] + b.z * colors[inst.colorBase + idx[2]];
    }
    vec2 uv1 = uv;
    if (inst.uv1Base != PATH_NONE) {
        uv1 = b.x * uv1s[inst.uv1Base + idx[0]] + b.y * uv1s[inst.uv1Base + idx[1]] + b.z * uv1s[inst.uv1Base + idx[2]];
    }
    vec3 geomN = path_normalize(mat3(inst.normalToWorld) * n, faceN);
    vec3 tangent = mat3(inst.modelToWorld) * t;
    vec3 binormal = mat3(inst.modelToWorld) * bn;
    // glTF doubleSided: a back face is the front of a surface facing the other way.
    if ((doubleSided || volume) && !front) {
        geomN = -geomN;
        tangent = -tangent;
        binormal = -binormal;
        faceN = -faceN;
    }
    // The geometric normal on the side the ray came from.
    h.ng = dot(faceN, dir) < 0.0 ? faceN : -faceN;
    vec4 albedo = m.baseColor * slot_sample(m, TEX_ALBEDO, uv, uv1) * color;
    vec3 N = geomN;
    if ((h.flags & PMAT_NORMAL_MAP) != 0u) {
        vec3 local = (slot_sample(m, TEX_NORMAL, uv, uv1).xyz - 0.5) * 2.0;
        local.xy *= m.params.z;
        N = path_normalize(tangent * local.x + binormal * local.y + geomN * local.z, geomN);
    }
    vec4 ms = slot_sample(m, TEX_METALLIC_SMOOTH, uv, uv1);
    h.s.N = N;
    h.s.V = -dir;
    h.s.albedo = albedo.rgb;
    h.s.metallic = ms.r * m.params.x;
    h.s.smoothness = ms.a * m.params.y;
    h.alpha = albedo.a;
    h.emissive = m.emissive.rgb * slot_sample(m, TEX_EMISSIVE, uv, uv1).rgb;
    h.clearcoat = 0.0;
    h.clearcoatRoughness = 0.0;
    h.clearcoatN = geomN;
    if (PT_CLEARCOAT && (h.flags & PMAT_CLEARCOAT) != 0u) {
        h.clearcoat = m.features[PARAM_MATERIAL_CLEARCOAT].x * slot_sample(m, TEX_CLEARCOAT, uv, uv1).r;
        h.clearcoatRoughness = m.features[PARAM_MATERIAL_CLEARCOAT].y * slot_sample(m, TEX_CLEARCOAT_ROUGHNESS, uv, uv1).g;
        if ((h.flags & PMAT_CLEARCOAT_NORMAL) != 0u) {
            vec3 local = (slot_sample(m, TEX_CLEARCOAT_NORMAL, uv, uv1).xyz - 0.5) * 2.0;
            local.xy *= m.features[PARAM_MATERIAL_CLEARCOAT].z;
            h.clearcoatN = path_normalize(tangent * local.x + binormal * local.y + geomN * local.z, geomN);
        }
    }
    h.transmission = 0.0;
    if (PT_TRANSMISSION && (h.flags & PMAT_TRANSMISSION) != 0u) {
        h.transmission = clamp(m.features[PARAM_MATERIAL_TRANSMISSION].x * slot_sample(m, TEX_TRANSMISSION, uv, uv1).r, 0.0, 1.0);
    }
    // KHR_materials_anisotropy: the raster's direction and strength (layers.glsl
    // anisotropy_direction), the texture read where the material has one.
    h.anisotropy = 0.0;
    h.anisotropyT = tangent;
    if (PT_ANISOTROPY && m.features[PARAM_MATERIAL_ANISOTROPY].x > 0.0) {
        bool textured = PT_TEXTURES && m.textures[TEX_ANISOTROPY] != PATH_NONE;
        vec3 texel = textured ? tex_sample(m.textures[TEX_ANISOTROPY], slot_uv(m, TEX_ANISOTROPY, uv, uv1)).rgb : vec3(0.0);
        h.anisotropy = anisotropy_direction(m.features[PARAM_MATERIAL_ANISOTROPY], textured, texel, N, tangent, binormal, h.anisotropyT);
    }
    // KHR_materials_iridescence: the factor times the texture's R; the thickness from the
    // minimum to the maximum by the thickness texture's G (the maximum without one).
    h.iridescence = 0.0;
    h.iridescenceThickness = 0.0;
    if (PT_IRIDESCENCE) {
        h.iridescence = clamp(m.features[PARAM_MATERIAL_IRIDESCENCE].x * slot_sample(m, TEX_IRIDESCENCE, uv, uv1).r, 0.0, 1.0);
        // MATERIAL_IRIDESCENCE's zw: the thickness minimum, and the maximum (negated
        // without a thickness texture, as the raster reads it).
        vec4 film = m.features[PARAM_MATERIAL_IRIDESCENCE];
        h.iridescenceThickness = abs(film.w);
        if (PT_TEXTURES && m.textures[TEX_IRIDESCENCE_THICKNESS] != PATH_NONE) {
            h.iridescenceThickness = max(mix(film.z, abs(film.w), slot_sample(m, TEX_IRIDESCENCE_THICKNESS, uv, uv1).g), 0.0);
        }
    }
    // KHR_materials_diffuse_transmission: the factor times the texture's A, the colour
    // times the colour texture's RGB.
    h.diffuseTransmission = 0.0;
    h.diffuseTransmissionColor = vec3(1.0);
    if (PT_DIFFUSE_TRANSMISSION) {
        h.diffuseTransmission = clamp(m.features[PARAM_MATERIAL_DIFFUSE_TRANSMISSION].x * slot_sample(m, TEX_DIFFUSE_TRANSMISSION, uv, uv1).a, 0.0, 1.0);
        h.diffuseTransmissionColor = clamp(m.features[PARAM_MATERIAL_DIFFUSE_TRANSMISSION].yzw * slot_sample(m, TEX_DIFFUSE_TRANSMISSION_COLOR, uv, uv1).rgb, vec3(0.0), vec3(1.0));
    }
    h.sheenColor = vec3(0.0);
    h.sheenRoughness = 0.0;
    if (PT_SHEEN && (h.flags & PMAT_SHEEN) != 0u) {
        h.sheenColor = m.features[PARAM_MATERIAL_SHEEN].rgb * slot_sample(m, TEX_SHEEN_COLOR, uv, uv1).rgb;
        h.sheenRoughness = m.features[PARAM_MATERIAL_SHEEN].a * slot_sample(m, TEX_SHEEN_ROUGHNESS, uv, uv1).a;
    }
    return h;
}

// Whether the ray passes through the surface it hit: a single-sided back face (the
// raster culls it), an alpha MASK texel below the cutoff, or BLEND's stochastic
// transparency (kept with probability alpha).
bool passes_through(Hit h) {
    if (h.passThrough) {
        return true;
    }
    if ((h.flags & PMAT_MASK) != 0u) {
        return h.alpha < materials[h.material].emissive.a;
    }
    if ((h.flags & PMAT_BLEND) != 0u) {
        return rnd() >= h.alpha;
    }
    return false;
}

#endif
