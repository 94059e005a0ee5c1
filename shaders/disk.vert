#version 330 core
// One instanced quad per disk. All geometry is computed in framebuffer pixels so that the
// fragment shader can anti-alias over exactly one pixel and the radius is exact in pixels.

layout(location = 0) in vec2 a_corner;   // quad corner in [-1, 1]^2 (triangle strip)
layout(location = 1) in vec2 a_centre;   // per instance: centre, world units
layout(location = 2) in float a_radius;  // per instance: radius, world units
layout(location = 3) in vec4 a_colour;   // per instance: RGBA8, normalised

uniform float u_scale;  // pixels per world unit (isotropic: the aspect ratio is kept)
uniform vec2 u_offset;  // framebuffer pixel position of the world origin
uniform vec2 u_target;  // framebuffer size in pixels

out vec2 v_local;  // offset from the disk centre, pixels
flat out float v_radius;
flat out vec4 v_colour;

void main() {
  float r = a_radius * u_scale;
  // One extra pixel around the disk leaves room for the anti-aliased fringe.
  v_local = a_corner * (r + 1.0);
  v_radius = r;
  v_colour = a_colour;
  vec2 pixel = u_offset + a_centre * u_scale + v_local;
  gl_Position = vec4(pixel / u_target * 2.0 - 1.0, 0.0, 1.0);
}
