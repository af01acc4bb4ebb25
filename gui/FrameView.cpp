// FrameView: the zoomable, pannable image widget every page uses for frames.
#include "gui/FrameView.h"

#include <algorithm>
#include <cmath>

#include <QMouseEvent>
#include <QPainter>
#include <QWheelEvent>

namespace flame::gui {

FrameView::FrameView(QWidget* parent) : QWidget(parent) {
  setMinimumSize(160, 160);
  setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Expanding);
  setFocusPolicy(Qt::ClickFocus);
}

void FrameView::setImage(const QImage& image) {
  image_ = image;
  ++images_;
  if (fit_) zoom_ = fitZoom();
  update();
}

void FrameView::setOutlines(std::vector<QRect> outlines) {
  outlines_ = std::move(outlines);
  update();
}

void FrameView::setPlaceholder(const QString& text) {
  placeholder_ = text;
  update();
}

void FrameView::setTitle(const QString& title) {
  title_ = title;
  update();
}

void FrameView::fitToWindow() {
  fit_ = true;
  offset_ = {};
  zoom_ = fitZoom();
  update();
}

double FrameView::fitZoom() const {
  if (image_.isNull()) return 1.0;
  return std::max(1e-3, std::min(width() / static_cast<double>(image_.width()), height() / static_cast<double>(image_.height())));
}

QPointF FrameView::imageOrigin() const {
  const QPointF size(image_.width() * zoom_, image_.height() * zoom_);
  return QPointF((width() - size.x()) / 2.0, (height() - size.y()) / 2.0) + offset_;
}

void FrameView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), QColor(24, 24, 28));
  if (image_.isNull()) {
    p.setPen(QColor(170, 170, 180));
    p.drawText(rect(), Qt::AlignCenter | Qt::TextWordWrap, placeholder_);
  } else {
    if (fit_) zoom_ = fitZoom();
    const QPointF origin = imageOrigin();
    const QRectF target(origin, QSizeF(image_.width() * zoom_, image_.height() * zoom_));
    p.setRenderHint(QPainter::SmoothPixmapTransform, zoom_ < 1.0);  // magnified pixels stay crisp
    p.drawImage(target, image_);
    if (!outlines_.empty()) {
      p.setPen(QPen(QColor(0, 230, 120), 2));
      p.setBrush(Qt::NoBrush);
      for (const QRect& r : outlines_)
        p.drawRect(QRectF(origin.x() + r.x() * zoom_, origin.y() + r.y() * zoom_, r.width() * zoom_, r.height() * zoom_));
    }
  }
  if (!title_.isEmpty()) {
    p.setPen(QColor(230, 230, 235));
    p.drawText(rect().adjusted(6, 4, -6, -4), Qt::AlignTop | Qt::AlignLeft, title_);
  }
}

void FrameView::wheelEvent(QWheelEvent* event) {
  if (image_.isNull()) return;
  const double factor = std::pow(1.0015, event->angleDelta().y());
  const double newZoom = std::clamp(zoom_ * factor, 0.05, 64.0);
  // Keep the image point under the cursor where it is.
  const QPointF cursor = event->position();
  const QPointF imagePoint = (cursor - imageOrigin()) / zoom_;
  fit_ = false;
  zoom_ = newZoom;
  const QPointF centred((width() - image_.width() * zoom_) / 2.0, (height() - image_.height() * zoom_) / 2.0);
  offset_ = cursor - imagePoint * zoom_ - centred;
  update();
  event->accept();
}

void FrameView::mousePressEvent(QMouseEvent* event) {
  if (event->button() != Qt::LeftButton) return;
  dragging_ = true;
  dragStart_ = event->position() - offset_;
}

void FrameView::mouseMoveEvent(QMouseEvent* event) {
  if (!dragging_) return;
  if (fit_) {
    fit_ = false;  // panning a fitted image keeps its zoom
  }
  offset_ = event->position() - dragStart_;
  update();
}

void FrameView::mouseReleaseEvent(QMouseEvent*) { dragging_ = false; }

void FrameView::mouseDoubleClickEvent(QMouseEvent*) { fitToWindow(); }

}  // namespace flame::gui
