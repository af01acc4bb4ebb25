// FitSession: ModelInput → FlameModel::fit → Reconstructor (quality) → compareHeldOut → ModelFile::save.
#include "core/model/FitSession.h"

#include "capture/OutputPolicy.h"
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
  CancellableStream all(*input->stream, cancel);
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
  FitResult out;
  out.frames = n;
  out.model = std::move(*model);
  out.model.source() = input->source;
  out.model.source().lastIndex = input->source.firstIndex + n - 1;
  int stage = FlameModel::fitPasses(r.options);

  if (r.measureQuality) {
    ++stage;
    QualitySummary summary;
    Reconstructor recon(out.model, fitted, input->conditioner, /*useFitted=*/true);
    Reconstruction frame;
    for (std::size_t i = 0; i < n; ++i) {
      if (cancelled(cancel)) return fail(all.name() + ": fit cancelled");
      FLAME_TRY(recon.read(i, frame));
      summary.add(frame.quality, input->source.firstIndex + i);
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
  if (!r.out.empty()) FLAME_TRY(ModelFile::save(out.model, r.out, r.overwrite));
  return out;
}

}  // namespace flame::model
