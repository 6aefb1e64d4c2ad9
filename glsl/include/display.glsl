#ifndef KAGAMI_DISPLAY_GLSL
#define KAGAMI_DISPLAY_GLSL
#extension GL_EXT_control_flow_attributes : require
// The display pass (src/render/display.rs): the frame's linear colour turned into exactly
// what the PNG and EXR writers store, so that only that is read back.
//
// Exactness against the CPU conversion (src/output.rs, display_rgba8):
// * Every add, subtract and multiply is `precise` (no contraction into FMA, no
//   reassociation) and in the order the CPU writes it; Vulkan requires these to be
//   correctly rounded in fp32, so they give the CPU's bits.
// * Division, which Vulkan lets be 2.5 ULP off, is corrected in integers (div_exact):
//   correctly rounded to nearest even, as the CPU's is.
// * min/max follow Rust's f32::min/max (NaN loses) rather than GLSL's (undefined on NaN).
// * The tonemap's constants come from Rust through push constants, so they are the CPU's
//   f32 values bit for bit (glslang folds constant expressions in double).
// * Rounding to 8 bits: in book colour the CPU's formula, exact under Vulkan's rounding
//   rules. In linear colour the 8-bit value is a monotone step function of the tonemapped
//   value (before the sRGB encode), so it is the number of the function's 255 steps at or
//   below it, found through a bucket table by the value's bits (no pow at all). The steps
//   and buckets are computed on the CPU from output.rs's own functions (display_steps and
//   step_buckets; its test checks every f32 in [0, 1]); comparing floats is exact on every
//   device.
// * Denormals, which a device may flush: the tonemap never divides by or into one, and a
//   flushed operand (below 2^-126) cannot move a result that lands near one of the steps
//   (the lowest is above 1e-4) by an ulp.

#include "tonemap.glsl"

// Each invocation converts DISPLAY_PIXELS_PER_INVOCATION consecutive pixels (in row-major
// order, so rows need not be a multiple of it) and stores each output as whole 16-byte
// vectors. A CPU driver pays per invocation and per scattered store far more than for the
// arithmetic (lavapipe, 512x512: a pass storing one word per pixel cost 1.3 ms, one uvec4
// per four pixels 0.5 ms); a GPU coalesces either. The buffers are padded to a multiple of
// four pixels; what lands past the frame is never read.
#define DISPLAY_PIXELS_PER_INVOCATION 4u
layout(local_size_x = 64, local_size_y = 1) in;

layout(set = 0, binding = 0, DISPLAY_FORMAT) uniform readonly image2D frameImage;
// RGBA8 per pixel, R in the low byte (the PNG's byte order on a little-endian host): four
// pixels a vector.
layout(set = 0, binding = 1, std430) writeonly buffer DisplayOut { uvec4 rgba8[]; };
// The linear value (EXR): four f32 words per pixel (one vector), or (DISPLAY_LINEAR_HALF)
// two words of f16 pairs, R in the low half (two pixels a vector).
layout(set = 0, binding = 2, std430) writeonly buffer LinearOut { uvec4 linearWords[]; };
// Linear colour's step table through output.rs's step_buckets: per bucket the number of
// steps at or below its first value, and the next step's bits.
layout(set = 0, binding = 3, std430) readonly buffer Steps { uvec2 buckets[]; };

// The flags of DISPLAY_FLAGS (display.rs's FLAG_*).
#define DISPLAY_WRITE_RGBA8 1u
#define DISPLAY_WRITE_LINEAR 2u
#define DISPLAY_ALPHA_COVERAGE 4u
#define DISPLAY_LINEAR_HALF 8u

// The colour mode (COLOR_MODE_*), fixed per pipeline so that book colour carries no
// tonemap code at all.
layout(constant_id = 0) const uint DISPLAY_COLOR_MODE = 0u;
// The DISPLAY_* flags, fixed per pipeline too: what a pass does not write it does not carry
// (on a CPU driver every line of a pipeline costs JIT time at start-up).
layout(constant_id = 1) const uint DISPLAY_FLAGS = 0u;

layout(push_constant) uniform DisplayPc {
    uint width;
    uint height;
    uint colorMode;
    uint flags;
    // output.rs's PBR Neutral constants, as f32.
    float startCompression;
    float desaturation;
    float toeEnd;
    float toeScale;
    float maxOffset;
    // output.rs's STEP_BUCKET_LOW_BITS and STEP_BUCKET_SHIFT, and the linear table's first
    // and last steps (display_steps(Linear)[1] and [255]).
    uint bucketLowBits;
    uint bucketShift;
    float firstStep;
    float lastStep;
} pc;

// Rust's f32::min / f32::max: a NaN operand loses.
float min_rs(float a, float b) { return isnan(a) ? b : (isnan(b) ? a : (b < a ? b : a)); }
float max_rs(float a, float b) { return isnan(a) ? b : (isnan(b) ? a : (b > a ? b : a)); }

// a / b correctly rounded to nearest even, for a and b positive normal, infinite or NaN (the
// tonemap's divisions: numerators 0.0576, 1 or the new peak >= 0.76, denominators >= 0.24).
// A quotient below the normal range is returned as 0: there the CPU's denormal quotient only
// ever scales a term that is then multiplied by 1 - g == 0, or is subtracted from 1.
float div_exact(float a, float b) {
    if (isnan(a) || isnan(b) || (isinf(a) && isinf(b))) {
        return uintBitsToFloat(0x7fc00000u);
    }
    if (isinf(a)) return a;
    if (isinf(b)) return 0.0;
    uint ba = floatBitsToUint(a), bb = floatBitsToUint(b);
    int e = int(ba >> 23) - int(bb >> 23);
    uint ma = (ba & 0x7fffffu) | 0x800000u;
    uint mb = (bb & 0x7fffffu) | 0x800000u;
    if (ma < mb) {
        ma <<= 1;
        e -= 1;
    }
    // ma / mb in [1, 2). q = floor(ma 2^23 / mb), 24 bits: guessed with the hardware's
    // division (within 2.5 ULP, so within 3 of q), then corrected with the exact remainder.
    // The remainder is computed mod 2^32 (uint arithmetic wraps), which is exact because the
    // true remainder is below 4 mb < 2^27 in magnitude.
    uint q = uint(float(ma) / float(mb) * 8388608.0);
    int r = int(ma * 8388608u - q * mb);
    // r lies within 4 mb of [0, mb). A second division counts how many mb it is off: float(r)
    // is within 4 of r and the quotient within 3e-7 relative, so the count is exact unless r
    // is within 2e-6 mb of a multiple of mb, where it is one off; one compare-and-step settles
    // that (no loops: a CPU driver runs a loop as long as its slowest lane).
    int k = int(floor(float(r) / float(mb)));
    q = uint(int(q) + k);
    r -= k * int(mb);
    if (r < 0) {
        q -= 1u;
        r += int(mb);
    } else if (r >= int(mb)) {
        q += 1u;
        r -= int(mb);
    }
    // Round to nearest even on the remainder: above half, or exactly half with q odd.
    uint twice = 2u * uint(r);
    if (twice > mb || (twice == mb && (q & 1u) != 0u)) {
        q += 1u;
        if (q == 0x1000000u) {
            q = 0x800000u;
            e += 1;
        }
    }
    int biased = e + 127;
    if (biased <= 0) return 0.0;
    if (biased >= 255) return uintBitsToFloat(0x7f800000u);
    return uintBitsToFloat((uint(biased) << 23) | (q & 0x7fffffu));
}

// f32 -> f16 bits, rounded to nearest even (IEEE 754, as half::f16::from_f32), in integers:
// packHalf2x16 leaves the rounding to the implementation. NaN stays a (quiet) NaN.
uint f32_to_f16_rne(float f) {
    uint x = floatBitsToUint(f);
    uint sign = (x >> 16) & 0x8000u;
    uint e = (x >> 23) & 0xffu;
    uint m = x & 0x7fffffu;
    if (e == 0xffu) {
        return sign | 0x7c00u | (m != 0u ? (0x200u | (m >> 13)) : 0u);
    }
    int ex = int(e) - 127 + 15;
    if (ex >= 31) {
        return sign | 0x7c00u;
    }
    if (ex >= 1) {
        uint h = (uint(ex) << 10) | (m >> 13);
        uint rem = m & 0x1fffu;
        // A carry out of the mantissa moves to the next exponent (or to infinity), as it should.
        if (rem > 0x1000u || (rem == 0x1000u && (h & 1u) != 0u)) {
            h += 1u;
        }
        return sign | h;
    }
    // Subnormal (or zero) result: the full significand shifted down, rounded.
    int shift = 14 - ex;
    if (shift > 24) {
        return sign;
    }
    uint full = m | (e != 0u ? 0x800000u : 0u);
    uint h = full >> uint(shift);
    uint rem = full & ((1u << uint(shift)) - 1u);
    uint half_ = 1u << uint(shift - 1);
    if (rem > half_ || (rem == half_ && (h & 1u) != 0u)) {
        h += 1u;
    }
    return sign | h;
}

// output.rs's pbr_neutral, operation for operation.
vec3 pbr_neutral_exact(vec3 c) {
    precise float x = min_rs(min_rs(c.r, c.g), c.b);
    precise float offset = x < pc.toeEnd ? x - pc.toeScale * x * x : pc.maxOffset;
    precise vec3 col = c - vec3(offset);
    precise float peak = max_rs(max_rs(col.r, col.g), col.b);
    if (peak < pc.startCompression) {
        return col;
    }
    precise float d = 1.0 - pc.startCompression;
    precise float newPeak = 1.0 - div_exact(d * d, peak + d - pc.startCompression);
    precise float scale = div_exact(newPeak, peak);
    col = col * scale;
    precise float g = 1.0 - div_exact(1.0, pc.desaturation * (peak - newPeak) + 1.0);
    precise vec3 outc = col * (1.0 - g) + vec3(newPeak * g);
    return outc;
}

// The 8-bit value of display input `v` in table `mode`: the number of steps at or below v.
// Book colour: the CPU's to_u8 (clamp, multiply, add 0.5, truncate), whose multiply and add
// Vulkan requires to be correctly rounded (precise: no FMA), so the formula is exact.
// Linear colour (after the sRGB encode, whose pow Vulkan does not round exactly): the step
// table read through output.rs's step_buckets, no pow and no search. v's bit pattern picks a
// bucket holding the count of steps below it; at most one step lies inside a bucket (the
// builder checks), so one compare with the next step finishes the count. Comparing floats is
// exact on every device. A NaN passes no step: 0.
uint quantize(float v, uint mode) {
    if (mode != COLOR_MODE_LINEAR) {
        precise float e = saturate_nan0(v) * 255.0 + 0.5;
        return uint(e);
    }
    if (!(v >= pc.firstStep)) {
        return 0u;
    }
    if (v >= pc.lastStep) {
        return 255u;
    }
    uvec2 b = buckets[(floatBitsToUint(v) - pc.bucketLowBits) >> pc.bucketShift];
    return b.x + uint(v >= uintBitsToFloat(b.y));
}

uint rgba8_of(vec4 c) {
    vec3 t = c.rgb;
    if (DISPLAY_COLOR_MODE == COLOR_MODE_LINEAR) {
        t = pbr_neutral_exact(c.rgb);
    }
    uint a = ((DISPLAY_FLAGS & DISPLAY_ALPHA_COVERAGE) != 0u && !(c.a > 0.0)) ? 0u : 255u;
    return quantize(t.r, DISPLAY_COLOR_MODE) | (quantize(t.g, DISPLAY_COLOR_MODE) << 8) | (quantize(t.b, DISPLAY_COLOR_MODE) << 16) | (a << 24);
}

void main() {
    // The dispatch is 2D only because one dimension's group count is limited (65535).
    uint group = gl_GlobalInvocationID.y * gl_NumWorkGroups.x * gl_WorkGroupSize.x + gl_GlobalInvocationID.x;
    uint first = group * DISPLAY_PIXELS_PER_INVOCATION;
    if (first >= pc.width * pc.height) {
        return;
    }
    uvec2 p = uvec2(first % pc.width, first / pc.width);
    uint rgba[DISPLAY_PIXELS_PER_INVOCATION];
    uint halves[2u * DISPLAY_PIXELS_PER_INVOCATION];
    // Not unrolled: one copy of the conversion keeps a CPU driver's JIT time down.
    [[dont_unroll]] for (uint k = 0u; k < DISPLAY_PIXELS_PER_INVOCATION; k++) {
        // Past the frame's last pixel (its padding): a copy of the last one, never read.
        vec4 c = imageLoad(frameImage, ivec2(min(p, uvec2(pc.width - 1u, pc.height - 1u))));
        p.x += 1u;
        if (p.x == pc.width) {
            p = uvec2(0u, p.y + 1u);
        }
        if ((DISPLAY_FLAGS & DISPLAY_WRITE_LINEAR) != 0u) {
            if ((DISPLAY_FLAGS & DISPLAY_LINEAR_HALF) != 0u) {
                halves[2u * k] = f32_to_f16_rne(c.r) | (f32_to_f16_rne(c.g) << 16);
                halves[2u * k + 1u] = f32_to_f16_rne(c.b) | (f32_to_f16_rne(c.a) << 16);
            } else {
                linearWords[DISPLAY_PIXELS_PER_INVOCATION * group + k] = floatBitsToUint(c);
            }
        }
        if ((DISPLAY_FLAGS & DISPLAY_WRITE_RGBA8) != 0u) {
            rgba[k] = rgba8_of(c);
        }
    }
    if ((DISPLAY_FLAGS & DISPLAY_WRITE_LINEAR) != 0u && (DISPLAY_FLAGS & DISPLAY_LINEAR_HALF) != 0u) {
        linearWords[2u * group] = uvec4(halves[0], halves[1], halves[2], halves[3]);
        linearWords[2u * group + 1u] = uvec4(halves[4], halves[5], halves[6], halves[7]);
    }
    if ((DISPLAY_FLAGS & DISPLAY_WRITE_RGBA8) != 0u) {
        rgba8[group] = uvec4(rgba[0], rgba[1], rgba[2], rgba[3]);
    }
}

#endif
