#version 450
// The visibility pass (--path compute), fragment stage: writes the triangle's global id
// (the draw's first, MaterialPc.triangleBase, + gl_PrimitiveID, + 1 so that 0 means no
// triangle). Same vertex stage, rasterization and depth test as the forward pass, so the
// same triangle lands in each pixel. alphaMode MASK still discards by the base colour's
// alpha (the material's set is bound per draw as forward does); BLEND is drawn opaque.
#include "surface.glsl"

layout(location = 0) out uint outId;

void main() {
    if (ALPHA_MODE == ALPHA_MASK) {
        ShadingInputs si = shading_inputs(fragment_interpolants());
        if (si.alpha < materialPc.alphaCutoff) {
            discard;
        }
    }
    outId = materialPc.triangleBase + uint(gl_PrimitiveID) + 1u;
}
