#version 330 core
// Coverage falls linearly from 1 to 0 over one pixel centred on the radius (the box-filtered
// coverage of a straight edge), so the edge is smooth and a disk's area (coverage summed) equals
// pi r^2 to within a fraction of a pixel; cheaper than smoothstep, which mattered for 1e5 small
// disks on llvmpipe. The distance is taken from gl_FragCoord (pixel centres) to the disk's
// centre, the same for quads and points, so both paths give the same pixels.

flat in vec2 v_centre;
flat in float v_radius;
flat in vec4 v_colour;

out vec4 frag_colour;

void main() {
  float d = length(gl_FragCoord.xy - v_centre);
  float coverage = clamp(v_radius + 0.5 - d, 0.0, 1.0);
  if (coverage <= 0.0) discard;
  frag_colour = vec4(v_colour.rgb, v_colour.a * coverage);
}
