// Durable file writes: write to a temporary, fsync, rename, fsync the folder.
#include "capture/FileIo.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>

namespace flame::capture {

namespace fs = std::filesystem;

std::string errnoText(int err) {
  if (err == ENOSPC) return "disk full (no space left on device)";
  if (err == EFBIG) return "file too large (file size limit reached)";
  if (err == EDQUOT) return "disk quota exceeded";
  return std::strerror(err);
}

Status syncPath(const std::string& path) {
  int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return fail(path + ": cannot open to sync: " + errnoText(errno));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  // Some file systems refuse fsync on a folder (EINVAL); the data is then as durable as they allow.
  if (rc != 0 && err != EINVAL) return fail(path + ": fsync failed: " + errnoText(err));
  return {};
}

namespace {

std::string parentOf(const std::string& path) {
  fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? std::string(".") : parent.string();
}

}  // namespace

Status writeAll(int fd, const void* data, std::size_t size, const std::string& path) {
  // A write past RLIMIT_FSIZE raises SIGXFSZ, which would end the process before write() could
  // return EFBIG: ignored, as RecordingWriter does, so that the limit is an error like a full disk.
  static const bool ignored = [] {
    std::signal(SIGXFSZ, SIG_IGN);
    return true;
  }();
  (void)ignored;
  const char* p = static_cast<const char*>(data);
  std::size_t left = size;
  while (left > 0) {
    ssize_t n = ::write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return fail(path + ": write failed: " + errnoText(n < 0 ? errno : EIO));
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  return {};
}

Status writeNewFile(const std::string& path, const void* data, std::size_t size) {
  int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) return fail(path + ": cannot create: " + errnoText(errno));
  Status st = writeAll(fd, data, size, path);
  if (::close(fd) != 0 && st) st = fail(path + ": write failed: " + errnoText(errno));
  if (!st) ::unlink(path.c_str());
  return st;
}

Status writeFileAtomic(const std::string& path, const std::string& content) {
  const std::string tmp = path + ".tmp";
  int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return fail(path + ": cannot create " + tmp + ": " + errnoText(errno));
  Status st = writeAll(fd, content.data(), content.size(), path);
  if (st && ::fsync(fd) != 0) st = fail(path + ": fsync failed: " + errnoText(errno));
  if (::close(fd) != 0 && st) st = fail(path + ": write failed: " + errnoText(errno));
  if (!st) {
    ::unlink(tmp.c_str());
    return st;
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    return fail(path + ": cannot replace: " + errnoText(err));
  }
  return syncPath(parentOf(path));
}

Status commitDurably(const std::string& tmp, const std::string& target) {
  std::error_code ec;
  if (fs::is_directory(tmp, ec)) {
    for (const auto& entry : fs::directory_iterator(tmp, ec))
      if (entry.is_regular_file()) FLAME_TRY(syncPath(entry.path().string()));
    if (ec) return fail(tmp + ": cannot list: " + ec.message());
  }
  FLAME_TRY(syncPath(tmp));
  if (std::rename(tmp.c_str(), target.c_str()) != 0)
    return fail(target + ": cannot rename " + tmp + " into place: " + errnoText(errno));
  return syncPath(parentOf(target));
}

Status replaceDurably(const std::string& tmp, const std::string& target) {
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(target, ec))) return commitDurably(tmp, target);
  const std::string old = target + ".old-" + std::to_string(::getpid());
  fs::remove_all(old, ec);
  if (std::rename(target.c_str(), old.c_str()) != 0)
    return fail(target + ": cannot move the previous one aside: " + errnoText(errno));
  if (Status s = commitDurably(tmp, target); !s) {
    std::rename(old.c_str(), target.c_str());
    return s;
  }
  fs::remove_all(old, ec);
  return {};
}

Result<std::string> readBoundedFile(const std::string& path, std::size_t maxBytes) {
  int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return fail(path + ": cannot open: " + errnoText(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    return fail(path + ": cannot read: " + errnoText(err));
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    return fail(path + (S_ISDIR(st.st_mode) ? ": is a folder, not a file"
                                            : ": is not a regular file (a device, FIFO or socket)"));
  }
  const auto tooLarge = [&](unsigned long long size) {
    return fail(path + ": is " + std::to_string(size) + " bytes, more than the " + std::to_string(maxBytes) +
                " bytes such a file may hold");
  };
  if (static_cast<unsigned long long>(st.st_size) > maxBytes) {
    ::close(fd);
    return tooLarge(static_cast<unsigned long long>(st.st_size));
  }
  // The size can change under us (a file still being written): read at most one byte past the limit.
  std::string out(static_cast<std::size_t>(st.st_size) + 1, '\0');
  std::size_t got = 0;
  for (;;) {
    if (got == out.size()) {
      if (out.size() > maxBytes) break;
      out.resize(std::min<std::size_t>(maxBytes + 1, out.size() * 2 + 4096));
    }
    ssize_t n = ::read(fd, out.data() + got, out.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int err = errno;
      ::close(fd);
      return fail(path + ": read failed: " + errnoText(err));
    }
    if (n == 0) break;
    got += static_cast<std::size_t>(n);
  }
  ::close(fd);
  if (got > maxBytes) return tooLarge(got);
  out.resize(got);
  return out;
}

Result<std::string> pathInFile(const std::string& file, const std::string& key, const std::string& value,
                               const std::string& option) {
  if (value.empty()) return std::string();
  namespace fs = std::filesystem;
  const fs::path folder = fs::path(file).parent_path();
  const std::string folderName = folder.empty() ? std::string(".") : folder.string();
  const auto refuse = [&] {
    return fail(file + ": " + key + ": " + value + " lies outside " + folderName + "; pass " + option + " to use it");
  };
  const fs::path p(value);
  if (p.is_absolute() || p.has_root_name() || p.has_root_directory()) return refuse();
  const fs::path rel = p.lexically_normal();
  if (rel.empty() || *rel.begin() == "..") return refuse();
  const fs::path joined = (folder / rel).lexically_normal();
  // A symbolic link inside the folder may still lead out of it.
  std::error_code ec;
  const fs::path base = fs::weakly_canonical(folder.empty() ? fs::path(".") : folder, ec);
  const fs::path real = fs::weakly_canonical(joined, ec);
  if (!ec) {
    const fs::path inside = real.lexically_relative(base);
    if (inside.empty() || *inside.begin() == "..") return refuse();
  }
  return joined.string();
}

}  // namespace flame::capture
