// GvcpClient: READREG and WRITEREG packets (GigE Vision 2.0, section 16), each waited for with poll.
#include "capture/aravis/GvcpClient.h"

#include <arpa/inet.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>

#include "capture/FileIo.h"

namespace flame::capture {

bool GvcpClient::isIpv4(const std::string& text) {
  in_addr a{};
  return ::inet_pton(AF_INET, text.c_str(), &a) == 1;
}

Result<GvcpClient> GvcpClient::open(const std::string& address, int timeoutMs) {
  sockaddr_in camera{};
  camera.sin_family = AF_INET;
  camera.sin_port = htons(kPort);
  if (::inet_pton(AF_INET, address.c_str(), &camera.sin_addr) != 1)
    return fail(address + ": not an IPv4 address (a GigE Vision camera's GVCP client needs one)");
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return fail(address + ": cannot open a UDP socket: " + errnoText(errno));
  return GvcpClient(fd, camera, timeoutMs);
}

GvcpClient::GvcpClient(GvcpClient&& other) noexcept
    : fd_(other.fd_), camera_(other.camera_), timeoutMs_(other.timeoutMs_), id_(other.id_), answered_(other.answered_) {
  other.fd_ = -1;
}

GvcpClient::~GvcpClient() {
  if (fd_ >= 0) ::close(fd_);
}

std::optional<uint32_t> GvcpClient::read(uint32_t address) {
  auto ack = request(0x0080, {address});  // READREG_CMD
  if (!ack || ack->size() < 4) return std::nullopt;
  const auto& b = *ack;
  return uint32_t{b[0]} << 24 | uint32_t{b[1]} << 16 | uint32_t{b[2]} << 8 | b[3];
}

bool GvcpClient::write(uint32_t address, uint32_t value) {
  return request(0x0082, {address, value}).has_value();  // WRITEREG_CMD
}

// Key 0x42, flags 0x01 (acknowledge), command, payload length, request id; big-endian words.
std::optional<std::vector<uint8_t>> GvcpClient::request(uint16_t command, const std::vector<uint32_t>& words) {
  answered_ = false;
  if (++id_ == 0) id_ = 1;  // 0 is not a request id
  const uint16_t id = id_;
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
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeoutMs_);
  for (;;) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) return std::nullopt;
    pollfd p{fd_, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(left));
    if (ready < 0 && errno == EINTR) continue;
    if (ready <= 0) return std::nullopt;
    uint8_t reply[576];
    const ssize_t n = ::recv(fd_, reply, sizeof reply, MSG_DONTWAIT);
    if (n < 8) continue;  // not a GVCP acknowledgement
    const uint16_t status = static_cast<uint16_t>(reply[0] << 8 | reply[1]);
    const uint16_t ackId = static_cast<uint16_t>(reply[6] << 8 | reply[7]);
    if (ackId != id) continue;  // a late answer to an earlier request
    answered_ = true;
    if (status != 0) return std::nullopt;
    return std::vector<uint8_t>(reply + 8, reply + n);
  }
}

}  // namespace flame::capture
