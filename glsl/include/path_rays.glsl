// The path tracer's rays (path_trace.comp, included after path_surface.glsl, whose
// surface_at and passes_through they use, and before path_bsdf.glsl): the origin offset
// off a surface, the closest surface a ray does not pass through, and the transmittance
// of a shadow ray through cut-outs and thin-walled transmissive surfaces.
#ifndef KAGAMI_PATH_RAYS_GLSL
#define KAGAMI_PATH_RAYS_GLSL

// ---------------------------------------------------------------- rays

// The origin of a ray leaving `p` to the side of `n` (Waechter and Binder 2019).
vec3 offset_ray(vec3 p, vec3 n) {
    ivec3 of = ivec3(OFFSET_INT_SCALE * n);
    vec3 pi = vec3(intBitsToFloat(floatBitsToInt(p.x) + (p.x < 0.0 ? -of.x : of.x)),
                   intBitsToFloat(floatBitsToInt(p.y) + (p.y < 0.0 ? -of.y : of.y)),
                   intBitsToFloat(floatBitsToInt(p.z) + (p.z < 0.0 ? -of.z : of.z)));
    return vec3(abs(p.x) < OFFSET_ORIGIN ? p.x + OFFSET_FLOAT_SCALE * n.x : pi.x,
                abs(p.y) < OFFSET_ORIGIN ? p.y + OFFSET_FLOAT_SCALE * n.y : pi.y,
                abs(p.z) < OFFSET_ORIGIN ? p.z + OFFSET_FLOAT_SCALE * n.z : pi.z);
}

// The closest surface along the ray that the ray does not pass through (see
// passes_through), or a hit with triangle TRACE_NO_HIT. `h` is its surface.
TraceHit trace_surface(inout vec3 origin, vec3 dir, out Hit h) {
    for (int i = 0; i < PATH_MAX_PASS_THROUGH; i++) {
        TraceHit th = traceClosest(origin, dir, 0.0, 3.0e38);
        raysTraced++;
        if (th.triangle == TRACE_NO_HIT) {
            return th;
        }
        h = surface_at(th, dir);
        if ((PT_FLAGS & FRAME_PASS_THROUGH) == 0u || !passes_through(h)) {
            return th;
        }
        // Beyond the surface, on the far side of its face.
        origin = offset_ray(h.pos, -h.ng);
    }
    TraceHit none;
    none.t = 0.0;
    none.triangle = TRACE_NO_HIT;
    none.b1 = 0.0;
    none.b2 = 0.0;
    return none;
}

// The dielectric's Fresnel (KHR_materials_ior / _specular as fresnel_mix_specular) at a
// cosine `c`, per channel.
vec3 dielectric_fresnel(vec3 f0d, float f90d, float c) {
    return f0d + (vec3(f90d) - f0d) * float(pow5(real(1.0 - clamp(c, 0.0, 1.0))));
}

// What a thin-walled transmissive surface lets through along a straight line at cosine
// `c` to its normal: the transmission weight of glTF's dielectric, (1 - metallic) t
// (1 - F) base colour (a smooth sheet: no refraction, no blur).
vec3 thin_transmittance(Hit h, float c) {
    PathMaterial m = materials[h.material];
    vec3 f0d = vec3(float(f0_from_ior(DIELECTRIC_IOR)));
    float f90d = 1.0;
    if (PT_DIELECTRIC && (h.flags & PMAT_DIELECTRIC) != 0u) {
        f0d = min(vec3(float(f0_from_ior(m.features[PARAM_MATERIAL_DIELECTRIC].x))) * m.features[PARAM_MATERIAL_SPECULAR].rgb, vec3(1.0)) * m.features[PARAM_MATERIAL_SPECULAR].w;
        f90d = m.features[PARAM_MATERIAL_SPECULAR].w;
    }
    float metal = clamp(float(h.s.metallic), 0.0, 1.0);
    return (1.0 - metal) * h.transmission * (vec3(1.0) - dielectric_fresnel(f0d, f90d, c)) * clamp(vec3(h.s.albedo), 0.0, 1.0);
}

// Whether `h` is a thin-walled transmissive surface (no volume behind it).
bool thin_transmits(Hit h) {
    return (h.flags & (PMAT_TRANSMISSION | PMAT_VOLUME)) == PMAT_TRANSMISSION && h.transmission > 0.0;
}

// What reaches `origin` along `dir` from `tmax` away: 1 where nothing is in between, 0
// where something opaque is. With cut-outs, surfaces the ray passes through are skipped
// (alpha MASK and BLEND, the latter stochastically); thin-walled transmissive surfaces
// dim it by their transmission; single-sided back faces and volumes block (a closed
// object's shadow; refraction cannot be followed by a straight shadow ray).
vec3 transmittance(vec3 origin, vec3 dir, float tmax) {
    if ((PT_FLAGS & (FRAME_CUTOUTS | FRAME_THIN_TRANSMISSION)) == 0u) {
        raysTraced++;
        return traceAny(origin, dir, 0.0, tmax) ? vec3(0.0) : vec3(1.0);
    }
    vec3 o = origin;
    float left = tmax;
    vec3 T = vec3(1.0);
    for (int i = 0; i < PATH_MAX_PASS_THROUGH; i++) {
        TraceHit th = traceClosest(o, dir, 0.0, left);
        raysTraced++;
        if (th.triangle == TRACE_NO_HIT) {
            return T;
        }
        Hit h = surface_at(th, dir);
        h.passThrough = false;
        if (!passes_through(h)) {
            if ((h.flags & (PMAT_TRANSMISSION | PMAT_VOLUME)) != PMAT_TRANSMISSION || h.transmission <= 0.0) {
                return vec3(0.0);
            }
            T *= thin_transmittance(h, abs(dot(vec3(h.s.N), dir)));
            if (!(max(T.r, max(T.g, T.b)) > 0.0)) {
                return vec3(0.0);
            }
        }
        vec3 next = offset_ray(h.pos, -h.ng);
        left -= length(next - o);
        o = next;
        if (left <= 0.0) {
            return T;
        }
    }
    return vec3(0.0);
}

#endif
