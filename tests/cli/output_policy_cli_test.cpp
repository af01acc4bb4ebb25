// The output policy and the bounded readers, end to end through flamectl: --overwrite replaces only
// a thing of the kind written, no output goes over (or inside, or around) an input, curate and learn
// refuse an existing file without --overwrite, and the JSON, CSV and LUT readers refuse devices,
// FIFOs, folders and oversized files at once. Every refusal is one line naming the option or file,
// exit 1 (2 for a bad --colormap, a usage error), and the user's data is byte for byte as before.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>

#include "support/TestSupport.h"

using namespace flame;
namespace fs = std::filesystem;

namespace {

std::string steadyFixture() { return test::sourceDir() + "/fixtures/data/steady.flrec"; }
std::string darkFixture() { return test::sourceDir() + "/fixtures/data/dark.flrec"; }

// Made once per ctest run for every test process, and only read: the steady fixture's dark, its
// model (no refinement, for speed) with least-squares dynamics, its parameter series, a process
// learned from that series and a selection of the fixture.
const std::string& shared() {
  static const std::string dir = test::sharedOnce("output-policy", [](const std::string& d) {
    auto ok = [](const test::RunResult& r, const char* what) {
      EXPECT_EQ(r.exitCode, 0) << what << ": " << r.err;
      return r.exitCode == 0;
    };
    if (!ok(test::runFlamectl(
                {"--quiet", "dark", "--source", darkFixture(), "--frames", "32", "--out", d + "/dark.fldark"}),
            "dark"))
      return false;
    if (!ok(test::runFlamectl({"--quiet", "fit", "--in", steadyFixture(), "--dark", d + "/dark.fldark", "--refine", "0",
                               "--out", d + "/m.flmodel"}),
            "fit"))
      return false;
    if (!ok(test::runFlamectl({"--quiet", "learn", "--model", d + "/m.flmodel", "--method", "least-squares"}), "learn"))
      return false;
    // The series: params.csv without its frame_id column.
    std::string series;
    const std::string params = test::readFile(d + "/m.flmodel/params.csv");
    for (std::size_t at = 0; at < params.size();) {
      const std::size_t end = params.find('\n', at);
      const std::string line = params.substr(at, end - at);
      series += line.substr(line.find(',') + 1) + "\n";
      at = end == std::string::npos ? params.size() : end + 1;
    }
    test::writeFile(d + "/series.csv", series);
    if (!ok(test::runFlamectl({"--quiet", "learn", "--series", d + "/series.csv", "--method", "least-squares", "--out",
                               d + "/arp.json"}),
            "learn --series"))
      return false;
    return ok(test::runFlamectl({"--quiet", "curate", "--in", steadyFixture(), "--out", d + "/sel.json"}), "curate");
  });
  return dir;
}
std::string darkFile() { return shared() + "/dark.fldark"; }
std::string learnedModel() { return shared() + "/m.flmodel"; }
std::string sharedSeries() { return shared() + "/series.csv"; }
std::string sharedProcess() { return shared() + "/arp.json"; }

/// A file's bytes, or for a large (sparse) one its size and modification time.
std::string contents(const std::string& path) {
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (size <= (std::uintmax_t{16} << 20)) return test::readFile(path);
  struct stat st {};
  ::stat(path.c_str(), &st);
  return std::to_string(size) + " bytes, modified " + std::to_string(st.st_mtim.tv_sec) + "." +
         std::to_string(st.st_mtim.tv_nsec);
}

/// Every file and folder under `root` (itself included), with each file's bytes: what "untouched"
/// is compared against.
std::map<std::string, std::string> snapshot(const std::string& root) {
  std::map<std::string, std::string> out;
  std::error_code ec;
  const auto st = fs::symlink_status(root, ec);
  if (!fs::exists(st)) return out;
  if (!fs::is_directory(st)) {
    out[""] = fs::is_regular_file(st) ? contents(root) : std::string("<special>");
    return out;
  }
  out["/"] = "<folder>";
  for (fs::recursive_directory_iterator it(root, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string rel = fs::relative(it->path(), root).string();
    const auto s = it->symlink_status(ec);
    if (fs::is_symlink(s))
      out[rel] = "<link to " + fs::read_symlink(it->path(), ec).string() + ">";
    else if (fs::is_directory(s))
      out[rel + "/"] = "<folder>";
    else if (fs::is_regular_file(s))
      out[rel] = contents(it->path().string());
    else
      out[rel] = "<special>";
  }
  return out;
}

std::size_t lines(const std::string& s) { return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n')); }

std::string joined(const std::vector<std::string>& args) {
  std::string s;
  for (const auto& a : args) s += (s.empty() ? "" : " ") + a;
  return s;
}

struct Refusal {
  std::vector<std::string> args;
  std::vector<std::string> says;  ///< each must appear in the one error line
  int exitCode = 1;
};

/// Runs each case against `dir` and checks the refusal: the exit code, one line on stderr holding
/// every expected piece, and `dir` exactly as before.
void expectRefusals(const std::string& dir, const std::vector<Refusal>& cases) {
  for (const Refusal& c : cases) {
    const auto before = snapshot(dir);
    const auto start = std::chrono::steady_clock::now();
    auto r = test::runFlamectl(c.args, 120.0);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const std::string what = "flamectl " + joined(c.args);
    EXPECT_EQ(r.exitCode, c.exitCode) << what << "\n" << r.err;
    EXPECT_EQ(lines(r.err), 1u) << what << "\n" << r.err;
    EXPECT_EQ(r.err.rfind("flamectl: ", 0), 0u) << what << "\n" << r.err;
    for (const std::string& s : c.says)
      EXPECT_NE(r.err.find(s), std::string::npos) << what << "\nwant: " << s << "\ngot:  " << r.err;
    // Refused before any work: nothing was fitted, recorded or encoded first.
    EXPECT_LT(seconds, 30.0) << what;
    EXPECT_TRUE(snapshot(dir) == before) << what << ": the folder changed";
  }
}

void writeText(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  test::writeFile(path, text);
}

/// A folder that is nobody's output: the user's notes and data.
std::string userFolder(const std::string& path) {
  writeText(path + "/notes.txt", "my notes\n");
  writeText(path + "/sub/data.bin", std::string("data\0\1\2", 7));
  return path;
}

/// A sparse file of `bytes` bytes: larger than a reader's limit without using the disk.
std::string sparseFile(const std::string& path, uintmax_t bytes) {
  test::writeFile(path, "a,b\n");
  fs::resize_file(path, bytes);
  return path;
}

}  // namespace

TEST(OutputPolicyCli, OverwriteReplacesOnlyAThingOfTheKindWritten) {
  const std::string m = learnedModel();
  ASSERT_FALSE(m.empty());
  const std::string dir = test::scratchDir();
  const std::string p1 = userFolder(dir + "/P1");
  const std::string u = userFolder(dir + "/U.flrec");
  const std::string thesis = dir + "/thesis.mp4";
  writeText(thesis, "chapter one\n");
  const std::string notes = dir + "/notes.txt";
  writeText(notes, "my notes\n");
  const std::string data = dir + "/data.bin";
  writeText(data, std::string("\0\1\2\3binary", 10));
  const std::string folderFound = "is a folder holding notes.txt and 1 more, not ";
  const std::string s = steadyFixture();

  expectRefusals(
      dir,
      {
          {{"record", "--source", "replay:" + s, "--frames", "3", "--fast", "--out", p1, "--overwrite"},
           {"--out: " + p1 + ": " + folderFound + "a recording; it was not replaced"}},
          {{"convert", s, "--out", p1, "--overwrite"}, {"--out: " + p1 + ": " + folderFound + "a recording"}},
          {{"fit", "--in", s, "--dark", darkFile(), "--refine", "0", "--out", p1, "--overwrite"},
           {"--out: " + p1 + ": " + folderFound + "a model folder"}},
          {{"fixtures", "generate", "--frames", "3", "--size", "32x24", "--out", p1, "--overwrite"},
           {"--out: " + p1 + ": " + folderFound + "a recording"}},
          {{"report", "--model", m, "--in", s, "--recon-out", p1, "--overwrite"},
           {"--recon-out: " + p1 + ": " + folderFound + "a recording"}},
          {{"synth", "--model", m, "--frames", "5", "--out", p1, "--overwrite"},
           {"--out: " + p1 + ": " + folderFound + "a folder of exported frames"}},
          {{"synth", "--model", m, "--frames", "5", "--out", u, "--overwrite"},
           {"--out: " + u + ": " + folderFound + "a recording"}},
          {{"synth", "--model", m, "--frames", "5", "--out", thesis, "--overwrite"},
           {"--out: " + thesis + ": is a file of 12 bytes, not a video"}},
          {{"synth", "--model", m, "--frames", "5", "--out", dir + "/new.mp4", "--params-out", data, "--overwrite"},
           {"--params-out: " + data + ": is a file of 10 bytes, not a CSV file"}},
          {{"sidebyside", "--model", m, "--in", s, "--out", p1, "--overwrite"},
           {"--out: " + p1 + ": " + folderFound + "a folder of exported frames"}},
          {{"sidebyside", "--model", m, "--in", s, "--out", thesis, "--overwrite"},
           {"--out: " + thesis + ": is a file of 12 bytes, not a video"}},
          {{"curate", "--in", s, "--out", notes, "--overwrite"},
           {"--out: " + notes + ": is a file of 9 bytes, not a JSON file"}},
          {{"curate", "--in", s, "--out", p1, "--overwrite"}, {"--out: " + p1 + ": " + folderFound + "a JSON file"}},
          {{"learn", "--series", sharedSeries(), "--method", "least-squares", "--out", notes, "--overwrite"},
           {"--out: " + notes + ": is a file of 9 bytes, not a JSON file"}},
          {{"learn", "--series", sharedSeries(), "--predict", sharedProcess(), "--out", data, "--overwrite"},
           {"--out: " + data + ": is a file of 10 bytes, not a CSV file"}},
          {{"dark", "--source", darkFixture(), "--frames", "8", "--out", notes, "--overwrite"},
           {"--out: " + notes + ": is a file of 9 bytes, not a dark file"}},
      });
}

TEST(OutputPolicyCli, AnOutputThatIsInsideOrHoldsAnInputIsRefused) {
  const std::string shared = learnedModel();
  ASSERT_FALSE(shared.empty());
  const std::string dir = test::scratchDir();
  // Copies: should a check fail, the fixtures and the shared model are not what is lost.
  const std::string S = dir + "/S.flrec", M = dir + "/M.flmodel", M2 = dir + "/M2.flmodel", D = dir + "/D.flrec";
  fs::copy(steadyFixture(), S, fs::copy_options::recursive);
  fs::copy(darkFixture(), D, fs::copy_options::recursive);
  fs::copy(shared, M, fs::copy_options::recursive);
  fs::copy(shared, M2, fs::copy_options::recursive);
  const std::string series = dir + "/in.csv", arp = dir + "/X.json";
  fs::copy_file(sharedSeries(), series);
  fs::copy_file(sharedProcess(), arp);
  const std::string nest = dir + "/runs";
  fs::create_directories(nest);
  fs::copy(steadyFixture(), nest + "/R.flrec", fs::copy_options::recursive);

  expectRefusals(
      dir,
      {
          {{"convert", S, "--out", S, "--overwrite"}, {"--out: " + S + ": is the input " + S}},
          {{"convert", S, "--out", S + "/inner.flrec"}, {"--out: " + S + "/inner.flrec: lies inside the input " + S}},
          {{"fit", "--in", S, "--dark", darkFile(), "--refine", "0", "--out", S, "--overwrite"},
           {"--out: " + S + ": is the input " + S}},
          {{"fit", "--in", nest + "/R.flrec", "--refine", "0", "--out", nest, "--overwrite"},
           {"--out: " + nest + ": holds the input " + nest + "/R.flrec"}},
          {{"report", "--model", M, "--in", S, "--recon-out", S, "--overwrite"},
           {"--recon-out: " + S + ": is the input " + S}},
          {{"report", "--model", M, "--in", S, "--recon-out", S + "/r.flrec"},
           {"--recon-out: " + S + "/r.flrec: lies inside the input " + S}},
          {{"report", "--model", M, "--in", S, "--recon-out", M, "--overwrite"},
           {"--recon-out: " + M + ": is the input " + M}},
          {{"record", "--source", "replay:" + S, "--frames", "3", "--fast", "--out", S, "--overwrite"},
           {"--out: " + S + ": is the input " + S}},
          {{"learn", "--series", series, "--method", "least-squares", "--out", series, "--overwrite"},
           {"--out: " + series + ": is the input " + series}},
          {{"learn", "--series", series, "--method", "least-squares", "--out", series},
           {"--out: " + series + " already exists (pass --overwrite to replace it)"}},
          {{"learn", "--predict", arp, "--series", series, "--out", arp, "--overwrite"},
           {"--out: " + arp + ": is the input " + arp}},
          {{"learn", "--predict", arp, "--series", series, "--out", arp}, {"--out: " + arp + " already exists"}},
          {{"learn", "--model", M, "--method", "least-squares", "--out", M + "/dynamics.json"},
           {"--out: " + M + "/dynamics.json: lies inside the input " + M}},
          {{"synth", "--model", M, "--frames", "5", "--out", M, "--overwrite"},
           {"--out: " + M + ": is the input " + M}},
          {{"synth", "--model", M, "--frames", "5", "--out", dir + "/x.mp4", "--params-out", M + "/params.csv",
            "--overwrite"},
           {"--params-out: " + M + "/params.csv: lies inside the input " + M}},
          {{"synth", "--model", M, "--blend", M2 + ":0.5", "--frames", "5", "--out", M2, "--overwrite"},
           {"--out: " + M2 + ": is the input " + M2}},
          {{"sidebyside", "--model", M, "--in", S, "--out", S + "/sbs.mp4"},
           {"--out: " + S + "/sbs.mp4: lies inside the input " + S}},
          {{"curate", "--in", S, "--out", S + "/frames.jsonl", "--overwrite"},
           {"--out: " + S + "/frames.jsonl: lies inside the input " + S}},
          {{"dark", "--source", D, "--frames", "8", "--out", D, "--overwrite"},
           {"--out: " + D + ": is the input " + D}},
      });
}

TEST(OutputPolicyCli, CurateAndLearnRefuseAnExistingFileWithoutOverwrite) {
  const std::string m = learnedModel();
  ASSERT_FALSE(m.empty());
  const std::string dir = test::scratchDir();
  const std::string sel = dir + "/sel.json", arp = dir + "/arp.json", pred = dir + "/pred.csv";
  const std::string oldJson = "{\"old\": true}\n", oldCsv = "a,b\n1,2\n";
  writeText(sel, oldJson);
  writeText(arp, oldJson);
  writeText(pred, oldCsv);
  const std::vector<std::string> curate = {"curate", "--in", steadyFixture(), "--out", sel};
  const std::vector<std::string> learn = {"learn", "--series", sharedSeries(), "--method", "least-squares",
                                          "--out", arp};
  const std::vector<std::string> predict = {"learn", "--series", sharedSeries(), "--predict", sharedProcess(),
                                            "--out", pred};
  expectRefusals(dir, {
                          {curate, {"--out: " + sel + " already exists (pass --overwrite to replace it)"}},
                          {learn, {"--out: " + arp + " already exists (pass --overwrite to replace it)"}},
                          {predict, {"--out: " + pred + " already exists (pass --overwrite to replace it)"}},
                      });
  // With --overwrite each replaces its own kind of file.
  for (auto args : {curate, learn, predict}) {
    args.push_back("--overwrite");
    auto r = test::runFlamectl(args);
    EXPECT_EQ(r.exitCode, 0) << joined(args) << "\n" << r.err;
  }
  EXPECT_NE(test::readFile(sel).find("\"format\": \"flame-selection\""), std::string::npos) << test::readFile(sel);
  EXPECT_NE(test::readFile(arp).find("\"method\""), std::string::npos) << test::readFile(arp);
  const std::string predicted = test::readFile(pred);
  EXPECT_NE(predicted, oldCsv);
  EXPECT_EQ(predicted.substr(0, predicted.find('\n')), test::readFile(sharedSeries()).substr(0, predicted.find('\n')));

  // --help says so.
  for (const char* command : {"curate", "learn"}) {
    auto h = test::runFlamectl({command, "--help"});
    EXPECT_EQ(h.exitCode, 0) << h.err;
    EXPECT_NE(h.out.find("--overwrite"), std::string::npos) << command << ":\n" << h.out;
  }
}

TEST(OutputPolicyCli, ReadersRefuseDevicesFifosFoldersAndOversizedFiles) {
  const std::string m = learnedModel();
  ASSERT_FALSE(m.empty());
  const std::string dir = test::scratchDir();
  const std::string fifo = dir + "/pipe";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string folder = dir + "/folder";
  fs::create_directories(folder);
  const std::string s = steadyFixture();
  const std::string out = dir + "/out";  // never created
  const std::string notRegular = ": is not a regular file (a device, FIFO or socket)";

  // Models with one file swapped for something that must not be read.
  const std::string fifoJson = dir + "/fifo-json.flmodel", zeroCsv = dir + "/zero-csv.flmodel";
  const std::string bigJson = dir + "/big-json.flmodel", bigCsv = dir + "/big-csv.flmodel";
  for (const std::string& copy : {fifoJson, zeroCsv, bigJson, bigCsv}) fs::copy(m, copy, fs::copy_options::recursive);
  fs::remove(fifoJson + "/model.json");
  ASSERT_EQ(::mkfifo((fifoJson + "/model.json").c_str(), 0600), 0);
  fs::remove(zeroCsv + "/params.csv");
  fs::create_symlink("/dev/zero", zeroCsv + "/params.csv");
  const std::string bigSize = std::to_string((std::uintmax_t{64} << 20) + 1);
  fs::resize_file(bigJson + "/model.json", (std::uintmax_t{64} << 20) + 1);  // past the 64 MiB limit
  fs::resize_file(bigCsv + "/params.csv", std::uintmax_t{2} << 30);          // far past 200 frames' worth

  const std::string bigSeries = sparseFile(dir + "/big.csv", (std::uintmax_t{1} << 30) + 1);
  const std::string bigSelection = sparseFile(dir + "/big.json", (std::uintmax_t{1} << 30) + 1);
  const std::string bigLut = dir + "/big.lut";
  writeText(bigLut, std::string((1 << 20) + 1, '#'));

  expectRefusals(
      dir,
      {
          // --series: /dev/zero grew past 1 GB in 10 s before; now it is refused unread.
          {{"learn", "--series", "/dev/zero", "--out", out}, {"/dev/zero" + notRegular}},
          {{"learn", "--series", fifo, "--out", out}, {fifo + notRegular}},
          {{"learn", "--series", folder, "--out", out}, {folder + ": is a folder, not a file"}},
          {{"learn", "--series", bigSeries, "--out", out},
           {bigSeries + ": is 1073741825 bytes, more than the 1073741824 bytes such a file may hold"}},
          // --predict
          {{"learn", "--predict", "/dev/zero", "--series", sharedSeries(), "--out", out}, {"/dev/zero" + notRegular}},
          {{"learn", "--predict", fifo, "--series", sharedSeries(), "--out", out}, {fifo + notRegular}},
          // --selection
          {{"fit", "--in", s, "--selection", "/dev/zero", "--out", out}, {"/dev/zero" + notRegular}},
          {{"fit", "--in", s, "--selection", fifo, "--out", out}, {fifo + notRegular}},
          {{"sidebyside", "--model", m, "--in", s, "--selection", folder, "--out", out + ".mp4"},
           {folder + ": is a folder, not a file"}},
          {{"fit", "--in", s, "--selection", bigSelection, "--out", out},
           {bigSelection + ": is 1073741825 bytes, more than"}},
          // --colormap (a usage error, as an unknown colour map name)
          {{"synth", "--model", m, "--frames", "5", "--out", out + ".mp4", "--colormap", "/dev/zero"},
           {"--colormap: /dev/zero" + notRegular},
           2},
          {{"synth", "--model", m, "--frames", "5", "--out", out + ".mp4", "--colormap", fifo},
           {"--colormap: " + fifo + notRegular},
           2},
          {{"sidebyside", "--model", m, "--in", s, "--out", out + ".mp4", "--colormap", folder},
           {"--colormap: " + folder + ": is a folder, not a file"},
           2},
          {{"synth", "--model", m, "--frames", "5", "--out", out + ".mp4", "--colormap", bigLut},
           {"--colormap: " + bigLut + ": is 1048577 bytes, more than the 1048576 bytes"},
           2},
          // model.json and params.csv, through --model and --blend
          {{"synth", "--model", m, "--blend", "/dev/zero:0.5", "--frames", "5", "--out", out + ".mp4"},
           {"/dev/zero: not a model folder"}},
          {{"synth", "--model", m, "--blend", fifoJson + ":0.5", "--frames", "5", "--out", out + ".mp4"},
           {fifoJson + "/model.json" + notRegular}},
          {{"report", "--model", zeroCsv, "--in", s}, {zeroCsv + "/params.csv" + notRegular}},
          {{"learn", "--model", fifoJson}, {fifoJson + "/model.json" + notRegular}},
          {{"report", "--model", bigJson, "--in", s},
           {bigJson + "/model.json: is " + bigSize + " bytes, more than the 67108864 bytes"}},
          {{"synth", "--model", bigCsv, "--frames", "5", "--out", out + ".mp4"},
           {bigCsv + "/params.csv: is 2147483648 bytes, more than"}},
      });
}
