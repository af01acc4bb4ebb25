// DemoCamera: an ArvGvFakeCamera whose fill pattern streams recording frames (or a generated plume) over loopback.
#include "capture/aravis/DemoCamera.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <pthread.h>
#include <sched.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <arv.h>

#include "capture/DataDir.h"
#include "capture/aravis/AravisSource.h"
#include "capture/formats/PixelFormat.h"

namespace flame::capture {

namespace fs = std::filesystem;

struct DemoFill {
  static void callback(ArvBuffer* buffer, void* data, guint32, guint32, ArvPixelFormat format) {
    static_cast<DemoCamera*>(data)->fillBuffer(buffer, static_cast<uint32_t>(format));
  }
};

namespace {

bool validName(std::string_view name) {
  if (name.empty() || name.size() > 15) return false;
  return std::all_of(name.begin(), name.end(),
                     [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_'; });
}

constexpr const char* kAddress = "127.0.0.1";
constexpr uint16_t kGvcpPort = 3956;
// GigE Vision bootstrap register "user-defined name": 16 bytes, NUL-terminated.
constexpr guint32 kUserNameAddress = 0x00E8;
constexpr guint32 kUserNameBytes = 16;

// The formats the demo camera offers, in the order of its PixelFormat enumeration.
constexpr const char* kDemoFormats[] = {"Mono8", "Mono12", "Mono12Packed", "Mono12p", "Mono16"};

// Aravis 0.8's GigE fake only warns when it cannot bind its control port and then runs deaf, so
// that a client reaches whatever camera holds the port. Bind it ourselves first to find out.
Status gvcpPortFree(const std::string& uri) {
  int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) return {};
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(kGvcpPort);
  inet_pton(AF_INET, kAddress, &a.sin_addr);
  int rc = ::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a);
  int err = errno;
  ::close(fd);
  if (rc != 0 && err == EADDRINUSE)
    return fail(uri + ": cannot start the demo camera: " + kAddress + ":" + std::to_string(kGvcpPort) +
                " (the GigE Vision control port) is taken by another camera on this host (arv-fake-gv-camera-0.8, "
                "another studio or flamectl); stop it, or open that camera as aravis:" +
                kAddress);
  return {};
}

}  // namespace

Status DemoOptions::check() const {
  if (!validName(name)) return fail("fake:" + name + ": the name must be 1-15 letters, digits, '-' or '_'");
  if (!(fps > 0.0 && fps <= 1000.0))
    return fail("fake:" + name + ": fps must be in (0, 1000], got " + std::to_string(fps));
  if (!isSupportedBitDepth(bitDepth) || bitDepth == 8)
    return fail("fake:" + name + ": bit depth must be 10, 12 or 16, got " + std::to_string(bitDepth));
  if (std::none_of(std::begin(kDemoFormats), std::end(kDemoFormats), [&](const char* f) { return pixelFormat == f; }))
    return fail("fake:" + name + ": pixel format " + pixelFormat +
                " is not one the demo camera offers (Mono8, Mono12, "
                "Mono12Packed, Mono12p, Mono16)");
  if (width < 16 || height < 16 || width > ARV_FAKE_CAMERA_SENSOR_WIDTH || height > ARV_FAKE_CAMERA_SENSOR_HEIGHT)
    return fail("fake:" + name + ": size must be within 16x16 .. 2048x2048, got " + std::to_string(width) + "x" +
                std::to_string(height));
  if (!(lostPacketRatio >= 0.0 && lostPacketRatio < 1.0))
    return fail("fake:" + name + ": lost packet ratio must be in [0, 1)");
  return {};
}

std::string DemoCamera::findRecording() {
  const std::string path = bundledFile("steady.flrec");
  std::error_code ec;
  return !path.empty() && fs::exists(fs::path(path) / "recording.json", ec) ? path : std::string();
}

std::string DemoCamera::genicamXml() {
  static const std::string xml = [] {
    ArvFakeCamera* probe = arv_fake_camera_new("xml");
    if (probe == nullptr) return std::string();
    std::size_t size = 0;
    const char* text = arv_fake_camera_get_genicam_xml(probe, &size);
    std::string base = text != nullptr ? std::string(text, size) : std::string();
    g_object_unref(probe);
    // Replace the PixelFormat enumeration (Aravis's offers Mono8, Mono16 and colour formats the
    // fake cannot fill); its register, and everything else, stays what the fake implements.
    const std::size_t begin = base.find("<Enumeration Name=\"PixelFormat\"");
    const std::size_t end = begin == std::string::npos ? begin : base.find("</Enumeration>", begin);
    if (end == std::string::npos) return std::string();
    std::string entries =
        "<Enumeration Name=\"PixelFormat\" NameSpace=\"Standard\">\n\t\t<DisplayName>Pixel format</DisplayName>\n";
    for (const char* name : kDemoFormats) {
      entries += "\t\t<EnumEntry Name=\"" + std::string(name) + "\" NameSpace=\"Standard\">\n\t\t\t<Value>" +
                 std::to_string(findPixelFormat(name)->pfnc) + "</Value>\n\t\t</EnumEntry>\n";
    }
    entries += "\t\t<pValue>PixelFormatRegister</pValue>\n\t";
    std::string patched = base.substr(0, begin) + entries + base.substr(end);
    // Decimation, which Aravis's fake lacks: registers of our own holding the factor minus one.
    const std::string category = "<pFeature>BinningVertical</pFeature>";
    const std::size_t inCategory = patched.find(category);
    const std::size_t binning = patched.find("<Integer Name=\"BinningHorizontal\"");
    if (inCategory == std::string::npos || binning == std::string::npos) return std::string();
    std::string nodes;
    for (const auto& [axis, address] : {std::pair<std::string, uint32_t>{"Horizontal", kDecimationHorizontalRegister},
                                        {"Vertical", kDecimationVerticalRegister}}) {
      char hex[16];
      std::snprintf(hex, sizeof hex, "0x%x", address);
      nodes += "<Integer Name=\"Decimation" + axis + "\" NameSpace=\"Standard\">\n\t\t<Description>Decimation in " +
               axis + " direction: one pixel of every N kept.</Description>\n\t\t<pValue>Decimation" + axis +
               "Value</pValue>\n\t\t<Min>1</Min>\n\t\t<Max>8</Max>\n\t</Integer>\n\n\t<IntConverter Name=\"Decimation" +
               axis + "Value\" NameSpace=\"Custom\">\n\t\t<pValue>Decimation" + axis +
               "Register</pValue>\n\t\t<FormulaTo>FROM-1</FormulaTo>\n\t\t<FormulaFrom>TO+1</FormulaFrom>\n\t</"
               "IntConverter>\n\n\t<IntReg Name=\"Decimation" +
               axis + "Register\" NameSpace=\"Custom\">\n\t\t<Address>" + hex +
               "</Address>\n\t\t<Length>4</Length>\n\t\t<AccessMode>RW</AccessMode>\n\t\t<pPort>Device</"
               "pPort>\n\t\t<Sign>Unsigned</Sign>\n\t\t<Endianess>BigEndian</Endianess>\n\t</IntReg>\n\n\t";
    }
    patched.insert(binning, nodes);
    patched.insert(inCategory + category.size(),
                   "\n\t\t<pFeature>DecimationHorizontal</pFeature>\n\t\t<pFeature>DecimationVertical</pFeature>");
    return patched;
  }();
  return xml;
}

Status DemoCamera::writeGenicamXml(const std::string& path) {
  const std::string xml = genicamXml();
  if (xml.empty()) return fail(path + ": Aravis's fake-camera description has no PixelFormat enumeration to replace");
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << xml;
  out.close();
  if (!out) return fail(path + ": cannot write the demo camera's GenICam XML");
  return {};
}

Result<std::unique_ptr<DemoCamera>> DemoCamera::start(const DemoOptions& options) {
  FLAME_TRY(options.check());
  std::unique_ptr<DemoCamera> demo(new DemoCamera());
  demo->options_ = options;
  const std::string uri = "fake:" + options.name;
  std::string path = options.recording;
  if (path.empty() && !options.generate) path = findRecording();
  if (!path.empty()) {
    std::error_code ec;
    if (!fs::exists(path, ec)) return fail(uri + ": no recording at " + path);
    auto sequence = FrameSequence::open(path, SequenceOptions{options.bitDepth});
    if (!sequence) return fail(uri + ": cannot read the demo recording: " + sequence.error());
    if ((*sequence)->size() == 0) return fail(uri + ": the demo recording " + path + " holds no frames");
    demo->width_ = (*sequence)->width();
    demo->height_ = (*sequence)->height();
    if (demo->width_ > ARV_FAKE_CAMERA_SENSOR_WIDTH || demo->height_ > ARV_FAKE_CAMERA_SENSOR_HEIGHT)
      return fail(uri + ": the demo recording " + path + " is larger than the fake sensor (2048x2048)");
    demo->sequence_ = std::move(sequence).value();
    demo->recordingPath_ = path;
  } else {
    demo->width_ = options.width;
    demo->height_ = options.height;
    // A plume: bright narrow core rising from the bottom, widening and fading with height.
    demo->plume_.create(demo->height_ * 2, demo->width_, CV_32F);
    double maxValue = std::ldexp(1.0, options.bitDepth) - 1.0;
    for (int y = 0; y < demo->plume_.rows; ++y) {
      double rise = 1.0 - std::fmod(static_cast<double>(y) / demo->height_, 1.0);  // 0 bottom .. 1 top
      double sigma = demo->width_ * (0.03 + 0.08 * rise);
      double peak = maxValue * (0.9 - 0.6 * rise) * (0.75 + 0.25 * std::sin(y * 0.05));
      auto* row = demo->plume_.ptr<float>(y);
      for (int x = 0; x < demo->width_; ++x) {
        double dx = x - demo->width_ * 0.5;
        row[x] = static_cast<float>(std::max(0.0, 40.0 + peak * std::exp(-dx * dx / (2 * sigma * sigma))));
      }
    }
  }
  demo->idToIndex_.assign(65536, -1);

  FLAME_TRY(gvcpPortFree(uri));
  // The fake reads its GenICam file once, when it is created.
  const char* tmp = std::getenv("TMPDIR");
  std::string xmlPath = std::string(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") + "/flame-demo-XXXXXX.xml";
  int fd = mkstemps(xmlPath.data(), 4);
  if (fd < 0) return fail(uri + ": cannot create a temporary file for the demo camera's GenICam XML in " + xmlPath);
  ::close(fd);
  Status written = writeGenicamXml(xmlPath);
  if (!written) {
    ::unlink(xmlPath.c_str());
    return fail(uri + ": " + written.error());
  }
  ArvGvFakeCamera* gv = arv_gv_fake_camera_new_full(kAddress, options.name.c_str(), xmlPath.c_str());
  ::unlink(xmlPath.c_str());
  if (gv == nullptr || !arv_gv_fake_camera_is_running(gv)) {
    if (gv != nullptr) g_object_unref(gv);
    return fail(uri + ": cannot start the demo camera on " + kAddress + ":" + std::to_string(kGvcpPort) +
                " (is another GigE Vision camera running on this host?)");
  }
  demo->gv_ = gv;
  if (options.lostPacketRatio > 0.0) g_object_set(gv, "gvsp-lost-packet-ratio", options.lostPacketRatio, nullptr);
  ArvFakeCamera* fake = arv_gv_fake_camera_get_fake_camera(gv);
  // The port probe above and the fake's own bind are two steps: a demo camera started at the same
  // instant elsewhere may have bound in between, leaving this one deaf and its client talking to the
  // other, whose serial is the same name. Mark this instance so that its client can tell.
  {
    static std::atomic<unsigned> instances{0};
    char token[kUserNameBytes] = {};
    std::snprintf(token, sizeof token, "fl%x-%x", static_cast<unsigned>(::getpid()) & 0xFFFFFFu,
                  instances.fetch_add(1) & 0xFFFFu);
    demo->token_ = token;
    arv_fake_camera_write_memory(fake, kUserNameAddress, kUserNameBytes, token);
  }
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_WIDTH, static_cast<guint32>(demo->width_));
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_HEIGHT, static_cast<guint32>(demo->height_));
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_PIXEL_FORMAT,
                                 findPixelFormat(options.pixelFormat)->pfnc);
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_ACQUISITION_FRAME_PERIOD_US,
                                 static_cast<guint32>(std::lround(1e6 / options.fps)));
  // In trigger mode the fake looks at its software-trigger latch once a slot of 1/frequency s (25
  // Hz by Aravis's default): four slots a frame period answer a trigger within a quarter of a
  // frame, and triggers that come faster than that share a slot, and a frame (a missed trigger).
  arv_fake_camera_set_trigger_frequency(fake, 4.0 * options.fps);
  {
    std::lock_guard lock(demo->fillMutex_);
    demo->attached_ = true;
  }
  arv_fake_camera_set_fill_pattern(fake, DemoFill::callback, demo.get());
  return demo;
}

DemoCamera::~DemoCamera() {
  if (gv_ != nullptr) {
    auto* gv = static_cast<ArvGvFakeCamera*>(gv_);
    // Detach the pattern first: the fake camera's thread may be filling a frame right now.
    {
      std::lock_guard lock(fillMutex_);
      attached_ = false;
    }
    arv_fake_camera_set_fill_pattern(arv_gv_fake_camera_get_fake_camera(gv), nullptr, nullptr);
    g_object_unref(gv);
  }
}

double DemoCamera::exposureSignalScale(double exposureUs, double gainDb) {
  if (exposureUs <= 0) return 1.0;
  return exposureUs / kDefaultExposureUs * std::pow(10.0, gainDb / 20.0);
}

std::size_t DemoCamera::sourceFrames() const { return sequence_ ? sequence_->size() : 64; }

void DemoCamera::generate(std::size_t index, cv::Mat& out) const {
  // Flicker: the plume slides up through its doubled height and breathes in brightness.
  double t = static_cast<double>(index);
  int shift = static_cast<int>(std::lround((0.5 + 0.5 * std::sin(t * 2 * M_PI / 64.0)) * (height_ - 1)));
  float gain = static_cast<float>(0.85 + 0.15 * std::sin(t * 2 * M_PI / 9.0));
  out.create(height_, width_, CV_16UC1);
  plume_.rowRange(shift, shift + height_).convertTo(out, CV_16U, gain);
}

Status DemoCamera::sourceFrame(std::size_t index, Frame& out) const {
  std::lock_guard lock(sourceMutex_);
  if (sequence_) return sequence_->read(index % sequence_->size(), out);
  generate(index % sourceFrames(), out.image);
  out.info = FrameInfo{};
  out.info.bitDepth = options_.bitDepth;
  return {};
}

std::optional<std::size_t> DemoCamera::sourceIndexOfId(uint16_t rawId) const {
  std::lock_guard lock(logMutex_);
  int64_t index = idToIndex_[rawId];
  if (index < 0) return std::nullopt;
  return static_cast<std::size_t>(index);
}

void DemoCamera::fillBuffer(void* arvBuffer, uint32_t pixelFormat) {
  // This runs on the fake camera's own thread, which stands in for a camera's hardware clock:
  // give it real-time priority where allowed, so that a busy host does not make the "camera"
  // miss its frame slots (the fake aligns frames to multiples of its period and skips late ones).
  thread_local bool prioritySet = false;
  if (!prioritySet) {
    prioritySet = true;
    sched_param param{};
    param.sched_priority = 5;
    pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  }
  std::lock_guard fill(fillMutex_);
  if (!attached_) return;
  auto* buffer = static_cast<ArvBuffer*>(arvBuffer);
  auto* gv = static_cast<ArvGvFakeCamera*>(gv_);
  ArvFakeCamera* fake = arv_gv_fake_camera_get_fake_camera(gv);
  // With a custom pattern the buffer reports a data size of 0; the fake camera sends
  // get_payload() bytes (what it allocated), so that is the space to fill.
  size_t ignored = 0;
  auto* data = static_cast<uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, &ignored)));
  size_t capacity = arv_fake_camera_get_payload(fake);
  guint32 w = 0, h = 0, x0 = 0, y0 = 0, exposureUs = 0, gainRaw = 0;
  arv_fake_camera_read_register(fake, ARV_FAKE_CAMERA_REGISTER_EXPOSURE_TIME_US, &exposureUs);
  arv_fake_camera_read_register(fake, ARV_FAKE_CAMERA_REGISTER_GAIN_RAW, &gainRaw);
  arv_fake_camera_read_register(fake, ARV_FAKE_CAMERA_REGISTER_WIDTH, &w);
  arv_fake_camera_read_register(fake, ARV_FAKE_CAMERA_REGISTER_HEIGHT, &h);
  arv_fake_camera_read_register(fake, ARV_FAKE_CAMERA_REGISTER_X_OFFSET, &x0);
  arv_fake_camera_read_register(fake, ARV_FAKE_CAMERA_REGISTER_Y_OFFSET, &y0);
  if (data == nullptr) return;

  uint64_t n = sent_.load();
  std::size_t index = static_cast<std::size_t>(n % sourceFrames());
  {
    std::lock_guard lock(sourceMutex_);
    if (sequence_) {
      if (!sequence_->read(index, scratch_).ok()) scratch_.image = cv::Mat::zeros(height_, width_, CV_16UC1);
    } else {
      generate(index, scratch_.image);
    }
  }
  // The signal follows exposure and gain as a sensor's does, clipped at full scale; at the
  // default exposure and no gain the frames go out as the recording holds them.
  const double scale = exposureSignalScale(exposureUs, gainRaw);
  if (scale != 1.0) {
    scratch_.image.convertTo(scaled_, CV_16U, scale);
    cv::min(scaled_, (1 << options_.bitDepth) - 1, scaled_);
    cv::swap(scaled_, scratch_.image);
  }
  // Binning and decimation, as the sensor does them; Width, Height and the offsets are in the
  // pixels that result.
  guint32 bh = 1, bv = 1, dh = 0, dv = 0;
  arv_fake_camera_read_register(fake, ARV_FAKE_CAMERA_REGISTER_BINNING_HORIZONTAL, &bh);
  arv_fake_camera_read_register(fake, ARV_FAKE_CAMERA_REGISTER_BINNING_VERTICAL, &bv);
  arv_fake_camera_read_register(fake, kDecimationHorizontalRegister, &dh);
  arv_fake_camera_read_register(fake, kDecimationVerticalRegister, &dv);
  const PixelFactor binning{static_cast<int>(std::clamp<guint32>(bh, 1, 64)),
                            static_cast<int>(std::clamp<guint32>(bv, 1, 64))};
  const PixelFactor decimation{static_cast<int>(std::min<guint32>(dh, 63)) + 1,
                               static_cast<int>(std::min<guint32>(dv, 63)) + 1};
  if (!binning.off() || !decimation.off()) {
    binAndDecimate(scratch_.image, binning, decimation, (1 << options_.bitDepth) - 1, binned_);
    cv::swap(binned_, scratch_.image);
  }
  packRows(scratch_.image, pixelFormat, data, capacity, static_cast<int>(w), static_cast<int>(h), static_cast<int>(x0),
           static_cast<int>(y0));
  {
    std::lock_guard lock(logMutex_);
    idToIndex_[arv_buffer_get_frame_id(buffer) & 0xFFFF] = static_cast<int64_t>(index);
  }
  sent_.fetch_add(1);
}

void DemoCamera::binAndDecimate(const cv::Mat& src, PixelFactor b, PixelFactor d, int fullScale, cv::Mat& out) {
  const int stepX = b.h * d.h, stepY = b.v * d.v;
  out.create(src.rows / stepY, src.cols / stepX, CV_16UC1);
  for (int y = 0; y < out.rows; ++y) {
    auto* row = out.ptr<uint16_t>(y);
    for (int x = 0; x < out.cols; ++x) {
      uint32_t sum = 0;
      for (int i = 0; i < b.v; ++i) {
        const auto* in = src.ptr<uint16_t>(y * stepY + i) + x * stepX;
        for (int j = 0; j < b.h; ++j) sum += in[j];
      }
      row[x] = static_cast<uint16_t>(std::min<uint32_t>(sum, static_cast<uint32_t>(fullScale)));
    }
  }
}

void DemoCamera::packRows(const cv::Mat& src, uint32_t pixelFormat, uint8_t* data, std::size_t capacity, int w, int h,
                          int x0, int y0) {
  const PixelFormat* format = findPixelFormatByPfnc(pixelFormat);
  if (format == nullptr || w <= 0 || h <= 0) return;
  // Values in the format's own depth: the source's numbers unless the format is shallower.
  const int shift = std::max(0, options_.bitDepth - format->bitDepth);
  auto value = [&](int y, int x) -> uint16_t {
    const int sy = y + y0, sx = x + x0;
    const uint16_t v = (sy < src.rows && sx < src.cols) ? src.at<uint16_t>(sy, sx) : 0;
    return static_cast<uint16_t>(v >> shift);
  };
  const std::size_t pixels = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  switch (format->packing) {
    case PixelPacking::Byte:
      for (int y = 0; y < h; ++y) {
        if (static_cast<std::size_t>(y + 1) * w > capacity) break;
        uint8_t* row = data + static_cast<std::size_t>(y) * w;
        for (int x = 0; x < w; ++x) row[x] = static_cast<uint8_t>(std::min<int>(255, value(y, x)));
      }
      break;
    case PixelPacking::Word16:  // GigE Vision Mono12 / Mono16: little-endian words
      for (int y = 0; y < h; ++y) {
        if (static_cast<std::size_t>(y + 1) * w * 2 > capacity) break;
        uint8_t* row = data + static_cast<std::size_t>(y) * w * 2;
        for (int x = 0; x < w; ++x) {
          const uint16_t v = value(y, x);
          row[2 * x] = static_cast<uint8_t>(v & 0xFF);
          row[2 * x + 1] = static_cast<uint8_t>(v >> 8);
        }
      }
      break;
    case PixelPacking::Mono12Packed:
    case PixelPacking::Mono12p: {
      // One bit stream of w·h pixels across rows (no line padding), two pixels in three bytes.
      rowScratch_.resize(pixels + 1);
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) rowScratch_[static_cast<std::size_t>(y) * w + x] = value(y, x) & 0x0FFF;
      rowScratch_[pixels] = 0;
      const bool legacy = format->packing == PixelPacking::Mono12Packed;
      for (std::size_t i = 0, o = 0; i < pixels && o < capacity; i += 2, o += 3) {
        const uint16_t p0 = rowScratch_[i], p1 = rowScratch_[i + 1];
        uint8_t b[3];
        if (legacy) {  // GigE Vision Mono12Packed: high bits first, low nibbles share the middle byte
          b[0] = static_cast<uint8_t>(p0 >> 4);
          b[1] = static_cast<uint8_t>((p0 & 0x0F) | (p1 & 0x0F) << 4);
          b[2] = static_cast<uint8_t>(p1 >> 4);
        } else {  // PFNC Mono12p: an LSB-first bit stream
          b[0] = static_cast<uint8_t>(p0 & 0xFF);
          b[1] = static_cast<uint8_t>(p0 >> 8 | (p1 & 0x0F) << 4);
          b[2] = static_cast<uint8_t>(p1 >> 4);
        }
        for (std::size_t k = 0; k < 3 && o + k < capacity; ++k) data[o + k] = b[k];
      }
      break;
    }
    default:
      break;  // not a format the demo camera offers
  }
}

Result<DemoOptions> DemoCamera::parseUri(std::string_view rest) {
  DemoOptions out;
  const std::size_t query = rest.find('?');
  const std::string_view name = rest.substr(0, query);
  if (!name.empty()) out.name = std::string(name);
  if (query == std::string_view::npos) return out;
  constexpr std::string_view key = "recording=";
  const std::string_view q = rest.substr(query + 1);
  if (q.substr(0, key.size()) != key || q.size() == key.size())
    return fail("fake:" + std::string(rest) + ": the only option is ?recording=PATH (the frames the camera streams)");
  out.recording = std::string(q.substr(key.size()));
  return out;
}

Result<std::unique_ptr<CaptureSource>> DemoCamera::open(std::string_view rest, const SourceOptions& options) {
  auto parsed = parseUri(rest);
  if (!parsed) return std::move(parsed).takeError();
  DemoOptions demoOptions = std::move(parsed).value();
  if (options.fps > 0.0) demoOptions.fps = options.fps;
  auto demo = DemoCamera::start(demoOptions);
  if (!demo) return std::move(demo).takeError();
  std::shared_ptr<DemoCamera> camera = std::move(demo).value();
  AravisOptions aravis;
  aravis.uri = "fake:" + demoOptions.name;
  aravis.backend = "fake";
  aravis.dataBitDepth = demoOptions.bitDepth;
  aravis.expectedSerial = demoOptions.name;   // refuse any other camera that answers at the address
  aravis.expectedUserName = camera->token();  // ... and any other demo camera of the same name
  aravis.keepIncomplete = options.keepIncomplete;
  auto source = AravisSource::open(camera->address(), options, aravis);
  if (!source) return std::move(source).takeError();
  (*source)->attachDemo(camera);
  return std::unique_ptr<CaptureSource>(std::move(source).value());
}

std::vector<DeviceDescription> DemoCamera::list(std::vector<std::string>* notes) {
  DeviceDescription d;
  d.uri = "fake:demo";
  d.backend = "fake";
  d.model = "Aravis GigE Vision fake camera (in-process, 127.0.0.1), 12-bit";
  d.serial = "demo";
  (void)notes;
  const std::string recording = findRecording();
  if (recording.empty()) {
    d.description = "demo camera: 40 fps, Mono12p 12-bit, generated flame (no fixtures/data/steady.flrec found)";
  } else {
    d.description = "demo camera: 40 fps, Mono12p 12-bit, frames of " + recording;
  }
  return {d};
}

}  // namespace flame::capture
