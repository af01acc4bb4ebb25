// V4l2Device: the thin system-call layer under the V4L2 backend (open/ioctl/mmap/poll/close), replaceable by a fake in
// tests.
#pragma once

#include <poll.h>
#include <sys/types.h>

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace flame::capture {

/// The calls V4l2Source makes, with the kernel's conventions: -1 (or MAP_FAILED) and errno on
/// failure. The real implementation forwards to the system; tests substitute an in-process device
/// that honours V4L2 semantics. Implementations must be callable from the control thread and the
/// source's thread at once (the kernel is).
class V4l2Device {
 public:
  virtual ~V4l2Device() = default;

  virtual int open(const std::string& path, int flags) = 0;
  virtual int close(int fd) = 0;
  virtual int ioctl(int fd, unsigned long request, void* arg) = 0;
  virtual void* mmap(std::size_t length, int prot, int flags, int fd, off_t offset) = 0;
  virtual int munmap(void* addr, std::size_t length) = 0;
  virtual int poll(struct pollfd* fds, nfds_t count, int timeoutMs) = 0;
  /// Device nodes to try when enumerating, e.g. every /dev/video* in name order.
  virtual std::vector<std::string> deviceNodes() = 0;
};

/// The real kernel interface (ioctl retried on EINTR).
std::shared_ptr<V4l2Device> systemV4l2Device();

}  // namespace flame::capture
