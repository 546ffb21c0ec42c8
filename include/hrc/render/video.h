// H.264 MP4 video files written through the ffmpeg command-line tool.
#ifndef HRC_RENDER_VIDEO_H_
#define HRC_RENDER_VIDEO_H_

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace hrc {

// A failure to write a video (ffmpeg missing or failing, a bad path).
class VideoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Subprocess;

// Encodes RGB frames into an H.264 (yuv420p) MP4 that common players open. The file appears
// at `path` only when Close() succeeds (it is written to a temporary name first).
// Not thread-safe: one thread writes one video.
class VideoWriter {
 public:
  // Starts ffmpeg for frames of `width` x `height` (both even) at `fps` frames per second.
  // Throws VideoError naming the problem.
  VideoWriter(const std::string& path, int width, int height, double fps);
  // Abandons an unclosed video: the temporary file is removed.
  ~VideoWriter();
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  // Appends one frame: width * height * 3 bytes, RGB, rows top-down.
  void Write(const std::vector<unsigned char>& rgb);

  // Finishes the file and moves it into place. Throws VideoError if ffmpeg failed.
  void Close();

  int frames() const { return frames_; }

 private:
  std::string path_, temp_path_;
  int width_, height_;
  int frames_ = 0;
  std::unique_ptr<Subprocess> ffmpeg_;
};

}  // namespace hrc

#endif  // HRC_RENDER_VIDEO_H_
