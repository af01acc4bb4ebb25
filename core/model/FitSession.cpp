// FitSession: ModelInput → FlameModel::fit → Reconstructor (quality) → compareHeldOut → ModelFile::save.
#include "core/model/FitSession.h"

#include <algorithm>
#include <cstdio>
#include <optional>
#include <vector>

#include "capture/OutputPolicy.h"
#include "capture/RecordingReader.h"
#include "core/model/ModelFile.h"
#include "core/model/Reconstructor.h"

namespace flame::model {

namespace {

/// A stream that stops being readable once the cancel flag is set (FlameModel::fit then fails at
/// the next frame it reads, which is how a fit in progress is cancelled).
class CancellableStream : public FrameStream {
 public:
  CancellableStream(FrameStream& base, const std::atomic<bool>* cancel) : base_(base), cancel_(cancel) {}
  std::size_t size() const override { return base_.size(); }
  int width() const override { return base_.width(); }
  int height() const override { return base_.height(); }
  int bitDepth() const override { return base_.bitDepth(); }
  std::string name() const override { return base_.name(); }
  Status read(std::size_t index, capture::Frame& out) override {
    if (cancelled(cancel_)) return fail(base_.name() + ": cancelled");
    return base_.read(index, out);
  }

 private:
  FrameStream& base_;
  const std::atomic<bool>* cancel_;
};

/// The frames of `base` at `indices`, in order: the whole frames of a recording.
class SubsetFrameStream : public FrameStream {
 public:
  SubsetFrameStream(FrameStream& base, std::vector<std::size_t> indices) : base_(base), indices_(std::move(indices)) {}
  std::size_t size() const override { return indices_.size(); }
  int width() const override { return base_.width(); }
  int height() const override { return base_.height(); }
  int bitDepth() const override { return base_.bitDepth(); }
  std::string name() const override { return base_.name(); }
  Status read(std::size_t index, capture::Frame& out) override {
    if (index >= indices_.size())
      return fail(name() + ": frame " + std::to_string(index) + " is out of range (" + std::to_string(indices_.size()) +
                  " frames)");
    return base_.read(indices_[index], out);
  }
  std::size_t baseIndex(std::size_t index) const { return indices_[index]; }

 private:
  FrameStream& base_;
  std::vector<std::size_t> indices_;
};

}  // namespace

int FitSession::stages() const {
  return FlameModel::fitPasses(request_.options) + (request_.measureQuality ? 1 : 0) + (request_.holdout ? 1 : 0);
}

Result<FitResult> FitSession::run(const StepCallback& progress, const std::atomic<bool>* cancel) const {
  const FitRequest& r = request_;
  FLAME_TRY(r.check());
  // The output policy, before the fit: the model folder is none of the inputs, and is replaced
  // (with overwrite) only when it is a model folder.
  if (!r.out.empty()) {
    if (!r.overwrite && !capture::outputIsFresh(r.out))
      return fail(r.out + ": already exists (remove it or choose another folder)");
    FLAME_TRY(capture::checkReplaceable(r.out, capture::OutputKind::Model,
                                        {r.input.recording, r.input.selection, r.input.dark}));
  }
  auto input = ModelInput::open(r.input);
  if (!input) return std::move(input).takeError();
  CancellableStream stream(*input->stream, cancel);
  FitResult out;
  // Without a selection (which curation made of whole frames), frames that arrived in part or
  // cannot be trusted are left out, and the result says so; none left is an error.
  std::optional<SubsetFrameStream> whole;
  if (r.input.selection.empty() && input->isRecording) {
    if (const auto* rec = dynamic_cast<const capture::RecordingReader*>(&input->stream->sequence())) {
      std::vector<std::size_t> keep;
      for (std::size_t i = 0; i < stream.size(); ++i) {
        const capture::FrameStatus st = rec->frames()[input->stream->first() + i].info.status;
        if (st == capture::FrameStatus::Complete)
          keep.push_back(i);
        else if (st == capture::FrameStatus::Incomplete)
          ++out.skippedIncomplete;
        else
          ++out.skippedCorrupt;
      }
      const std::size_t skipped = out.skippedIncomplete + out.skippedCorrupt;
      if (skipped > 0) {
        const std::string why = std::to_string(out.skippedIncomplete) + " incomplete, " +
                                std::to_string(out.skippedCorrupt) + " corrupt in frames.jsonl";
        if (keep.empty())
          return fail(r.input.recording + ": none of its " + std::to_string(stream.size()) + " frames is whole (" +
                      why + "): nothing to fit");
        out.skippedNote = r.input.recording + ": left " + std::to_string(skipped) + " of " +
                          std::to_string(stream.size()) + " frames out of the fit, not whole (" + why + ")";
        whole.emplace(stream, std::move(keep));
      }
    }
  }
  FrameStream& all = whole ? static_cast<FrameStream&>(*whole) : stream;
  std::size_t n = all.size();
  if (r.holdout) {
    auto train = heldOutTrainFrames(all.size(), *r.holdout, r.options, all.name());
    if (!train) return std::move(train).takeError();
    n = *train;
  }
  const int stages = this->stages();
  RangeFrameStream fitted(all, 0, n);
  auto model =
      FlameModel::fit(fitted, r.options, input->conditioner, [&](int pass, std::size_t done, std::size_t total) {
        if (progress) progress({pass, stages, done, total});
      });
  if (cancelled(cancel)) return fail(all.name() + ": fit cancelled");
  if (!model) return std::move(model).takeError();
  out.frames = n;
  out.model = std::move(*model);
  out.model.source() = input->source;
  out.model.source().lastIndex = input->source.firstIndex + (whole ? whole->baseIndex(n - 1) : n - 1);
  int stage = FlameModel::fitPasses(r.options);

  if (r.measureQuality) {
    ++stage;
    QualitySummary summary;
    Reconstructor recon(out.model, fitted, input->conditioner, /*useFitted=*/true);
    Reconstruction frame;
    for (std::size_t i = 0; i < n; ++i) {
      if (cancelled(cancel)) return fail(all.name() + ": fit cancelled");
      FLAME_TRY(recon.read(i, frame));
      summary.add(frame.quality, input->source.firstIndex + (whole ? whole->baseIndex(i) : i));
      if (progress) progress({stage, stages, i + 1, n});
    }
    summary.finish();
    out.quality = summary;
  }
  if (r.holdout) {
    ++stage;
    if (progress) progress({stage, stages, 0, all.size() - n});
    auto c = compareHeldOut(all, out.model, n, input->conditioner);
    if (cancelled(cancel)) return fail(all.name() + ": fit cancelled");
    if (!c) return std::move(c).takeError();
    out.heldOut = *c;
    if (progress) progress({stage, stages, all.size() - n, all.size() - n});
  }
  // The colour transfer, when the frames are colour: their intensities as the fit saw them,
  // paired with the colour of the same pixels.
  capture::FrameSequence& sequence = input->stream->sequence();
  if (sequence.hasColour()) {
    ColourTransferFit colour(out.model.bitDepth());
    const cv::Rect box = input->conditioner.roi().empty()
                             ? cv::Rect(0, 0, sequence.width(), sequence.height())
                             : cv::Rect(input->conditioner.roi().x, input->conditioner.roi().y,
                                        input->conditioner.roi().width, input->conditioner.roi().height);
    const cv::Mat mask = input->conditioner.mask().empty() ? cv::Mat() : input->conditioner.mask()(box);
    const std::size_t count = std::min(n, kColourFrames);
    capture::Frame raw;
    cv::Mat conditioned, bgr;
    for (std::size_t k = 0; k < count; ++k) {
      if (cancelled(cancel)) return fail(all.name() + ": fit cancelled");
      const std::size_t i = count > 1 ? k * (n - 1) / (count - 1) : 0;
      FLAME_TRY(fitted.read(i, raw));
      FLAME_TRY(input->conditioner.apply(raw, conditioned));
      FLAME_TRY(sequence.readColour(input->stream->first() + (whole ? whole->baseIndex(i) : i), bgr));
      colour.add(conditioned, raw.image(box), bgr(box), mask);
    }
    auto transfer = colour.finish(r.input.recording);
    if (transfer) {
      char line[256];
      std::snprintf(line, sizeof line,
                    "colour learned from %zu frames: %llu flame pixels (%llu clipped; %llu left out under a "
                    "subtracted background), RMS error %.1f of 255 on them",
                    count, static_cast<unsigned long long>(transfer->flamePixels),
                    static_cast<unsigned long long>(transfer->clippedPixels),
                    static_cast<unsigned long long>(transfer->backgroundPixels), transfer->rmsErrorRgb);
      out.colourNote = line;
      out.model.colour() = std::move(*transfer);
    } else {
      out.colourNote = transfer.error();
    }
  }
  if (!r.out.empty()) FLAME_TRY(ModelFile::save(out.model, r.out, r.overwrite));
  return out;
}

}  // namespace flame::model
