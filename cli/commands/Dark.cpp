// flamectl dark: builds a master dark (or bias) from a recording or a camera, or describes a .fldark file.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "calibration/DarkBuilder.h"
#include "calibration/DarkFile.h"
#include "capture/CaptureSource.h"
#include "capture/FrameSequence.h"
#include "cli/Command.h"
#include "cli/Output.h"

namespace {

using namespace flame;
using namespace flame::calibration;

struct DarkArgs {
  std::string source;
  std::size_t frames = 32;
  std::string out;
  std::string method = "sigma-clip";
  double sigma = 5.0;
  double hotSigma = 8.0;
  std::string bias;
  std::string type = "dark";
  double sensorTemp = 0.0;
  bool haveTemp = false;
  bool overwrite = false;
  bool noLightCheck = false;
  double timeout = 60.0;
  std::string info;
  bool json = false;
};

std::string num(double v, int decimals = 1) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

nlohmann::json summaryJson(const MasterDark& dark, const std::string& file) {
  DarkSummary s = summarize(dark);
  nlohmann::json j;
  j["file"] = file;
  j["header"] = dark.header.toJson();
  j["level_dn"] = s.level;
  j["fixed_pattern_dn"] = s.levelSpread;
  j["noise_dn"] = s.noise;
  j["hot_pixels"] = s.hotPixels;
  j["hot_fraction"] = s.hotFraction;
  if (s.hasBias) {
    j["bias_level_dn"] = s.biasLevel;
    j["dark_current_dn"] = s.darkCurrent;
    j["dark_current_dn_per_s"] = s.darkCurrentPerS;
  } else {
    j["bias_level_dn"] = nullptr;
    j["dark_current_dn"] = nullptr;
    j["dark_current_dn_per_s"] = nullptr;
  }
  return j;
}

void printSummary(const MasterDark& dark, const std::string& file) {
  const DarkHeader& h = dark.header;
  DarkSummary s = summarize(dark);
  std::cout << file << ": " << toString(h.imageType) << ", " << h.frameCount << " frames of " << h.width << "x"
            << h.height << " (" << h.bitDepth << "-bit, exposure " << num(h.exposureUs) << " us, gain "
            << num(h.gainDb, 2) << " dB) combined by " << toString(h.method);
  if (h.method == CombineMethod::SigmaClip) std::cout << " at " << num(h.clipSigma) << " sigma";
  if (h.method == CombineMethod::SigmaClip)
    std::cout << ", " << num(100.0 * h.clippedFraction, 3) << "% of samples clipped";
  std::cout << "\n";
  if (!h.cameraModel.empty() || !h.cameraSerial.empty())
    std::cout << "  camera: " << (h.cameraModel.empty() ? "?" : h.cameraModel) << " serial "
              << (h.cameraSerial.empty() ? "?" : h.cameraSerial) << ", ROI "
              << (h.roi.empty() ? std::string("full frame") : h.roi.toString())
              << (h.sensorTemperatureC ? ", sensor " + num(*h.sensorTemperatureC) + " C" : std::string()) << "\n";
  if (s.hasBias) {
    std::cout << "  bias level: " << num(s.biasLevel, 2) << " DN (median, from " << h.biasFile << ", exposure "
              << num(h.biasExposureUs) << " us)\n";
    std::cout << "  dark current: " << num(s.darkCurrent, 2) << " DN in this exposure, " << num(s.darkCurrentPerS, 2)
              << " DN/s (median)\n";
  } else {
    std::cout << "  level: " << num(s.level, 2)
              << " DN (median; bias and dark current together: pass --bias to separate them)\n";
  }
  std::cout << "  fixed-pattern noise: " << num(s.levelSpread, 2) << " DN (spatial 1.4826 MAD of the level)\n";
  std::cout << "  noise: " << num(s.noise, 2) << " DN (median temporal std)\n";
  std::cout << "  hot pixels: " << s.hotPixels << " (" << num(100.0 * s.hotFraction, 3) << "%, above median + "
            << num(h.hotSigma) << " x 1.4826 MAD in level or noise)\n";
  std::cout << "  date: " << h.dateObs << (h.source.empty() ? std::string() : ", from " + h.source) << "\n";
}

bool isLiveUri(const std::string& uri) {
  for (const char* scheme : {"fake:", "aravis:", "v4l2:", "libcamera:"})
    if (uri.rfind(scheme, 0) == 0) return true;
  return false;
}

int runInfo(const DarkArgs& a) {
  auto dark = loadDark(a.info);
  if (!dark) return cli::reportError(dark.error());
  if (a.json)
    std::cout << summaryJson(*dark, a.info).dump(2) << "\n";
  else
    printSummary(*dark, a.info);
  return cli::kOk;
}

int runBuild(const DarkArgs& a, const cli::GlobalOptions& g) {
  if (a.source.empty()) return cli::reportError("--source is required (or --info FILE)", cli::kUsageError);
  if (a.out.empty()) return cli::reportError("--out is required when building a dark", cli::kUsageError);
  if (a.frames < 2) return cli::reportError("--frames: at least 2 frames are needed", cli::kUsageError);
  DarkBuilderOptions o;
  if (!parseCombineMethod(a.method, o.method))
    return cli::reportError("--method: '" + a.method + "' is not mean, median or sigma-clip", cli::kUsageError);
  if (!parseImageType(a.type, o.imageType))
    return cli::reportError("--type: '" + a.type + "' is not dark or bias", cli::kUsageError);
  o.clipSigma = a.sigma;
  o.hotSigma = a.hotSigma;
  o.checkLight = !a.noLightCheck;
  if (a.haveTemp) o.sensorTemperatureC = a.sensorTemp;
  if (!a.bias.empty()) {
    auto bias = loadDark(a.bias);
    if (!bias) return cli::reportError("--bias: " + bias.error());
    o.bias = std::make_shared<MasterDark>(std::move(*bias));
    o.biasPath = a.bias;
  }
  if (Status s = o.check(); !s) return cli::reportError(s.error(), cli::kUsageError);
  const std::string sourcePath = isLiveUri(a.source) ? std::string() : capture::sourceFile(a.source);
  if (int rc = cli::checkOutput("--out", a.out, capture::OutputKind::Dark, a.overwrite, {sourcePath, a.bias}))
    return rc;

  Result<MasterDark> dark = Error{""};
  if (isLiveUri(a.source)) {
    capture::SourceOptions so;
    auto source = capture::openSource(a.source, so);
    if (!source) return cli::reportError(source.error());
    dark = DarkBuilder::fromSource(**source, a.frames, o, a.timeout);
  } else {
    std::string path = a.source.rfind("replay:", 0) == 0 ? a.source.substr(7) : a.source;
    auto seq = capture::FrameSequence::open(path);
    if (!seq) return cli::reportError(seq.error());
    cli::Progress progress("dark", a.frames, g.quiet);
    dark = DarkBuilder::fromSequence(**seq, a.frames, o, {},
                                     [&](std::size_t done, std::size_t) { progress.update(done); });
    progress.finish();
  }
  if (!dark) return cli::reportError(dark.error());
  if (Status s = saveDark(a.out, *dark, a.overwrite); !s) return cli::reportError(s.error());
  if (!g.quiet) {
    if (a.json)
      std::cout << summaryJson(*dark, a.out).dump(2) << "\n";
    else {
      printSummary(*dark, a.out);
      std::cout << "wrote " << a.out << "\n";
    }
  }
  return cli::kOk;
}

const bool registered = cli::registerCommand(
    {"dark", "Build a master dark or bias (.fldark), or describe one", 40,
     [](CLI::App& app, const cli::GlobalOptions& g) -> std::function<int()> {
       auto a = std::make_shared<DarkArgs>();
       app.add_option("--source", a->source, "Recording, TIFF stack, folder, video, replay:PATH or camera URI");
       app.add_option("--frames", a->frames, "Frames to combine")->capture_default_str();
       app.add_option("--out", a->out, "Output NAME.fldark");
       app.add_option("--method", a->method, "mean, median or sigma-clip")->capture_default_str();
       app.add_option("--sigma", a->sigma, "Clipping threshold of sigma-clip, in 1.4826 MAD")->capture_default_str();
       app.add_option("--hot-sigma", a->hotSigma, "Hot-pixel threshold, in 1.4826 MAD above the median")
           ->capture_default_str();
       app.add_option("--bias", a->bias, "A bias .fldark (built with --type bias) to separate dark current");
       app.add_option("--type", a->type, "dark or bias")->capture_default_str();
       app.add_option_function<double>(
           "--sensor-temp",
           [a](double t) {
             a->sensorTemp = t;
             a->haveTemp = true;
           },
           "Sensor temperature in C, recorded as CCD-TEMP");
       app.add_flag("--overwrite", a->overwrite, "Replace an existing dark file (anything else is refused)");
       app.add_flag("--no-light-check", a->noLightCheck,
                    "Accept frames that look lit: a bright pedestal, or a sensor whose defects cluster (a flame is "
                    "refused even 2 px wide)");
       app.add_option("--timeout", a->timeout, "Seconds to wait for a camera's frames")->capture_default_str();
       app.add_option("--info", a->info, "Describe an existing .fldark instead of building one");
       app.add_flag("--json", a->json, "Print the summary as JSON");
       return [a, &g]() -> int { return a->info.empty() ? runBuild(*a, g) : runInfo(*a); };
     }});

}  // namespace
