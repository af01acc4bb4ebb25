// SynthesisSession: synthesize, side-by-side and evaluate, on top of Synthesizer, FrameOutput and RealismEvaluator.
#include "core/synthesis/SynthesisSession.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <filesystem>

#include <opencv2/imgproc.hpp>

#include "capture/FileIo.h"
#include "capture/OutputPolicy.h"
#include "core/model/Reconstructor.h"
#include "core/synthesis/FrameOutput.h"
#include "core/synthesis/Plots.h"
#include "core/synthesis/SideBySideCanvas.h"
#include "core/synthesis/Synthesizer.h"

namespace flame::synthesis {

namespace fs = std::filesystem;

namespace {

double modelFps(const model::FlameModel& m, double requested) {
  if (requested > 0) return requested;
  return m.source().fps > 0 ? m.source().fps : 40.0;
}

Result<learning::ArProcess> checkedProcess(const model::FlameModel& model, const std::string& modelPath) {
  auto process = processOf(model, modelPath);
  if (!process) return process;
  Status st = Synthesizer::check(model, *process);
  if (!st) return fail(modelPath + ": " + st.error());
  return process;
}

/// The output policy for one output of a job, checked before anything is written.
Status checkJobOutput(const std::string& out, capture::OutputKind kind, bool overwrite,
                      const std::vector<std::string>& inputs) {
  if (out.empty()) return {};
  if (!overwrite && !capture::outputIsFresh(out)) return fail(out + ": already exists (use --overwrite)");
  return capture::checkReplaceable(out, kind, inputs);
}

/// What a job reads: the model, a colour map file, and the job's own list.
std::vector<std::string> jobInputs(const std::string& modelPath, const std::string& colormap,
                                   std::vector<std::string> inputs) {
  inputs.push_back(modelPath);
  if (colourSpecIsFile(colormap)) inputs.push_back(colormap);
  return inputs;
}

/// Writes the parameter CSV under NAME.partial with checked writes (a short write fails the job),
/// then makes it durable and renames it into place; the destructor removes a partial one.
class ParamsCsv {
 public:
  Status open(const std::string& path, const std::vector<std::string>& names, bool overwrite) {
    if (path.empty()) return {};
    std::error_code ec;
    if (fs::exists(path, ec) && !overwrite) return fail(path + ": already exists (use --overwrite)");
    FLAME_TRY(capture::checkReplaceable(path, capture::OutputKind::CsvFile));
    tmp_ = path + ".partial";
    fs::remove(tmp_, ec);
    fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd_ < 0) return fail(path + ": cannot create " + tmp_ + ": " + capture::errnoText(errno));
    path_ = path;
    buf_ = "frame_id";
    for (const auto& n : names) buf_ += ',' + n;
    buf_ += '\n';
    return {};
  }
  Status write(uint64_t id, const Eigen::VectorXd& x) {
    if (path_.empty()) return {};
    buf_ += std::to_string(id);
    char cell[32];
    for (int i = 0; i < x.size(); ++i) {
      std::snprintf(cell, sizeof cell, ",%.9g", x[i]);
      buf_ += cell;
    }
    buf_ += '\n';
    return buf_.size() >= kFlushBytes ? flush() : Status{};
  }
  Status close() {
    if (path_.empty()) return {};
    Status st = flush();
    if (::close(fd_) != 0 && st) st = fail(path_ + ": write failed: " + capture::errnoText(errno));
    fd_ = -1;
    if (st) st = capture::replaceDurably(tmp_, path_);
    if (!st) discard();
    path_.clear();
    return st;
  }
  ~ParamsCsv() { discard(); }

 private:
  static constexpr std::size_t kFlushBytes = 1 << 16;
  Status flush() {
    Status st = capture::writeAll(fd_, buf_.data(), buf_.size(), path_);
    buf_.clear();
    return st;
  }
  void discard() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    std::error_code ec;
    if (!tmp_.empty()) fs::remove(tmp_, ec);
    tmp_.clear();
  }
  std::string path_, tmp_, buf_;
  int fd_ = -1;
};

// Without an ROI or a selection of the user's, the frames are cut to the region the model was
// fitted on: its ROI and its mask (mask.png in the model folder).
model::InputSpec withModelRegion(const model::FlameModel& model, model::InputSpec input) {
  if (!input.roi.empty() || !input.selection.empty()) return input;
  input.roi = model.source().roi;
  if (input.mask.empty())
    if (auto mask = model.source().pathOf("mask", "--model"); mask) input.mask = *mask;
  return input;
}

}  // namespace

DisplayMapping displayFor(const model::FlameModel& model, const DisplayMapping& requested) {
  std::vector<cv::Mat> samples;
  if (requested.mode == DisplayMapping::Mode::Auto) {
    const Eigen::MatrixXd& x = model.params();
    const Eigen::Index n = std::min<Eigen::Index>(16, x.rows());
    for (Eigen::Index k = 0; k < n; ++k) {
      const Eigen::Index row = n > 1 ? k * (x.rows() - 1) / (n - 1) : 0;
      samples.push_back(model.render(x.row(row).transpose()));
    }
  }
  return requested.resolved(samples, model.bitDepth());
}

bool colourSpecIsFile(const std::string& spec) {
  const auto names = Colormap::names();
  return !spec.empty() && spec != "learned" && std::find(names.begin(), names.end(), spec) == names.end();
}

Result<Colormap> exportColour(const model::FlameModel& model, const std::string& modelPath, const std::string& spec,
                              DisplayMapping* display) {
  if (spec.empty() || spec == "learned") {
    if (model.colour()) {
      if (display && display->mode == DisplayMapping::Mode::Auto) display->mode = DisplayMapping::Mode::Absolute;
      return Colormap::fromTransfer(*model.colour());
    }
    if (spec == "learned")
      return fail("--colormap: " + modelPath +
                  " has no learned colour (fit it on a colour video or image folder); give flame, gray, ice or a "
                  "LUT file");
    return Colormap::named("flame");
  }
  return Colormap::fromSpec(spec);
}

Status SynthJob::check() const {
  if (frames == 0) return fail("--frames: must be greater than 0");
  if (out.empty()) return fail("--out: required");
  if (FrameOutput::kindOf(out) == FrameOutput::Kind::Recording && display.mode != DisplayMapping::Mode::Auto)
    return fail("--display: " + out +
                " is a .flrec, which keeps the raw 16-bit values; --display maps MP4 and PNG only");
  if (!(fps >= 0 && fps <= 1000)) {
    char got[32];
    std::snprintf(got, sizeof got, "%g", fps);
    return fail(std::string("--fps: must lie in (0, 1000], got ") + got);
  }
  return manipulation.check();
}

Status synthesize(const model::FlameModel& model, const std::string& modelPath, const SynthJob& job,
                  const Progress& progress, const std::atomic<bool>* cancel) {
  FLAME_TRY(job.check());
  const std::vector<std::string> inputs = jobInputs(modelPath, job.colormap, job.inputs);
  FLAME_TRY(checkJobOutput(job.out, FrameOutput::outputKindOf(job.out), job.overwrite, inputs));
  FLAME_TRY(checkJobOutput(job.paramsOut, capture::OutputKind::CsvFile, job.overwrite, inputs));
  DisplayMapping display = job.display;
  auto colormap = exportColour(model, modelPath, job.colormap, &display);
  if (!colormap) return Error{colormap.error()};
  auto process = checkedProcess(model, modelPath);
  if (!process) return Error{process.error()};
  Synthesizer synth(model, *process, job.seed);
  synth.setManipulation(job.manipulation);

  OutputOptions oo;
  oo.width = model.width();
  oo.height = model.height();
  oo.bitDepth = model.bitDepth();
  oo.fps = modelFps(model, job.fps);
  oo.overwrite = job.overwrite;
  oo.preset = job.preset;
  oo.source = "synthesis";
  // A .flrec keeps the raw values and records no range: the 16 renders that resolve an auto range
  // (half a second at 1000x1000) are for MP4 and PNG only.
  if (FrameOutput::kindOf(job.out) != FrameOutput::Kind::Recording) oo.display = displayFor(model, display);
  oo.colour = colormap->name();
  // The parameters are written whatever the video does: a video that cannot be opened or fails
  // midway still leaves the whole CSV, and the error is returned after it.
  ParamsCsv csv;
  FLAME_TRY(csv.open(job.paramsOut, model.paramNames(), job.overwrite));
  FrameOutput output;
  Status video = output.open(job.out, oo, *colormap);
  if (!video && job.paramsOut.empty()) return video;
  Status st = synth.run(
      job.frames, 0.0,
      [&](const cv::Mat& frame, const Eigen::VectorXd& x, uint64_t i) -> Status {
        if (video) {
          video = output.write(frame);
          if (!video) {
            output.abort();
            if (job.paramsOut.empty()) return video;
          }
        }
        if (Status c = csv.write(i, x); !c) {
          output.abort();
          return c;
        }
        if (progress) progress(i + 1, job.frames);
        return {};
      },
      cancel);
  if (!st) {
    output.abort();
    return st;
  }
  if (cancel && cancel->load()) {
    output.abort();
    return fail(job.out + ": cancelled");
  }
  FLAME_TRY(csv.close());
  if (!video) return video;
  return output.close();
}

Status sideBySide(const model::FlameModel& model, const std::string& modelPath, const SideBySideJob& job,
                  const Progress& progress, const std::atomic<bool>* cancel) {
  if (job.out.empty()) return fail("--out: required");
  if (FrameOutput::kindOf(job.out) == FrameOutput::Kind::Recording)
    return fail(job.out + ": a side-by-side video is colour: give OUT.mp4 or a folder");
  std::vector<std::string> inputs = jobInputs(modelPath, job.colormap, job.inputs);
  for (const std::string& in : {job.input.recording, job.input.selection, job.input.dark}) inputs.push_back(in);
  FLAME_TRY(checkJobOutput(job.out, FrameOutput::outputKindOf(job.out), job.overwrite, inputs));
  FLAME_TRY(job.manipulation.check());
  DisplayMapping requested = job.display;
  auto colormap = exportColour(model, modelPath, job.colormap, &requested);
  if (!colormap) return Error{colormap.error()};
  auto process = checkedProcess(model, modelPath);
  if (!process) return Error{process.error()};
  auto input = model::ModelInput::open(withModelRegion(model, job.input));
  if (!input) return Error{input.error()};
  model::FrameStream& stream = *input->stream;
  FLAME_TRY(input->conditioner.check(stream.width(), stream.height(), stream.name()));

  const int w = model.width(), h = model.height();
  SideBySideCanvas canvas(w, h);
  const DisplayMapping display = displayFor(model, requested);
  OutputOptions oo;
  oo.width = canvas.width();
  oo.height = canvas.height();
  oo.display = display;
  oo.colour = colormap->name();
  oo.bitDepth = model.bitDepth();
  oo.fps = modelFps(model, 0);
  oo.overwrite = job.overwrite;
  oo.preset = job.preset;
  oo.rgbFrames = true;  // the composed canvas is RGB
  FrameOutput output;
  FLAME_TRY(output.open(job.out, oo, *colormap));
  Synthesizer synth(model, *process, job.seed);
  synth.setManipulation(job.manipulation);
  const uint64_t n = job.frames ? std::min<uint64_t>(job.frames, stream.size()) : stream.size();
  model::Reconstructor recon(model, stream, input->conditioner, /*useFitted=*/false, /*measure=*/true);
  model::Reconstruction f;
  cv::Mat synthFrame(h, w, CV_16UC1), in, rec, syn;
  for (uint64_t i = 0; i < n; ++i) {
    if (cancel && cancel->load()) {
      output.abort();
      return fail(job.out + ": cancelled");
    }
    Status st = recon.read(i, f);
    if (st) st = synth.next(synthFrame);
    if (!st) {
      output.abort();
      return st;
    }
    colormap->apply(f.conditioned, display.low, display.high, in);
    colormap->apply(f.rendered, display.low, display.high, rec);
    colormap->apply(synthFrame, display.low, display.high, syn);
    if (st = output.writeRgb(canvas.compose(in, rec, syn, f.index, f.quality.psnrFlame)); !st) {
      output.abort();
      return st;
    }
    if (progress) progress(i + 1, n);
  }
  return output.close();
}

Result<RealismReport> evaluate(const model::FlameModel& model, const std::string& modelPath, const EvaluateJob& job,
                               const Progress& progress, EvaluationSeries* seriesOut) {
  std::string plots = job.plots;
  while (plots.size() > 1 && plots.back() == '/') plots.pop_back();
  if (!plots.empty()) {
    std::vector<std::string> inputs = jobInputs(modelPath, job.colormap, {});
    for (const std::string& in : {job.input.recording, job.input.selection, job.input.dark}) inputs.push_back(in);
    FLAME_TRY(checkJobOutput(plots, capture::OutputKind::PlotFolder, job.overwrite, inputs));
  }
  auto colormap = Colormap::fromSpec(job.colormap);
  if (!colormap) return std::move(colormap).takeError();
  auto process = checkedProcess(model, modelPath);
  if (!process) return std::move(process).takeError();
  auto input = model::ModelInput::open(withModelRegion(model, job.input));
  if (!input) return std::move(input).takeError();
  model::FrameStream& stream = *input->stream;
  FLAME_TRY(input->conditioner.check(stream.width(), stream.height(), stream.name()));
  const Eigen::MatrixXd& fitted = model.params();
  if (fitted.rows() < 16)
    return fail(modelPath + ": too few fitted frames (" + std::to_string(fitted.rows()) +
                ") to compare spectra; need 16");
  const uint64_t n = job.frames ? job.frames : std::max<uint64_t>(16 * static_cast<uint64_t>(fitted.rows()), 2000);
  const double full = (1 << model.bitDepth()) - 1;
  RealismEvaluator ev(full);
  // The contact sheet's frames: 8 evenly spaced of each kind, through the exports' display range.
  constexpr std::size_t kSheet = 8;
  EvaluationSeries series;
  const DisplayMapping display = displayFor(model, {});
  auto sheetIndex = [](uint64_t i, uint64_t total) {
    if (total == 0) return false;
    for (std::size_t k = 0; k < kSheet; ++k)
      if (i == (total > 1 ? k * (total - 1) / (kSheet - 1) : 0)) return true;
    return false;
  };
  auto keep = [&](const cv::Mat& frame, std::vector<cv::Mat>& frames, std::vector<uint64_t>& ids, uint64_t id) {
    if ((plots.empty() && !seriesOut) || frames.size() >= kSheet) return;
    cv::Mat rgb;
    colormap->apply(frame, display.low, display.high, rgb);
    frames.push_back(rgb);
    ids.push_back(id);
  };
  capture::Frame raw;
  cv::Mat conditioned;
  const uint64_t total = stream.size() + n;
  for (std::size_t i = 0; i < stream.size(); ++i) {
    FLAME_TRY(stream.read(i, raw));
    FLAME_TRY(input->conditioner.apply(raw, conditioned));
    ev.addInputFrame(conditioned);
    if (sheetIndex(i, stream.size())) keep(conditioned, series.inputFrames, series.inputFrameIds, i);
    if (progress) progress(i + 1, total);
  }
  Synthesizer synth(model, *process, job.seed);
  Eigen::MatrixXd synthesized(static_cast<Eigen::Index>(n), model.paramCount());
  cv::Mat frame(model.height(), model.width(), CV_32FC1);
  Eigen::VectorXd x;
  // The sheet's synthesized frames are spread over as many frames as the input has (the same span).
  const uint64_t span = std::min<uint64_t>(n, stream.size());
  for (uint64_t i = 0; i < n; ++i) {
    FLAME_TRY(synth.next(frame, &x));
    synthesized.row(static_cast<Eigen::Index>(i)) = x.transpose();
    ev.addSynthesizedFrame(frame);
    if (i < span && sheetIndex(i, span)) keep(frame, series.synthesizedFrames, series.synthesizedFrameIds, i);
    if (progress) progress(stream.size() + i + 1, total);
  }
  RealismReport report = ev.compare(fitted, synthesized, model.paramNames(), modelFps(model, 0));
  if (plots.empty() && !seriesOut) return report;

  series.fps = report.fps;
  series.welchSegment = report.welchSegment;
  series.names = model.paramNames();
  series.fitted = fitted;
  series.synthesized = synthesized;
  series.inputLight = ev.inputLight();
  series.synthesizedLight = ev.synthesizedLight();
  series.trainingLogLikelihood = process->logLikelihoodHistory;
  series.heldOutLogLikelihood = process->heldOutLogLikelihoodHistory;
  series.method = process->method;
  series.keptIteration = process->keptIteration;
  if (seriesOut) *seriesOut = series;
  if (plots.empty()) return report;
  const std::string tmp = plots + ".partial";
  std::error_code ec;
  fs::remove_all(tmp, ec);
  fs::create_directories(tmp, ec);
  if (ec) return fail(tmp + ": cannot create folder: " + ec.message());
  Status st = writePlots(series, report, tmp);
  if (st && job.overwrite) fs::remove_all(plots, ec);
  if (st) st = capture::commitDurably(tmp, plots);
  if (!st) {
    fs::remove_all(tmp, ec);
    return Error{st.error()};
  }
  return report;
}

}  // namespace flame::synthesis
