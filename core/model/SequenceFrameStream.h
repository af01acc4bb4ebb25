// SequenceFrameStream: a FrameStream over a capture::FrameSequence (a .flrec, TIFF stack, ...), optionally one index
// range of it.
#pragma once

#include <memory>

#include "capture/FrameSequence.h"
#include "core/model/FrameStream.h"

namespace flame::model {

/// Frames `first..last` (inclusive) of a sequence. Owns the sequence.
class SequenceFrameStream : public FrameStream {
 public:
  /// Fails when the range lies outside the sequence (the message names the sequence's path).
  static Result<std::unique_ptr<SequenceFrameStream>> create(std::unique_ptr<capture::FrameSequence> sequence,
                                                             std::size_t first, std::size_t last);
  /// Every frame of the sequence.
  static Result<std::unique_ptr<SequenceFrameStream>> create(std::unique_ptr<capture::FrameSequence> sequence);

  std::size_t size() const override { return last_ - first_ + 1; }
  int width() const override { return sequence_->width(); }
  int height() const override { return sequence_->height(); }
  int bitDepth() const override { return sequence_->bitDepth(); }
  std::string name() const override { return sequence_->path(); }
  std::size_t first() const { return first_; }
  std::size_t last() const { return last_; }
  Status read(std::size_t index, capture::Frame& out) override;
  capture::FrameSequence& sequence() { return *sequence_; }

 private:
  SequenceFrameStream() = default;
  std::unique_ptr<capture::FrameSequence> sequence_;
  std::size_t first_ = 0;
  std::size_t last_ = 0;
};

}  // namespace flame::model
