// GvcpClient: a GigE Vision control-protocol client of its own, beside Aravis's connection, to ask a camera whether it
// still answers.
#pragma once

#include <netinet/in.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "capture/Result.h"

namespace flame::capture {

/// Reads and writes a GigE Vision camera's bootstrap registers over GVCP (UDP port 3956) from a
/// socket of its own, so another connection — Aravis's, which may be blocked in its own retries —
/// is not involved. A camera answers any host's READREG (one held by another controller, or in
/// exclusive mode, answers with an error status: still an answer). Each request waits `timeoutMs`
/// for its acknowledgement and is not retried. Not thread-safe; one per thread.
class GvcpClient {
 public:
  static constexpr uint32_t kControlChannelPrivilege = 0x0A00;  ///< 0 free, 2 control, 1 exclusive
  static constexpr uint16_t kPort = 3956;

  /// A client of the camera at IPv4 address `address` ("192.168.1.20"); errors name the address.
  static Result<GvcpClient> open(const std::string& address, int timeoutMs = 200);
  GvcpClient(GvcpClient&& other) noexcept;
  GvcpClient& operator=(GvcpClient&&) = delete;
  GvcpClient(const GvcpClient&) = delete;
  ~GvcpClient();

  /// The register's value; nullopt when the camera did not answer in time or refused.
  std::optional<uint32_t> read(uint32_t address);
  /// True when the camera acknowledged the write.
  bool write(uint32_t address, uint32_t value);
  /// True when the camera acknowledged the last request at all, with any status.
  bool answered() const { return answered_; }

  /// True when `text` is an IPv4 address in dotted form.
  static bool isIpv4(const std::string& text);

 private:
  GvcpClient(int fd, const sockaddr_in& camera, int timeoutMs) : fd_(fd), camera_(camera), timeoutMs_(timeoutMs) {}
  /// The acknowledgement's payload when its status is success.
  std::optional<std::vector<uint8_t>> request(uint16_t command, const std::vector<uint32_t>& words);

  int fd_ = -1;
  sockaddr_in camera_{};
  int timeoutMs_ = 200;
  uint16_t id_ = 0;
  bool answered_ = false;
};

}  // namespace flame::capture
