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

 private:
  pid_t pid_ = -1;
};

/// A GVCP client of its own on 127.0.0.1:3956 (another program, as the camera sees it): reads and
/// writes bootstrap registers, so a test can see when flamectl holds the camera (CCP, 0x0A00) or
/// hold it itself. Each request waits 200 ms for its acknowledgement.
class GvcpClient {
 public:
  static constexpr uint32_t kControlChannelPrivilege = 0x0A00;  ///< 0 free, 2 control, 1 exclusive
  GvcpClient() {
    fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
    timeval tv{0, 200000};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    camera_.sin_family = AF_INET;
    camera_.sin_port = htons(3956);
    camera_.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  }
  ~GvcpClient() {
    if (fd_ >= 0) ::close(fd_);
  }
  GvcpClient(const GvcpClient&) = delete;
  GvcpClient& operator=(const GvcpClient&) = delete;

  /// The register's value; nullopt when the camera did not answer or refused.
  std::optional<uint32_t> read(uint32_t address) {
    auto ack = request(0x0080, {address});
    if (!ack || ack->size() < 4) return std::nullopt;
    return word(*ack, 0);
  }
  /// True when the camera acknowledged the write.
  bool write(uint32_t address, uint32_t value) { return request(0x0082, {address, value}).has_value(); }

 private:
  static uint32_t word(const std::vector<uint8_t>& b, std::size_t at) {
    return uint32_t{b[at]} << 24 | uint32_t{b[at + 1]} << 16 | uint32_t{b[at + 2]} << 8 | b[at + 3];
  }
  // GVCP: key 0x42, flags (ack wanted), command, payload length, request id; big-endian words.
  std::optional<std::vector<uint8_t>> request(uint16_t command, const std::vector<uint32_t>& words) {
    const uint16_t id = ++id_;
    const uint16_t length = static_cast<uint16_t>(4 * words.size());
    std::vector<uint8_t> packet = {0x42,
                                   0x01,
                                   static_cast<uint8_t>(command >> 8),
                                   static_cast<uint8_t>(command),
                                   static_cast<uint8_t>(length >> 8),
                                   static_cast<uint8_t>(length),
                                   static_cast<uint8_t>(id >> 8),
                                   static_cast<uint8_t>(id)};
    for (uint32_t w : words)
      for (int shift = 24; shift >= 0; shift -= 8) packet.push_back(static_cast<uint8_t>(w >> shift));
    if (::sendto(fd_, packet.data(), packet.size(), 0, reinterpret_cast<const sockaddr*>(&camera_), sizeof camera_) < 0)
      return std::nullopt;
    for (;;) {
      uint8_t reply[576];
      const ssize_t n = ::recv(fd_, reply, sizeof reply, 0);
      if (n < 8) return std::nullopt;  // timed out
      const uint16_t status = static_cast<uint16_t>(reply[0] << 8 | reply[1]);
      const uint16_t ackId = static_cast<uint16_t>(reply[6] << 8 | reply[7]);
      if (ackId != id) continue;  // a late answer to an earlier request
      if (status != 0) return std::nullopt;
      return std::vector<uint8_t>(reply + 8, reply + n);
    }
  }
  int fd_ = -1;
  sockaddr_in camera_{};
  uint16_t id_ = 0;
};

}  // namespace flame::test
