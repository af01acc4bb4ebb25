// The recording reader on thousands of damaged copies of a valid recording: it returns an error or frames, never
// crashes (ASan and UBSan watch).
#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "capture/RecordingReader.h"
#include "support/Synthetic.h"
#include "support/TestSupport.h"

using namespace flame;
namespace fs = std::filesystem;

TEST(RecordingMutation, DamagedFilesNeverCrashTheReader) {
  std::string dir = test::scratchDir();
  const std::string good = dir + "/good.flrec";
  test::writeSyntheticRecording(good, 16, 12, 4);
  const char* names[] = {"recording.json", "frames.jsonl", "frames.tif"};
  std::string original[3];
  for (int i = 0; i < 3; ++i) original[i] = test::readFile(good + "/" + names[i]);
  const std::string bad = dir + "/bad.flrec";
  fs::create_directories(bad);
  std::mt19937_64 rng(12345);
  int opened = 0, refused = 0;
  for (int round = 0; round < 1500; ++round) {
    const int target = static_cast<int>(rng() % 3);
    for (int i = 0; i < 3; ++i) {
      std::string bytes = original[i];
      if (i == target && !bytes.empty()) {
        const int edits = 1 + static_cast<int>(rng() % 4);
        for (int e = 0; e < edits && !bytes.empty(); ++e) {
          const size_t at = rng() % bytes.size();
          switch (rng() % 4) {
            case 0:
              bytes[at] = static_cast<char>(rng());
              break;  // flip a byte
            case 1:
              bytes.resize(at);
              break;  // truncate
            case 2:
              bytes.insert(at, 1 + rng() % 8, static_cast<char>(rng()));
              break;  // insert
            case 3:
              bytes[at] = static_cast<char>(bytes[at] ^ (1 << (rng() % 8)));
              break;  // flip a bit
          }
        }
      }
      test::writeFile(bad + "/" + names[i], bytes);
    }
    auto r = capture::RecordingReader::open(bad);
    if (!r.ok()) {
      ++refused;
      EXPECT_FALSE(r.error().empty());
      EXPECT_EQ(r.error().find('\n'), std::string::npos) << r.error();
      continue;
    }
    ++opened;
    capture::Frame f;
    for (size_t k = 0; k < (*r)->size(); ++k) (void)(*r)->read(k, f);
  }
  std::cout << "1500 damaged recordings: " << refused << " refused with an error, " << opened << " opened\n";
  EXPECT_GT(refused, 500);
}
