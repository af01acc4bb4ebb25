// FrameView: the zoomable, pannable image widget every page uses for frames, with the pixel readout.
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
  setMouseTracking(true);  // the readout follows the cursor without a button held
}

void FrameView::setImage(const QImage& image, const cv::Mat& values) {
  if (!mask_.isNull() && mask_.size() != image.size()) mask_ = QImage();  // another geometry
  const bool resized = image.size() != image_.size();
  image_ = image;
  values_ =
      values.channels() == 1 && values.cols == image.width() && values.rows == image.height() ? values : cv::Mat();
  ++images_;
  if (fit_) zoom_ = fitZoom();
  if (resized && !fit_) boundPan();
  updateReadout();
  update();
}

QPoint FrameView::pixelAt(const QPointF& widgetPos) const {
  if (image_.isNull()) return {-1, -1};
  const QPointF p = widgetToImage(widgetPos);
  const double x = std::floor(p.x()), y = std::floor(p.y());
  if (x < 0 || y < 0 || x >= image_.width() || y >= image_.height()) return {-1, -1};
  return {static_cast<int>(x), static_cast<int>(y)};
}

void FrameView::updateReadout() {
  QString text;
  const QPoint px = hover_ ? pixelAt(cursor_) : QPoint(-1, -1);
  if (px.x() >= 0) {
    text = QString("%1, %2").arg(px.x()).arg(px.y());
    if (!values_.empty()) {
      const cv::Mat one = values_(cv::Rect(px.x(), px.y(), 1, 1));
      double v = 0.0;
      cv::minMaxLoc(one, &v);
      const bool integral = values_.depth() != CV_32F && values_.depth() != CV_64F && values_.depth() != CV_16F;
      text += ": " + (integral ? QString::number(static_cast<long long>(v)) : QString::number(v, 'g', 6));
    }
  }
  if (text == readout_) return;
  readout_ = text;
  update();
  emit readoutChanged(readout_);
}

void FrameView::boundPan() {
  if (image_.isNull()) return;
  // The image point under the widget's centre, held inside the image.
  const QPointF centre(width() / 2.0, height() / 2.0);
  const QPointF q = (centre - imageOrigin()) / zoom_;
  const QPointF held(std::clamp(q.x(), 0.0, static_cast<double>(image_.width())),
                     std::clamp(q.y(), 0.0, static_cast<double>(image_.height())));
  if (held == q) return;
  const QPointF centred((width() - image_.width() * zoom_) / 2.0, (height() - image_.height() * zoom_) / 2.0);
  offset_ = centre - held * zoom_ - centred;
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
  updateReadout();
  update();
}

void FrameView::setMaskEditing(bool on) {
  editing_ = on;
  if (on && mask_.isNull() && !image_.isNull()) clearMask();
  setCursor(on ? Qt::CrossCursor : Qt::ArrowCursor);
  update();
}

void FrameView::setMask(const QImage& mask) {
  mask_ = mask.convertToFormat(QImage::Format_Grayscale8);
  update();
}

void FrameView::clearMask() {
  if (image_.isNull()) {
    mask_ = QImage();
  } else {
    mask_ = QImage(image_.size(), QImage::Format_Grayscale8);
    mask_.fill(255);
  }
  update();
}

QPointF FrameView::imageToWidget(const QPointF& p) const { return imageOrigin() + p * zoom_; }

QPointF FrameView::widgetToImage(const QPointF& p) const { return (p - imageOrigin()) / zoom_; }

void FrameView::paintMask(const QPointF& widgetPos, bool exclude) {
  if (mask_.isNull()) clearMask();
  if (mask_.isNull()) return;
  const QPointF c = widgetToImage(widgetPos);
  const int r = brush_;
  const uchar value = exclude ? 0 : 255;
  for (int y = std::max(0, static_cast<int>(c.y()) - r); y <= std::min(mask_.height() - 1, static_cast<int>(c.y()) + r);
       ++y) {
    uchar* row = mask_.scanLine(y);
    for (int x = std::max(0, static_cast<int>(c.x()) - r);
         x <= std::min(mask_.width() - 1, static_cast<int>(c.x()) + r); ++x) {
      const double dx = x + 0.5 - c.x(), dy = y + 0.5 - c.y();
      if (dx * dx + dy * dy <= static_cast<double>(r) * r) row[x] = value;
    }
  }
  update();
}

double FrameView::fitZoom() const {
  if (image_.isNull()) return 1.0;
  return std::max(
      1e-3, std::min(width() / static_cast<double>(image_.width()), height() / static_cast<double>(image_.height())));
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
    if (!mask_.isNull() && (editing_ || mask_.size() == image_.size())) {
      // Left-out pixels tinted red.
      QImage tint(mask_.size(), QImage::Format_ARGB32_Premultiplied);
      for (int y = 0; y < mask_.height(); ++y) {
        const uchar* m = mask_.constScanLine(y);
        auto* t = reinterpret_cast<QRgb*>(tint.scanLine(y));
        for (int x = 0; x < mask_.width(); ++x) t[x] = m[x] ? qRgba(0, 0, 0, 0) : qRgba(110, 0, 0, 110);
      }
      p.drawImage(target, tint);
    }
    if (stroke_ == Stroke::Rectangle) {
      p.setPen(QPen(QColor(255, 210, 0), 1, Qt::DashLine));
      p.drawRect(QRectF(imageToWidget(rectStart_), imageToWidget(rectEnd_)).normalized());
    }
    if (!outlines_.empty()) {
      p.setPen(QPen(QColor(0, 230, 120), 2));
      p.setBrush(Qt::NoBrush);
      for (const QRect& r : outlines_)
        p.drawRect(
            QRectF(origin.x() + r.x() * zoom_, origin.y() + r.y() * zoom_, r.width() * zoom_, r.height() * zoom_));
    }
  }
  if (!title_.isEmpty()) {
    p.setPen(QColor(230, 230, 235));
    p.drawText(rect().adjusted(6, 4, -6, -4), Qt::AlignTop | Qt::AlignLeft, title_);
  }
  if (!readout_.isEmpty()) {
    const QRect box = p.fontMetrics().boundingRect(readout_).adjusted(-4, -2, 4, 2);
    const QRect placed(QPoint(6, height() - 6 - box.height()), box.size());
    p.fillRect(placed, QColor(0, 0, 0, 170));
    p.setPen(QColor(255, 230, 120));
    p.drawText(placed, Qt::AlignCenter, readout_);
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
  boundPan();
  cursor_ = cursor;
  hover_ = true;
  updateReadout();
  update();
  event->accept();
}

void FrameView::mousePressEvent(QMouseEvent* event) {
  if (editing_ && !image_.isNull() && event->button() != Qt::MiddleButton) {
    if (event->button() == Qt::LeftButton && (event->modifiers() & Qt::ShiftModifier)) {
      stroke_ = Stroke::Rectangle;
      rectStart_ = rectEnd_ = widgetToImage(event->position());
      return;
    }
    stroke_ = event->button() == Qt::LeftButton    ? Stroke::Exclude
              : event->button() == Qt::RightButton ? Stroke::Include
                                                   : Stroke::None;
    if (stroke_ != Stroke::None) paintMask(event->position(), stroke_ == Stroke::Exclude);
    return;
  }
  if (event->button() != (editing_ ? Qt::MiddleButton : Qt::LeftButton)) return;
  dragging_ = true;
  dragStart_ = event->position() - offset_;
}

void FrameView::mouseMoveEvent(QMouseEvent* event) {
  cursor_ = event->position();
  hover_ = true;
  if (stroke_ == Stroke::Rectangle) {
    rectEnd_ = widgetToImage(event->position());
    updateReadout();
    update();
    return;
  }
  if (stroke_ != Stroke::None) {
    paintMask(event->position(), stroke_ == Stroke::Exclude);
    updateReadout();
    return;
  }
  if (dragging_) {
    fit_ = false;  // panning a fitted image keeps its zoom
    offset_ = event->position() - dragStart_;
    boundPan();
    update();
  }
  updateReadout();
}

void FrameView::mouseReleaseEvent(QMouseEvent*) {
  dragging_ = false;
  const Stroke ended = stroke_;
  stroke_ = Stroke::None;
  if (ended == Stroke::Rectangle) {
    const QRectF r = QRectF(rectStart_, rectEnd_).normalized();
    const QRect bounds(QPoint(0, 0), image_.size());
    const QRect pixels =
        QRect(QPoint(static_cast<int>(std::floor(r.left())), static_cast<int>(std::floor(r.top()))),
              QPoint(static_cast<int>(std::ceil(r.right())) - 1, static_cast<int>(std::ceil(r.bottom())) - 1))
            .intersected(bounds);
    update();
    if (pixels.width() > 1 && pixels.height() > 1) emit roiDrawn(pixels);
  } else if (ended != Stroke::None) {
    emit maskEdited();
  }
}

void FrameView::mouseDoubleClickEvent(QMouseEvent*) {
  dragging_ = false;
  fitToWindow();
}

void FrameView::leaveEvent(QEvent*) {
  hover_ = false;
  updateReadout();
}

void FrameView::resizeEvent(QResizeEvent*) {
  if (fit_)
    zoom_ = fitZoom();
  else
    boundPan();
  updateReadout();
}

}  // namespace flame::gui
