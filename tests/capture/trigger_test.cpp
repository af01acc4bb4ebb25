// Trigger settings: --trigger parsing, the ledger that counts frames against software triggers, recording.json's
// trigger.
#include <gtest/gtest.h>

#include <chrono>

#include <nlohmann/json.hpp>

#include "capture/CaptureSource.h"
#include "capture/RecordingInfo.h"
#include "capture/TriggerLedger.h"

using namespace flame::capture;
using namespace std::chrono_literals;

TEST(TriggerSettings, ParsesFreeRunSoftwareAndLineNamesAndRefusesTheRest) {
  auto free = parseTrigger("free-run");
  ASSERT_TRUE(free.ok());
  EXPECT_EQ(free->mode, TriggerMode::FreeRun);
  auto soft = parseTrigger("Software");
  ASSERT_TRUE(soft.ok());
  EXPECT_EQ(soft->mode, TriggerMode::Software);
  auto line = parseTrigger("line1");
  ASSERT_TRUE(line.ok());
  EXPECT_EQ(line->mode, TriggerMode::External);
  EXPECT_EQ(line->line, "line1");  // matched to the camera's spelling when set
  line->activation = "FallingEdge";
  EXPECT_EQ(line->describe(), "line1 FallingEdge");
  EXPECT_EQ(soft->describe(), "software");
  for (const char* bad : {"", "Line 0", "line0!", "free run", "-"}) {
    auto r = parseTrigger(bad, "--trigger");
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_EQ(r.error().rfind("--trigger: ", 0), 0u) << r.error();
  }
}

TEST(TriggerLedger, EachFrameAnswersTheOldestTriggerAndATriggerLeftWaitingIsMissed) {
  TriggerLedger ledger(1.0);
  const auto t0 = TriggerLedger::Clock::now();
  for (int i = 0; i < 5; ++i) ledger.sent(t0 + i * 100ms);
  ledger.update(2, t0 + 450ms);
  EXPECT_EQ(ledger.counts().sent, 5u);
  EXPECT_EQ(ledger.counts().answered, 2u);
  EXPECT_EQ(ledger.counts().pending, 3u);
  EXPECT_EQ(ledger.counts().missed, 0u);
  EXPECT_EQ(ledger.nextDeadline(), t0 + 200ms + 1s);
  // One more frame; then the last two wait past their timeout.
  ledger.update(3, t0 + 1350ms);
  EXPECT_EQ(ledger.counts().answered, 3u);
  EXPECT_EQ(ledger.counts().missed, 1u);  // sent at 300 ms
  EXPECT_EQ(ledger.counts().pending, 1u);
  ledger.update(3, t0 + 1400ms);
  EXPECT_EQ(ledger.counts().missed, 2u);
  EXPECT_EQ(ledger.counts().pending, 0u);
  EXPECT_EQ(ledger.nextDeadline(), TriggerLedger::Clock::time_point::max());
  // A frame no trigger asked for is extra, never an answer to a later trigger.
  ledger.update(4, t0 + 1500ms);
  EXPECT_EQ(ledger.counts().extra, 1u);
  ledger.sent(t0 + 1600ms);
  ledger.closeOut();
  const TriggerCounts c = ledger.counts();
  EXPECT_EQ(c.sent, 6u);
  EXPECT_EQ(c.answered + c.missed, c.sent);
  EXPECT_EQ(c.missed, 3u);
  ledger.reset(10);
  ledger.sent(t0);
  ledger.update(11, t0 + 10ms);
  EXPECT_EQ(ledger.counts().answered, 1u);
  EXPECT_EQ(ledger.counts().sent, 1u);
}

TEST(TriggerRecord, RoundTripsThroughRecordingJsonAndBadValuesAreRefusedNamingTheKey) {
  RecordingInfo info;
  info.backend = "fake";
  info.width = 8;
  info.height = 8;
  info.fps = 10;
  TriggerRecord tr;
  tr.settings.mode = TriggerMode::Software;
  tr.rate = 10;
  tr.sent = 12;
  tr.missed = 2;
  info.trigger = tr;
  auto back = RecordingInfo::fromJson(info.toJson(), "r.json");
  ASSERT_TRUE(back.ok()) << back.error();
  ASSERT_TRUE(back->trigger.has_value());
  EXPECT_EQ(*back->trigger, tr);

  TriggerRecord line;
  line.settings.mode = TriggerMode::External;
  line.settings.line = "Line0";
  line.settings.activation = "RisingEdge";
  info.trigger = line;
  const nlohmann::json j = info.toJson();
  EXPECT_EQ(j["trigger"]["mode"], "external");
  EXPECT_FALSE(j["trigger"].contains("sent"));
  back = RecordingInfo::fromJson(j, "r.json");
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(*back->trigger, line);

  info.trigger.reset();
  EXPECT_FALSE(info.toJson().contains("trigger"));
  EXPECT_FALSE(RecordingInfo::fromJson(info.toJson(), "r.json")->trigger.has_value()) << "absent: free-run";

  nlohmann::json bad = j;
  bad["trigger"]["mode"] = "sometimes";
  EXPECT_NE(RecordingInfo::fromJson(bad, "r.json").error().find("r.json trigger: unknown mode 'sometimes'"),
            std::string::npos);
  bad = info.toJson();
  bad["trigger"] = {{"mode", "software"}, {"sent", 2}, {"missed", 3}};
  EXPECT_NE(RecordingInfo::fromJson(bad, "r.json").error().find("missed 3 is more than sent 2"), std::string::npos);
  bad["trigger"] = 7;
  EXPECT_NE(RecordingInfo::fromJson(bad, "r.json").error().find("'trigger' must be an object"), std::string::npos);
  bad["trigger"] = {{"mode", "software"}, {"rate", "fast"}};
  EXPECT_NE(RecordingInfo::fromJson(bad, "r.json").error().find("'rate' must be a number"), std::string::npos);
}
