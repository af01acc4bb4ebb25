// flamectl devices: the demo camera and every camera each built-in backend can open, with a note per empty backend.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "capture/CaptureSource.h"
#include "cli/Command.h"
#include "cli/Output.h"

namespace flame::cli {
namespace {

struct DevicesArgs {
  bool json = false;
};

int runDevices(const DevicesArgs& a) {
  std::vector<std::string> notes;
  std::vector<capture::DeviceDescription> devices = capture::listDevices(&notes);
  if (a.json) {
    nlohmann::json list = nlohmann::json::array();
    for (const auto& d : devices)
      list.push_back({{"uri", d.uri},
                      {"backend", d.backend},
                      {"model", d.model},
                      {"serial", d.serial},
                      {"description", d.description}});
    nlohmann::json j = {{"devices", list}, {"notes", notes}};
    std::printf("%s\n", j.dump(2).c_str());
    return kOk;
  }
  std::size_t width = 4;
  for (const auto& d : devices) width = std::max(width, d.uri.size());
  for (const auto& d : devices) {
    std::printf("%-*s  %-8s  %s%s%s\n", static_cast<int>(width), d.uri.c_str(), d.backend.c_str(), d.model.c_str(),
                d.serial.empty() ? "" : (" [" + d.serial + "]").c_str(), "");
    if (!d.description.empty()) std::printf("%-*s  %-8s  %s\n", static_cast<int>(width), "", "", d.description.c_str());
  }
  if (devices.empty()) std::printf("no devices found\n");
  for (const auto& n : notes) std::printf("note: %s\n", n.c_str());
  return kOk;
}

const bool registered = registerCommand({"devices", "List the demo camera and the cameras of every backend", 15,
                                         [](CLI::App& app, const GlobalOptions&) -> std::function<int()> {
                                           auto a = std::make_shared<DevicesArgs>();
                                           app.add_flag("--json", a->json, "Print the list as JSON");
                                           return [a] { return runDevices(*a); };
                                         }});

}  // namespace
}  // namespace flame::cli
