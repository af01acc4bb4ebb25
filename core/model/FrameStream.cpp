// FrameStream: the in-memory stream used by tests, benchmarks and the GUI.
#include "core/model/FrameStream.h"

namespace flame::model {

MatFrameStream::MatFrameStream(std::vector<cv::Mat> images, int bitDepth, std::string name,
                               std::vector<uint64_t> frameIds)
    : images_(std::move(images)), ids_(std::move(frameIds)), bitDepth_(bitDepth), name_(std::move(name)) {
  if (ids_.size() != images_.size()) {
    ids_.resize(images_.size());
    for (std::size_t i = 0; i < ids_.size(); ++i) ids_[i] = i;
  }
}

Status MatFrameStream::read(std::size_t index, capture::Frame& out) {
  if (index >= images_.size())
    return fail(name_ + ": frame " + std::to_string(index) + " is out of range (" + std::to_string(images_.size()) +
                " frames)");
  out.image = images_[index];
  out.info = {};
  out.info.frameId = ids_[index];
  out.info.bitDepth = bitDepth_;
  return {};
}

}  // namespace flame::model
