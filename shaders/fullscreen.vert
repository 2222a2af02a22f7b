#version 150
// One triangle that covers the target, from gl_VertexID (no vertex buffer). v_uv runs 0..1
// across the target with v_uv.y = 0 on the target's first (bottom) row: a source texture uploaded
// top row first lands top row first in the target's texture, so ImGui::Image shows both the same
// way up with its default UVs.
out vec2 v_uv;
void main() {
  vec2 p = vec2(float((gl_VertexID & 1) << 1), float(gl_VertexID & 2));  // (0,0) (2,0) (0,2)
  v_uv = p;
  gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
