#include "ui/gl_util.h"

#include <vtk_glew.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

namespace qs::ui {
namespace fs = std::filesystem;

std::string ResourceDir(const std::string& sub, const std::string& probe) {
  std::vector<fs::path> candidates;
  if (const char* env = std::getenv("QUADSIGHT_DATA_DIR"); env && *env) candidates.push_back(fs::path(env) / sub);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    candidates.push_back(exe.parent_path() / sub);
    candidates.push_back(exe.parent_path() / ".." / "share" / "quadsight" / sub);
  }
#ifdef QS_SOURCE_DIR
  candidates.push_back(fs::path(QS_SOURCE_DIR) / sub);
#endif
  for (const fs::path& c : candidates) {
    if (fs::exists(c / probe, ec)) return c.lexically_normal().string();
  }
  return "";
}

Texture::~Texture() {
  if (id_) glDeleteTextures(1, &id_);
}

void Texture::Upload(const cv::Mat& image) {
  if (image.empty()) return;
  const cv::Mat m = image.isContinuous() ? image : image.clone();
  if (!id_) glGenTextures(1, &id_);
  glBindTexture(GL_TEXTURE_2D, id_);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
  const bool realloc = m.cols != width_ || m.rows != height_ || m.type() != type_;
  GLint internal = GL_RGB8;
  GLenum format = GL_BGR, type = GL_UNSIGNED_BYTE;
  if (m.type() == CV_8UC1) {
    internal = GL_R8;
    format = GL_RED;
  } else if (m.type() == CV_32FC1) {
    internal = GL_R32F;
    format = GL_RED;
    type = GL_FLOAT;
  }
  if (realloc) {
    const GLint filter = m.type() == CV_32FC1 ? GL_NEAREST : GL_LINEAR;
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, filter);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, filter);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glTexImage2D(GL_TEXTURE_2D, 0, internal, m.cols, m.rows, 0, format, type, m.data);
    width_ = m.cols;
    height_ = m.rows;
    type_ = m.type();
  } else {
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, m.cols, m.rows, format, type, m.data);
  }
  glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
}

void PairTextures::Update(const PipelineSnapshot& s) {
  left.Upload(s.left);
  right.Upload(s.right);
  frame_index = s.frame_index;
}

RenderTarget::~RenderTarget() {
  if (fbo_) glDeleteFramebuffers(1, &fbo_);
  if (texture_) glDeleteTextures(1, &texture_);
  if (depth_) glDeleteRenderbuffers(1, &depth_);
}

void RenderTarget::Resize(int width, int height, bool with_depth) {
  width = std::max(width, 1);
  height = std::max(height, 1);
  if (fbo_ && width == width_ && height == height_ && (depth_ != 0) == with_depth) return;
  if (!fbo_) glGenFramebuffers(1, &fbo_);
  if (!texture_) glGenTextures(1, &texture_);
  glBindTexture(GL_TEXTURE_2D, texture_);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, width, height, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, texture_, 0);
  if (with_depth) {
    if (!depth_) glGenRenderbuffers(1, &depth_);
    glBindRenderbuffer(GL_RENDERBUFFER, depth_);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_);
  }
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  width_ = width;
  height_ = height;
}

void RenderTarget::Bind() const {
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glViewport(0, 0, width_, height_);
}

void RenderTarget::BindDefault(int width, int height) {
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glViewport(0, 0, width, height);
}

namespace {

bool ReadFile(const std::string& path, std::string* text) {
  std::ifstream in(path);
  if (!in) return false;
  std::ostringstream ss;
  ss << in.rdbuf();
  *text = ss.str();
  return true;
}

GLuint Compile(GLenum kind, const std::string& source, const std::string& path, std::string* error) {
  const GLuint s = glCreateShader(kind);
  const char* src = source.c_str();
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048] = {0};
    glGetShaderInfoLog(s, sizeof(log), nullptr, log);
    *error = path + ": " + log;
    glDeleteShader(s);
    return 0;
  }
  return s;
}

}  // namespace

ShaderPass::~ShaderPass() {
  if (program_) glDeleteProgram(program_);
  if (vao_) glDeleteVertexArrays(1, &vao_);
}

bool ShaderPass::Load(const std::string& shader_dir, const std::string& fragment_file, std::string* error) {
  const std::string vpath = shader_dir + "/fullscreen.vert", fpath = shader_dir + "/" + fragment_file;
  std::string vsrc, fsrc;
  for (const auto& [path, text] : {std::pair{&vpath, &vsrc}, std::pair{&fpath, &fsrc}}) {
    if (!ReadFile(*path, text)) {
      *error = "cannot read " + *path;
      return false;
    }
  }
  const GLuint vs = Compile(GL_VERTEX_SHADER, vsrc, vpath, error);
  if (!vs) return false;
  const GLuint fsh = Compile(GL_FRAGMENT_SHADER, fsrc, fpath, error);
  if (!fsh) {
    glDeleteShader(vs);
    return false;
  }
  const GLuint p = glCreateProgram();
  glAttachShader(p, vs);
  glAttachShader(p, fsh);
  glBindFragDataLocation(p, 0, "frag_color");
  glLinkProgram(p);
  glDeleteShader(vs);
  glDeleteShader(fsh);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048] = {0};
    glGetProgramInfoLog(p, sizeof(log), nullptr, log);
    *error = fpath + ": link: " + log;
    glDeleteProgram(p);
    return false;
  }
  program_ = p;
  glGenVertexArrays(1, &vao_);  // a core context draws only with a vertex array bound
  return true;
}

void ShaderPass::Begin(const RenderTarget& target, unsigned input, const char* sampler) const {
  target.Bind();
  glDisable(GL_BLEND);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_SCISSOR_TEST);
  glDisable(GL_CULL_FACE);
  glUseProgram(program_);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, input);
  glUniform1i(glGetUniformLocation(program_, sampler), 0);
}

void ShaderPass::SetFloat(const char* name, float v) const { glUniform1f(glGetUniformLocation(program_, name), v); }

void ShaderPass::SetVec3(const char* name, float x, float y, float z) const {
  glUniform3f(glGetUniformLocation(program_, name), x, y, z);
}

void ShaderPass::Draw() const {
  glBindVertexArray(vao_);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glBindVertexArray(0);
  glUseProgram(0);
}

}  // namespace qs::ui
