// Headless offscreen rendering of a MuJoCo scene through OSMesa, with text overlays and extra
// decoration geoms. Knows nothing of the twin: it draws any (m, d).
#ifndef HRC_RENDER_RENDERER_H_
#define HRC_RENDER_RENDERER_H_

#include <mujoco/mujoco.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace hrc {

// A bad render request (size, camera) or a failure of the GL context.
class RenderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What to render: frame size in pixels (both even, for yuv420p video) and a named camera of the
// model.
struct RenderOptions {
  int width = 640;
  int height = 480;
  std::string camera = "overview";
};

// A line of overlay text: a label and its value, drawn as two columns.
struct OverlayLine {
  std::string label;
  std::string value;
};

// Extra things drawn into one frame: overlay text in the top-left corner and extra geoms
// (e.g. safety zones) added to the scene after the model's own geoms.
struct FrameDecor {
  std::vector<OverlayLine> overlay;
  std::vector<mjvGeom> geoms;
};

// Returns the names of the cameras defined in `m`.
std::vector<std::string> CameraNames(const mjModel* m);

// Checks `options` against `m`: even width and height in [16, 4096], a camera of the model.
// Throws RenderError naming the option and the accepted values.
void ValidateRenderOptions(const mjModel* m, const RenderOptions& options);

// An OSMesa GL context, a MuJoCo scene and render context for one model and frame size.
// Thread-safety: a Renderer must be created, used and destroyed on one thread, and only one
// Renderer may be current per thread (OSMesa binds the context to the calling thread).
class Renderer {
 public:
  // Creates the context for model `m` (which must outlive the Renderer). Throws RenderError
  // for invalid options or when no OSMesa context can be made.
  Renderer(const mjModel* m, const RenderOptions& options);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Renders the scene of (m, d) with `decor` and returns the frame as RGB bytes, rows top-down
  // (width * height * 3). `m` must be the model given at construction or a copy of it; `d` is
  // only read (MuJoCo's scene update takes a non-const pointer).
  const std::vector<unsigned char>& Render(const mjModel* m, mjData* d, const FrameDecor& decor);

  int width() const { return options_.width; }
  int height() const { return options_.height; }

 private:
  struct Gl;
  RenderOptions options_;
  std::unique_ptr<Gl> gl_;
  mjvScene scene_;
  mjvCamera camera_;
  mjvOption option_;
  mjrContext context_;
  std::vector<unsigned char> bottom_up_, rgb_;
};

}  // namespace hrc

#endif  // HRC_RENDER_RENDERER_H_
