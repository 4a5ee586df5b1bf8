/* OSMesa, loaded when the simulator first makes a rendering context, not
 * when the program starts. Linked directly, libOSMesa and the LLVM it links
 * (llvmpipe) cost every run ~58 MB of resident memory at start-up, also a
 * hardware build's and a command that never renders (README.md, "Memory").
 * Here every OSMesa and GL function the simulator calls is defined, with
 * the prototype of its header, and calls through a pointer that
 * OSMesaCreateContextExt fills from dlopen: if the library cannot be
 * loaded, that returns NULL with the reason logged (sim_render_init turns
 * it into an error), and no other entry point is reached without a
 * context. A function added to the renderer must be added to the list (the
 * link fails until it is). */
#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>

#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>

#include "common/mv_status.h"

#ifndef MV_OSMESA_SONAME
#define MV_OSMESA_SONAME "libOSMesa.so.8"
#endif

/* V: returns nothing; R: returns a value. (ret, name, params, args) */
#define SIM_GL_FUNCS(V, R) \
    V(void, OSMesaDestroyContext, (OSMesaContext ctx), (ctx)) \
    R(OSMesaContext, OSMesaGetCurrentContext, (void), ()) \
    R(GLboolean, OSMesaGetDepthBuffer, (OSMesaContext c, GLint *width, GLint *height, GLint *bytesPerValue, void **buffer), (c, width, height, bytesPerValue, buffer)) \
    R(GLboolean, OSMesaMakeCurrent, (OSMesaContext ctx, void *buffer, GLenum type, GLsizei width, GLsizei height), (ctx, buffer, type, width, height)) \
    V(void, OSMesaPixelStore, (GLint pname, GLint value), (pname, value)) \
    V(void, glActiveTexture, (GLenum texture), (texture)) \
    V(void, glAttachShader, (GLuint program, GLuint shader), (program, shader)) \
    V(void, glBegin, (GLenum mode), (mode)) \
    V(void, glBindTexture, (GLenum target, GLuint texture), (target, texture)) \
    V(void, glCallList, (GLuint list), (list)) \
    V(void, glClear, (GLbitfield mask), (mask)) \
    V(void, glClearColor, (GLclampf red, GLclampf green, GLclampf blue, GLclampf alpha), (red, green, blue, alpha)) \
    V(void, glClearDepth, (GLclampd depth), (depth)) \
    V(void, glColor4ub, (GLubyte red, GLubyte green, GLubyte blue, GLubyte alpha), (red, green, blue, alpha)) \
    V(void, glColorMask, (GLboolean red, GLboolean green, GLboolean blue, GLboolean alpha), (red, green, blue, alpha)) \
    V(void, glColorMaterial, (GLenum face, GLenum mode), (face, mode)) \
    V(void, glCompileShader, (GLuint shader), (shader)) \
    V(void, glCopyTexSubImage2D, (GLenum target, GLint level, GLint xoffset, GLint yoffset, GLint x, GLint y, GLsizei width, GLsizei height), (target, level, xoffset, yoffset, x, y, width, height)) \
    R(GLuint, glCreateProgram, (void), ()) \
    R(GLuint, glCreateShader, (GLenum type), (type)) \
    V(void, glCullFace, (GLenum mode), (mode)) \
    V(void, glDeleteLists, (GLuint list, GLsizei range), (list, range)) \
    V(void, glDeleteProgram, (GLuint program), (program)) \
    V(void, glDeleteShader, (GLuint shader), (shader)) \
    V(void, glDeleteTextures, (GLsizei n, const GLuint *textures), (n, textures)) \
    V(void, glDepthFunc, (GLenum func), (func)) \
    V(void, glDisable, (GLenum cap), (cap)) \
    V(void, glEnable, (GLenum cap), (cap)) \
    V(void, glEnd, (void), ()) \
    V(void, glEndList, (void), ()) \
    V(void, glFinish, (void), ()) \
    R(GLuint, glGenLists, (GLsizei range), (range)) \
    V(void, glGenTextures, (GLsizei n, GLuint *textures), (n, textures)) \
    R(GLenum, glGetError, (void), ()) \
    V(void, glGetProgramiv, (GLuint program, GLenum pname, GLint *params), (program, pname, params)) \
    V(void, glGetShaderInfoLog, (GLuint shader, GLsizei bufSize, GLsizei *length, GLchar *infoLog), (shader, bufSize, length, infoLog)) \
    V(void, glGetShaderiv, (GLuint shader, GLenum pname, GLint *params), (shader, pname, params)) \
    R(GLint, glGetUniformLocation, (GLuint program, const GLchar *name), (program, name)) \
    R(GLboolean, glIsEnabled, (GLenum cap), (cap)) \
    V(void, glLightModelfv, (GLenum pname, const GLfloat *params), (pname, params)) \
    V(void, glLightfv, (GLenum light, GLenum pname, const GLfloat *params), (light, pname, params)) \
    V(void, glLinkProgram, (GLuint program), (program)) \
    V(void, glLoadMatrixd, (const GLdouble *m), (m)) \
    V(void, glMaterialf, (GLenum face, GLenum pname, GLfloat param), (face, pname, param)) \
    V(void, glMaterialfv, (GLenum face, GLenum pname, const GLfloat *params), (face, pname, params)) \
    V(void, glMatrixMode, (GLenum mode), (mode)) \
    V(void, glNewList, (GLuint list, GLenum mode), (list, mode)) \
    V(void, glNormal3d, (GLdouble nx, GLdouble ny, GLdouble nz), (nx, ny, nz)) \
    V(void, glPixelStorei, (GLenum pname, GLint param), (pname, param)) \
    V(void, glPolygonOffset, (GLfloat factor, GLfloat units), (factor, units)) \
    V(void, glPopMatrix, (void), ()) \
    V(void, glPushMatrix, (void), ()) \
    V(void, glScissor, (GLint x, GLint y, GLsizei width, GLsizei height), (x, y, width, height)) \
    V(void, glShadeModel, (GLenum mode), (mode)) \
    V(void, glShaderSource, (GLuint shader, GLsizei count, const GLchar *const *string, const GLint *length), (shader, count, string, length)) \
    V(void, glTexCoord2d, (GLdouble s, GLdouble t), (s, t)) \
    V(void, glTexEnvi, (GLenum target, GLenum pname, GLint param), (target, pname, param)) \
    V(void, glTexImage2D, (GLenum target, GLint level, GLint internalFormat, GLsizei width, GLsizei height, GLint border, GLenum format, GLenum type, const GLvoid *pixels), (target, level, internalFormat, width, height, border, format, type, pixels)) \
    V(void, glTexParameteri, (GLenum target, GLenum pname, GLint param), (target, pname, param)) \
    V(void, glUniform1f, (GLint location, GLfloat v0), (location, v0)) \
    V(void, glUniform1i, (GLint location, GLint v0), (location, v0)) \
    V(void, glUniformMatrix4fv, (GLint location, GLsizei count, GLboolean transpose, const GLfloat *value), (location, count, transpose, value)) \
    V(void, glUseProgram, (GLuint program), (program)) \
    V(void, glVertex3d, (GLdouble x, GLdouble y, GLdouble z), (x, y, z)) \
    V(void, glBindFramebuffer, (GLenum target, GLuint framebuffer), (target, framebuffer)) \
    V(void, glBlitFramebuffer, (GLint srcX0, GLint srcY0, GLint srcX1, GLint srcY1, GLint dstX0, GLint dstY0, GLint dstX1, GLint dstY1, GLbitfield mask, GLenum filter), (srcX0, srcY0, srcX1, srcY1, dstX0, dstY0, dstX1, dstY1, mask, filter)) \
    V(void, glBindRenderbuffer, (GLenum target, GLuint renderbuffer), (target, renderbuffer)) \
    R(GLenum, glCheckFramebufferStatus, (GLenum target), (target)) \
    V(void, glDeleteFramebuffers, (GLsizei n, const GLuint *framebuffers), (n, framebuffers)) \
    V(void, glDeleteRenderbuffers, (GLsizei n, const GLuint *renderbuffers), (n, renderbuffers)) \
    V(void, glDepthRange, (GLclampd near_val, GLclampd far_val), (near_val, far_val)) \
    V(void, glDrawBuffer, (GLenum mode), (mode)) \
    V(void, glFramebufferRenderbuffer, (GLenum target, GLenum attachment, GLenum renderbuffertarget, GLuint renderbuffer), (target, attachment, renderbuffertarget, renderbuffer)) \
    V(void, glFramebufferTexture2D, (GLenum target, GLenum attachment, GLenum textarget, GLuint texture, GLint level), (target, attachment, textarget, texture, level)) \
    V(void, glFrontFace, (GLenum mode), (mode)) \
    V(void, glGenFramebuffers, (GLsizei n, GLuint *framebuffers), (n, framebuffers)) \
    V(void, glGenRenderbuffers, (GLsizei n, GLuint *renderbuffers), (n, renderbuffers)) \
    V(void, glGetIntegerv, (GLenum pname, GLint *params), (pname, params)) \
    V(void, glReadBuffer, (GLenum mode), (mode)) \
    V(void, glReadPixels, (GLint x, GLint y, GLsizei width, GLsizei height, GLenum format, GLenum type, GLvoid *pixels), (x, y, width, height, format, type, pixels)) \
    V(void, glRenderbufferStorage, (GLenum target, GLenum internalformat, GLsizei width, GLsizei height), (target, internalformat, width, height)) \
    V(void, glViewport, (GLint x, GLint y, GLsizei width, GLsizei height), (x, y, width, height))

#define POINTER(ret, name, params, args) static ret(*p_##name) params;
SIM_GL_FUNCS(POINTER, POINTER)
static OSMesaContext (*p_OSMesaCreateContextExt)(GLenum, GLint, GLint, GLint, OSMesaContext);

static int loaded; /* 1: every pointer is set; -1: the load failed */

static void load_once(void)
{
    void *lib = dlopen(MV_OSMESA_SONAME, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        mv_log(MV_LOG_ERROR, "sim_gl_load", "cannot load %s: %s (is libosmesa6 installed?)", MV_OSMESA_SONAME,
               dlerror());
        loaded = -1;
        return;
    }
    /* Resolved through a void * (dlsym's type), as POSIX allows. */
#define RESOLVE(ret, name, params, args)                                                          \
    {                                                                                             \
        void *f = dlsym(lib, #name);                                                              \
        if (!f) {                                                                                 \
            mv_log(MV_LOG_ERROR, "sim_gl_load", "%s has no %s", MV_OSMESA_SONAME, #name);         \
            loaded = -1;                                                                          \
            return;                                                                               \
        }                                                                                         \
        *(void **)&p_##name = f;                                                                  \
    }
    SIM_GL_FUNCS(RESOLVE, RESOLVE)
    RESOLVE(, OSMesaCreateContextExt, , )
    loaded = 1; /* kept loaded until the process ends, as a linked library is */
}

/* Loads the library once, whichever thread makes the first context. */
static int load(void)
{
    static pthread_once_t once = PTHREAD_ONCE_INIT;
    pthread_once(&once, load_once);
    return loaded > 0;
}

/* An entry point other than context creation reached with no library: a
 * bug in the caller (no context), not a condition to recover from. */
static void need(const char *name)
{
    if (!load()) {
        fprintf(stderr, "mavric: %s called without OSMesa\n", name);
        abort();
    }
}

#define DEFINE_V(ret, name, params, args) \
    ret name params                        \
    {                                      \
        if (loaded <= 0)                   \
            need(#name);                   \
        p_##name args;                     \
    }
#define DEFINE_R(ret, name, params, args) \
    ret name params                        \
    {                                      \
        if (loaded <= 0)                   \
            need(#name);                   \
        return p_##name args;              \
    }
SIM_GL_FUNCS(DEFINE_V, DEFINE_R)

/* Context creation loads the library, and without it fails as OSMesa does:
 * NULL (the reason is logged). */
OSMesaContext OSMesaCreateContextExt(GLenum format, GLint depthBits, GLint stencilBits, GLint accumBits,
                                     OSMesaContext sharelist)
{
    return load() ? p_OSMesaCreateContextExt(format, depthBits, stencilBits, accumBits, sharelist) : NULL;
}
