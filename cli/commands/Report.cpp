// flamectl report: reconstructs every frame from the model and prints its fidelity (PSNR flame/frame, NCC); optionally writes the reconstructions.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "capture/RecordingWriter.h"
#include "capture/Roi.h"
#include "cli/Command.h"
#include "cli/Output.h"
#include "core/model/FlameModel.h"
#include "core/model/ModelFile.h"
#include "core/model/ModelInput.h"
#include "core/model/Quality.h"

namespace {

using namespace flame;
using namespace flame::model;
namespace fs = std::filesystem;

struct ReportArgs {
  std::string model, in, selection, dark, reconOut;
  bool json = false;
  bool overwrite = false;
};

bool sameFile(const std::string& a, const std::string& b) {
  std::error_code ec;
  return !a.empty() && !b.empty() && fs::exists(a, ec) && fs::exists(b, ec) && fs::equivalent(a, b, ec);
}

int runReport(const ReportArgs& a, const cli::GlobalOptions& g) {
  auto model = ModelFile::load(a.model);
  if (!model) return cli::reportError(model.error());
  // The model remembers its ROI and dark: the frames are conditioned exactly as when fitted.
  InputSpec spec{a.in, a.selection, a.dark.empty() ? model->source().dark : a.dark, model->source().roi};
  auto input = ModelInput::open(spec);
  if (!input) return cli::reportError(input.error());
  auto& stream = *input->stream;
  const cv::Size size = input->conditioner.outputSize(stream.width(), stream.height());
  if (size.width != model->width() || size.height != model->height())
    return cli::reportError(a.in + ": frames are " + std::to_string(size.width) + "x" + std::to_string(size.height) +
                            " after the model's ROI, but " + a.model + " was fitted on " +
                            std::to_string(model->width()) + "x" + std::to_string(model->height()));
  // On the recording the model was fitted on, frames keep their fitted x; any other frame is projected.
  std::map<uint64_t, Eigen::Index> fitted;
  const bool sameRecording = sameFile(a.in, model->source().recording) &&
                             input->source.recordingStart == model->source().recordingStart;
  if (sameRecording)
    for (std::size_t r = 0; r < model->frameIds().size(); ++r) fitted[model->frameIds()[r]] = static_cast<Eigen::Index>(r);

  capture::RecordingWriter writer;
  if (!a.reconOut.empty()) {
    capture::RecordingInfo info = input->recordingInfo;
    info.backend = "flame-model";
    info.model = "reconstruction of " + a.in + " by " + a.model;
    info.width = model->width();
    info.height = model->height();
    info.bitDepth = model->bitDepth();
    if (!input->isRecording) info.fps = stream.sequence().fps();
    if (!model->source().roi.empty()) {
      // The reconstruction covers the model's crop of the sensor.
      capture::Roi r = model->source().roi;
      r.x += info.roi.x;
      r.y += info.roi.y;
      info.roi = r;
    }
    info.calibration = "";
    info.startTime = capture::isoTimeNow();
    capture::RecordingOptions ro;
    ro.overwrite = a.overwrite;
    if (Status s = writer.open(a.reconOut, info, ro); !s) return cli::reportError(s.error());
  }

  QualitySummary summary;
  std::size_t projected = 0;
  cli::Progress progress("report", stream.size(), g.quiet || a.json);
  capture::Frame raw;
  cv::Mat conditioned, recon(model->height(), model->width(), CV_32F), out16(model->height(), model->width(), CV_16U);
  for (std::size_t i = 0; i < stream.size(); ++i) {
    const std::string where = a.in + ": frame " + std::to_string(input->source.firstIndex + i);
    if (Status s = stream.read(i, raw); !s) return cli::reportError(s.error());
    if (Status s = input->conditioner.apply(raw, conditioned); !s) return cli::reportError(where + ": " + s.error());
    Eigen::VectorXd x;
    auto it = fitted.find(raw.info.frameId);
    if (it != fitted.end()) {
      x = model->params().row(it->second).transpose();
    } else {
      auto p = model->project(conditioned);
      if (!p) return cli::reportError(where + ": " + p.error());
      x = *p;
      ++projected;
    }
    model->render(x, recon);
    summary.add(measureQuality(conditioned, recon, model->bitDepth()), input->source.firstIndex + i);
    if (!a.reconOut.empty()) {
      model->render(x, out16);
      capture::Frame f;
      f.image = out16;
      f.info = raw.info;
      f.info.bitDepth = model->bitDepth();
      if (Status s = writer.write(f); !s) return cli::reportError(s.error());
    }
    progress.update(i + 1);
  }
  progress.finish();
  summary.finish();
  if (!a.reconOut.empty())
    if (Status s = writer.close(stream.size(), 0); !s) return cli::reportError(s.error());

  if (a.json) {
    nlohmann::json j = summary.toJson();
    j["model"] = a.model;
    j["recording"] = a.in;
    j["projected_frames"] = projected;
    j["fitted_frames"] = stream.size() - projected;
    if (!a.reconOut.empty()) j["reconstruction"] = a.reconOut;
    std::cout << j.dump(2) << "\n";
  } else if (!g.quiet) {
    std::cout << a.model << " on " << a.in << " (" << stream.size() - projected << " fitted, " << projected
              << " projected frames)\n"
              << summary.table();
    if (!a.reconOut.empty()) std::cout << "reconstructions written to " << a.reconOut << "\n";
  }
  return 0;
}

const bool registered = cli::registerCommand(
    {"report", "Reconstruct frames from a flame model and print its fidelity", 65,
     [](CLI::App& app, const cli::GlobalOptions& g) -> std::function<int()> {
       auto a = std::make_shared<ReportArgs>();
       app.add_option("--model", a->model, "Model folder (NAME.flmodel)")->required();
       app.add_option("--in", a->in, "Recording to reconstruct (the fitted one or one of the same geometry)")->required();
       app.add_option("--selection", a->selection, "Only the selected run of a selection file");
       app.add_option("--dark", a->dark, "Master dark (default: the one the model was fitted with)");
       app.add_option("--recon-out", a->reconOut, "Write the reconstructions as a .flrec recording");
       app.add_flag("--overwrite", a->overwrite, "Replace an existing --recon-out recording");
       app.add_flag("--json", a->json, "Print the figures as JSON");
       return [a, &g] { return runReport(*a, g); };
     }});

}  // namespace
