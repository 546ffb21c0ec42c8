#include "hrc/render/video.h"

#include <cstdio>
#include <filesystem>

#include "subprocess.h"

namespace hrc {

VideoWriter::VideoWriter(const std::string& path, int width, int height, double fps)
    : path_(path), temp_path_(path + ".part"), width_(width), height_(height) {
  if (width < 2 || height < 2 || width % 2 || height % 2) {
    throw VideoError("video " + path + ": frame size " + std::to_string(width) + "x" +
                     std::to_string(height) + " must be even in both directions");
  }
  if (!(fps > 0 && fps <= 240)) {
    throw VideoError("video " + path + ": fps " + std::to_string(fps) + " must be in (0, 240]");
  }
  std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent)) {
    throw VideoError("video " + path + ": folder " + parent.string() + " does not exist");
  }
  char rate[32];
  std::snprintf(rate, sizeof rate, "%.6g", fps);
  std::vector<std::string> argv = {
      "ffmpeg", "-nostdin", "-hide_banner", "-loglevel", "error", "-y",
      // raw RGB frames on stdin
      "-f", "rawvideo", "-pix_fmt", "rgb24", "-s",
      std::to_string(width) + "x" + std::to_string(height), "-framerate", rate, "-i", "-",
      // H.264 in yuv420p, index at the front so players start at once
      "-c:v", "libx264", "-preset", "veryfast", "-crf", "26", "-pix_fmt", "yuv420p", "-movflags",
      "+faststart", "-f", "mp4", temp_path_};
  try {
    ffmpeg_ = std::make_unique<Subprocess>(argv, "apt-get install -y ffmpeg");
  } catch (const std::exception& e) {
    throw VideoError("video " + path + ": " + e.what());
  }
}

VideoWriter::~VideoWriter() {
  if (ffmpeg_) {
    ffmpeg_->Finish();
    std::error_code ec;
    std::filesystem::remove(temp_path_, ec);
  }
}

void VideoWriter::Write(const std::vector<unsigned char>& rgb) {
  if (!ffmpeg_) throw VideoError("video " + path_ + ": already closed");
  if (rgb.size() != static_cast<size_t>(width_) * height_ * 3) {
    throw VideoError("video " + path_ + ": frame of " + std::to_string(rgb.size()) +
                     " bytes, expected " + std::to_string(width_ * height_ * 3));
  }
  if (!ffmpeg_->Write(rgb.data(), rgb.size())) {
    int status = ffmpeg_->Finish();
    std::string message = ffmpeg_->FailureMessage(status);
    ffmpeg_.reset();
    std::error_code ec;
    std::filesystem::remove(temp_path_, ec);
    throw VideoError("video " + path_ + ": " + message);
  }
  ++frames_;
}

void VideoWriter::Close() {
  if (!ffmpeg_) return;
  int status = ffmpeg_->Finish();
  std::string message = ffmpeg_->FailureMessage(status);
  ffmpeg_.reset();
  std::error_code ec;
  if (status != 0) {
    std::filesystem::remove(temp_path_, ec);
    throw VideoError("video " + path_ + ": " + message);
  }
  std::filesystem::rename(temp_path_, path_, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(temp_path_, ignored);
    throw VideoError("video " + path_ + ": cannot move it into place: " + ec.message());
  }
}

}  // namespace hrc
