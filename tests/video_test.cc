// MP4 writing through ffmpeg: the file decodes as H.264 yuv420p with every frame written.
#include "hrc/render/video.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

namespace hrc {
namespace {

std::string Shell(const std::string& cmd) {
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  std::string out;
  char buf[1024];
  while (size_t n = std::fread(buf, 1, sizeof(buf), p)) out.append(buf, n);
  pclose(p);
  return out;
}

std::vector<unsigned char> Frame(int w, int h, int k) {
  std::vector<unsigned char> rgb(static_cast<size_t>(w) * h * 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      unsigned char* p = &rgb[3 * (y * w + x)];
      p[0] = static_cast<unsigned char>(4 * x + k);
      p[1] = static_cast<unsigned char>(4 * y);
      p[2] = static_cast<unsigned char>(8 * k);
    }
  }
  return rgb;
}

TEST(VideoTest, WritesDecodableH264WithAllFrames) {
  std::string path = testing::TempDir() + "/video_test.mp4";
  std::filesystem::remove(path);
  VideoWriter video(path, 64, 48, 10);
  for (int k = 0; k < 23; ++k) video.Write(Frame(64, 48, k));
  EXPECT_FALSE(std::filesystem::exists(path)) << "visible before Close";
  video.Close();
  EXPECT_EQ(video.frames(), 23);
  ASSERT_TRUE(std::filesystem::exists(path));
  std::string probe = Shell(
      "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
      "stream=codec_name,pix_fmt,width,height,nb_read_frames,avg_frame_rate -of csv=p=0 " +
      path);
  EXPECT_EQ(probe, "h264,64,48,yuv420p,10/1,23\n");
}

TEST(VideoTest, RejectsOddSizeAndBadFps) {
  std::string path = testing::TempDir() + "/odd.mp4";
  EXPECT_THROW(VideoWriter(path, 63, 48, 10), VideoError);
  EXPECT_THROW(VideoWriter(path, 64, 48, 0), VideoError);
}

TEST(VideoTest, MissingFolderIsNamed) {
  try {
    VideoWriter video("/nonexistent/dir/a.mp4", 64, 48, 10);
    ADD_FAILURE() << "accepted";
  } catch (const VideoError& e) {
    EXPECT_NE(std::string(e.what()).find("folder /nonexistent/dir does not exist"),
              std::string::npos)
        << e.what();
  }
}

TEST(VideoTest, WrongFrameSizeThrows) {
  VideoWriter video(testing::TempDir() + "/wrong.mp4", 64, 48, 10);
  EXPECT_THROW(video.Write(Frame(32, 48, 0)), VideoError);
}

TEST(VideoTest, UnclosedVideoLeavesNoFile) {
  std::string path = testing::TempDir() + "/unclosed.mp4";
  std::filesystem::remove(path);
  {
    VideoWriter video(path, 64, 48, 10);
    video.Write(Frame(64, 48, 0));
  }
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(path + ".part"));
}

}  // namespace
}  // namespace hrc
