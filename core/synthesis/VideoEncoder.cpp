// VideoEncoder: ffmpeg fed through a pipe by a writer thread, its output renamed into place when whole.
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
                          const std::string& comment, Input input) {
  if (pid_ > 0 || thread_.joinable()) return fail(path + ": encoder already open");
  if (width <= 0 || height <= 0 || width > 16384 || height > 16384)
    return fail(path + ": frame size must lie in 1..16384 each way, got " + std::to_string(width) + "x" +
                std::to_string(height));
  if (!(fps > 0 && fps <= 1000)) return fail(path + ": frame rate must lie in (0, 1000]");
  path_ = path;
  width_ = width;
  height_ = height;
  input_ = input;
  // The temporary keeps the .mp4 ending so ffmpeg picks the container from it.
  tmp_ = path + ".partial.mp4";
  log_ = path + ".ffmpeg.log";
  int pipefd[2];
  if (pipe2(pipefd, O_CLOEXEC) != 0) return fail(path + ": cannot create a pipe: " + std::strerror(errno));
  // A frame is 1.5-3 MB: the largest pipe an unprivileged process may ask for (1 MiB by default,
  // against 64 KiB) takes it in a few writes instead of 25-50 wake-ups of each side. Best effort.
  (void)fcntl(pipefd[1], F_SETPIPE_SZ, 1 << 20);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, pipefd[0], 0);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  char size[32], rate[32];
  const bool yuv = input == Input::Yuv420;
  // YUV frames come padded already; RGB ones are padded by ffmpeg's filter below.
  std::snprintf(size, sizeof size, "%dx%d", yuv ? paddedWidth() : width, yuv ? paddedHeight() : height);
  std::snprintf(rate, sizeof rate, "%.6g", fps);
  // -xerror: without it ffmpeg exits 0 after "Error writing trailer of OUT: File too large", and a
  // cut-off video was renamed into place as whole.
  std::vector<std::string> args = {"ffmpeg", "-hide_banner", "-loglevel", "error",    "-xerror",
                                   "-y",     "-f",           "rawvideo",  "-pix_fmt", yuv ? "yuv420p" : "rgb24",
                                   "-s",     size,           "-r",        rate,       "-i",
                                   "-",      "-an"};
  // yuv420p halves the chroma each way, so H.264 needs an even size: an odd width or height gets
  // one black column or row on the right or at the bottom.
  if (!yuv && (width % 2 || height % 2)) {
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
  queue_.clear();
  spare_.clear();
  stopping_ = broken_ = writing_ = false;
  queued_ = written_ = 0;
  thread_ = std::thread([this] { run(); });
  return {};
}

Status VideoEncoder::checkFrame(const cv::Mat& frame) const {
  if (input_ == Input::Yuv420) {
    if (frame.type() != CV_8UC1 || frame.cols != paddedWidth() || frame.rows != paddedHeight() * 3 / 2 ||
        !frame.isContinuous())
      return fail(path_ + ": frame is not " + std::to_string(paddedWidth()) + "x" + std::to_string(paddedHeight()) +
                  " YUV 4:2:0");
  } else if (frame.type() != CV_8UC3 || frame.cols != width_ || frame.rows != height_) {
    return fail(path_ + ": frame is not " + std::to_string(width_) + "x" + std::to_string(height_) + " RGB");
  }
  return {};
}

Status VideoEncoder::write(const cv::Mat& frame) {
  if (fd_ < 0) return fail(path_ + ": encoder not open");
  FLAME_TRY(checkFrame(frame));
  cv::Mat copy;
  {
    std::lock_guard lock(mutex_);
    if (!spare_.empty()) {
      copy = std::move(spare_.back());
      spare_.pop_back();
    }
  }
  frame.copyTo(copy);  // continuous, and reuses a spare buffer of the same size
  return submit(copy);
}

Status VideoEncoder::submit(cv::Mat& frame) {
  if (fd_ < 0) return fail(path_ + ": encoder not open");
  FLAME_TRY(checkFrame(frame));
  if (!frame.isContinuous()) return write(frame.clone());
  {
    std::unique_lock lock(mutex_);
    cv_.wait(lock, [&] { return broken_ || queue_.size() < kQueueDepth; });
    if (!broken_) {
      queue_.push_back(std::move(frame));
      frame = cv::Mat();
      ++queued_;
      if (!spare_.empty()) {
        frame = std::move(spare_.back());
        spare_.pop_back();
      }
    }
  }
  cv_.notify_all();
  bool broken;
  {
    std::lock_guard lock(mutex_);
    broken = broken_;
  }
  // ffmpeg stopped reading: its own reason, and nothing left behind.
  if (broken) return finish();
  return {};
}

void VideoEncoder::run() {
  while (true) {
    cv::Mat frame;
    {
      std::unique_lock lock(mutex_);
      cv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping, and everything written
      frame = std::move(queue_.front());
      queue_.pop_front();
      writing_ = true;
    }
    cv_.notify_all();  // a place in the queue is free
    const char* p = frame.ptr<char>();
    size_t left = frame.total() * frame.elemSize();
    bool ok = true;
    while (left > 0) {
      const ssize_t n = ::write(fd_, p, left);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        ok = false;
        break;
      }
      p += n;
      left -= static_cast<size_t>(n);
    }
    {
      std::lock_guard lock(mutex_);
      writing_ = false;
      if (ok) {
        ++written_;
        if (spare_.size() < 2) spare_.push_back(std::move(frame));
      } else {
        broken_ = true;
        queue_.clear();
      }
    }
    cv_.notify_all();
    if (!ok) return;
  }
}

void VideoEncoder::stopWriter() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

Status VideoEncoder::close() {
  if (fd_ < 0 && pid_ < 0) return fail(path_ + ": encoder not open");
  return finish();
}

Status VideoEncoder::finish() {
  stopWriter();
  const bool whole = !broken_ && written_ == queued_;
  int status = 0;
  waitpid(pid_, &status, 0);
  pid_ = -1;
  const bool ffmpegFailed = !WIFEXITED(status) || WEXITSTATUS(status) != 0;
  if (ffmpegFailed || !whole) {
    // ffmpeg's first line says why (a full disk: "… No space left on device"); the log and the
    // partial video go, so a failed export leaves nothing behind.
    std::ifstream in(log_);
    std::string first;
    std::getline(in, first);
    unlink(tmp_.c_str());
    unlink(log_.c_str());
    if (first.empty() && WIFSIGNALED(status)) first = std::string("killed by signal ") + strsignal(WTERMSIG(status));
    if (!ffmpegFailed)
      return fail(path_ + ": ffmpeg stopped reading its input after " + std::to_string(written_) + " of " +
                  std::to_string(queued_) + " frames");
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
  // ffmpeg first: a writer blocked on the pipe then fails at once instead of filling it.
  if (pid_ > 0) kill(pid_, SIGKILL);
  {
    std::lock_guard lock(mutex_);
    queue_.clear();
  }
  stopWriter();
  if (pid_ > 0) {
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
    unlink(tmp_.c_str());
    unlink(log_.c_str());
  }
}

}  // namespace flame::synthesis
