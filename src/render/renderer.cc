#include "hrc/render/renderer.h"

#include <GL/osmesa.h>

#include <cstring>

namespace hrc {

struct Renderer::Gl {
  OSMesaContext context = nullptr;
  std::vector<unsigned char> buffer;  // the OSMesa colour buffer (RGBA)
};

std::vector<std::string> CameraNames(const mjModel* m) {
  std::vector<std::string> names;
  for (int i = 0; i < m->ncam; ++i) {
    const char* name = mj_id2name(m, mjOBJ_CAMERA, i);
    if (name) names.emplace_back(name);
  }
  return names;
}

void ValidateRenderOptions(const mjModel* m, const RenderOptions& o) {
  auto check_size = [](const char* what, int v) {
    if (v < 16 || v > 4096 || v % 2 != 0) {
      throw RenderError(std::string(what) + " " + std::to_string(v) +
                        ": must be an even number of pixels in [16, 4096] (H.264 yuv420p "
                        "needs even sizes)");
    }
  };
  check_size("width", o.width);
  check_size("height", o.height);
  if (mj_name2id(m, mjOBJ_CAMERA, o.camera.c_str()) < 0) {
    std::string known;
    for (const std::string& n : CameraNames(m)) known += (known.empty() ? "" : ", ") + n;
    throw RenderError("camera '" + o.camera + "': not in the model (cameras: " + known + ")");
  }
}

Renderer::Renderer(const mjModel* m, const RenderOptions& options)
    : options_(options), gl_(std::make_unique<Gl>()) {
  ValidateRenderOptions(m, options);
  const int w = options.width, h = options.height;

  // an OSMesa context drawing into our own buffer: no display, no EGL
  gl_->context = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
  if (!gl_->context) throw RenderError("OSMesa: cannot create a GL context");
  gl_->buffer.assign(static_cast<size_t>(w) * h * 4, 0);
  if (!OSMesaMakeCurrent(gl_->context, gl_->buffer.data(), GL_UNSIGNED_BYTE, w, h)) {
    OSMesaDestroyContext(gl_->context);
    throw RenderError("OSMesa: cannot make the GL context current");
  }

  // the offscreen buffer takes its size from the model: use a copy sized to the frame
  mjModel* sized = mj_copyModel(nullptr, m);
  sized->vis.global.offwidth = w;
  sized->vis.global.offheight = h;
  mjv_defaultScene(&scene_);
  mjv_defaultCamera(&camera_);
  mjv_defaultOption(&option_);
  mjr_defaultContext(&context_);
  mjv_makeScene(sized, &scene_, m->ngeom + 1000);
  int font = h >= 900 ? mjFONTSCALE_200 : h >= 600 ? mjFONTSCALE_150 : mjFONTSCALE_100;
  mjr_makeContext(sized, &context_, font);
  mj_deleteModel(sized);
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  if (context_.currentBuffer != mjFB_OFFSCREEN) {
    mjr_freeContext(&context_);
    mjv_freeScene(&scene_);
    OSMesaDestroyContext(gl_->context);
    throw RenderError("OSMesa: the offscreen framebuffer is not supported");
  }

  camera_.type = mjCAMERA_FIXED;
  camera_.fixedcamid = mj_name2id(m, mjOBJ_CAMERA, options.camera.c_str());
  bottom_up_.resize(static_cast<size_t>(w) * h * 3);
  rgb_.resize(bottom_up_.size());
}

Renderer::~Renderer() {
  OSMesaMakeCurrent(gl_->context, gl_->buffer.data(), GL_UNSIGNED_BYTE, options_.width,
                    options_.height);
  mjr_freeContext(&context_);
  mjv_freeScene(&scene_);
  OSMesaDestroyContext(gl_->context);
}

const std::vector<unsigned char>& Renderer::Render(const mjModel* m, mjData* d,
                                                   const FrameDecor& decor) {
  const int w = options_.width, h = options_.height;
  mjrRect viewport = {0, 0, w, h};
  mjv_updateScene(m, d, &option_, nullptr, &camera_, mjCAT_ALL, &scene_);

  // decoration geoms go after the model's, as far as the scene has room
  for (const mjvGeom& g : decor.geoms) {
    if (scene_.ngeom >= scene_.maxgeom) break;
    scene_.geoms[scene_.ngeom++] = g;
  }
  mjr_render(viewport, &scene_, &context_);

  // overlay: labels in one column, values in the next
  if (!decor.overlay.empty()) {
    std::string labels, values;
    for (const OverlayLine& line : decor.overlay) {
      labels += (labels.empty() ? "" : "\n") + line.label;
      values += (values.empty() ? "" : "\n") + line.value;
    }
    mjr_overlay(mjFONT_NORMAL, mjGRID_TOPLEFT, viewport, labels.c_str(), values.c_str(), &context_);
  }

  // rows come back bottom-up: flip them
  mjr_readPixels(bottom_up_.data(), nullptr, viewport, &context_);
  const size_t row = static_cast<size_t>(w) * 3;
  for (int y = 0; y < h; ++y) {
    std::memcpy(rgb_.data() + y * row, bottom_up_.data() + (h - 1 - y) * row, row);
  }
  return rgb_;
}

}  // namespace hrc
