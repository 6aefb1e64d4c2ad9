// The path tracer's BSDF: lobe weights, f cos from the raster's per-light code, the
// mixture's density and sampling, the emitters' sampling densities, the power heuristic.
// Part of glsl/path_trace.comp, included by it after its bindings and random numbers (and
// path_surface.glsl before path_bsdf.glsl); not meant to be included elsewhere.
#ifndef KAGAMI_PATH_BSDF_GLSL
#define KAGAMI_PATH_BSDF_GLSL

// ---------------------------------------------------------------- the BSDF

// E_ss of the white conductor at (N.V, perceptual roughness), bilinear in the table.
float ess_lookup(float NoV, float roughness) {
    uint n = frame.options.w;
    vec2 p = clamp(vec2(NoV, roughness), 0.0, 1.0) * float(n - 1u);
    uvec2 i0 = uvec2(min(floor(p), vec2(float(n - 2u))));
    vec2 f = p - vec2(i0);
    float a = mix(ess[i0.y * n + i0.x], ess[i0.y * n + i0.x + 1u], f.x);
    float c = mix(ess[(i0.y + 1u) * n + i0.x], ess[(i0.y + 1u) * n + i0.x + 1u], f.x);
    return mix(a, c, f.y);
}

// What the layers of a hit need once per vertex (their view-dependent factors).
struct Lobes {
    float rough;      // base perceptual roughness (clamped as ggx_geometry)
    float alpha;
    float NoV;
    float ess;        // E_ss for the compensation
    vec3 f0d;         // the dielectric's f0 and f90 (KHR_materials_ior / _specular)
    float f90d;
    float sheenAlpha;
    float sheenPeak;
    float sheenScale; // 1 - peak E_sheen(N.V)
    float coatAlpha;
    float coatNoV;
    float coatScale;  // 1 - c F_coat(N_c.V)
    float pDiffuse;   // lobe selection probabilities
    float pSpecular;
    float pCoat;
    float pTransmit;
    float pDiffuseT;  // KHR_materials_diffuse_transmission's back lobe
    vec3 irD;         // KHR_materials_iridescence: the film's Fresnel over the dielectric
    vec3 irM;         // ... and over the metal, at N.V (as the raster evaluates it)
};

Lobes lobes_of(Hit h) {
    Lobes o;
    vec3 N = vec3(h.s.N);
    vec3 V = vec3(h.s.V);
    o.rough = max(1.0 - clamp(float(h.s.smoothness), 0.0, 1.0), float(MIN_PERCEPTUAL_ROUGHNESS));
    o.alpha = o.rough * o.rough;
    o.NoV = max(clamp(dot(N, V), 0.0, 1.0), float(MIN_N_DOT_V));
    o.ess = 1.0;
    o.f0d = vec3(float(f0_from_ior(DIELECTRIC_IOR)));
    o.f90d = 1.0;
    PathMaterial m = materials[h.material];
    if (PT_DIELECTRIC && (h.flags & PMAT_DIELECTRIC) != 0u) {
        o.f0d = min(vec3(float(f0_from_ior(m.features[PARAM_MATERIAL_DIELECTRIC].x))) * m.features[PARAM_MATERIAL_SPECULAR].rgb, vec3(1.0)) * m.features[PARAM_MATERIAL_SPECULAR].w;
        o.f90d = m.features[PARAM_MATERIAL_SPECULAR].w;
    }
    if ((PT_FLAGS & FRAME_MULTISCATTER) != 0u && PT_MODEL == SHADING_STANDARD) {
        o.ess = ess_lookup(o.NoV, o.rough);
    }
    o.irD = vec3(0.0);
    o.irM = vec3(0.0);
    if (PT_IRIDESCENCE && h.iridescence > 0.0) {
        o.irD = thin_film_fresnel(m.features[PARAM_MATERIAL_IRIDESCENCE].y, h.iridescenceThickness, o.NoV, o.f0d);
        o.irM = thin_film_fresnel(m.features[PARAM_MATERIAL_IRIDESCENCE].y, h.iridescenceThickness, o.NoV, clamp(vec3(h.s.albedo), vec3(0.0), vec3(1.0)));
    }
    o.sheenPeak = max(h.sheenColor.r, max(h.sheenColor.g, h.sheenColor.b));
    float sr = max(clamp(h.sheenRoughness, 0.0, 1.0), MIN_SHEEN_ROUGHNESS);
    o.sheenAlpha = sr * sr;
    o.sheenScale = o.sheenPeak > 0.0 ? 1.0 - o.sheenPeak * sheen_albedo(o.NoV, o.sheenAlpha) : 1.0;
    float cr = max(clamp(h.clearcoatRoughness, 0.0, 1.0), float(MIN_PERCEPTUAL_ROUGHNESS));
    o.coatAlpha = cr * cr;
    o.coatNoV = max(clamp(dot(h.clearcoatN, V), 0.0, 1.0), float(MIN_N_DOT_V));
    float fc0 = float(f0_from_ior(DIELECTRIC_IOR));
    float fv = fc0 + (1.0 - fc0) * float(pow5(real(1.0 - o.coatNoV)));
    o.coatScale = h.clearcoat > 0.0 ? 1.0 - h.clearcoat * fv : 1.0;
    // Lobe weights: the diffuse colour's and the specular's reflectance at N.V.
    float metal = clamp(float(h.s.metallic), 0.0, 1.0);
    vec3 base = clamp(vec3(h.s.albedo), 0.0, 1.0);
    float fr = pow5(1.0 - o.NoV);
    vec3 spec = mix(o.f0d + (vec3(o.f90d) - o.f0d) * fr, base + (1.0 - base) * fr, metal);
    float wd = dot(PATH_LUMINANCE, base * (1.0 - metal) * (1.0 - dot(PATH_LUMINANCE, spec))) + o.sheenPeak;
    float ws = dot(PATH_LUMINANCE, spec);
    float wc = h.clearcoat * fv;
    // KHR_materials_transmission: that share of the diffuse base transmits instead.
    float wt = wd * h.transmission;
    wd *= 1.0 - h.transmission;
    // KHR_materials_diffuse_transmission: that share of the rest leaves through the back.
    float wdt = wd * h.diffuseTransmission;
    wd *= 1.0 - h.diffuseTransmission;
    if (PT_MODEL == SHADING_LAMBERT) {
        ws = 0.0;
        wc = 0.0;
        wt = 0.0;
        wdt = 0.0;
        wd = 1.0;
    }
    wd *= o.coatScale;
    ws *= o.coatScale;
    wt *= o.coatScale;
    wdt *= o.coatScale;
    float total = wd + ws + wc + wt + wdt;
    o.pDiffuse = total > 0.0 ? wd / total : 1.0;
    o.pSpecular = total > 0.0 ? ws / total : 0.0;
    o.pCoat = total > 0.0 ? wc / total : 0.0;
    o.pTransmit = total > 0.0 ? wt / total : 0.0;
    o.pDiffuseT = total > 0.0 ? wdt / total : 0.0;
    if (PT_MODEL != SHADING_LAMBERT) {
        // Every lobe that has weight keeps a floor of probability.
        o.pDiffuse = h.transmission < 1.0 ? max(o.pDiffuse, PATH_MIN_LOBE) : 0.0;
        o.pSpecular = max(o.pSpecular, PATH_MIN_LOBE);
        o.pCoat = h.clearcoat > 0.0 ? max(o.pCoat, PATH_MIN_LOBE) : 0.0;
        o.pTransmit = h.transmission > 0.0 && metal < 1.0 ? max(o.pTransmit, PATH_MIN_LOBE) : 0.0;
        o.pDiffuseT = h.diffuseTransmission > 0.0 && h.transmission < 1.0 && metal < 1.0 ? max(o.pDiffuseT, PATH_MIN_LOBE) : 0.0;
        float s = o.pDiffuse + o.pSpecular + o.pCoat + o.pTransmit + o.pDiffuseT;
        o.pDiffuse /= s;
        o.pSpecular /= s;
        o.pCoat /= s;
        o.pTransmit /= s;
        o.pDiffuseT /= s;
    }
    return o;
}

// KHR_materials_diffuse_transmission's lobe times the cosine toward unit `L` behind the
// surface: (1 - metallic) (1 - transmission) dt (1 - F(V.H')) c / pi (-N.L), H' the half
// vector of V and L mirrored through the surface (the raster's
// diffuse_transmission_light); 0 for L in front.
vec3 diffuse_btdf_fcos(Hit h, Lobes o, vec3 L) {
    vec3 n = vec3(h.s.N);
    vec3 V = vec3(h.s.V);
    float NoL = -dot(n, L);
    if (!(NoL > 0.0)) {
        return vec3(0.0);
    }
    vec3 H = path_normalize(L - 2.0 * dot(n, L) * n + V, n);
    float metal = clamp(float(h.s.metallic), 0.0, 1.0);
    float t = PT_TRANSMISSION ? h.transmission : 0.0;
    vec3 F = dielectric_fresnel(o.f0d, o.f90d, clamp(dot(V, H), 0.0, 1.0));
    return (1.0 - metal) * (1.0 - t) * h.diffuseTransmission * (vec3(1.0) - F) * h.diffuseTransmissionColor / IBL_PI * NoL;
}

// f(l, v) cos(theta_l) toward unit L: the raster's per-light response for a unit light.
vec3 bsdf_fcos(Hit h, Lobes o, vec3 L) {
    uint model = PT_MODEL;
    vec3 f = light_radiance(model, h.s, L, vec3(1.0));
    if (PT_DIELECTRIC && (h.flags & PMAT_DIELECTRIC) != 0u && model == SHADING_STANDARD) {
        PathMaterial m = materials[h.material];
        f = light_radiance_dielectric(h.s, L, vec3(1.0), m.features[PARAM_MATERIAL_DIELECTRIC].x, m.features[PARAM_MATERIAL_SPECULAR].rgb, m.features[PARAM_MATERIAL_SPECULAR].w, 1.0);
    }
    // KHR_materials_anisotropy and _iridescence: the raster's layered lobe (the stretched
    // GGX, the film's Fresnel), its diffuse share what the transmissions leave.
    bool layered = (PT_ANISOTROPY && h.anisotropy > 0.0) || (PT_IRIDESCENCE && h.iridescence > 0.0);
    float away = (PT_TRANSMISSION ? h.transmission : 0.0);
    away += (1.0 - away) * (PT_DIFFUSE_TRANSMISSION ? h.diffuseTransmission : 0.0);
    if (layered && model == SHADING_STANDARD) {
        PathMaterial pm = materials[h.material];
        bool own = PT_DIELECTRIC && (h.flags & PMAT_DIELECTRIC) != 0u;
        float ior = own ? pm.features[PARAM_MATERIAL_DIELECTRIC].x : float(DIELECTRIC_IOR);
        vec3 specColor = own ? pm.features[PARAM_MATERIAL_SPECULAR].rgb : vec3(1.0);
        float specWeight = own ? pm.features[PARAM_MATERIAL_SPECULAR].w : 1.0;
        f = shade_standard_layered(h.s, L, vec3(1.0), ior, specColor, specWeight, 1.0 - away, h.anisotropyT, h.anisotropy, h.iridescence, o.irD, o.irM);
    }
    if ((PT_FLAGS & FRAME_MULTISCATTER) != 0u && model == SHADING_STANDARD) {
        f += standard_ms_extra(h.s, L, o.f0d, o.f90d, o.ess);
    }
    // glTF's dielectric base is mix(diffuse, specular_btdf, transmission), its diffuse
    // mix(diffuse_brdf, diffuse_btdf, diffuseTransmission): the share of the diffuse
    // reflection, (1 - F(V.H)) base / pi N.L, that either transmission takes is not
    // reflected (the transmission lobe, sampled apart, carries it through; the diffuse
    // transmission's lobe is added below for a light behind).
    if (away > 0.0 && SHADING_IS_GLTF(model) && !(layered && model == SHADING_STANDARD)) {
        vec3 n = vec3(h.s.N);
        float NoL = max(dot(n, L), 0.0);
        vec3 H = path_normalize(L + vec3(h.s.V), n);
        float metal = clamp(float(h.s.metallic), 0.0, 1.0);
        vec3 diffuse = (1.0 - metal) * (vec3(1.0) - dielectric_fresnel(o.f0d, o.f90d, dot(vec3(h.s.V), H))) * clamp(vec3(h.s.albedo), 0.0, 1.0) / IBL_PI * NoL;
        f -= away * diffuse;
    }
    if (PT_DIFFUSE_TRANSMISSION && h.diffuseTransmission > 0.0 && SHADING_IS_GLTF(model)) {
        f += diffuse_btdf_fcos(h, o, L);
    }
    if (PT_SHEEN && o.sheenPeak > 0.0) {
        f = f * o.sheenScale + sheen_light(vec3(h.s.N), vec3(h.s.V), L, vec3(1.0), h.sheenColor, o.NoV, o.sheenAlpha);
    }
    if (PT_CLEARCOAT && h.clearcoat > 0.0) {
        f = f * o.coatScale + h.clearcoat * clearcoat_light(h.clearcoatN, vec3(h.s.V), L, vec3(1.0), o.coatNoV, o.coatAlpha, float(f0_from_ior(DIELECTRIC_IOR)));
    }
    bvec3 bad = isnan(f);
    return max(vec3(bad.x ? 0.0 : f.x, bad.y ? 0.0 : f.y, bad.z ? 0.0 : f.z), vec3(0.0));
}

// The density of the GGX visible-normal sample of reflected direction L about n with
// roughness alpha: D_v(h) / (4 V.H) = G1(V) D(h) / (4 N.V).
float vndf_pdf(vec3 n, vec3 V, vec3 L, float alpha) {
    float NoV = dot(n, V);
    float NoL = dot(n, L);
    if (!(NoV > 0.0) || !(NoL > 0.0)) {
        return 0.0;
    }
    vec3 hv = normalize(V + L);
    float NoH = max(dot(n, hv), 0.0);
    // D from 1 - (N.H)^2 = |N x H|^2, as the BRDF takes it: near a mirror (alpha 2e-3)
    // the form with 1 - (N.H)^2 cancels to a few per cent of D.
    vec3 nxh = cross(n, hv);
    float a2 = alpha * alpha;
    float g1 = 2.0 * NoV / (NoV + sqrt(a2 + (1.0 - a2) * NoV * NoV));
    return g1 * float(D_GGX(real(NoH), real(dot(nxh, nxh)), real(alpha))) / (4.0 * NoV);
}

// KHR_materials_anisotropy's lobe roughnesses: along the hit's direction T and across.
vec2 anisotropic_alphas(Hit h, Lobes o) {
    return vec2(mix(o.alpha, 1.0, h.anisotropy * h.anisotropy), o.alpha);
}

// The density of the anisotropic GGX visible-normal sample of L (roughness alphas.x
// along unit t, alphas.y across it, about n): G1(V) D(h) / (4 N.V), both anisotropic.
float vndf_aniso_pdf(vec3 n, vec3 t, vec3 V, vec3 L, vec2 alphas) {
    float NoV = dot(n, V);
    float NoL = dot(n, L);
    if (!(NoV > 0.0) || !(NoL > 0.0)) {
        return 0.0;
    }
    vec3 b = cross(n, t);
    vec3 hv = normalize(V + L);
    float tv = dot(t, V) * alphas.x;
    float bv = dot(b, V) * alphas.y;
    float g1 = 2.0 * NoV / (NoV + sqrt(tv * tv + bv * bv + NoV * NoV));
    float d = D_GGX_anisotropic(max(dot(n, hv), 0.0), dot(t, hv), dot(b, hv), alphas.x, alphas.y);
    return g1 * d / (4.0 * NoV);
}

// An anisotropic GGX visible-normal reflection of V about n (see vndf_aniso_pdf).
vec3 sample_vndf_aniso_dir(vec3 n, vec3 t, vec3 V, vec2 alphas, vec2 xi) {
    vec3 b = cross(n, t);
    vec3 vl = vec3(dot(V, t), dot(V, b), dot(V, n));
    if (vl.z <= 0.0) {
        return vec3(0.0);
    }
    vec3 hl = sample_ggx_vndf_aniso(xi, vl, alphas);
    return reflect(-V, t * hl.x + b * hl.y + n * hl.z);
}

// The mixture's density of L.
float bsdf_pdf(Hit h, Lobes o, vec3 L) {
    vec3 N = vec3(h.s.N);
    vec3 V = vec3(h.s.V);
    float p = o.pDiffuse * max(dot(N, L), 0.0) / IBL_PI + o.pDiffuseT * max(-dot(N, L), 0.0) / IBL_PI;
    if (o.pSpecular > 0.0) {
        // The stretched lobe is sampled stretched (an isotropic sample of it leaves
        // fireflies where it is wide and the isotropic lobe narrow).
        bool aniso = PT_ANISOTROPY && h.anisotropy > 0.0;
        p += o.pSpecular * (aniso ? vndf_aniso_pdf(N, h.anisotropyT, V, L, anisotropic_alphas(h, o)) : vndf_pdf(N, V, L, o.alpha));
    }
    if (o.pCoat > 0.0) {
        p += o.pCoat * vndf_pdf(h.clearcoatN, V, L, o.coatAlpha);
    }
    return p;
}

// A GGX visible-normal reflection of V about n.
vec3 sample_vndf_dir(vec3 n, vec3 V, float alpha, vec2 xi) {
    vec3 t, b;
    basis_of(n, t, b);
    vec3 vl = vec3(dot(V, t), dot(V, b), dot(V, n));
    if (vl.z <= 0.0) {
        return vec3(0.0);
    }
    vec3 hl = sample_ggx_vndf(xi, vl, alpha);
    vec3 hw = t * hl.x + b * hl.y + n * hl.z;
    return reflect(-V, hw);
}

// A direction from the mixture for the lobe choice `u` in [pTransmit, 1) (zero when the
// chosen lobe gave none): the diffuse transmission's cosine lobe about -N, then the
// reflection lobes.
vec3 bsdf_sample(Hit h, Lobes o, float u) {
    vec3 N = vec3(h.s.N);
    vec3 V = vec3(h.s.V);
    u -= o.pTransmit;
    vec2 xi = vec2(rnd(), rnd());
    if (u < o.pDiffuseT) {
        vec3 t, b;
        basis_of(-N, t, b);
        float r = sqrt(xi.x);
        float phi = 2.0 * IBL_PI * xi.y;
        return t * (r * cos(phi)) + b * (r * sin(phi)) - N * sqrt(max(1.0 - xi.x, 0.0));
    }
    u -= o.pDiffuseT;
    if (u < o.pDiffuse) {
        vec3 t, b;
        basis_of(N, t, b);
        float r = sqrt(xi.x);
        float phi = 2.0 * IBL_PI * xi.y;
        return t * (r * cos(phi)) + b * (r * sin(phi)) + N * sqrt(max(1.0 - xi.x, 0.0));
    }
    if (u < o.pDiffuse + o.pSpecular) {
        if (PT_ANISOTROPY && h.anisotropy > 0.0) {
            return sample_vndf_aniso_dir(N, h.anisotropyT, V, anisotropic_alphas(h, o), xi);
        }
        return sample_vndf_dir(N, V, o.alpha, xi);
    }
    return sample_vndf_dir(h.clearcoatN, V, o.coatAlpha, xi);
}

// An emitter's sampling weight, as trace/tables.rs computes it: area x luminance of the factor.
float emitter_weight(uint tri) {
    TraceTriangle t = bvhTriangles[tri];
    PathMaterial m = materials[instances[t.instanceIndex].material];
    if ((m.textures[PMAT_FLAGS_WORD] & PMAT_UNLIT) != 0u) {
        return 0.0;
    }
    float lum = dot(PATH_LUMINANCE, max(m.emissive.rgb, vec3(0.0)));
    return 0.5 * length(cross(t.p1 - t.p0, t.p2 - t.p0)) * lum;
}

// An emitter drawn by its CDF for u in [0, 1): its BVH triangle and its probability.
uint emitter_pick(float u, out float prob) {
    uint n = emitterCount;
    uint lo = 0u;
    uint hi = n - 1u;
    // The last i with cdf[i] <= u.
    while (lo < hi) {
        uint mid = (lo + hi + 1u) >> 1u;
        if (uintBitsToFloat(emitterData[n + mid]) <= u) {
            lo = mid;
        } else {
            hi = mid - 1u;
        }
    }
    prob = uintBitsToFloat(emitterData[n + lo + 1u]) - uintBitsToFloat(emitterData[n + lo]);
    return emitterData[lo];
}

// The density over solid angle with which emitter sampling picks the point at distance
// `dist` on triangle `tri`, seen at cosine `cosE` from its surface.
float emitter_pdf(uint tri, float dist, float cosE) {
    float total = frame.env.w;
    TraceTriangle t = bvhTriangles[tri];
    float area = 0.5 * length(cross(t.p1 - t.p0, t.p2 - t.p0));
    if (!(total > 0.0) || !(area > 0.0) || !(cosE > 0.0)) {
        return 0.0;
    }
    return (emitter_weight(tri) / total) / area * dist * dist / cosE;
}

float power_heuristic(float a, float b) {
    float a2 = a * a;
    float b2 = b * b;
    return a2 + b2 > 0.0 ? a2 / (a2 + b2) : 0.0;
}

#endif
