// Acquisition fan-out: a slow consumer never stalls the recorder; every drop is counted where it happens.
#include <gtest/gtest.h>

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
