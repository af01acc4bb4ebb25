// flamectl loads the camera backends and video codecs only when a command needs them (capture/Module.h):
// what a process loads, seen through the dynamic loader's own log, and a missing or damaged module
// named in one line.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "support/GigeFakes.h"
#include "support/TestSupport.h"

namespace {

namespace fs = std::filesystem;
using flame::test::run;
using flame::test::runFlamectl;
using flame::test::scratchDir;

struct Loaded {
  flame::test::RunResult result;
  std::set<std::string> libraries;  ///< file names of every shared object the process loaded
};

/// Runs flamectl with the dynamic loader logging each object it loads (LD_DEBUG=files, on stderr
/// with the program's own lines; LD_DEBUG_OUTPUT keeps them apart).
Loaded runLogged(const std::vector<std::string>& args, const std::vector<std::string>& env = {}) {
  static int calls = 0;  // a folder of its own for each run's log files (ld.PID)
  const std::string log = scratchDir("ld" + std::to_string(++calls)) + "/ld";
  std::vector<std::string> argv = {"env", "LD_DEBUG=files", "LD_DEBUG_OUTPUT=" + log};
  argv.insert(argv.end(), env.begin(), env.end());
  argv.push_back(flame::test::flamectl());
  argv.insert(argv.end(), args.begin(), args.end());
  Loaded l;
  l.result = run(argv);
  for (const auto& entry : fs::directory_iterator(fs::path(log).parent_path())) {
    if (entry.path().filename().string().rfind("ld.", 0) != 0) continue;
    std::istringstream in(flame::test::readFile(entry.path().string()));
    std::string line;
    while (std::getline(in, line)) {
      // "     12345:	file=libz.so.1 [0];  needed by ./flamectl [0]" and "file=/path/lib.so [0];  dynamically loaded
      // by …"
      const auto at = line.find("file=");
      if (at == std::string::npos) continue;
      const auto end = line.find(" [", at);
      l.libraries.insert(fs::path(line.substr(at + 5, end - at - 5)).filename().string());
    }
  }
  return l;
}

bool loadedAny(const Loaded& l, const std::string& prefix) {
  return std::any_of(l.libraries.begin(), l.libraries.end(),
                     [&](const std::string& n) { return n.rfind(prefix, 0) == 0; });
}

std::string listed(const Loaded& l) {
  std::string s;
  for (const auto& n : l.libraries) s += n + " ";
  return s;
}

const std::vector<std::string> kHeavy = {"libflame_capture_aravis",
                                         "libflame_capture_libcamera",
                                         "libflame_capture_media",
                                         "libaravis",
                                         "libcamera",
                                         "libopencv_videoio",
                                         "libopencv_imgcodecs",
                                         "libavcodec",
                                         "libgio"};

TEST(Modules, HelpAndInfoLoadNoCameraBackendAndNoVideoCodec) {
  const std::string rec = flame::test::sourceDir() + "/fixtures/data/steady.flrec";
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"--help"}, {"info", rec}, {"curate", "--help"}}) {
    Loaded l = runLogged(args);
    ASSERT_EQ(l.result.exitCode, 0) << args[0] << ": " << l.result.err;
    ASSERT_FALSE(l.libraries.empty()) << "the loader logged nothing";
    for (const std::string& heavy : kHeavy) EXPECT_FALSE(loadedAny(l, heavy)) << args[0] << " loaded " << heavy;
    // libflame_capture, OpenCV core and imgproc, libtiff, libpng and what they need, under ASan too.
    EXPECT_LT(l.libraries.size(), 40u) << args[0] << ": " << listed(l);
    std::printf("flamectl %s: %zu shared libraries loaded\n", args[0].c_str(), l.libraries.size());
  }
}

TEST(Modules, AVideoLoadsTheMediaModuleAndACameraTheAravisModule) {
  const std::string dir = scratchDir();
  auto gen = runFlamectl({"--quiet", "fixtures", "generate", "--frames", "3", "--size", "32x32", "--out",
                          dir + "/f.flrec", "--video", dir + "/f.avi"});
  ASSERT_EQ(gen.exitCode, 0) << gen.err;
  Loaded video = runLogged({"info", dir + "/f.avi"});
  ASSERT_EQ(video.result.exitCode, 0) << video.result.err;
  EXPECT_TRUE(loadedAny(video, "libflame_capture_media")) << listed(video);
  EXPECT_TRUE(loadedAny(video, "libopencv_videoio"));
  EXPECT_FALSE(loadedAny(video, "libflame_capture_aravis"));
  EXPECT_FALSE(loadedAny(video, "libcamera"));
#ifdef FLAME_HAVE_ARAVIS
  flame::test::LoopbackLock lock;  // the demo camera binds 127.0.0.1:3956, as every GigE test's camera does
  Loaded camera = runLogged({"features", "fake:demo", "Width"});
  ASSERT_EQ(camera.result.exitCode, 0) << camera.result.err;
  EXPECT_TRUE(loadedAny(camera, "libflame_capture_aravis")) << listed(camera);
  EXPECT_TRUE(loadedAny(camera, "libaravis"));
  EXPECT_FALSE(loadedAny(camera, "libflame_capture_media"));
  EXPECT_FALSE(loadedAny(camera, "libcamera"));
#endif
}

TEST(Modules, AMissingOrDamagedModuleIsOneLineNamingItsFile) {
  const std::string dir = scratchDir();
  const std::string empty = dir + "/modules";
  fs::create_directories(empty);
  auto gen = runFlamectl({"--quiet", "fixtures", "generate", "--frames", "2", "--size", "32x32", "--out",
                          dir + "/f.flrec", "--video", dir + "/f.avi"});
  ASSERT_EQ(gen.exitCode, 0) << gen.err;
  const std::string env = "FLAME_MODULE_DIR=" + empty;
  auto ctl = [&](std::vector<std::string> args) {
    args.insert(args.begin(), {"env", env, flame::test::flamectl()});
    return run(args);
  };

  // A video with no media module: the video and the module are named, and nothing is written.
  auto video = ctl({"convert", dir + "/f.avi", "--out", dir + "/v.flrec"});
  EXPECT_EQ(video.exitCode, 1);
  EXPECT_EQ(video.err, "flamectl: " + dir + "/f.avi: cannot read videos: " + empty +
                           "/libflame_capture_media.so: cannot load the media module: cannot open shared object "
                           "file: No such file or directory\n");
  EXPECT_FALSE(fs::exists(dir + "/v.flrec"));
  // Recordings need no module.
  auto info = ctl({"info", dir + "/f.flrec"});
  EXPECT_EQ(info.exitCode, 0) << info.err;

#ifdef FLAME_HAVE_ARAVIS
  auto camera = ctl({"record", "--source", "fake:demo", "--frames", "2", "--out", dir + "/r.flrec"});
  EXPECT_NE(camera.exitCode, 0);
  EXPECT_EQ(camera.err, "flamectl: fake: " + empty +
                            "/libflame_capture_aravis.so: cannot load the aravis module: cannot open shared object "
                            "file: No such file or directory\n");
  EXPECT_FALSE(fs::exists(dir + "/r.flrec"));
  // `devices` still lists what it can and says why the rest is missing.
  auto devices = ctl({"devices"});
  EXPECT_EQ(devices.exitCode, 0) << devices.err;
  EXPECT_NE(devices.out.find("aravis: " + empty + "/libflame_capture_aravis.so: cannot load"), std::string::npos)
      << devices.out;
#endif

  // A damaged module (not a shared object) is refused with the loader's reason, never run.
  flame::test::writeFile(empty + "/libflame_capture_media.so", "not an ELF file\n");
  auto damaged = ctl({"info", dir + "/f.avi"});
  EXPECT_EQ(damaged.exitCode, 1);
  EXPECT_NE(damaged.err.find(empty + "/libflame_capture_media.so: cannot load the media module: "), std::string::npos)
      << damaged.err;
  EXPECT_EQ(std::count(damaged.err.begin(), damaged.err.end(), '\n'), 1) << damaged.err;
}

}  // namespace
