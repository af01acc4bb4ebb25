// The damaged-input corpus (tests/corpus/damaged, made by tests/corpus/make_damaged.py): every
// flamectl command of tests/corpus/damaged-cases.json, given a damaged file, exits with the code
// and the one error line written there, and leaves every file of the corpus as it was and no output.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cctype>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "support/TestSupport.h"

namespace fs = std::filesystem;
using flame::test::readFile;

namespace {

struct Case {
  std::vector<std::string> args;
  int exit = 0;
  std::string error;
  std::string name;  ///< for the test's name: the arguments' letters and digits
};

std::vector<Case> loadCases() {
  std::ifstream in(flame::test::sourceDir() + "/tests/corpus/damaged-cases.json");
  const auto doc = nlohmann::json::parse(in);
  std::vector<Case> cases;
  for (const auto& c : doc) {
    Case k{c.at("args").get<std::vector<std::string>>(), c.at("exit").get<int>(), c.at("error").get<std::string>(), ""};
    k.name = std::to_string(cases.size());
    for (const auto& a : k.args) {
      if (a.rfind("{OUT}", 0) == 0) continue;
      k.name += "_";
      for (char ch : a)
        if (std::isalnum(static_cast<unsigned char>(ch))) k.name += ch;
    }
    cases.push_back(std::move(k));
  }
  return cases;
}

/// Every file under `dir` (relative path) with its bytes: what "left as it was" is compared with.
std::map<std::string, std::string> snapshot(const std::string& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string rel = fs::relative(e.path(), dir).string();
    files[rel] = e.is_directory() ? std::string("<folder>") : readFile(e.path().string());
  }
  return files;
}

}  // namespace

// One process runs them all in turn: each case is one flamectl run, and a test process of its own
// per case would cost more than the run (about 1.3 s to start either under ASan).
TEST(DamagedCorpus, EachDamagedInputGetsItsOneLineErrorAndNothingIsTouched) {
  const auto cases = loadCases();
  ASSERT_GE(cases.size(), 50u);
  const std::string dir = flame::test::scratchDir();
  const std::string corpus = dir + "/damaged", out = dir + "/out";
  fs::copy(flame::test::sourceDir() + "/tests/corpus/damaged", corpus, fs::copy_options::recursive);
  const auto before = snapshot(corpus);
  ASSERT_GT(before.size(), 100u) << "the corpus was not copied";
  // Relative paths, as a user types them: the errors name the files as given.
  const fs::path was = fs::current_path();
  fs::current_path(corpus);
  for (const Case& c : cases) {
    SCOPED_TRACE("case " + c.name);
    fs::create_directories(out);
    std::vector<std::string> args;
    for (const auto& a : c.args) args.push_back(a.rfind("{OUT}", 0) == 0 ? out + a.substr(5) : a);
    const auto r = flame::test::runFlamectl(args, 120);
    EXPECT_EQ(r.exitCode, c.exit) << r.err;
    std::string err = r.err;
    while (!err.empty() && err.back() == '\n') err.pop_back();
    EXPECT_EQ(err, c.error) << "not the one line expected";
    EXPECT_EQ(err.find('\n'), std::string::npos) << "more than one line on stderr";
    const auto after = snapshot(corpus);
    for (const auto& [path, bytes] : before) {
      auto it = after.find(path);
      if (it == after.end())
        ADD_FAILURE() << path << " was removed";
      else
        EXPECT_TRUE(it->second == bytes) << path << " was changed";
    }
    for (const auto& [path, bytes] : after) EXPECT_TRUE(before.count(path)) << path << " was left in the corpus";
    EXPECT_TRUE(fs::is_empty(out)) << "an output was left in " << out;
    fs::remove_all(out);
  }
  fs::current_path(was);
}
