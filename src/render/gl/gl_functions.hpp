#pragma once
// The GL entry points the renderer uses, as a table of function pointers filled from the
// backend's own GetProcAddress. Why a table and not direct calls: the OSMesa and EGL backends
// live in one binary, libepoxy and Debian's GLEW do not work with OSMesa, and linking libGL next
// to libOSMesa breaks OSMesa; each backend's GetProcAddress gives pointers that are valid for
// its own contexts, so nothing links against a GL library at all.
#include <GL/glcorearb.h>

namespace gpf::render {

// X(return type, name without the gl prefix, parameter list)
#define GPF_GL_FUNCTIONS(X)                                                              \
  X(GLenum, GetError, (void))                                                            \
  X(const GLubyte*, GetString, (GLenum))                                                 \
  X(void, GetIntegerv, (GLenum, GLint*))                                                 \
  X(void, Viewport, (GLint, GLint, GLsizei, GLsizei))                                    \
  X(void, Scissor, (GLint, GLint, GLsizei, GLsizei))                                     \
  X(void, ClearColor, (GLfloat, GLfloat, GLfloat, GLfloat))                              \
  X(void, Clear, (GLbitfield))                                                           \
  X(void, Enable, (GLenum))                                                              \
  X(void, Disable, (GLenum))                                                             \
  X(void, BlendFuncSeparate, (GLenum, GLenum, GLenum, GLenum))                           \
  X(void, Finish, (void))                                                                \
  X(void, PixelStorei, (GLenum, GLint))                                                  \
  X(void, ReadPixels, (GLint, GLint, GLsizei, GLsizei, GLenum, GLenum, void*))           \
  X(void, GenFramebuffers, (GLsizei, GLuint*))                                           \
  X(void, DeleteFramebuffers, (GLsizei, const GLuint*))                                  \
  X(void, BindFramebuffer, (GLenum, GLuint))                                             \
  X(GLenum, CheckFramebufferStatus, (GLenum))                                            \
  X(void, GenRenderbuffers, (GLsizei, GLuint*))                                          \
  X(void, DeleteRenderbuffers, (GLsizei, const GLuint*))                                 \
  X(void, BindRenderbuffer, (GLenum, GLuint))                                            \
  X(void, RenderbufferStorage, (GLenum, GLenum, GLsizei, GLsizei))                       \
  X(void, FramebufferRenderbuffer, (GLenum, GLenum, GLenum, GLuint))                     \
  X(GLuint, CreateShader, (GLenum))                                                      \
  X(void, DeleteShader, (GLuint))                                                        \
  X(void, ShaderSource, (GLuint, GLsizei, const GLchar* const*, const GLint*))           \
  X(void, CompileShader, (GLuint))                                                       \
  X(void, GetShaderiv, (GLuint, GLenum, GLint*))                                         \
  X(void, GetShaderInfoLog, (GLuint, GLsizei, GLsizei*, GLchar*))                        \
  X(GLuint, CreateProgram, (void))                                                       \
  X(void, DeleteProgram, (GLuint))                                                       \
  X(void, AttachShader, (GLuint, GLuint))                                                \
  X(void, DetachShader, (GLuint, GLuint))                                                \
  X(void, LinkProgram, (GLuint))                                                         \
  X(void, GetProgramiv, (GLuint, GLenum, GLint*))                                        \
  X(void, GetProgramInfoLog, (GLuint, GLsizei, GLsizei*, GLchar*))                       \
  X(void, UseProgram, (GLuint))                                                          \
  X(GLint, GetUniformLocation, (GLuint, const GLchar*))                                  \
  X(void, Uniform1f, (GLint, GLfloat))                                                   \
  X(void, Uniform2f, (GLint, GLfloat, GLfloat))                                          \
  X(void, Uniform4f, (GLint, GLfloat, GLfloat, GLfloat, GLfloat))                        \
  X(void, GenVertexArrays, (GLsizei, GLuint*))                                           \
  X(void, DeleteVertexArrays, (GLsizei, const GLuint*))                                  \
  X(void, BindVertexArray, (GLuint))                                                     \
  X(void, GenBuffers, (GLsizei, GLuint*))                                                \
  X(void, DeleteBuffers, (GLsizei, const GLuint*))                                       \
  X(void, BindBuffer, (GLenum, GLuint))                                                  \
  X(void, BufferData, (GLenum, GLsizeiptr, const void*, GLenum))                         \
  X(void, EnableVertexAttribArray, (GLuint))                                             \
  X(void, VertexAttribPointer, (GLuint, GLint, GLenum, GLboolean, GLsizei, const void*)) \
  X(void, VertexAttribDivisor, (GLuint, GLuint))                                         \
  X(void, DrawArrays, (GLenum, GLint, GLsizei))                                          \
  X(void, DrawArraysInstanced, (GLenum, GLint, GLsizei, GLsizei))                        \
  X(void, GenTextures, (GLsizei, GLuint*))                                               \
  X(void, DeleteTextures, (GLsizei, const GLuint*))                                      \
  X(void, BindTexture, (GLenum, GLuint))                                                 \
  X(void, TexImage2D,                                                                    \
    (GLenum, GLint, GLint, GLsizei, GLsizei, GLint, GLenum, GLenum, const void*))        \
  X(void, TexSubImage2D,                                                                 \
    (GLenum, GLint, GLint, GLint, GLsizei, GLsizei, GLenum, GLenum, const void*))        \
  X(void, FramebufferTexture2D, (GLenum, GLenum, GLenum, GLuint, GLint))                 \
  X(void, BlitFramebuffer,                                                               \
    (GLint, GLint, GLint, GLint, GLint, GLint, GLint, GLint, GLbitfield, GLenum))

struct GlFunctions {
#define GPF_GL_MEMBER(ret, name, params) ret(APIENTRY* name) params = nullptr;
  GPF_GL_FUNCTIONS(GPF_GL_MEMBER)
#undef GPF_GL_MEMBER
};

using GlProcLoader = void (*(*)(const char* name))();

// Fills every entry through load("glName"); throws std::runtime_error naming the backend and
// the first missing function.
void load_gl_functions(GlFunctions& gl, GlProcLoader load, const char* backend);

}  // namespace gpf::render
