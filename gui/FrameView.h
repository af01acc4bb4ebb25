// FrameView: paints one image with zoom (wheel), pan (drag) and outlines; fits the widget until the user zooms.
#pragma once

#include <QImage>
#include <QPointF>
#include <QRect>
#include <QString>
#include <QWidget>
#include <algorithm>
#include <vector>

namespace flame::gui {

/// GUI thread only. setImage() is cheap (implicitly shared QImage); painting scales on the fly.
class FrameView : public QWidget {
  Q_OBJECT
 public:
  explicit FrameView(QWidget* parent = nullptr);

  void setImage(const QImage& image);
  const QImage& image() const { return image_; }
  /// Rectangles in image coordinates drawn over the image (plume outlines).
  void setOutlines(std::vector<QRect> outlines);
  /// Shown when there is no image ("No source running").
  void setPlaceholder(const QString& text);
  void setTitle(const QString& title);
  /// The line shown above the image ("frame 12 · range 0–4095 · 0 saturated" on the Camera page).
  const QString& title() const { return title_; }
  double zoom() const { return zoom_; }
  /// Back to fitting the widget.
  void fitToWindow();
  /// Images painted so far (for tests and the display-rate counter).
  uint64_t paintedImages() const { return images_; }

  /// Mask editing: while on, the left button paints pixels out of the analysed region and the
  /// right button paints them back, with a round brush of `brushRadius()` image pixels; a
  /// Shift-drag draws a rectangle (roiDrawn). Panning is then the middle button. The mask is
  /// Grayscale8 of the image's size, 255 = analysed, 0 = left out (the curation mask file format).
  void setMaskEditing(bool on);
  bool maskEditing() const { return editing_; }
  void setMask(const QImage& mask);
  const QImage& mask() const { return mask_; }
  void clearMask();
  void setBrushRadius(int pixels) { brush_ = std::max(1, pixels); }
  int brushRadius() const { return brush_; }
  /// Widget position of an image point, and back (the current zoom and pan).
  QPointF imageToWidget(const QPointF& p) const;
  QPointF widgetToImage(const QPointF& p) const;

 signals:
  void maskEdited();
  void roiDrawn(QRect imageRect);

 protected:
  void paintEvent(QPaintEvent* event) override;
  void wheelEvent(QWheelEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;
  void mouseDoubleClickEvent(QMouseEvent* event) override;
  QSize sizeHint() const override { return {480, 480}; }

 private:
  double fitZoom() const;
  QPointF imageOrigin() const;  // widget position of the image's top-left corner

  QImage image_;
  std::vector<QRect> outlines_;
  QString placeholder_;
  QString title_;
  bool fit_ = true;
  double zoom_ = 1.0;
  QPointF offset_;  // pan, widget pixels, relative to the centred image
  QPointF dragStart_;
  bool dragging_ = false;
  uint64_t images_ = 0;
  void paintMask(const QPointF& widgetPos, bool exclude);
  bool editing_ = false;
  QImage mask_;
  int brush_ = 6;
  enum class Stroke { None, Exclude, Include, Rectangle } stroke_ = Stroke::None;
  QPointF rectStart_, rectEnd_;  // image coordinates of a Shift-drag
};

}  // namespace flame::gui
