// RecordingWriter: BigTIFF pages appended and linked one by one, a jsonl line per page, recording.json at both ends.
#include "capture/RecordingWriter.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/uio.h>
#include <unistd.h>
#include <zlib.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <vector>

#include <nlohmann/json.hpp>

#include "capture/BackendSupport.h"
#include "capture/FileIo.h"
#include "capture/OutputPolicy.h"

namespace flame::capture {

namespace fs = std::filesystem;

namespace {

Status writeAll(int fd, const void* data, size_t size, off_t offset, const std::string& file) {
  const char* p = static_cast<const char*>(data);
  while (size > 0) {
    ssize_t n = pwrite(fd, p, size, offset);
    if (n < 0) {
      if (errno == EINTR) continue;
      return fail(file + ": write failed: " + errnoText(errno));
    }
    if (n == 0) return fail(file + ": write failed: no progress");
    p += n;
    size -= static_cast<size_t>(n);
    offset += n;
  }
  return {};
}

Status appendAll(int fd, const std::string& text, const std::string& file) {
  const char* p = text.data();
  size_t size = text.size();
  while (size > 0) {
    ssize_t n = ::write(fd, p, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      return fail(file + ": write failed: " + errnoText(errno));
    }
    p += n;
    size -= static_cast<size_t>(n);
  }
  return {};
}

// TIFF tag types.
constexpr uint16_t kShort = 3, kLong = 4, kLong8 = 16;

struct IfdEntry {
  uint16_t tag, type;
  uint64_t count, value;
};

void put16(std::vector<uint8_t>& b, uint16_t v) {
  b.push_back(v & 0xff);
  b.push_back(v >> 8);
}
void put64(std::vector<uint8_t>& b, uint64_t v) {
  for (int i = 0; i < 8; ++i) b.push_back(static_cast<uint8_t>(v >> (8 * i)));
}

}  // namespace

/// A BigTIFF file written page by page, each page one write of [IFD][strip data]. Each IFD's
/// next-IFD pointer already names the offset where the following page's IFD will be written; the
/// last one is set to 0 when the file is closed. Nothing written is ever rewritten on the capture
/// path, and a crash at any point leaves a chain of whole pages that ends at the end of the file
/// (the reader of an interrupted recording stops there; see docs/recording-format.md).
class RecordingWriter::Tiff {
 public:
  ~Tiff() {
    if (fd_ >= 0) ::close(fd_);
  }

  Status open(const std::string& path) {
    path_ = path;
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd_ < 0) return fail(path + ": cannot create: " + errnoText(errno));
    std::vector<uint8_t> header = {'I', 'I', 43, 0, 8, 0, 0, 0};
    put64(header, 16);  // the first IFD follows the header
    FLAME_TRY(writeAll(fd_, header.data(), header.size(), 0, path_));
    end_ = header.size();
    lastNext_ = 0;
    return {};
  }

  Status append(const cv::Mat& image, bool deflate) {
    const uint64_t w = static_cast<uint64_t>(image.cols), h = static_cast<uint64_t>(image.rows);
    const size_t raw = static_cast<size_t>(w * h * 2);
    const uint8_t* data = image.ptr<uint8_t>();
    if (!image.isContinuous()) {
      contiguous_.resize(raw);
      for (int y = 0; y < image.rows; ++y) std::memcpy(contiguous_.data() + y * w * 2, image.ptr(y), w * 2);
      data = contiguous_.data();
    }
    size_t stripBytes = raw;
    if (deflate) {
      uLongf bound = compressBound(static_cast<uLong>(raw));
      compressed_.resize(bound);
      if (compress2(compressed_.data(), &bound, data, static_cast<uLong>(raw), 6) != Z_OK)
        return fail(path_ + ": deflate failed");
      stripBytes = bound;
      data = compressed_.data();
    }
    constexpr uint64_t kEntries = 12;
    const uint64_t ifdOffset = end_;
    const uint64_t ifdBytes = 8 + kEntries * 20 + 8;
    const uint64_t stripOffset = ifdOffset + ifdBytes;
    const uint64_t pad = stripBytes & 1;  // the next IFD starts on a word boundary
    const uint64_t nextIfd = stripOffset + stripBytes + pad;

    const IfdEntry entries[kEntries] = {
        {254, kLong, 1, 2},  // NewSubfileType: page of a multi-page image
        {256, kLong, 1, w},
        {257, kLong, 1, h},
        {258, kShort, 1, 16},
        {259, kShort, 1, deflate ? 8u : 1u},
        {262, kShort, 1, 1},  // BlackIsZero
        {273, kLong8, 1, stripOffset},
        {277, kShort, 1, 1},
        {278, kLong, 1, h},
        {279, kLong8, 1, stripBytes},
        {284, kShort, 1, 1},
        {339, kShort, 1, 1},  // unsigned integer samples
    };
    ifd_.clear();
    put64(ifd_, kEntries);
    for (const IfdEntry& e : entries) {
      put16(ifd_, e.tag);
      put16(ifd_, e.type);
      put64(ifd_, e.count);
      put64(ifd_, e.value);  // every value fits the 8-byte field (little-endian, left-justified)
    }
    put64(ifd_, nextIfd);
    static const uint8_t zero = 0;
    iovec iov[3] = {
        {ifd_.data(), ifd_.size()}, {const_cast<uint8_t*>(data), stripBytes}, {const_cast<uint8_t*>(&zero), pad}};
    const size_t total = ifd_.size() + stripBytes + pad;
    ssize_t n;
    do {
      n = pwritev(fd_, iov, pad ? 3 : 2, static_cast<off_t>(end_));
    } while (n < 0 && errno == EINTR);
    if (n < 0) return fail(path_ + ": write failed: " + errnoText(errno));
    if (static_cast<size_t>(n) < total) {
      // A short write (rare): finish it from a flat copy of what remains.
      std::vector<uint8_t> rest(ifd_.begin(), ifd_.end());
      rest.insert(rest.end(), data, data + stripBytes);
      if (pad) rest.push_back(0);
      FLAME_TRY(writeAll(fd_, rest.data() + n, total - static_cast<size_t>(n), static_cast<off_t>(end_) + n, path_));
    }
    lastNext_ = ifdOffset + 8 + kEntries * 20;
    end_ += total;
    bytes_ = total;
    return {};
  }

  /// Flushes the pages written so far to the disk (the sync policy; the file stays open).
  Status sync() {
    if (fd_ >= 0 && fdatasync(fd_) != 0) return fail(path_ + ": fsync failed: " + errnoText(errno));
    return {};
  }

  /// Ends the page chain at the last page written (or leaves an empty file's header pointing
  /// nowhere) and flushes the file to disk.
  Status finish() {
    if (fd_ < 0) return {};
    const uint8_t zeros[8] = {};
    FLAME_TRY(writeAll(fd_, zeros, 8, static_cast<off_t>(lastNext_ ? lastNext_ : 8), path_));
    if (fsync(fd_) != 0) return fail(path_ + ": fsync failed: " + errnoText(errno));
    return {};
  }

  uint64_t lastPageBytes() const { return bytes_; }

 private:
  std::string path_;
  int fd_ = -1;
  uint64_t end_ = 0;
  uint64_t lastNext_ = 0;  // file offset of the last IFD's next pointer; 0 before the first page
  uint64_t bytes_ = 0;
  std::vector<uint8_t> ifd_, compressed_, contiguous_;
};

RecordingWriter::RecordingWriter() = default;

RecordingWriter::~RecordingWriter() {
  if (open_) (void)close(0, 0);
}

Status RecordingWriter::open(const std::string& dir, const RecordingInfo& info, const RecordingOptions& options) {
  if (open_) return fail(dir + ": writer already open");
  if (!isSupportedBitDepth(info.bitDepth))
    return fail(dir + ": unsupported bit depth " + std::to_string(info.bitDepth));
  if (info.width <= 0 || info.height <= 0) return fail(dir + ": frame size must be positive");
  if (options.queueDepth == 0) return fail(dir + ": queue depth must be at least 1");
  if (!(options.syncEverySeconds >= 0.0 && options.syncEverySeconds <= 86400.0))
    return fail(dir + ": the sync interval must lie in [0, 86400] s, got " + formatNumber(options.syncEverySeconds));
  // Writing to a file over a size limit raises SIGXFSZ, which would kill the process before the
  // error could be reported; ignored, the write fails with EFBIG instead.
  signal(SIGXFSZ, SIG_IGN);

  std::error_code ec;
  const bool exists = !outputIsFresh(dir);
  if (exists && !options.overwrite) return fail(dir + ": already exists (choose another name or remove it)");
  FLAME_TRY(checkReplaceable(dir, OutputKind::Recording, options.inputs));
  if (exists) {
    fs::remove_all(dir, ec);
    if (ec) return fail(dir + ": cannot remove the old recording: " + ec.message());
  }
  // The folders about to be created, deepest first, for discard() to take back.
  createdDirs_.clear();
  for (fs::path p = fs::absolute(dir, ec); !p.empty() && !fs::exists(fs::symlink_status(p, ec)); p = p.parent_path()) {
    createdDirs_.push_back(p.string());
    if (p == p.parent_path()) break;
  }
  fs::create_directories(dir, ec);
  if (ec) return fail(dir + ": cannot create folder: " + ec.message());

  dir_ = dir;
  info_ = info;
  info_.compression = options.deflate ? "deflate" : "none";
  info_.framesWritten = info_.framesDropped = info_.framesReceived = info_.framesIncomplete = 0;
  info_.complete = false;
  info_.fpsMeasured = 0;
  info_.fpsClock.clear();
  // Until close() says otherwise: a recording whose writer is killed says how it ended.
  info_.stopReason = kStopInterrupted;
  info_.stopDetail = "the writer never closed it";
  stopReason_.clear();
  stopDetail_.clear();
  if (info_.startTime.empty()) info_.startTime = isoTimeNow();
  options_ = options;

  tiff_ = std::make_unique<Tiff>();
  FLAME_TRY(tiff_->open(dir + "/frames.tif"));
  std::string jsonl = dir + "/frames.jsonl";
  jsonlFd_ = ::open(jsonl.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_APPEND | O_CLOEXEC, 0644);
  if (jsonlFd_ < 0) return fail(jsonl + ": cannot create: " + errnoText(errno));
  FLAME_TRY(writeInfo(false));
  reserveSpace();
  written_ = dropped_ = bytes_ = incompleteWritten_ = syncs_ = 0;
  pagesSinceSync_ = 0;
  lastSync_ = std::chrono::steady_clock::now();
  {
    std::lock_guard meter(meterMutex_);
    meter_ = FrameRateMeter{};
  }
  failed_ = false;
  stopping_ = false;
  open_ = true;
  thread_ = std::thread([this] { run(); });
  return {};
}

bool RecordingWriter::push(const FrameRef& frame) {
  if (!frame) return false;
  {
    std::lock_guard meter(meterMutex_);
    meter_.add(frame->info);
  }
  {
    std::lock_guard lock(mutex_);
    if (!open_ || stopping_ || failed_ || queue_.size() >= options_.queueDepth) {
      dropped_.fetch_add(1);
      return false;
    }
    queue_.push_back(frame);
  }
  cv_.notify_one();
  return true;
}

Status RecordingWriter::enqueue(const FrameRef& frame) {
  if (!frame) return fail(dir_ + ": no frame to queue");
  {
    std::unique_lock lock(mutex_);
    if (!open_ || stopping_) return fail("recording writer: not open");
    // run() notifies after every page it takes off the queue and after every page it writes.
    cv_.wait(lock, [&] { return failed_.load() || queue_.size() < options_.queueDepth; });
    if (failed_) return fail(error());
    {
      std::lock_guard meter(meterMutex_);
      meter_.add(frame->info);
    }
    queue_.push_back(frame);
  }
  cv_.notify_all();
  return {};
}

Status RecordingWriter::write(const Frame& frame) {
  if (!open_) return fail("recording writer: not open");
  if (failed_) return fail(error());
  // Keep order with frames queued by push(): wait for the queue to drain first.
  {
    std::unique_lock lock(mutex_);
    cv_.wait(lock, [&] { return queue_.empty() && !busy_; });
  }
  {
    std::lock_guard meter(meterMutex_);
    meter_.add(frame.info);
  }
  Status st = writePage(frame);
  if (!st) setError(st.error());
  return st;
}

double RecordingWriter::measuredFps() const {
  std::lock_guard meter(meterMutex_);
  return meter_.fps();
}

std::string RecordingWriter::measuredClock() const {
  std::lock_guard meter(meterMutex_);
  return meter_.clock();
}

void RecordingWriter::run() {
  while (true) {
    FrameRef frame;
    {
      std::unique_lock lock(mutex_);
      cv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping and drained
      frame = std::move(queue_.front());
      queue_.pop_front();
      busy_ = true;
    }
    cv_.notify_all();  // room in the queue for enqueue()
    if (!failed_) {
      Status st = writePage(*frame);
      if (!st) setError(st.error());
    } else {
      dropped_.fetch_add(1);
    }
    frame.reset();  // the buffer goes back to the source's pool at once
    {
      std::lock_guard lock(mutex_);
      busy_ = false;
    }
    cv_.notify_all();
  }
}

Status RecordingWriter::writePage(const Frame& frame) {
  if (frame.image.type() != CV_16UC1 || frame.image.cols != info_.width || frame.image.rows != info_.height)
    return fail(dir_ + ": frame " + std::to_string(frame.info.frameId) + " is " + std::to_string(frame.image.cols) +
                "x" + std::to_string(frame.image.rows) + ", the recording is " + std::to_string(info_.width) + "x" +
                std::to_string(info_.height) + " 16-bit");
  FLAME_TRY(tiff_->append(frame.image, options_.deflate));
  FrameRecord record{written_.load(), frame.info};
  std::string line = record.toJson().dump() + "\n";
  FLAME_TRY(appendAll(jsonlFd_, line, dir_ + "/frames.jsonl"));
  bytes_.fetch_add(tiff_->lastPageBytes() + line.size());
  if (frame.info.status != FrameStatus::Complete) incompleteWritten_.fetch_add(1);
  written_.fetch_add(1);
  return syncIfDue();
}

Status RecordingWriter::syncIfDue() {
  ++pagesSinceSync_;
  const auto now = std::chrono::steady_clock::now();
  const bool byFrames = options_.syncEveryFrames > 0 && pagesSinceSync_ >= options_.syncEveryFrames;
  const bool bySeconds = options_.syncEverySeconds > 0.0 &&
                         std::chrono::duration<double>(now - lastSync_).count() >= options_.syncEverySeconds;
  if (!byFrames && !bySeconds) return {};
  // The pages before the lines that index them: after a power cut, every line left has its page.
  FLAME_TRY(tiff_->sync());
  if (fdatasync(jsonlFd_) != 0) return fail(dir_ + "/frames.jsonl: fsync failed: " + errnoText(errno));
  pagesSinceSync_ = 0;
  lastSync_ = now;
  syncs_.fetch_add(1);
  return {};
}

Status RecordingWriter::writeInfo(bool complete) {
  RecordingInfo out = info_;
  out.framesWritten = written_.load();
  out.framesIncomplete = incompleteWritten_.load();
  out.complete = complete;
  return writeFileAtomic(dir_ + "/recording.json", out.toJson().dump(2) + "\n");
}

void RecordingWriter::reserveSpace() {
  reserve_ = dir_ + "/" + kReserveFile;
  const int fd = ::open(reserve_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    reserve_.clear();  // no space to set aside: the recording goes on without it
    return;
  }
  const bool ok = ::posix_fallocate(fd, 0, kReserveBytes) == 0;
  ::close(fd);
  if (!ok) releaseSpace();
}

void RecordingWriter::releaseSpace() {
  if (!reserve_.empty()) ::unlink(reserve_.c_str());
  reserve_.clear();
}

void RecordingWriter::setStopReason(std::string reason, std::string detail) {
  stopReason_ = std::move(reason);
  stopDetail_ = std::move(detail);
}

void RecordingWriter::setTriggerCounts(uint64_t sent, uint64_t missed) {
  if (!info_.trigger) return;
  info_.trigger->sent = sent;
  info_.trigger->missed = missed;
}

Status RecordingWriter::checkpoint(uint64_t framesReceived, uint64_t framesDroppedUpstream) {
  if (!open_) return fail("recording writer: not open");
  info_.framesReceived = std::max<uint64_t>(framesReceived, written_.load() + dropped_.load());
  info_.framesDropped = framesDroppedUpstream + dropped_.load();
  info_.fpsMeasured = measuredFps();
  info_.fpsClock = measuredClock();
  return writeInfo(false);
}

bool RecordingWriter::stopWorker(bool onlyIfEmpty) {
  {
    std::lock_guard lock(mutex_);
    if (onlyIfEmpty && (written_.load() > 0 || !queue_.empty() || busy_)) return false;
    stopping_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  open_ = false;
  return true;
}

Status RecordingWriter::close(uint64_t framesReceived, uint64_t framesDroppedUpstream) {
  if (!open_) return fail("recording writer: not open");
  stopWorker();

  Status st = tiff_->finish();
  if (st && fsync(jsonlFd_) != 0) st = fail(dir_ + "/frames.jsonl: fsync failed: " + errnoText(errno));
  ::close(jsonlFd_);
  jsonlFd_ = -1;
  tiff_.reset();
  if (!st) setError(st.error());

  info_.framesReceived = std::max<uint64_t>(framesReceived, written_.load() + dropped_.load());
  info_.framesDropped = framesDroppedUpstream + dropped_.load();
  info_.fpsMeasured = measuredFps();
  info_.fpsClock = measuredClock();
  // The space set aside at open is freed for the closing recording.json, which then fits even
  // when the pages filled the disk.
  releaseSpace();
  if (failed_) {
    std::lock_guard lock(errorMutex_);
    info_.stopReason = errorReason_;
    info_.stopDetail = error_;
  } else if (!stopReason_.empty()) {
    info_.stopReason = stopReason_;
    info_.stopDetail = stopDetail_;
  } else {
    info_.stopReason = kStopEndOfInput;
    info_.stopDetail.clear();
  }
  Status infoStatus = writeInfo(true);
  if (failed_) return fail(error());
  return infoStatus;
}

Status RecordingWriter::discard() {
  if (!open_) return fail("recording writer: not open");
  if (!stopWorker(true)) return fail(dir_ + ": holds frames already, and is closed rather than removed");
  (void)tiff_->finish();
  tiff_.reset();
  ::close(jsonlFd_);
  jsonlFd_ = -1;
  releaseSpace();
  // Only the names open() writes: anything else found in the folder keeps it (and is said).
  std::error_code ec;
  for (const char* name : {"frames.tif", "frames.jsonl", "recording.json"}) fs::remove(dir_ + "/" + name, ec);
  for (const std::string& d : createdDirs_) {
    fs::remove(d, ec);  // an empty folder only
    if (ec) return fail(d + ": cannot remove the folder of a recording that never began: " + ec.message());
  }
  createdDirs_.clear();
  return {};
}

std::string RecordingWriter::error() const {
  std::lock_guard lock(errorMutex_);
  return error_;
}

void RecordingWriter::setError(const std::string& message) {
  std::lock_guard lock(errorMutex_);
  if (error_.empty()) {
    error_ = message;
    // Every writer words errno through errnoText, so its wording tells the cause.
    const auto says = [&](int err) { return message.find(errnoText(err)) != std::string::npos; };
    errorReason_ = says(ENOSPC) || says(EDQUOT) ? kStopDiskFull : says(EFBIG) ? kStopFileTooLarge : kStopWriteError;
  }
  failed_ = true;
}

}  // namespace flame::capture
