// Reconstructor: one frame conditioned, parameterised (fitted or projected), rendered and measured.
#include "core/model/Reconstructor.h"

#include <string>

namespace flame::model {

Reconstructor::Reconstructor(const FlameModel& model, FrameStream& stream, const FrameConditioner& conditioner,
                             bool useFitted, bool measure)
    : model_(model), stream_(stream), conditioner_(conditioner), measure_(measure) {
  if (useFitted)
    for (std::size_t r = 0; r < model.frameIds().size(); ++r)
      fitted_[model.frameIds()[r]] = static_cast<Eigen::Index>(r);
}

Status Reconstructor::read(std::size_t index, Reconstruction& out) {
  out.index = index;
  FLAME_TRY(stream_.read(index, out.raw));
  if (Status s = conditioner_.apply(out.raw, out.conditioned); !s)
    return frameError(stream_, index, out.raw.info.frameId, s.error());
  if (out.conditioned.cols != model_.width() || out.conditioned.rows != model_.height())
    return frameError(stream_, index, out.raw.info.frameId,
                      "the frame is " + std::to_string(out.conditioned.cols) + "x" +
                          std::to_string(out.conditioned.rows) + " after the ROI, but the model was fitted on " +
                          std::to_string(model_.width()) + "x" + std::to_string(model_.height()));
  auto it = fitted_.find(out.raw.info.frameId);
  out.fitted = it != fitted_.end();
  if (out.fitted) {
    out.x = model_.params().row(it->second).transpose();
  } else {
    auto x = model_.project(out.conditioned);
    if (!x) return frameError(stream_, index, out.raw.info.frameId, x.error());
    out.x = std::move(*x);
  }
  if (out.rendered.rows != model_.height() || out.rendered.cols != model_.width() || out.rendered.type() != CV_32FC1)
    out.rendered.create(model_.height(), model_.width(), CV_32FC1);
  model_.render(out.x, out.rendered);
  if (measure_) out.quality = measureQuality(out.conditioned, out.rendered, model_.bitDepth());
  return {};
}

}  // namespace flame::model
