// RecordingReader: cross-checks recording.json, frames.jsonl and frames.tif, then serves pages.
#include "capture/RecordingReader.h"

#include <sys/stat.h>

#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "capture/TiffStack.h"

namespace flame::capture {

class RecordingReader::Pages {
 public:
  std::unique_ptr<TiffStack> stack;
};

namespace {

Result<std::string> slurp(const std::string& path) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) return fail(path + ": missing");
  if (!S_ISREG(st.st_mode)) return fail(path + ": not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(path + ": cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

RecordingReader::~RecordingReader() = default;

Result<std::unique_ptr<RecordingReader>> RecordingReader::open(const std::string& dirIn) {
  std::string dir = dirIn;
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  struct stat st {};
  if (stat(dir.c_str(), &st) != 0) return fail(dir + ": no such recording");
  if (!S_ISDIR(st.st_mode)) return fail(dir + ": not a recording folder (NAME.flrec/)");

  std::unique_ptr<RecordingReader> r(new RecordingReader());
  r->dir_ = dir;

  const std::string infoPath = dir + "/recording.json";
  auto infoText = slurp(infoPath);
  if (!infoText) return std::move(infoText).takeError();
  nlohmann::json infoJson = nlohmann::json::parse(*infoText, nullptr, /*allow_exceptions=*/false);
  if (infoJson.is_discarded()) return fail(infoPath + ": not valid JSON");
  auto info = RecordingInfo::fromJson(infoJson, infoPath);
  if (!info) return std::move(info).takeError();
  r->info_ = *info;
  const bool interrupted = !r->info_.complete;

  const std::string jsonlPath = dir + "/frames.jsonl";
  auto lines = slurp(jsonlPath);
  if (!lines) return std::move(lines).takeError();
  const std::string& text = *lines;
  size_t pos = 0, lineNo = 0;
  while (pos < text.size()) {
    size_t nl = text.find('\n', pos);
    ++lineNo;
    const std::string where = jsonlPath + ":" + std::to_string(lineNo);
    if (nl == std::string::npos) {
      // A last line without its newline was cut off while being written.
      if (interrupted) break;
      return fail(where + ": last line is incomplete (file truncated)");
    }
    std::string_view line(text.data() + pos, nl - pos);
    pos = nl + 1;
    nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded()) {
      if (interrupted && pos >= text.size()) break;
      return fail(where + ": not valid JSON");
    }
    auto rec = FrameRecord::fromJson(j, where);
    if (!rec) return std::move(rec).takeError();
    if (rec->index != r->records_.size())
      return fail(where + ": index " + std::to_string(rec->index) + " where " + std::to_string(r->records_.size()) +
                  " was expected");
    if (rec->info.bitDepth != r->info_.bitDepth)
      return fail(where + ": bit_depth " + std::to_string(rec->info.bitDepth) + " differs from recording.json's " +
                  std::to_string(r->info_.bitDepth));
    if (!r->records_.empty() && rec->info.frameId <= r->records_.back().info.frameId)
      return fail(where + ": frame_id " + std::to_string(rec->info.frameId) +
                  " does not increase (duplicated or reordered page)");
    r->records_.push_back(*rec);
  }
  if (!interrupted && r->records_.size() != r->info_.framesWritten)
    return fail(jsonlPath + ": lists " + std::to_string(r->records_.size()) + " frames but recording.json says " +
                std::to_string(r->info_.framesWritten) + " were written");

  r->pages_ = std::make_unique<Pages>();
  const std::string tifPath = dir + "/frames.tif";
  if (r->records_.empty()) {
    struct stat ts {};
    if (stat(tifPath.c_str(), &ts) != 0) return fail(tifPath + ": missing");
    // No frame listed: a closed recording's frames.tif must hold no page either (40 pages beside an
    // empty frames.jsonl read as "0 frames, complete").
    if (!interrupted && ts.st_size > 0) {
      auto stack = TiffStack::open(tifPath, {});
      if (stack && (*stack)->pages() > 0)
        return fail(tifPath + ": has " + std::to_string((*stack)->pages()) + " pages but frames.jsonl lists 0 frames");
    }
    return r;
  }
  TiffStack::Options opts;
  opts.tolerateTruncation = interrupted;
  if (interrupted) opts.maxPages = r->records_.size();
  auto stack = TiffStack::open(tifPath, opts);
  if (!stack) return std::move(stack).takeError();
  if ((*stack)->width() != r->info_.width || (*stack)->height() != r->info_.height || (*stack)->bitsPerSample() != 16)
    return fail(tifPath + ": pages are " + std::to_string((*stack)->width()) + "x" +
                std::to_string((*stack)->height()) + " " + std::to_string((*stack)->bitsPerSample()) +
                "-bit, recording.json says " + std::to_string(r->info_.width) + "x" + std::to_string(r->info_.height) +
                " 16-bit");
  if (interrupted) {
    if ((*stack)->pages() < r->records_.size()) r->records_.resize((*stack)->pages());
  } else if ((*stack)->pages() != r->records_.size()) {
    return fail(tifPath + ": has " + std::to_string((*stack)->pages()) + " pages but frames.jsonl lists " +
                std::to_string(r->records_.size()) + " frames");
  }
  r->pages_->stack = std::move(stack).value();
  return r;
}

uint64_t RecordingReader::frameIdGaps() const {
  uint64_t gaps = 0;
  for (size_t i = 1; i < records_.size(); ++i) gaps += records_[i].info.frameId - records_[i - 1].info.frameId - 1;
  return gaps;
}

Status RecordingReader::read(std::size_t index, Frame& out) {
  if (index >= records_.size())
    return fail(dir_ + ": frame " + std::to_string(index) + " does not exist (" + std::to_string(records_.size()) +
                " frames)");
  FLAME_TRY(pages_->stack->read(index, out.image));
  out.info = records_[index].info;
  if (info_.bitDepth < 16) {
    double maxv = 0;
    cv::minMaxLoc(out.image, nullptr, &maxv);
    if (maxv > static_cast<double>((1 << info_.bitDepth) - 1))
      return fail(dir_ + "/frames.tif: page " + std::to_string(index) + " holds value " +
                  std::to_string(static_cast<int>(maxv)) + ", beyond " + std::to_string(info_.bitDepth) + " bits");
  }
  return {};
}

}  // namespace flame::capture
