// The OpenGL 3.3 core API for the viewer: prototypes straight from Mesa's
// headers (libGL exports every core entry point, so no loader is needed).
// Only ui/*.cpp that draw include this; no GL type appears in a ui header
// that the controller or the app sees.
#pragma once

#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/gl.h>
#include <GL/glext.h>
