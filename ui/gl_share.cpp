#include "ui/gl_share.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#define GLFW_EXPOSE_NATIVE_X11
#define GLFW_EXPOSE_NATIVE_GLX
#include <GLFW/glfw3native.h>

namespace closeup::ui {

GlShare gl_share_of(GLFWwindow* window) {
  GlShare g;
  g.glx_context = reinterpret_cast<intptr_t>(glfwGetGLXContext(window));
  g.x11_display = reinterpret_cast<intptr_t>(glfwGetX11Display());
  if (!g.glx_context || !g.x11_display) return {};
  return g;
}

}  // namespace closeup::ui
