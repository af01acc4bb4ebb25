// GigE Vision fakes for tests: a lock that keeps fakes of concurrent tests apart, and
// arv-fake-gv-camera-0.8 run as a child process.
#pragma once

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "capture/aravis/GvcpClient.h"

namespace flame::test {

constexpr const char* kFakeTool = "arv-fake-gv-camera-0.8";

// Every GigE fake on this host binds 127.0.0.1:3956: tests that start one take this lock so that
// ctest -j cannot run two at once.
class LoopbackLock {
 public:
  LoopbackLock() {
    fd_ = ::open("/tmp/flame-gige-loopback.lock", O_CREAT | O_RDWR, 0666);
    if (fd_ >= 0) ::flock(fd_, LOCK_EX);
  }
  ~LoopbackLock() {
    if (fd_ >= 0) ::close(fd_);
  }

 private:
  int fd_ = -1;
};

// arv-fake-gv-camera-0.8 as a child process.
class ExternalFake {
 public:
  /// `genicam`: an XML file for -g ("" for Aravis's own description).
  /// `serial`: its serial number ("" for the tool's own, GV01).
  explicit ExternalFake(int lostPerThousand, const std::string& genicam = "", const std::string& serial = "") {
    std::string ratio = std::to_string(lostPerThousand);
    std::vector<std::string> args{kFakeTool, "-i", "127.0.0.1", "-r", ratio};
    if (!genicam.empty()) args.insert(args.end(), {"-g", genicam});
    if (!serial.empty()) args.insert(args.end(), {"-s", serial});
    // Everything the child needs is allocated before fork(): the parent may have other threads.
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_ = fork();
    if (pid_ == 0) {
      int null = ::open("/dev/null", O_RDWR);
      dup2(null, 1);
      dup2(null, 2);
      execvp(kFakeTool, argv.data());
      _exit(127);
    }
  }
  ~ExternalFake() { kill(); }
  void kill() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
      pid_ = -1;
    }
  }
  pid_t pid() const { return pid_; }
  /// SIGSTOP, and waits until the fake has stopped: a signal is delivered asynchronously, and a
  /// request sent at once could still be answered (a setting then "succeeded" on a stopped camera).
  void stop() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGSTOP);
    int status = 0;
    while (waitpid(pid_, &status, WUNTRACED) == pid_ && !WIFSTOPPED(status) && !WIFEXITED(status) &&
           !WIFSIGNALED(status)) {
    }
  }
  void resume() {
    if (pid_ > 0) ::kill(pid_, SIGCONT);
  }
  /// Waits until the fake answers a GVCP request on 127.0.0.1:3956 (each waits 200 ms): "" once it
  /// does, else what did not happen, for the test's assertion: ASSERT_EQ(fake.waitUntilUp(), "").
  /// Nothing takes control of it, so it is free for what the test opens next.
  std::string waitUntilUp(double timeoutS = 10.0) {
    const std::string down = std::string(kFakeTool) + " did not answer on 127.0.0.1:3956 within " +
                             std::to_string(static_cast<int>(timeoutS)) + " s";
    auto client = capture::GvcpClient::open("127.0.0.1", 200);
    if (!client) return down + " (" + client.error() + ")";
    timeval start{}, now{};
    gettimeofday(&start, nullptr);
    do {
      if (waitpid(pid_, nullptr, WNOHANG) == pid_) {
        pid_ = -1;  // reaped
        return std::string(kFakeTool) + " exited before it answered";
      }
      (void)client->read(capture::GvcpClient::kControlChannelPrivilege);
      if (client->answered()) return "";
      gettimeofday(&now, nullptr);
    } while ((now.tv_sec - start.tv_sec) + (now.tv_usec - start.tv_usec) / 1e6 < timeoutS);
    return down;
  }

 private:
  pid_t pid_ = -1;
};

/// A GVCP client of its own on 127.0.0.1:3956 (another program, as the camera sees it): reads and
/// writes bootstrap registers, so a test can see when flamectl holds the camera (CCP, 0x0A00) or
/// hold it itself. Each request waits 200 ms for its acknowledgement. (capture::GvcpClient, the
/// one flamectl's open watches a camera with, on the loopback address.)
class GvcpClient {
 public:
  static constexpr uint32_t kControlChannelPrivilege = capture::GvcpClient::kControlChannelPrivilege;
  GvcpClient() : client_(capture::GvcpClient::open("127.0.0.1", 200).value()) {}
  std::optional<uint32_t> read(uint32_t address) { return client_.read(address); }
  bool write(uint32_t address, uint32_t value) { return client_.write(address, value); }

 private:
  capture::GvcpClient client_;
};

}  // namespace flame::test
