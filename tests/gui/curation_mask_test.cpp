// Studio curation page: the mask editor — painting with the mouse leaves pixels out of the analysis, Shift-drag draws
// the rectangle.
#include <gtest/gtest.h>
#include <QSignalSpy>
#include <QTest>

#include <filesystem>

#include "StudioTestSupport.h"
#include "gui/CurationPage.h"
#include "gui/FrameView.h"
#include "gui/MainWindow.h"
#include "gui/StudioSession.h"
#include "support/TestSupport.h"

namespace flame::gui {
namespace {

// Drags over image points of the view with `button` (and modifiers), as a user would.
void drag(FrameView& view, QPointF from, QPointF to, Qt::MouseButton button, Qt::KeyboardModifiers mods = {}) {
  const QPoint a = view.imageToWidget(from).toPoint(), b = view.imageToWidget(to).toPoint();
  QTest::mousePress(&view, button, mods, a);
  for (int i = 1; i <= 8; ++i) {
    QMouseEvent move(QEvent::MouseMove, QPointF(a + (b - a) * i / 8.0),
                     view.mapToGlobal(QPointF(a + (b - a) * i / 8.0)), Qt::NoButton, button, mods);
    QApplication::sendEvent(&view, &move);
  }
  QTest::mouseRelease(&view, button, mods, b);
}

TEST(CurationMask, PaintedPixelsAreLeftOutAndTheRectangleIsTheRegion) {
  const std::string scratch = test::scratchDir();
  const std::string recording = scratch + "/steady.flrec";
  std::filesystem::copy(StudioSession::dataDir().toStdString() + "/steady.flrec", recording,
                        std::filesystem::copy_options::recursive);
  MainWindow w;
  w.show();
  CurationPage& cur = w.curation();
  cur.setRecording(QString::fromStdString(recording));
  QSignalSpy analyzed(&cur, &CurationPage::analyzed);
  cur.analyze();
  ASSERT_TRUE(test::waitFor([&] { return analyzed.count() > 0; }, 120.0)) << w.lastError().toStdString();
  const curation::FrameEntry before = cur.selection()->frames[10];
  ASSERT_TRUE(before.flamePresent);
  cur.scrub(10);

  FrameView& view = cur.frameView();
  view.setMaskEditing(true);
  ASSERT_EQ(view.mask().size(), view.image().size());
  // Paint the whole top half out, then put a strip back with the right button.
  view.setBrushRadius(12);
  for (int y = 0; y < 64; y += 8) drag(view, {0, double(y)}, {127, double(y)}, Qt::LeftButton);
  EXPECT_EQ(qGray(view.mask().pixel(64, 20)), 0);
  EXPECT_EQ(qGray(view.mask().pixel(64, 120)), 255);
  drag(view, {64, 0}, {64, 40}, Qt::RightButton);
  EXPECT_EQ(qGray(view.mask().pixel(64, 20)), 255);

  // Shift-drag: the analysed rectangle, shown in the region field.
  QSignalSpy drawn(&view, &FrameView::roiDrawn);
  drag(view, {10, 10}, {118, 126}, Qt::LeftButton, Qt::ShiftModifier);
  ASSERT_EQ(drawn.count(), 1);
  const QRect r = drawn.at(0).at(0).toRect();
  EXPECT_NEAR(r.x(), 10, 1);
  EXPECT_NEAR(r.width(), 108, 2);

  // Analysing again uses mask and rectangle together, written next to the recording.
  cur.analyze();
  ASSERT_TRUE(test::waitFor([&] { return analyzed.count() > 1; }, 120.0)) << w.lastError().toStdString();
  EXPECT_EQ(cur.maskPath().toStdString(), scratch + "/steady.mask.png");
  ASSERT_TRUE(std::filesystem::exists(scratch + "/steady.mask.png"));
  EXPECT_EQ(cur.selection()->mask, scratch + "/steady.mask.png");
  EXPECT_TRUE(cur.selection()->roi.empty());  // folded into the mask
  const curation::FrameEntry after = cur.selection()->frames[10];
  std::cout << "frame 10: flame area " << before.area << " px with the whole frame, " << after.area
            << " px with the top half painted out\n";
  EXPECT_LT(after.area, before.area);

  // Clear: the whole frame again, and the next analysis uses no mask file.
  view.clearMask();
  EXPECT_EQ(qGray(view.mask().pixel(64, 100)), 255);
  cur.analyze();
  ASSERT_TRUE(test::waitFor([&] { return analyzed.count() > 2; }, 120.0)) << w.lastError().toStdString();
  EXPECT_TRUE(cur.maskPath().isEmpty());
}

}  // namespace
}  // namespace flame::gui
