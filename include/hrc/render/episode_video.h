// Renders evaluation episodes of the twin: frame decoration (overlay and SSM zones around the
// human) and an episode runner that writes an MP4 and records a timeline on the way.
#ifndef HRC_RENDER_EPISODE_VIDEO_H_
#define HRC_RENDER_EPISODE_VIDEO_H_

#include <string>

#include "hrc/base/config.h"
#include "hrc/env/env.h"
#include "hrc/env/policy.h"
#include "hrc/render/renderer.h"
#include "hrc/render/timeline.h"

namespace hrc {

// Returns the overlay (time, action, override, separation and zone, halts, human task) and the
// SSM zone outlines around the human (S_p and the slowing distance, horizontal projection,
// coloured by the zone the robot is in) for the current state of `twin`. With `belief` (tracked
// mode: the goal filter's estimate now), also the filter's two most likely zones, the true
// target and the expected time to leaving as text, and a bar in front of every human zone as
// tall as its posterior, the true target's standing on a white disc.
FrameDecor DecorateFrame(const Twin& twin, const std::string& policy_name,
                         const IntentEstimate* belief = nullptr);

// What an episode video should be.
struct EpisodeVideoOptions {
  RenderConfig render;        // size, camera, fps, speed, max_seconds, timeline_dt
  std::string video_path;     // the MP4 to write; empty: frames are rendered but not encoded
  bool render_frames = true;  // false: no rendering at all (the reference run of tests)
};

// What rendering an episode did.
struct EpisodeVideoResult {
  EpisodeStats stats;  // of the whole episode (it runs to its end after max_seconds)
  Timeline timeline;
  int frames = 0;
  double render_s = 0;       // wall time in scene update, GL rendering and read-back
  double frames_wall_s = 0;  // wall time from the start to the last frame (incl. encoding)
  double wall_s = 0;         // wall time of the whole episode incl. encoding
};

// Runs one evaluation episode of `policy` from `seed` on the cell of `config`, rendering a
// frame every render.speed / render.fps simulated seconds until render.max_seconds. The
// episode's outcome is the same as without rendering (the renderer only reads the twin).
// Throws RenderError or VideoError.
EpisodeVideoResult RenderEpisode(const Config& config, const std::string& policy_name,
                                 Policy* policy, uint64_t seed, const EpisodeVideoOptions& options);

}  // namespace hrc

#endif  // HRC_RENDER_EPISODE_VIDEO_H_
