// KHR_lights_punctual's point and spot lights: the direction toward the light and the
// attenuation of its intensity at a surface point. Light units as the extension defines
// them: a point or spot light's colour times intensity is in candela, so intensity /
// distance^2 is the illuminance (lux) that the BRDF multiplies, as a directional
// light's lux does.
#ifndef KAGAMI_PUNCTUAL_GLSL
#define KAGAMI_PUNCTUAL_GLSL

#include "light.glsl"

// The squared distance below which the inverse square law is held constant: 1/d^2
// stays <= 1e8, and times an intensity of 1e6 far below fp32's max; a light closer than
// 1e-4 scene units to the surface it lights is a modelling accident, not a scene.
const float PUNCTUAL_MIN_DISTANCE_SQ = 1e-8;

// KHR_lights_punctual's recommended range falloff, clamp(1 - (d/r)^4, 0, 1) / d^2, or
// the inverse square law alone when the light has no range (range = 0).
float punctual_distance_attenuation(float distanceSq, float range) {
    float inverseSquare = 1.0 / max(distanceSq, PUNCTUAL_MIN_DISTANCE_SQ);
    if (range <= 0.0) {
        return inverseSquare;
    }
    float ratioSq = distanceSq / (range * range);
    return clamp(1.0 - ratioSq * ratioSq, 0.0, 1.0) * inverseSquare;
}

// KHR_lights_punctual's spot cone: with cd the cosine between the spot's axis and the
// direction from the light to the point, saturate(cd * scale + offset)^2, which is 1
// inside the inner cone, 0 outside the outer one and smooth between.
float spot_angular_attenuation(vec3 spotAxis, vec3 lightToPoint, float scale, float offset) {
    float cd = dot(spotAxis, lightToPoint);
    float a = clamp(cd * scale + offset, 0.0, 1.0);
    return a * a;
}

// Light `light` at the surface point `worldPos`: the unit direction toward it (`L`) and
// its colour scaled by the attenuation (`color`).
void punctual_light(Light light, vec3 worldPos, out vec3 L, out vec3 color) {
    vec3 toLight = light.position - worldPos;
    float distanceSq = dot(toLight, toLight);
    // At the light's own position there is no direction: any unit vector, no light.
    L = distanceSq > 0.0 ? toLight * inversesqrt(distanceSq) : vec3(0.0, 0.0, 1.0);
    float attenuation = distanceSq > 0.0 ? punctual_distance_attenuation(distanceSq, light.range) : 0.0;
    if (light.kind == LIGHT_SPOT) {
        attenuation *= spot_angular_attenuation(light.direction.xyz, -L, light.spotScale, light.spotOffset);
    }
    color = light.color.rgb * attenuation;
}

#endif
