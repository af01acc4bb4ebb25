// Acquisition fan-out: a slow consumer never stalls the recorder; every drop is counted where it happens; consumers
// join and leave while frames flow.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <mutex>
#include <thread>

#include "capture/Acquisition.h"
#include "capture/RecordingReader.h"
#include "capture/RecordingWriter.h"
#include "capture/replay/ReplaySource.h"
#include "support/Synthetic.h"
#include "support/TestSupport.h"

using namespace flame;
using namespace flame::capture;

namespace {
class SlowConsumer : public QueuedConsumer {
 public:
  SlowConsumer() : QueuedConsumer(2) { startWorker(); }
  ~SlowConsumer() override { finish(); }
  std::string name() const override { return "slow"; }

 protected:
  void process(const Frame&) override { std::this_thread::sleep_for(std::chrono::milliseconds(30)); }
};
}  // namespace

TEST(Acquisition, SlowConsumerDropsAreItsOwnAndTheRecorderGetsEveryFrame) {
  std::string in = test::scratchDir() + "/in.flrec";
  test::writeSyntheticRecording(in, 64, 64, 60, 200.0);
  SourceOptions o;
  o.poolSize = 16;
  o.realtime = false;  // as fast as buffers come back: far faster than the slow consumer
  auto src = ReplaySource::open(in, o);
  ASSERT_TRUE(src.ok());
  RecordingWriter writer;
  RecordingInfo info;
  info.width = info.height = 64;
  info.backend = "test";
  ASSERT_TRUE(writer.open(test::scratchDir() + "/out.flrec", info).ok());
  SlowConsumer slow;
  LatestFrameConsumer preview;
  Acquisition acq(**src);
  acq.addConsumer(writer);
  acq.addConsumer(slow);
  acq.addConsumer(preview);
  ASSERT_TRUE(acq.start().ok());
  ASSERT_TRUE(acq.wait(0, 60).ok());
  acq.stop();
  slow.finish();
  ASSERT_TRUE(writer.close((*src)->stats().received, 0).ok());

  auto stats = acq.consumerStats();
  ASSERT_EQ(stats.size(), 3u);
  EXPECT_EQ(stats[0].offered, 60u);
  EXPECT_EQ(stats[0].dropped, 0u);
  EXPECT_EQ(writer.written(), 60u);
  EXPECT_GT(stats[1].dropped, 0u);  // the slow one could not keep up…
  EXPECT_EQ(stats[1].dropped, slow.drops());
  EXPECT_EQ(slow.processed() + slow.drops(), 60u);  // …and every frame is accounted for
  EXPECT_EQ((*src)->stats().droppedPipeline, 0u);
  EXPECT_GT(preview.skipped(), 0u);
  std::cout << "slow consumer processed " << slow.processed() << ", dropped " << slow.drops() << " of 60\n";

  auto r = RecordingReader::open(writer.path());
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ((*r)->size(), 60u);
}

TEST(Acquisition, PoolExhaustionIsCountedAsPipelineDrops) {
  std::string in = test::scratchDir() + "/in.flrec";
  test::writeSyntheticRecording(in, 16, 16, 30, 400.0);
  SourceOptions o;
  o.poolSize = 2;
  auto src = ReplaySource::open(in, o);
  ASSERT_TRUE(src.ok());
  // A consumer that hoards references starves the pool.
  struct Hoarder : FrameConsumer {
    std::vector<FrameRef> held;
    std::string name() const override { return "hoarder"; }
    bool offer(const FrameRef& f) override {
      held.push_back(f);
      return true;
    }
  } hoarder;
  Acquisition acq(**src);
  acq.addConsumer(hoarder);
  ASSERT_TRUE(acq.start().ok());
  ASSERT_TRUE(acq.wait(0, 30).ok());
  acq.stop();
  EXPECT_EQ(hoarder.held.size(), 2u);
  EXPECT_EQ((*src)->stats().received, 2u);
  EXPECT_EQ((*src)->stats().droppedPipeline, 28u);
  hoarder.held.clear();
}

namespace {
// test::IdLog notes the id of every frame it is offered, and counts any frame offered after the
// test said it was removed (removeConsumer() returned).

// True when `part` is a run of consecutive ids that `whole` holds, in the same order, without a gap.
bool isUnbrokenRunOf(const std::vector<uint64_t>& part, const std::vector<uint64_t>& whole) {
  if (part.empty()) return false;
  auto at = std::find(whole.begin(), whole.end(), part.front());
  if (at == whole.end() || static_cast<std::size_t>(whole.end() - at) < part.size()) return false;
  return std::equal(part.begin(), part.end(), at);
}
}  // namespace

// A consumer added while frames flow gets every frame from then on, and one removed gets no frame
// once removeConsumer() returned; the consumer that stays sees every frame throughout. Repeated
// while a looping replay runs as fast as it can, so that adds and removes land mid-delivery.
TEST(Acquisition, ConsumersAddedAndRemovedWhileRunningSeeAnUnbrokenRunAndNothingAfterRemoval) {
  std::string in = test::scratchDir() + "/in.flrec";
  test::writeSyntheticRecording(in, 16, 16, 50, 400.0);
  SourceOptions o;
  o.realtime = false;
  o.loop = true;
  auto src = ReplaySource::open(in, o);
  ASSERT_TRUE(src.ok()) << src.error();
  test::IdLog live("live");
  Acquisition acq(**src);
  ASSERT_TRUE(acq.addConsumer(live));
  ASSERT_TRUE(acq.start().ok());
  ASSERT_TRUE(test::waitUntil([&] { return live.count() >= 10; }, 30.0, 0.001));
  constexpr int kCycles = 40;
  std::vector<std::unique_ptr<test::IdLog>> joined;
  for (int c = 0; c < kCycles; ++c) {
    joined.push_back(std::make_unique<test::IdLog>("joined"));
    test::IdLog& j = *joined.back();
    ASSERT_TRUE(acq.addConsumer(j));
    ASSERT_TRUE(test::waitUntil([&] { return j.count() >= 3; }, 30.0, 0.0005)) << "cycle " << c;
    auto stats = acq.removeConsumer(j);
    j.removed = true;
    ASSERT_TRUE(stats.has_value());
    EXPECT_EQ(stats->name, "joined");
    EXPECT_EQ(stats->offered, j.count()) << "cycle " << c;
    EXPECT_EQ(stats->dropped, 0u);
  }
  // Frames keep flowing to the consumer that stayed; none reaches a removed one.
  const std::size_t seen = live.count();
  ASSERT_TRUE(test::waitUntil([&] { return live.count() >= seen + 20; }, 30.0, 0.001));
  acq.stop();
  const std::vector<uint64_t> all = live.ids();
  for (std::size_t i = 1; i < all.size(); ++i) ASSERT_EQ(all[i], all[i - 1] + 1) << "the live consumer missed a frame";
  for (int c = 0; c < kCycles; ++c) {
    EXPECT_EQ(joined[c]->lateFrames.load(), 0u) << "cycle " << c << ": a frame came after removeConsumer() returned";
    EXPECT_TRUE(isUnbrokenRunOf(joined[c]->ids(), all)) << "cycle " << c;
  }
  ASSERT_EQ(acq.consumerStats().size(), 1u);
  EXPECT_EQ(acq.consumerStats()[0].offered, all.size());
}

TEST(Acquisition, AConsumerAddedTwiceIsOfferedEachFrameOnceAndRemovingAStrangerSaysSo) {
  std::string in = test::scratchDir() + "/in.flrec";
  test::writeSyntheticRecording(in, 16, 16, 12, 400.0);
  SourceOptions o;
  o.realtime = false;
  auto src = ReplaySource::open(in, o);
  ASSERT_TRUE(src.ok()) << src.error();
  test::IdLog log("log"), stranger("stranger");
  Acquisition acq(**src);
  EXPECT_TRUE(acq.addConsumer(log));
  EXPECT_FALSE(acq.addConsumer(log));
  EXPECT_FALSE(acq.removeConsumer(stranger).has_value());
  ASSERT_TRUE(acq.start().ok());
  ASSERT_TRUE(acq.wait(0, 30).ok());
  acq.stop();
  EXPECT_EQ(log.count(), 12u);
  EXPECT_EQ(stranger.count(), 0u);
  auto stats = acq.removeConsumer(log);
  ASSERT_TRUE(stats.has_value());
  EXPECT_EQ(stats->offered, 12u);
  EXPECT_TRUE(acq.consumerStats().empty());
}

// ended() reports how the source ended by itself, without waiting, and nothing before.
TEST(Acquisition, EndedSaysNothingWhileTheSourceRunsAndOkAtTheEndOfAReplay) {
  std::string in = test::scratchDir() + "/in.flrec";
  test::writeSyntheticRecording(in, 16, 16, 40, 20.0);
  auto src = ReplaySource::open(in, {});
  ASSERT_TRUE(src.ok()) << src.error();
  test::IdLog log("log");
  Acquisition acq(**src);
  acq.addConsumer(log);
  EXPECT_FALSE(acq.ended().has_value());
  ASSERT_TRUE(acq.start().ok());
  EXPECT_FALSE(acq.ended().has_value()) << "40 frames at 20 fps cannot have ended at once";
  ASSERT_TRUE(test::waitUntil([&] { return acq.ended().has_value(); }, 30.0));
  EXPECT_TRUE(acq.ended()->ok());
  EXPECT_EQ(log.count(), 40u);
}
