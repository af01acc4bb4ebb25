// HistogramView: the live histogram of raw values with the display range marked.
#pragma once

#include <cstdint>
#include <vector>

#include <QWidget>

namespace flame::gui {

/// GUI thread only. Bars are log-scaled so that the few flame pixels stay visible beside the background.
class HistogramView : public QWidget {
  Q_OBJECT
 public:
  explicit HistogramView(QWidget* parent = nullptr);
  void setHistogram(std::vector<uint32_t> bins, int low, int high, int bitDepth);

 protected:
  void paintEvent(QPaintEvent* event) override;
  QSize sizeHint() const override { return {256, 90}; }

 private:
  std::vector<uint32_t> bins_;
  int low_ = 0;
  int high_ = 0;
  int bitDepth_ = 12;
};

}  // namespace flame::gui
