#version 330 core
// Flat-coloured geometry (walls, later panel backgrounds and lines) given in framebuffer pixels.

layout(location = 0) in vec2 a_pixel;

uniform vec2 u_target;  // framebuffer size in pixels

void main() { gl_Position = vec4(a_pixel / u_target * 2.0 - 1.0, 0.0, 1.0); }
