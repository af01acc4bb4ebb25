// HistogramView: paints log-scaled histogram bars, the display range and the saturated bin.
#include "gui/HistogramView.h"

#include <algorithm>
#include <cmath>

#include <QPainter>

namespace flame::gui {

HistogramView::HistogramView(QWidget* parent) : QWidget(parent) {
  setMinimumHeight(70);
  setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Fixed);
}

void HistogramView::setHistogram(std::vector<uint32_t> bins, int low, int high, int bitDepth) {
  bins_ = std::move(bins);
  low_ = low;
  high_ = high;
  bitDepth_ = bitDepth;
  update();
}

void HistogramView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), QColor(32, 32, 36));
  if (bins_.empty()) return;
  const double maxLog = std::log1p(static_cast<double>(*std::max_element(bins_.begin(), bins_.end())));
  const double w = width() / static_cast<double>(bins_.size());
  const int h = height() - 2;
  for (std::size_t i = 0; i < bins_.size(); ++i) {
    const double frac = maxLog > 0 ? std::log1p(static_cast<double>(bins_[i])) / maxLog : 0.0;
    const bool last = i + 1 == bins_.size();
    p.fillRect(QRectF(i * w, h - frac * h, std::max(1.0, w), frac * h),
               last && bins_[i] ? QColor(230, 40, 40) : QColor(170, 190, 220));
  }
  const double full = static_cast<double>((1 << bitDepth_) - 1);
  p.setPen(QPen(QColor(255, 200, 0), 1));
  for (int v : {low_, high_}) {
    const double x = v / full * width();
    p.drawLine(QPointF(x, 0), QPointF(x, height()));
  }
}

}  // namespace flame::gui
