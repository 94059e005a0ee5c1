#version 330 core
// Coverage falls from 1 to 0 over one pixel centred on the radius, so the edge is smooth and a
// disk's area (coverage summed) equals pi r^2 to within a fraction of a pixel.

in vec2 v_local;
flat in float v_radius;
flat in vec4 v_colour;

out vec4 frag_colour;

void main() {
  float coverage = 1.0 - smoothstep(v_radius - 0.5, v_radius + 0.5, length(v_local));
  if (coverage <= 0.0) discard;
  frag_colour = vec4(v_colour.rgb, v_colour.a * coverage);
}
