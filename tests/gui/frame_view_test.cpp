// Studio frame view: the pixel readout names the raw pixel under the cursor at every zoom and after a pan; zoom is
// about the cursor, pan is bounded; through mouse and wheel events on a shown widget.
#include <gtest/gtest.h>
#include <QApplication>
#include <QSignalSpy>
#include <QTest>
#include <QWheelEvent>

#include <cmath>

#include "StudioTestSupport.h"
#include "gui/CameraPage.h"
#include "gui/FrameView.h"
#include "gui/MainWindow.h"
#include "gui/PreviewWorker.h"
#include "support/Synthetic.h"
#include "support/TestSupport.h"

// Failures print the text, not its UTF-16 code units.
inline void PrintTo(const QString& s, std::ostream* os) { *os << '"' << s.toStdString() << '"'; }

namespace flame::gui {
namespace {

// A 40×30 frame whose raw value says where it is: 1000 + x + 50 y (12-bit), and a display image of
// it whose grey levels are not those numbers (every pixel 0–255, most of them clipped).
constexpr int kW = 40, kH = 30;
uint16_t rawAt(int x, int y) { return static_cast<uint16_t>(1000 + x + 50 * y); }

struct KnownFrame {
  cv::Mat raw = cv::Mat(kH, kW, CV_16UC1);
  QImage display = QImage(kW, kH, QImage::Format_RGB32);
  KnownFrame() {
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        raw.at<uint16_t>(y, x) = rawAt(x, y);
        display.setPixel(x, y, qRgb((x * 7) % 256, (x * 7) % 256, (x * 7) % 256));
      }
  }
};

QString expected(int x, int y) { return QString("%1, %2: %3").arg(x).arg(y).arg(rawAt(x, y)); }

void hover(FrameView& view, QPointF p) { QTest::mouseMove(&view, p.toPoint()); }

void wheel(FrameView& view, QPointF at, int angle) {
  QWheelEvent e(at, view.mapToGlobal(at), QPoint(), QPoint(0, angle), Qt::NoButton, Qt::NoModifier, Qt::NoScrollPhase,
                false);
  QApplication::sendEvent(&view, &e);
}

void drag(FrameView& view, QPoint from, QPoint to) {
  QTest::mousePress(&view, Qt::LeftButton, {}, from);
  for (int i = 1; i <= 5; ++i) QTest::mouseMove(&view, from + (to - from) * i / 5);
  QTest::mouseRelease(&view, Qt::LeftButton, {}, to);
}

// Shows the known frame in a 400×300 view: it fits at 10×, filling the widget exactly.
void show(FrameView& view, const KnownFrame& frame) {
  view.resize(400, 300);
  view.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&view));
  view.setImage(frame.display, frame.raw);
  ASSERT_DOUBLE_EQ(view.zoom(), 10.0);
}

TEST(FrameView, TheReadoutNamesTheRawPixelUnderTheCursorAtEveryZoomAndAfterAPan) {
  KnownFrame frame;
  FrameView view;
  show(view, frame);
  if (HasFatalFailure()) return;
  QSignalSpy changed(&view, &FrameView::readoutChanged);
  // Fitted: 10 widget pixels a pixel, from (0, 0).
  hover(view, {7 * 10 + 5, 3 * 10 + 5});
  ASSERT_TRUE(test::waitFor([&] { return view.readout() == expected(7, 3); }, 5.0)) << view.readout().toStdString();
  EXPECT_GE(changed.count(), 1);
  EXPECT_EQ(changed.last().at(0).toString(), expected(7, 3));
  hover(view, {39 * 10 + 9, 29 * 10 + 9});  // the bottom-right pixel's last widget pixel
  EXPECT_EQ(view.readout(), expected(39, 29));
  hover(view, {1, 1});  // (QTest takes (0, 0) for the widget's centre)
  EXPECT_EQ(view.readout(), expected(0, 0));

  // Zoom in twice about the pixel (20, 10)'s centre: the cursor stays on it, and the pixels around
  // it are where the new zoom puts them.
  const QPointF c(20 * 10 + 5, 10 * 10 + 5);
  hover(view, c);
  for (int step = 0; step < 2; ++step) {
    const double before = view.zoom();
    wheel(view, c, 240);
    ASSERT_GT(view.zoom(), before * 1.3) << "the wheel did not zoom in";
    EXPECT_EQ(view.readout(), expected(20, 10)) << "zoom moved the pixel under the cursor";
    const double z = view.zoom();
    // (20.5, 10.5) stays at c: pixel (x, y)'s centre is at c + (x − 20, y − 10) · z.
    for (const QPoint px : {QPoint(21, 10), QPoint(22, 12), QPoint(17, 8)}) {
      hover(view, c + QPointF(px.x() - 20, px.y() - 10) * z);
      EXPECT_EQ(view.readout(), expected(px.x(), px.y())) << "zoom " << z;
    }
    hover(view, c);
  }

  // Pan by a drag of (−37, −23) widget pixels: every pixel moves by it.
  const double z = view.zoom();
  const QPoint from = c.toPoint(), to = from + QPoint(-37, -23);
  drag(view, from, to);
  for (const QPoint px : {QPoint(20, 10), QPoint(23, 11), QPoint(18, 12)}) {
    const QPointF at = c + QPointF(px.x() - 20, px.y() - 10) * z + QPointF(-37, -23);
    hover(view, at);
    EXPECT_EQ(view.readout(), expected(px.x(), px.y())) << "after the pan, at zoom " << z;
  }

  // A new frame under a still cursor: the readout follows the pixel's new value.
  cv::Mat brighter = frame.raw + 7;
  view.setImage(frame.display, brighter);
  EXPECT_EQ(view.readout(), QString("18, 12: %1").arg(rawAt(18, 12) + 7));
  // Without raw values the readout gives the coordinates alone, never the display's grey level.
  view.setImage(frame.display);
  EXPECT_EQ(view.readout(), QString("18, 12"));

  // Off the image, and out of the view: no readout.
  view.fitToWindow();
  view.resize(600, 300);  // the fitted image now has 100 px of background either side
  ASSERT_TRUE(test::waitFor([&] { return view.width() == 600; }, 5.0));
  view.setImage(frame.display, frame.raw);
  hover(view, {50, 150});
  EXPECT_EQ(view.readout(), QString()) << "a readout over the background";
  hover(view, {100 + 5, 5});
  EXPECT_EQ(view.readout(), expected(0, 0));
  QEvent leave(QEvent::Leave);
  QApplication::sendEvent(&view, &leave);
  EXPECT_EQ(view.readout(), QString());
}

TEST(FrameView, ZoomIsAboutTheCursorAndClampedAndPanIsBounded) {
  KnownFrame frame;
  FrameView view;
  show(view, frame);
  if (HasFatalFailure()) return;
  // Zoom about an off-centre cursor, in and out: the image point under it does not move.
  const QPointF cursor(87, 211);
  const QPointF under = view.widgetToImage(cursor);
  for (const int angle : {120, 360, -240, 600}) {
    wheel(view, cursor, angle);
    const QPointF now = view.widgetToImage(cursor);
    EXPECT_NEAR(now.x(), under.x(), 1e-6) << "angle " << angle;
    EXPECT_NEAR(now.y(), under.y(), 1e-6) << "angle " << angle;
  }
  // The zoom stops at 64× and at 0.05×.
  for (int i = 0; i < 40; ++i) wheel(view, cursor, 1200);
  EXPECT_DOUBLE_EQ(view.zoom(), 64.0);
  for (int i = 0; i < 60; ++i) wheel(view, cursor, -1200);
  EXPECT_DOUBLE_EQ(view.zoom(), 0.05);

  // Pan: a drag far beyond the image leaves the widget's centre on the image, every way.
  view.fitToWindow();
  wheel(view, {200, 150}, 480);  // about 2×: the image is larger than the view
  const QPointF centre(view.width() / 2.0, view.height() / 2.0);
  for (const QPoint d : {QPoint(5000, 0), QPoint(-5000, 0), QPoint(0, 5000), QPoint(0, -5000), QPoint(4000, -4000)}) {
    const QPoint start(200, 150);
    drag(view, start, start + d);
    const QPointF onImage = view.widgetToImage(centre);
    EXPECT_GE(onImage.x(), -1e-9) << d.x() << "," << d.y();
    EXPECT_LE(onImage.x(), kW + 1e-9) << d.x() << "," << d.y();
    EXPECT_GE(onImage.y(), -1e-9) << d.x() << "," << d.y();
    EXPECT_LE(onImage.y(), kH + 1e-9) << d.x() << "," << d.y();
    // It stops at the edge: the image's far side reaches the centre exactly, it is not reset.
    if (d.x() > 0) EXPECT_NEAR(onImage.x(), 0.0, 1e-6);
    if (d.x() < 0) EXPECT_NEAR(onImage.x(), kW, 1e-6);
    if (d.y() > 0) EXPECT_NEAR(onImage.y(), 0.0, 1e-6);
    if (d.y() < 0) EXPECT_NEAR(onImage.y(), kH, 1e-6);
  }
  // A drag within the bounds moves the image by the drag, to the widget pixel.
  view.fitToWindow();
  wheel(view, {200, 150}, 480);
  const QPointF before = view.imageToWidget({10, 10});
  drag(view, {200, 150}, {230, 140});
  const QPointF after = view.imageToWidget({10, 10});
  EXPECT_NEAR(after.x() - before.x(), 30.0, 1e-6);
  EXPECT_NEAR(after.y() - before.y(), -10.0, 1e-6);
  // Double-click fits again.
  QTest::mouseClick(&view, Qt::LeftButton, {}, QPoint(100, 100));
  QTest::mouseDClick(&view, Qt::LeftButton, {}, QPoint(100, 100));
  QTest::mouseRelease(&view, Qt::LeftButton, {}, QPoint(100, 100));
  EXPECT_DOUBLE_EQ(view.zoom(), 10.0);
  EXPECT_NEAR(view.imageToWidget({0, 0}).x(), 0.0, 1e-9);
}

// On the Camera page, the live view reads out the source's raw frame: paused on a replay, the
// value under the cursor is the 16-bit frame's (PreviewWorker::latestRaw(), the snapshot's copy),
// not the 8-bit grey level the display range painted there.
TEST(FrameView, TheCameraPagesLiveViewReadsOutTheSourcesRawFrame) {
  const std::string replay = test::scratchDir() + "/source.flrec";
  test::writeSyntheticRecording(replay, 96, 64, 40, 40.0);
  MainWindow w;
  w.resize(1400, 900);
  w.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&w));
  CameraPage& cam = w.camera();
  cam.openSource(QString::fromStdString("replay:" + replay));
  ASSERT_TRUE(test::waitFor([&] { return cam.framesShown() >= 3; }, 30.0)) << w.lastError().toStdString();
  cam.setLive(false);
  ASSERT_TRUE(test::waitFor([&] { return !cam.isLive(); }, 30.0));
  FrameView& view = cam.view();
  // The frame shown is the last one mapped once the worker has nothing newer.
  cv::Mat raw;
  ASSERT_TRUE(test::waitFor(
      [&] {
        raw = cam.preview().latestRaw().image;
        return !view.values().empty() && raw.size == view.values().size && cv::countNonZero(raw != view.values()) == 0;
      },
      10.0));
  ASSERT_EQ(raw.type(), CV_16UC1);
  int differs = 0;
  for (const QPoint px : {QPoint(48, 32), QPoint(10, 5), QPoint(90, 60), QPoint(47, 50)}) {
    const QPointF at = view.imageToWidget(QPointF(px) + QPointF(0.5, 0.5));
    hover(view, at);
    EXPECT_EQ(view.readout(), QString("%1, %2: %3").arg(px.x()).arg(px.y()).arg(raw.at<uint16_t>(px.y(), px.x())));
    differs += raw.at<uint16_t>(px.y(), px.x()) != qGray(view.image().pixel(px));
  }
  EXPECT_GT(differs, 0) << "the raw values equal the grey levels: the test cannot tell them apart";
  EXPECT_EQ(w.errorCount(), 0) << w.lastError().toStdString();
}

}  // namespace
}  // namespace flame::gui
