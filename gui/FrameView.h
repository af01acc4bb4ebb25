// FrameView: paints one image with zoom (wheel), pan (drag), outlines and the raw value under the cursor.
#pragma once

#include <QImage>
#include <QPointF>
#include <QRect>
#include <QString>
#include <QWidget>
#include <algorithm>
#include <opencv2/core.hpp>
#include <vector>

namespace flame::gui {

/// GUI thread only. setImage() is cheap (implicitly shared QImage and cv::Mat); painting scales on
/// the fly. Zoom is about the cursor (wheel, 0.05× to 64×), pan is a drag bounded so that the
/// widget's centre always lies on the image (it cannot be dragged out of sight), double-click fits.
class FrameView : public QWidget {
  Q_OBJECT
 public:
  explicit FrameView(QWidget* parent = nullptr);

  /// `values`: the raw numbers behind the image (one channel, any depth, the image's size: the
  /// camera's 16-bit frame, a float map), read out under the cursor instead of the grey levels
  /// painted. Without them (or of another size) the readout gives the coordinates alone.
  void setImage(const QImage& image, const cv::Mat& values = cv::Mat());
  const QImage& image() const { return image_; }
  const cv::Mat& values() const { return values_; }
  /// "x, y: value" of the image pixel under the cursor (x to the right, y down, from 0 at the
  /// top-left pixel; the raw value, not the display's grey level), "x, y" without values, "" when
  /// the cursor is off the image or outside the view. Painted at the view's bottom-left corner.
  const QString& readout() const { return readout_; }
  /// The image pixel under a widget position, or (-1, -1) off the image.
  QPoint pixelAt(const QPointF& widgetPos) const;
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
  /// The readout changed (the cursor moved to another pixel, the pixel's value changed with a new
  /// frame, zoom or pan moved another pixel under the cursor, or the cursor left).
  void readoutChanged(QString text);

 protected:
  void paintEvent(QPaintEvent* event) override;
  void wheelEvent(QWheelEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;
  void mouseDoubleClickEvent(QMouseEvent* event) override;
  void leaveEvent(QEvent* event) override;
  void resizeEvent(QResizeEvent* event) override;
  QSize sizeHint() const override { return {480, 480}; }

 private:
  double fitZoom() const;
  QPointF imageOrigin() const;  // widget position of the image's top-left corner
  void boundPan();              // keeps the widget's centre on the image
  void updateReadout();

  cv::Mat values_;
  QString readout_;
  QPointF cursor_;
  bool hover_ = false;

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
