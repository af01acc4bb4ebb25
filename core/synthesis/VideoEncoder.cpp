// VideoEncoder: spawns ffmpeg with a pipe on its standard input and renames its output when whole.
#include "core/synthesis/VideoEncoder.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

#include "capture/FileIo.h"

extern char** environ;

namespace flame::synthesis {

VideoEncoder::~VideoEncoder() { abort(); }

Status VideoEncoder::open(const std::string& path, int width, int height, double fps, const std::string& preset,
                          const std::string& comment) {
  if (width <= 0 || height <= 0 || width > 16384 || height > 16384)
    return fail(path + ": frame size must lie in 1..16384 each way, got " + std::to_string(width) + "x" +
                std::to_string(height));
  if (!(fps > 0 && fps <= 1000)) return fail(path + ": frame rate must lie in (0, 1000]");
  path_ = path;
  width_ = width;
  height_ = height;
  // The temporary keeps the .mp4 ending so ffmpeg picks the container from it.
  tmp_ = path + ".partial.mp4";
  log_ = path + ".ffmpeg.log";
  int pipefd[2];
  if (pipe2(pipefd, O_CLOEXEC) != 0) return fail(path + ": cannot create a pipe: " + std::strerror(errno));
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, pipefd[0], 0);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  char size[32], rate[32];
  std::snprintf(size, sizeof size, "%dx%d", width, height);
  std::snprintf(rate, sizeof rate, "%.6g", fps);
  // -xerror: without it ffmpeg exits 0 after "Error writing trailer of OUT: File too large", and a
  // cut-off video was renamed into place as whole.
  std::vector<std::string> args = {"ffmpeg", "-hide_banner", "-loglevel", "error", "-xerror", "-y",
                                   "-f",     "rawvideo",     "-pix_fmt",  "rgb24", "-s",      size,
                                   "-r",     rate,           "-i",        "-",     "-an"};
  // yuv420p halves the chroma each way, so H.264 needs an even size: an odd width or height gets
  // one black column or row on the right or at the bottom.
  if (width % 2 || height % 2) {
    const std::vector<std::string> pad = {
        "-vf", "pad=" + std::to_string(paddedWidth()) + ":" + std::to_string(paddedHeight()) + ":0:0:black"};
    args.insert(args.end(), pad.begin(), pad.end());
  }
  for (const char* a : {"-c:v", "libx264", "-preset"}) args.emplace_back(a);
  args.push_back(preset);
  for (const char* a : {"-pix_fmt", "yuv420p", "-movflags", "+faststart"}) args.emplace_back(a);
  if (!comment.empty()) {
    args.emplace_back("-metadata");
    args.push_back("comment=" + comment);
  }
  args.push_back(tmp_);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  int rc = posix_spawnp(&pid_, "ffmpeg", &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(pipefd[0]);
  if (rc != 0) {
    ::close(pipefd[1]);
    pid_ = -1;
    return fail(path + ": cannot start ffmpeg (" + std::strerror(rc) + "); install the ffmpeg package");
  }
  fd_ = pipefd[1];
  // A dead ffmpeg must turn into an error from write(), not a SIGPIPE that ends the process.
  signal(SIGPIPE, SIG_IGN);
  return {};
}

Status VideoEncoder::write(const cv::Mat& rgb) {
  if (fd_ < 0) return fail(path_ + ": encoder not open");
  if (rgb.type() != CV_8UC3 || rgb.cols != width_ || rgb.rows != height_)
    return fail(path_ + ": frame is not " + std::to_string(width_) + "x" + std::to_string(height_) + " RGB");
  for (int y = 0; y < rgb.rows; ++y) {
    const char* p = rgb.ptr<char>(y);
    size_t left = static_cast<size_t>(rgb.cols) * 3;
    while (left > 0) {
      ssize_t n = ::write(fd_, p, left);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return finish();  // ffmpeg ended: its own reason, and nothing left behind
      p += n;
      left -= static_cast<size_t>(n);
    }
  }
  return {};
}

Status VideoEncoder::close() {
  if (fd_ < 0 && pid_ < 0) return fail(path_ + ": encoder not open");
  return finish();
}

Status VideoEncoder::finish() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  int status = 0;
  waitpid(pid_, &status, 0);
  pid_ = -1;
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    // ffmpeg's first line says why (a full disk: "… No space left on device"); the log and the
    // partial video go, so a failed export leaves nothing behind.
    std::ifstream in(log_);
    std::string first;
    std::getline(in, first);
    unlink(tmp_.c_str());
    unlink(log_.c_str());
    if (first.empty() && WIFSIGNALED(status)) first = std::string("killed by signal ") + strsignal(WTERMSIG(status));
    return fail(path_ + ": ffmpeg failed" + (first.empty() ? "" : ": " + first));
  }
  unlink(log_.c_str());
  if (Status s = capture::replaceDurably(tmp_, path_); !s) {
    unlink(tmp_.c_str());
    return s;
  }
  return {};
}

void VideoEncoder::abort() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (pid_ > 0) {
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
    unlink(tmp_.c_str());
    unlink(log_.c_str());
  }
}

}  // namespace flame::synthesis
