#version 450
// The shadow pass (render/shadow.rs), fragment stage of opaque casters: depth only, so
// nothing to do; the rasterizer writes the biased depth.
void main() {
}
