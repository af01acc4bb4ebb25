// ModelTestSupport: what several model tests need — the quality of a model's fitted frames.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "core/model/FlameModel.h"
#include "core/model/Quality.h"
#include "tests/core/model/SyntheticFlame.h"

namespace flame::test {

/// Every fitted frame rendered from its row of X and compared with the frame (12-bit).
inline model::QualitySummary reconstructAll(const model::FlameModel& model, const std::vector<cv::Mat>& frames) {
  model::QualitySummary q;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const Eigen::VectorXd x = model.params().row(static_cast<Eigen::Index>(i)).transpose();
    q.add(model::measureQuality(toFloat(frames[i]), model.render(x), 12), i);
  }
  q.finish();
  return q;
}

}  // namespace flame::test
