// render_system_test.cpp: `augur-sim render` draws a PNG of one moment and an animated GIF of a
// whole episode (matplotlib through /usr/bin/python3, as a user runs it).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "process_support.hpp"

namespace {

using augur::sim::test::run_augur_sim;

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Frames in a GIF: one graphic control extension (21 F9 04) precedes each frame Pillow writes.
int gif_frames(const std::string& bytes) {
  int frames = 0;
  for (std::size_t at = bytes.find("\x21\xF9\x04"); at != std::string::npos;
       at = bytes.find("\x21\xF9\x04", at + 3)) {
    ++frames;
  }
  return frames;
}

TEST(RenderSystem, WritesAPngOfOneMomentAndAGifOfAWholeEpisode) {
  const std::string dir = ::testing::TempDir() + "/render_system";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  int status = 0;
  std::string out = run_augur_sim("render --seed 4 -o " + dir + "/scene.png", &status);
  ASSERT_EQ(status, 0) << out;
  EXPECT_EQ(read_bytes(dir + "/scene.png").substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_NE(out.find("seed 4"), std::string::npos) << out;

  out = run_augur_sim("render --episode --behavior triangle --seed 4 -o " + dir + "/episode.gif",
                      &status);
  ASSERT_EQ(status, 0) << out;
  const std::string gif = read_bytes(dir + "/episode.gif");
  EXPECT_EQ(gif.substr(0, 6), "GIF89a");
  EXPECT_GT(gif_frames(gif), 10) << "an animation of the whole episode";
}

// The plotting interpreter gets its arguments as a vector, never through a shell: a path with a
// quote and a command in it is just a file name.
TEST(RenderSystem, AnOutputPathWithAQuoteRunsNoCommand) {
  const std::string dir = ::testing::TempDir() + "/render_quote";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  // Through a shell, '...' would close the quote and run `touch pwned` in the working directory.
  const std::string png = dir + "/it's;touch pwned;'.png";
  std::filesystem::remove("pwned");
  int status = 0;
  const std::string out = run_augur_sim("render --seed 4 -o \"" + png + "\"", &status);
  ASSERT_EQ(status, 0) << out;
  EXPECT_EQ(read_bytes(png).substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_FALSE(std::filesystem::exists("pwned"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/pwned"));
}

// An output it cannot draw (a still as BMP, an episode as PNG) is refused before simulating,
// with a message naming the file and error 166.
TEST(RenderSystem, AnOutputOfTheWrongTypeIsAClearError) {
  for (const std::string& args :
       {"render --seed 4 -o " + ::testing::TempDir() + "/scene.bmp",
        "render --episode --seed 4 -o " + ::testing::TempDir() + "/episode.png"}) {
    int status = 0;
    const std::string out = run_augur_sim(args, &status);
    EXPECT_NE(status, 0) << args;
    EXPECT_NE(out.find(args.substr(args.rfind('/'))), std::string::npos) << out;
    EXPECT_NE(out.find("166"), std::string::npos) << out;
    EXPECT_EQ(out.find("Traceback"), std::string::npos) << out;
  }
}

}  // namespace
