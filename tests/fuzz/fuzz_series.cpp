// Fuzz target: the CSV time-series reader and the ARP.json loader of the learner.
#include <cstdint>
#include <string>

#include "FuzzSupport.h"
#include "core/learning/ArProcess.h"
#include "core/learning/TimeSeries.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto parts = flame::fuzz::splitParts(data, size, 2);
  (void)flame::learning::TimeSeries::parseCsv(std::string(parts[0]), "fuzz.csv");
  if (parts.size() > 1) (void)flame::learning::ArProcess::fromJson(std::string(parts[1]), "fuzz.json");
  return 0;
}
