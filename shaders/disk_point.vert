#version 330 core
// One point per disk (GL_POINTS with gl_PointSize): a single vertex instead of an instanced
// quad's four, which on llvmpipe is most of a small disk's cost. Same outputs as disk.vert.

layout(location = 1) in vec2 a_centre;   // centre, world units
layout(location = 2) in float a_radius;  // radius, world units
layout(location = 3) in vec4 a_colour;   // RGBA8, normalised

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
  // A square of side 2 r + 1.5 around the centre: the fringe reaches r + 0.5, and the quarter
  // pixel to spare covers round-off (tests compare it with the quad path, whose square is
  // 2 r + 2). Every pixel of the square is shaded, so a tight square is a cheaper frame.
  gl_PointSize = 2.0 * r + 1.5;
  gl_Position = vec4(v_centre / u_target * 2.0 - 1.0, 0.0, 1.0);
}
