#version 330 core

flat in vec4 v_ends;
flat in vec4 v_params;
flat in vec2 v_shape;
flat in vec4 v_colour;

out vec4 frag_colour;

void main() {
  vec2 p = gl_FragCoord.xy;  // pixel centre
  vec2 a = v_ends.xy, b = v_ends.zw;
  float hw = v_params.x;
  float t = 0.0, d;
  float len = length(b - a);
  if (v_shape.x < 0.5) {  // segment with round caps: distance to the segment
    vec2 ab = b - a;
    t = len > 0.0 ? clamp(dot(p - a, ab) / (len * len), 0.0, 1.0) : 0.0;
    d = length(p - (a + t * ab));
  } else if (v_shape.x < 1.5) {  // square centred on a, half side hw
    vec2 q = abs(p - a);
    d = max(q.x, q.y);
  } else if (v_shape.x < 2.5) {  // diamond centred on a, hw from the centre to an edge
    vec2 q = abs(p - a);
    d = (q.x + q.y) * 0.70710678;
  } else {  // rectangle [a, b]: signed distance to its edges, hw = 0
    vec2 q = max(a - p, p - b);
    d = max(q.x, q.y);
  }
  float cov = v_shape.y > 0.0 ? clamp(v_shape.y + 0.5 - abs(d - (hw - v_shape.y)), 0.0, 1.0)
                              : clamp(hw + 0.5 - d, 0.0, 1.0);
  if (v_params.z > 0.0) {  // dashes along the polyline's arc length
    float m = mod(v_params.y + t * len, v_params.z + v_params.w);
    cov *= clamp(min(m, v_params.z - m) + 0.5, 0.0, 1.0);
  }
  if (cov <= 0.0) discard;
  frag_colour = vec4(v_colour.rgb, v_colour.a * cov);
}
