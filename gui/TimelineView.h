// TimelineView: a recording's frames coloured by verdict, its clean runs, and the chosen run with draggable ends.
#pragma once

#include <cstddef>

#include <QWidget>

#include "core/curation/Selection.h"

namespace flame::gui {

/// GUI thread. Click or drag in the frame strip to scrub; drag an end of the chosen run (the
/// yellow band) to move it. The widget only reports; the page validates the new run.
class TimelineView : public QWidget {
  Q_OBJECT
 public:
  explicit TimelineView(QWidget* parent = nullptr);
  void setSelection(const curation::Selection* selection);
  void setRun(curation::FrameRun run);
  void setCursor(std::size_t index);
  std::size_t cursorIndex() const { return cursor_; }
  /// Colour of a frame's verdict (the legend uses the same).
  static QColor colourOf(const curation::FrameEntry& entry);

 signals:
  void scrubbed(std::size_t index);
  void runEdited(std::size_t first, std::size_t last);

 protected:
  void paintEvent(QPaintEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;
  QSize sizeHint() const override { return {800, 110}; }

 private:
  std::size_t indexAt(double x) const;
  double xOf(std::size_t index) const;

  const curation::Selection* selection_ = nullptr;
  curation::FrameRun run_;
  std::size_t cursor_ = 0;
  enum class Drag { None, Scrub, First, Last } drag_ = Drag::None;
};

}  // namespace flame::gui
