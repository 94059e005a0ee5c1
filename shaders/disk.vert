#version 330 core
// One instanced quad per disk: the path for disks too large for a point, or whose centre lies
// outside the framebuffer (GL drops a point whose centre is clipped). All geometry is in
// framebuffer pixels so that the fragment shader can anti-alias over exactly one pixel and the
// radius is exact in pixels; disk.frag is shared with the point path (disk_point.vert), so both
// give the same pixels.

layout(location = 0) in vec2 a_corner;   // quad corner in [-1, 1]^2 (triangle strip)
layout(location = 1) in vec2 a_centre;   // per instance: centre, world units
layout(location = 2) in float a_radius;  // per instance: radius, world units
layout(location = 3) in vec4 a_colour;   // per instance: RGBA8, normalised

uniform float u_scale;  // pixels per world unit (isotropic: the aspect ratio is kept)
uniform vec2 u_offset;  // framebuffer pixel position of the world origin
uniform vec2 u_target;  // framebuffer size in pixels

flat out vec2 v_centre;  // disk centre, framebuffer pixels
flat out float v_radius;
flat out vec4 v_colour;

void main() {
  float r = a_radius * u_scale;
  v_centre = u_offset + a_centre * u_scale;
  v_radius = r;
  v_colour = a_colour;
  // One extra pixel around the disk leaves room for the anti-aliased fringe.
  vec2 pixel = v_centre + a_corner * (r + 1.0);
  gl_Position = vec4(pixel / u_target * 2.0 - 1.0, 0.0, 1.0);
}
