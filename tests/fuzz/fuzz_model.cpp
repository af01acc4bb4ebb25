// Fuzz target: the model folder's model.json and params.csv parsers.
#include <cstdint>
#include <string>

#include "FuzzSupport.h"
#include "core/model/ModelFile.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto parts = flame::fuzz::splitParts(data, size, 2);
  auto m = flame::model::ModelFile::parseJson(std::string(parts[0]), "model.json");
  if (m.ok() && parts.size() > 1) (void)flame::model::ModelFile::parseParams(std::string(parts[1]), "params.csv", *m);
  return 0;
}
