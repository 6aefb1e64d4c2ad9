#version 450
// Environment precompute, step 1: the equirectangular source resampled into mip 0 of
// an RGBA16F cube map (one invocation per texel of each face; z = face).
#include "ibl.glsl"

// 8x8 texels a workgroup, as the shading pass (bindings.glsl, SHADE_GROUP_SIZE): square
// tiles of 64 fill a warp or wave exactly.
layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;
layout(set = 0, binding = 0) uniform sampler2D srcEquirect;
layout(set = 0, binding = 1, rgba16f) uniform writeonly image2DArray dstCube;

layout(push_constant) uniform Pc {
    uint size; // face size of the mip written
} pc;

void main() {
    uvec3 id = gl_GlobalInvocationID;
    if (id.x >= pc.size || id.y >= pc.size) return;
    vec2 st = (vec2(id.xy) + 0.5) / float(pc.size) * 2.0 - 1.0;
    vec3 d = cube_dir(id.z, st);
    vec3 c = textureLod(srcEquirect, dir_to_equirect(d), 0.0).rgb;
    imageStore(dstCube, ivec3(id), vec4(c, 1.0));
}
