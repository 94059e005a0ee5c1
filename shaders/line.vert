#version 330 core
// Anti-aliased primitives of plots: line segments with round caps (polylines, error bars, ticks),
// markers and rectangles. Each is a quad a little larger than the shape; the fragment shader
// computes coverage from the distance to the exact shape, so widths are exact in pixels and
// edges are smooth. Coordinates are framebuffer pixels, y upwards.

layout(location = 0) in vec2 a_pixel;   // corner of the quad
layout(location = 1) in vec4 a_ends;    // segment ends a and b (rectangle: min and max corner)
layout(location = 2) in vec4 a_params;  // half width, arc length at a, dash length, gap length
layout(location = 3) in vec2 a_shape;   // kind (0 segment, 1 square, 2 diamond, 3 rectangle),
                                        // ring half width (0: filled)
layout(location = 4) in vec4 a_colour;

uniform vec2 u_target;  // framebuffer size in pixels

flat out vec4 v_ends;
flat out vec4 v_params;
flat out vec2 v_shape;
flat out vec4 v_colour;

void main() {
  v_ends = a_ends;
  v_params = a_params;
  v_shape = a_shape;
  v_colour = a_colour;
  gl_Position = vec4(a_pixel / u_target * 2.0 - 1.0, 0.0, 1.0);
}
