// SequenceFrameStream: reads the frames of a capture::FrameSequence for the model.
#include "core/model/SequenceFrameStream.h"

namespace flame::model {

Result<std::unique_ptr<SequenceFrameStream>> SequenceFrameStream::create(
    std::unique_ptr<capture::FrameSequence> sequence, std::size_t first, std::size_t last) {
  if (!sequence) return fail("internal: no sequence");
  const std::size_t n = sequence->size();
  if (n == 0) return fail(sequence->path() + ": the recording holds no frames");
  if (first > last || last >= n)
    return fail(sequence->path() + ": frames " + std::to_string(first) + ".." + std::to_string(last) +
                " lie outside the recording (" + std::to_string(n) + " frames)");
  std::unique_ptr<SequenceFrameStream> s(new SequenceFrameStream);
  s->sequence_ = std::move(sequence);
  s->first_ = first;
  s->last_ = last;
  return s;
}

Result<std::unique_ptr<SequenceFrameStream>> SequenceFrameStream::create(
    std::unique_ptr<capture::FrameSequence> sequence) {
  if (!sequence) return fail("internal: no sequence");
  if (sequence->size() == 0) return fail(sequence->path() + ": the recording holds no frames");
  const std::size_t last = sequence->size() - 1;
  return create(std::move(sequence), 0, last);
}

Status SequenceFrameStream::read(std::size_t index, capture::Frame& out) {
  if (index >= size()) return fail(name() + ": frame " + std::to_string(index) + " is out of range");
  return sequence_->read(first_ + index, out);
}

}  // namespace flame::model
