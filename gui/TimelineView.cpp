// TimelineView: paints verdicts, gaps, clean runs and the chosen run; turns drags into scrub and run edits.
#include "gui/TimelineView.h"

#include <algorithm>
#include <cmath>

#include <QMouseEvent>
#include <QPainter>

namespace flame::gui {

namespace {
constexpr int kStripTop = 18;
constexpr int kStripHeight = 40;
constexpr int kRunsTop = kStripTop + kStripHeight + 6;
constexpr int kRunsHeight = 12;
}  // namespace

TimelineView::TimelineView(QWidget* parent) : QWidget(parent) {
  setMinimumHeight(100);
  setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Fixed);
  setMouseTracking(false);
}

void TimelineView::setSelection(const curation::Selection* selection) {
  selection_ = selection;
  run_ = selection ? selection->selected : curation::FrameRun{};
  cursor_ = 0;
  update();
}

void TimelineView::setRun(curation::FrameRun run) {
  run_ = run;
  update();
}

void TimelineView::setCursor(std::size_t index) {
  cursor_ = index;
  update();
}

QColor TimelineView::colourOf(const curation::FrameEntry& e) {
  using curation::Reason;
  if (e.accepted()) return QColor(60, 180, 90);
  auto has = [&](Reason r) { return std::find(e.reasons.begin(), e.reasons.end(), r) != e.reasons.end(); };
  if (has(Reason::Incomplete)) return QColor(150, 80, 200);
  if (has(Reason::Saturated)) return QColor(220, 50, 50);
  if (has(Reason::MultiplePlumes)) return QColor(240, 150, 30);
  if (has(Reason::NoFlame)) return QColor(120, 120, 120);
  if (has(Reason::Smoke)) return QColor(90, 140, 200);
  return QColor(200, 200, 60);  // cut off
}

double TimelineView::xOf(std::size_t index) const {
  const std::size_t n = selection_ ? std::max<std::size_t>(1, selection_->frames.size()) : 1;
  return 4.0 + (width() - 8.0) * static_cast<double>(index) / static_cast<double>(n);
}

std::size_t TimelineView::indexAt(double x) const {
  if (!selection_ || selection_->frames.empty()) return 0;
  const double n = static_cast<double>(selection_->frames.size());
  const double i = std::floor((x - 4.0) / (width() - 8.0) * n);
  return static_cast<std::size_t>(std::clamp(i, 0.0, n - 1.0));
}

void TimelineView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), QColor(36, 36, 40));
  if (!selection_ || selection_->frames.empty()) {
    p.setPen(QColor(170, 170, 180));
    p.drawText(rect(), Qt::AlignCenter, "Analyse a recording to see its timeline");
    return;
  }
  const auto& frames = selection_->frames;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const double x0 = xOf(i), x1 = xOf(i + 1);
    p.fillRect(QRectF(x0, kStripTop, std::max(1.0, x1 - x0), kStripHeight), colourOf(frames[i]));
    if (i > 0 && frames[i].frameId != frames[i - 1].frameId + 1) {  // a gap: frames were lost here
      p.fillRect(QRectF(x0 - 1, kStripTop - 4, 2.5, kStripHeight + 8), Qt::black);
    }
  }
  for (const auto& r : selection_->runs)
    p.fillRect(QRectF(xOf(r.first), kRunsTop, xOf(r.last + 1) - xOf(r.first), kRunsHeight), QColor(90, 140, 220));
  if (run_.length() > 1 || run_.last > 0) {
    const QRectF band(xOf(run_.first), kStripTop - 6, xOf(run_.last + 1) - xOf(run_.first),
                      kRunsTop + kRunsHeight - kStripTop + 10);
    p.setPen(QPen(QColor(255, 210, 0), 2));
    p.setBrush(QColor(255, 210, 0, 40));
    p.drawRect(band);
    p.fillRect(QRectF(band.left() - 3, band.top(), 6, band.height()), QColor(255, 210, 0));
    p.fillRect(QRectF(band.right() - 3, band.top(), 6, band.height()), QColor(255, 210, 0));
  }
  p.setPen(QPen(Qt::white, 1));
  const double cx = (xOf(cursor_) + xOf(cursor_ + 1)) / 2.0;
  p.drawLine(QPointF(cx, 2), QPointF(cx, height() - 2));
  p.drawText(QRectF(4, 0, width() - 8, kStripTop - 2), Qt::AlignLeft | Qt::AlignVCenter,
             QString("frame %1 of %2 · chosen run %3–%4 (%5 frames)")
                 .arg(cursor_)
                 .arg(frames.size())
                 .arg(run_.first)
                 .arg(run_.last)
                 .arg(run_.length()));
}

void TimelineView::mousePressEvent(QMouseEvent* event) {
  if (!selection_ || selection_->frames.empty()) return;
  const double x = event->position().x();
  if (std::abs(x - xOf(run_.first)) < 6)
    drag_ = Drag::First;
  else if (std::abs(x - xOf(run_.last + 1)) < 6)
    drag_ = Drag::Last;
  else {
    drag_ = Drag::Scrub;
    cursor_ = indexAt(x);
    emit scrubbed(cursor_);
  }
  update();
}

void TimelineView::mouseMoveEvent(QMouseEvent* event) {
  if (drag_ == Drag::None) return;
  const std::size_t i = indexAt(event->position().x());
  if (drag_ == Drag::Scrub) {
    if (i != cursor_) {
      cursor_ = i;
      emit scrubbed(i);
    }
  } else if (drag_ == Drag::First) {
    run_.first = std::min(i, run_.last);
  } else {
    run_.last = std::max(i, run_.first);
  }
  update();
}

void TimelineView::mouseReleaseEvent(QMouseEvent*) {
  if (drag_ == Drag::First || drag_ == Drag::Last) emit runEdited(run_.first, run_.last);
  drag_ = Drag::None;
}

}  // namespace flame::gui
