#version 150
// Live HSV mask preview: the camera image through the landmark thresholds, on OpenCV's 8-bit
// HSV scale (H 0..179 in twice-degrees, S and V 0..255; core/vision/hsv_thresholds.h). The hue
// window wraps through 0 when u_h_lo > u_h_hi, as red does. Pixels inside are drawn bright
// (u_overlay = 1: the image tinted towards white; 0: plain white), pixels outside dark.
// Float HSV here versus OpenCV's integer rounding can differ by one level at a bound.
in vec2 v_uv;
out vec4 frag_color;
uniform sampler2D u_image;   // RGB (the BGR frame uploaded as GL_BGR)
uniform float u_h_lo, u_h_hi, u_s_lo, u_s_hi, u_v_lo, u_v_hi;
uniform float u_overlay;

void main() {
  vec3 rgb = texture(u_image, v_uv).rgb;
  vec3 c = floor(rgb * 255.0 + 0.5);
  float v = max(c.r, max(c.g, c.b));
  float mn = min(c.r, min(c.g, c.b));
  float delta = v - mn;
  float s = v > 0.0 ? floor(255.0 * delta / v + 0.5) : 0.0;
  float h = 0.0;  // degrees
  if (delta > 0.0) {
    if (v == c.r) h = 60.0 * (c.g - c.b) / delta;
    else if (v == c.g) h = 120.0 + 60.0 * (c.b - c.r) / delta;
    else h = 240.0 + 60.0 * (c.r - c.g) / delta;
    if (h < 0.0) h += 360.0;
  }
  float h8 = floor(h * 0.5 + 0.5);
  if (h8 >= 180.0) h8 -= 180.0;
  bool hue_in = u_h_lo <= u_h_hi ? (h8 >= u_h_lo && h8 <= u_h_hi) : (h8 >= u_h_lo || h8 <= u_h_hi);
  bool inside = hue_in && s >= u_s_lo && s <= u_s_hi && v >= u_v_lo && v <= u_v_hi;
  vec3 bright = mix(vec3(1.0), mix(rgb, vec3(1.0, 1.0, 0.3), 0.6), u_overlay);
  vec3 dark = rgb * 0.35 * u_overlay;
  frag_color = vec4(inside ? bright : dark, 1.0);
}
