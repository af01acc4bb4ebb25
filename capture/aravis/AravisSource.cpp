// AravisSource: Aravis camera control, the recycled ArvBuffer stream and the delivery thread that unpacks into frames.
#include "capture/aravis/AravisSource.h"

#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <ctime>
#include <functional>
#include <initializer_list>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>
#include <vector>

#include <arv.h>

#include "capture/BackendSupport.h"
#include "capture/aravis/AravisFeatures.h"
#include "capture/aravis/ArrivedBytes.h"
#include "capture/aravis/DemoCamera.h"
#include "capture/aravis/FrameIdUnwrapper.h"
#include "capture/aravis/GvcpClient.h"
#include "capture/formats/PixelFormat.h"

namespace flame::capture {

namespace {

// What an ArvBuffer becomes. Every status but success is a failed frame, as Aravis counts it
// (aborted too: Aravis aborts a frame still waiting for resends when newer ones crowd it out).
enum class BufferFate { Deliver, Bad };

BufferFate fateOf(ArvBufferStatus status, FrameStatus& frameStatus) {
  switch (status) {
    case ARV_BUFFER_STATUS_SUCCESS:
      frameStatus = FrameStatus::Complete;
      return BufferFate::Deliver;
    case ARV_BUFFER_STATUS_MISSING_PACKETS:
    case ARV_BUFFER_STATUS_TIMEOUT:
    case ARV_BUFFER_STATUS_ABORTED:
      frameStatus = FrameStatus::Incomplete;
      return BufferFate::Bad;
    default:
      frameStatus = FrameStatus::Corrupt;
      return BufferFate::Bad;
  }
}

// Formats the unpackers handle and Aravis can name (Mono12p has no ARV_PIXEL_FORMAT_ constant in
// 0.8.26, but cameras name it by string).
// A string feature read from the camera, copied at once (Aravis owns the buffer until the next
// read). A string register that fills its whole length comes back from Aravis 0.8 without a
// terminating zero (found by ASan: strlen read past the 33-byte cache of a 32-byte register), so
// the copy stops at the register's length. The first of `names` the camera has wins; "" if none.
/// A GVCP request the camera never answered (Aravis retried it for 2.5 s): the camera stopped.
bool isTimeout(const GError* err) {
  return err != nullptr && ((err->domain == ARV_DEVICE_ERROR && err->code == ARV_DEVICE_ERROR_TIMEOUT) ||
                            (err->message != nullptr && std::strstr(err->message, "imeout") != nullptr));
}

/// `timedOut` (if given) is set when a read got no answer at all; the other names are not tried then.
std::string stringFeature(ArvDevice* device, std::initializer_list<const char*> names, bool* timedOut = nullptr) {
  for (const char* name : names) {
    ArvGcNode* node = arv_device_get_feature(device, name);
    if (node == nullptr || !ARV_IS_GC_STRING(node)) continue;
    GError* err = nullptr;
    const gint64 maxLength = arv_gc_string_get_max_length(ARV_GC_STRING(node), &err);
    if (isTimeout(err) && timedOut != nullptr) {
      g_clear_error(&err);
      *timedOut = true;
      return std::string();
    }
    g_clear_error(&err);
    const char* value = arv_gc_string_get_value(ARV_GC_STRING(node), &err);
    if (err != nullptr || value == nullptr) {
      const bool silent = isTimeout(err);
      g_clear_error(&err);
      if (silent && timedOut != nullptr) {
        *timedOut = true;
        return std::string();
      }
      continue;
    }
    return maxLength > 0 ? std::string(value, strnlen(value, static_cast<std::size_t>(maxLength))) : std::string(value);
  }
  return std::string();
}

/// arv_camera_is_feature_available, whose answer may need the camera's registers (a feature's
/// pIsAvailable): `timedOut` (if given) is set when one went unanswered. Unasked, such a timeout
/// read as "not available" after 2.5 s of retries, and the next feature cost as much again.
bool featureAvailable(ArvCamera* camera, const char* feature, bool* timedOut = nullptr) {
  GError* err = nullptr;
  const bool available = arv_camera_is_feature_available(camera, feature, &err);
  if (timedOut != nullptr && isTimeout(err)) *timedOut = true;
  g_clear_error(&err);
  return available;
}

// The available entries of an enumeration feature ("TriggerSource"); empty when the camera lacks it.
/// `timedOut` (if given) is set when the camera left the read unanswered.
std::vector<std::string> enumEntries(ArvCamera* camera, const char* feature, bool* timedOut = nullptr) {
  std::vector<std::string> out;
  if (!featureAvailable(camera, feature, timedOut)) return out;
  GError* err = nullptr;
  guint n = 0;
  const char** names = arv_camera_dup_available_enumerations_as_strings(camera, feature, &n, &err);
  if (timedOut != nullptr && isTimeout(err)) *timedOut = true;
  g_clear_error(&err);
  for (guint i = 0; names != nullptr && i < n; ++i)
    if (names[i] != nullptr) out.emplace_back(names[i]);
  g_free(names);
  return out;
}

std::string joined(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& i : items) out += (out.empty() ? "" : ", ") + i;
  return out;
}

// The entry of `items` equal to `name` without regard to case ("line0" finds "Line0").
const std::string* findNoCase(const std::vector<std::string>& items, const std::string& name) {
  for (const std::string& i : items)
    if (i.size() == name.size() && std::equal(i.begin(), i.end(), name.begin(), [](char a, char b) {
          return std::tolower(static_cast<unsigned char>(a)) == std::tolower(static_cast<unsigned char>(b));
        }))
      return &i;
  return nullptr;
}

// A string or enumeration feature's value, copied at once; "" when absent or unreadable.
/// `timedOut` (if given) is set when the camera left the read unanswered.
std::string stringValue(ArvCamera* camera, const char* feature, bool* timedOut = nullptr) {
  if (!featureAvailable(camera, feature, timedOut)) return {};
  GError* err = nullptr;
  const char* value = arv_camera_get_string(camera, feature, &err);
  std::string out = err == nullptr && value != nullptr ? value : "";
  if (timedOut != nullptr && isTimeout(err)) *timedOut = true;
  g_clear_error(&err);
  return out;
}

// An integer feature's value, or `fallback` when the camera lacks it or it cannot be read;
// `timedOut` (if given) is set when the camera left a read unanswered.
int64_t integerValue(ArvCamera* camera, const char* feature, int64_t fallback, bool* timedOut = nullptr) {
  if (!featureAvailable(camera, feature, timedOut)) return fallback;
  GError* err = nullptr;
  const gint64 v = arv_camera_get_integer(camera, feature, &err);
  if (err != nullptr) {
    if (timedOut != nullptr && isTimeout(err)) *timedOut = true;
    g_clear_error(&err);
    return fallback;
  }
  return v;
}

// An integer feature's bounds; {0, 0} when the camera lacks it.
/// `timedOut` (if given) is set when the camera left the read unanswered.
Range integerRange(ArvCamera* camera, const char* feature, bool* timedOut = nullptr) {
  Range r;
  if (!featureAvailable(camera, feature, timedOut)) return r;
  GError* err = nullptr;
  gint64 lo = 0, hi = 0;
  arv_camera_get_integer_bounds(camera, feature, &lo, &hi, &err);
  if (err != nullptr) {
    if (timedOut != nullptr && isTimeout(err)) *timedOut = true;
    g_clear_error(&err);
    return r;
  }
  r.min = static_cast<double>(lo);
  r.max = static_cast<double>(hi);
  return r;
}

PixelFactor readFactor(ArvCamera* camera, const char* hName, const char* vName, bool* timedOut = nullptr) {
  const int h = static_cast<int>(integerValue(camera, hName, 1, timedOut));
  if (timedOut != nullptr && *timedOut) return PixelFactor{1, 1};
  return PixelFactor{h, static_cast<int>(integerValue(camera, vName, 1, timedOut))};
}

bool isOurFormat(const char* name) {
  return name != nullptr && findPixelFormat(name) != nullptr && findPixelFormat(name)->pfnc != 0;
}

}  // namespace

Status AravisOptions::check() const {
  if (streamBuffers < 16)
    return fail("aravis: stream buffers must be at least 16, got " + std::to_string(streamBuffers));
  if (dataBitDepth != 0 && !isSupportedBitDepth(dataBitDepth))
    return fail("aravis: data bit depth must be 8, 10, 12 or 16, got " + std::to_string(dataBitDepth));
  if (!(lostAfterS > 0.0) || lostAfterS > 60.0)
    return fail("aravis: camera-lost timeout must be in (0, 60] s, got " + formatNumber(lostAfterS));
  if (!(controlWaitS >= 0.0) || controlWaitS > 600.0)
    return fail("aravis: the wait for control must lie in [0, 600] s, got " + formatNumber(controlWaitS));
  return {};
}

struct AravisSource::Impl {
  SourceOptions options;
  AravisOptions aravis;
  std::string uri;
  std::string label;  // uri plus model, for messages
  ArvCamera* camera = nullptr;
  ArvDevice* device = nullptr;  // borrowed from camera
  bool gv = false;
  std::string watchAddress;            // a GigE camera's IPv4 address, asked over GVCP by runWatched(); "" for USB3
  std::atomic<bool> abandoned{false};  // a start the camera left unanswered: nothing more is asked of it
  gulong controlLostHandler = 0;
  std::atomic<bool> controlLost{false};

  mutable std::mutex streamMutex;  // guards `stream` against stats() from other threads
  ArvStream* stream = nullptr;
  AravisTransportStats lastTransport;

  mutable std::mutex infoMutex;
  SourceInfo info;
  TriggerMode trigger = TriggerMode::FreeRun;
  std::string priorityNote;

  const PixelFormat* format = nullptr;
  std::size_t payloadBytes = 0;  // of every ArvBuffer of the current stream
  ArrivedBytes arrived;          // delivery thread (and start(), before it runs)
  std::unique_ptr<FramePool> pool;
  std::vector<std::unique_ptr<FramePool>> retiredPools;  // still referenced by consumers

  FrameHandler onFrame;
  EndHandler onEnd;
  std::thread thread;
  std::atomic<bool> running{false};
  std::atomic<bool> stopRequested{false};
  std::atomic<double> exposureUs{0.0};
  std::atomic<double> gainDb{0.0};

  std::atomic<uint64_t> received{0};
  std::atomic<uint64_t> incomplete{0};
  std::atomic<uint64_t> droppedTransport{0};
  std::atomic<uint64_t> droppedPipeline{0};
  std::atomic<uint64_t> idGapFrames{0};
  std::atomic<uint64_t> failedDropped{0};
  std::atomic<uint64_t> failedSeen{0};
  std::atomic<bool> draining{false};
  std::atomic<bool> lost{false};  // the stream ended on an error: the camera is gone

  ~Impl() {
    if (controlLostHandler != 0 && device != nullptr) g_signal_handler_disconnect(device, controlLostHandler);
    // Releasing a GigE camera that is gone waits out GVCP timeouts and retries for seconds; a lost
    // camera's connection is abandoned instead (a small, deliberate leak, once per lost camera),
    // so that the error reaches the user within the 3 s the studio promises.
    if (lost.load()) camera = nullptr;
    g_clear_object(&camera);
  }

  Status error(const std::string& what) const { return fail(uri + ": " + what); }

  /// start()'s talk with the camera: reads the geometry, creates the stream with its buffers and
  /// starts the acquisition. On the caller's thread, or on runWatched()'s for a GigE camera.
  Status beginStream(FrameHandler handler, EndHandler ender);
  /// After a start the camera left unanswered: the stream's thread is stopped and the stream and
  /// the camera's connection are abandoned (releasing them would wait out GVCP retries).
  void abandonStream();

  static void onControlLost(ArvGvDevice*, gpointer data) { static_cast<Impl*>(data)->controlLost.store(true); }

  // Runs on Aravis's stream thread: raise its priority, never touch the camera.
  static void streamCallback(void* data, ArvStreamCallbackType type, ArvBuffer*) {
    if (type != ARV_STREAM_CALLBACK_TYPE_INIT) return;
    auto* self = static_cast<Impl*>(data);
    std::string note;
    sched_param param{};
    param.sched_priority = 10;
    int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
    if (rc == 0) {
      note = "stream thread: real-time priority (SCHED_FIFO 10)";
    } else {
      std::string why = std::strerror(rc);
      pid_t tid = static_cast<pid_t>(syscall(SYS_gettid));
      if (setpriority(PRIO_PROCESS, static_cast<id_t>(tid), -10) == 0) {
        note = "stream thread: nice -10 (real-time priority refused: " + why + ")";
      } else {
        note = "stream thread: normal priority (real-time refused: " + why +
               "; nice -10 refused: " + std::strerror(errno) + ")";
      }
      std::cerr << "flame: " << self->uri << ": " << note << "\n";
    }
    std::lock_guard lock(self->infoMutex);
    self->priorityNote = note;
  }

  // A camera on a loopback address is a process on this host (arv-fake-gv-camera-0.8, the demo
  // camera): no wire limits its packets, and it cannot negotiate them (Aravis's fake has no
  // GevSCPSFireTestPacket, so arv_camera_gv_auto_packet_size keeps its 1400 bytes). At 1400 bytes a
  // 1000x1000 Mono16 frame is 1,430 datagrams, each waking the real-time stream thread, which then
  // preempts the camera's own sending thread: with one core busy, the camera sent 20 of its 40
  // frames a second, with consecutive ids (docs/performance.md). So the largest packet the camera
  // allows instead, on loopback only. Control thread, at open.
  void useLargestLoopbackPacket() {
    GError* err = nullptr;
    gint64 lo = 0, hi = 0;
    arv_device_get_integer_feature_bounds(device, "GevSCPSPacketSize", &lo, &hi, &err);
    if (!answered(err, "reading the packet-size range")) return;
    const gint64 inc =
        std::max<gint64>(1, arv_device_get_integer_feature_increment(device, "GevSCPSPacketSize", nullptr));
    // 65,500: an IPv4 datagram's limit (the packet size counts the IP and UDP headers) with room to spare.
    const gint64 top = std::min<gint64>(hi, 65500);
    const gint64 target = top < lo ? 0 : lo + (top - lo) / inc * inc;
    const guint current = arv_camera_gv_get_packet_size(camera, &err);
    if (!answered(err, "reading the packet size") || target <= static_cast<gint64>(current)) return;
    arv_camera_gv_set_packet_size(camera, static_cast<gint>(target), &err);
    if (isTimeout(err)) {
      answered(err, "setting the packet size");
      return;
    }
    if (err != nullptr)
      std::cerr << "flame: " << uri << ": packet size " << target << " refused (" << takeMessage(err) << "), keeping "
                << current << " bytes\n";
  }

  AravisTransportStats readTransport() const {
    AravisTransportStats t;
    if (stream == nullptr) return lastTransport;
    guint64 completed = 0, failures = 0, underruns = 0;
    arv_stream_get_statistics(stream, &completed, &failures, &underruns);
    t.completed = completed;
    t.failures = failures;
    t.underruns = underruns;
    if (ARV_IS_GV_STREAM(stream)) {
      guint64 resent = 0, missing = 0;
      arv_gv_stream_get_statistics(ARV_GV_STREAM(stream), &resent, &missing);
      t.resentPackets = resent;
      t.missingPackets = missing;
    }
    return t;
  }

  // The first request the camera left unanswered ("" while it answers). Control thread only.
  std::string unanswered;
  // Notes a timeout in `err` (what was being done) and clears it; false once a request went
  // unanswered. open(), the setters and start() then fail at once with stoppedAnswering().
  bool answered(GError*& err, const char* doing) {
    if (isTimeout(err) && unanswered.empty()) unanswered = std::string(doing) + ": " + err->message;
    g_clear_error(&err);
    return unanswered.empty();
  }
  // Whether the camera has a control (arv_camera_is_exposure_time_available and its kind), asked
  // with an error: the answer may need a register, and a camera that stopped answering is named so,
  // not as one without the control ("has no exposure control" after 2.5 s of retries).
  Result<bool> has(gboolean (*isAvailable)(ArvCamera*, GError**), const char* doing) {
    GError* err = nullptr;
    const bool yes = isAvailable(camera, &err) != FALSE;
    if (!answered(err, doing)) return stoppedAnswering();
    return yes;
  }

  // A request's error: a timeout is the camera that stopped answering (stoppedAnswering), any other
  // is `what` with Aravis's message.
  Status failed(GError*& err, const std::string& what) {
    if (isTimeout(err)) {
      answered(err, what.c_str());
      return stoppedAnswering();
    }
    return error(what + ": " + takeMessage(err));
  }

  // After the first unanswered request: one line, at once, rather than a further 2.5 s per request
  // (a camera killed while being opened took 48 s to be reported as "cannot set pixel format").
  // Its connection is abandoned like a lost camera's: releasing it would wait out more retries.
  Error stoppedAnswering() {
    lost.store(true);
    return fail(uri + ": the camera stopped answering (no reply to a GVCP request for 2.5 s, " + unanswered +
                "); check that it is powered and connected");
  }

  // Who holds the camera, by the GigE Vision bootstrap: the Primary Application IP register
  // (0x0A14, optional), else the destination of stream channel 0 (SCDA, 0x0D18), which a controller
  // sets to its own address to receive frames; "" when neither says.
  std::string controllerIp() const {
    for (guint64 address : {guint64{0x0A14}, guint64{0x0D18}}) {
      guint32 ip = 0;
      if (!arv_device_read_register(device, address, &ip, nullptr) || ip == 0) continue;
      return std::to_string(ip >> 24) + "." + std::to_string((ip >> 16) & 0xFF) + "." +
             std::to_string((ip >> 8) & 0xFF) + "." + std::to_string(ip & 0xFF);
    }
    return {};
  }

  // Asks for control every second until the camera grants it or aravis.controlWaitS have passed.
  Status waitForControl() {
    // A camera that stopped while control was being taken does not answer a read either; one held
    // by another controller still does.
    const auto stillAnswers = [this] {
      guint32 ccp = 0;
      GError* err = nullptr;
      arv_device_read_register(device, 0x0A00, &ccp, &err);
      return answered(err, "reading the control register");
    };
    if (!stillAnswers()) return stoppedAnswering();
    const std::string ip = controllerIp();
    const std::string holder = "held by another controller" + (ip.empty() ? std::string() : " (IP " + ip + ")");
    std::cerr << "flame: " << uri << ": " << holder << "; waiting up to " << formatNumber(aravis.controlWaitS)
              << " s for it to let go\n";
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(aravis.controlWaitS);
    for (;;) {
      if (arv_gv_device_take_control(ARV_GV_DEVICE(device), nullptr)) return {};
      if (!stillAnswers()) return stoppedAnswering();
      if (std::chrono::steady_clock::now() >= deadline) break;
      std::this_thread::sleep_for(std::chrono::seconds(1));
    }
    // Its connection would wait out GVCP retries to release a control it never had.
    lost.store(true);
    return fail(uri + ": " + holder + " for the " + formatNumber(aravis.controlWaitS) +
                " s waited; close the program that has it open, or wait for its heartbeat to time out");
  }

  // Reads back what the camera applies now. Control thread only. Stops at the first request the
  // camera leaves unanswered (see `unanswered`).
  void refreshInfo() {
    GError* err = nullptr;
    gint x = 0, y = 0, w = 0, h = 0;
    arv_camera_get_region(camera, &x, &y, &w, &h, &err);
    if (!answered(err, "reading the region")) return;
    gint sw = 0, sh = 0;
    arv_camera_get_sensor_size(camera, &sw, &sh, &err);
    if (!answered(err, "reading the sensor size")) return;
    const char* pfText = arv_camera_get_pixel_format_as_string(camera, &err);
    std::string pf = pfText != nullptr ? pfText : "";
    if (!answered(err, "reading the pixel format")) return;
    // Whether a feature is available may itself be read from the camera: asked with an error too.
    const bool hasExposure = arv_camera_is_exposure_time_available(camera, &err);
    if (!answered(err, "reading the exposure")) return;
    double exposure = hasExposure ? arv_camera_get_exposure_time(camera, &err) : 0.0;
    if (!answered(err, "reading the exposure")) return;
    const bool hasGain = arv_camera_is_gain_available(camera, &err);
    if (!answered(err, "reading the gain")) return;
    double gain = hasGain ? arv_camera_get_gain(camera, &err) : 0.0;
    if (!answered(err, "reading the gain")) return;
    const bool hasRate = arv_camera_is_frame_rate_available(camera, &err);
    if (!answered(err, "reading the frame rate")) return;
    double fps = hasRate ? arv_camera_get_frame_rate(camera, &err) : 0.0;
    if (!answered(err, "reading the frame rate")) return;
    bool silent = false;
    const PixelFactor binning = readFactor(camera, "BinningHorizontal", "BinningVertical", &silent);
    const PixelFactor decimation =
        silent ? PixelFactor{1, 1} : readFactor(camera, "DecimationHorizontal", "DecimationVertical", &silent);
    if (silent) {
      if (unanswered.empty()) unanswered = "reading the binning and decimation: no answer";
      return;
    }
    // The full frame in the pixels delivered: the sensor over binning and decimation.
    const int fullW = sw / std::max(1, binning.h * decimation.h), fullH = sh / std::max(1, binning.v * decimation.v);
    exposureUs.store(exposure);
    gainDb.store(gain);
    std::lock_guard lock(infoMutex);
    info.width = w;
    info.height = h;
    info.roi = (x == 0 && y == 0 && (sw == 0 || (w == fullW && h == fullH))) ? Roi{} : Roi{x, y, w, h};
    info.binning = binning;
    info.decimation = decimation;
    info.pixelFormat = pf;
    format = findPixelFormat(info.pixelFormat);
    info.bitDepth = aravis.dataBitDepth != 0 && format != nullptr && format->bitDepth == 16
                        ? aravis.dataBitDepth
                        : (format != nullptr ? format->bitDepth : 0);
    info.exposureUs = exposure;
    info.gainDb = gain;
    info.fps = fps;
  }

  // What starts a frame now, as the camera reads it (the trigger selector as left by
  // arv_camera_set_trigger: FrameStart where the camera has it). Control thread only. `timedOut` is
  // set when a read went unanswered.
  TriggerSettings readTrigger(bool& timedOut) const {
    TriggerSettings t;
    if (stringValue(camera, "TriggerMode", &timedOut) != "On" || timedOut) return t;
    const std::string source = stringValue(camera, "TriggerSource", &timedOut);
    if (source == "Software") {
      t.mode = TriggerMode::Software;
      return t;
    }
    t.mode = TriggerMode::External;
    t.line = source;
    t.activation = stringValue(camera, "TriggerActivation", &timedOut);
    return t;
  }

  /// The trigger the camera holds, stored as trigger and info.trigger; a camera that left a read
  /// unanswered is stoppedAnswering() (what was read then is not the camera's).
  Result<TriggerSettings> readBackTrigger() {
    bool timedOut = false;
    const TriggerSettings t = readTrigger(timedOut);
    if (timedOut) {
      if (unanswered.empty()) unanswered = "reading the trigger back: no answer";
      return stoppedAnswering();
    }
    std::lock_guard lock(infoMutex);
    trigger = t.mode;
    info.trigger = t;
    return t;
  }

  Status refuseWhileRunning(const char* what) const {
    if (running.load()) return error(std::string("stop the stream before changing ") + what);
    return {};
  }

  // The camera that answered must be the one asked for: a second GigE camera (or fake) on the same
  // address answers for it otherwise, and its frames would be recorded under the wrong name.
  Status checkIdentity(const std::string& id, const std::string& serial, const std::string& deviceId) const {
    std::string model;
    {
      std::lock_guard lock(infoMutex);
      model = info.model;
    }
    auto found = [&](const std::string& what) {
      return fail(uri + ": the camera that answered is " + (model.empty() ? std::string("a camera") : model) +
                  " with serial '" + serial + "', " + what + "; refusing to record another camera's frames");
    };
    if (!aravis.expectedSerial.empty()) {
      if (serial != aravis.expectedSerial)
        return found("not '" + aravis.expectedSerial + "' (another camera holds its address)");
      if (!aravis.expectedUserName.empty()) {
        char name[17] = {};
        GError* err = nullptr;
        if (!gv || !arv_device_read_memory(device, 0x00E8, 16, name, &err)) {
          std::string why = err != nullptr ? takeMessage(err) : "not a GigE Vision camera";
          return fail(uri + ": cannot read the camera's user-defined name to check it is this one (" + why + ")");
        }
        if (aravis.expectedUserName != name)
          return fail(uri + ": the camera that answered is another demo camera with serial '" + serial +
                      "' (instance '" + name + "', not this one's '" + aravis.expectedUserName +
                      "'): another studio or flamectl started one on the same address at the same moment; "
                      "refusing to record another camera's frames");
      }
      return {};
    }
    if (id.empty()) return {};  // the first camera, whichever it is
    if (id == serial || id == deviceId) return {};
    if (id.size() > serial.size() && !serial.empty() && id.ends_with("-" + serial))
      return {};  // Aravis ids: VENDOR-[MODEL-]SERIAL
    if (std::string user = stringFeature(device, {"DeviceUserID"}); !user.empty() && user == id) return {};
    GInetAddress* asked = g_inet_address_new_from_string(id.c_str());
    if (asked != nullptr) {
      bool same = false;
      if (gv) {
        GSocketAddress* address = arv_gv_device_get_device_address(ARV_GV_DEVICE(device));
        if (address != nullptr && G_IS_INET_SOCKET_ADDRESS(address))
          same = g_inet_address_equal(asked, g_inet_socket_address_get_address(G_INET_SOCKET_ADDRESS(address)));
      }
      g_object_unref(asked);
      if (same) return {};
      return found("not the camera at " + id);
    }
    if (gv && std::count(id.begin(), id.end(), ':') == 5) {  // a MAC address
      guint32 high = 0, low = 0;
      arv_device_read_register(device, 0x0008, &high, nullptr);  // GigE Vision bootstrap: MAC high / low
      arv_device_read_register(device, 0x000C, &low, nullptr);
      char mac[18];
      std::snprintf(mac, sizeof mac, "%02x:%02x:%02x:%02x:%02x:%02x", (high >> 8) & 0xFF, high & 0xFF,
                    (low >> 24) & 0xFF, (low >> 16) & 0xFF, (low >> 8) & 0xFF, low & 0xFF);
      std::string lower = id;
      std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
      if (lower == mac) return {};
      return found("MAC " + std::string(mac) + ", not " + id);
    }
    return found("not '" + id + "'");
  }

  // Back to Aravis, holding the pre-fill pattern again where the transport wrote (ArrivedBytes).
  void recycle(ArvBuffer* buffer) {
    if (auto* bytes = static_cast<uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, nullptr))); bytes != nullptr)
      std::memcpy(bytes, arrived.pattern(payloadBytes).data(), payloadBytes);
    arv_stream_push_buffer(stream, buffer);
  }

  void run();
  Status deliver(ArvBuffer* buffer, FrameIdUnwrapper& ids);
  Status setFactor(const char* option, const char* hName, const char* vName, const PixelFactor& f);
};

namespace {

/// The IPv4 address of the GigE Vision camera arv_camera_new(name) would open: the one whose
/// device id, physical id (MAC), address or serial number is `name`, or the first camera for "".
/// "" when it is not a GigE camera or is not found. Aravis's device list is updated (a discovery,
/// about 1.5 s) only when it holds no match: arv_camera_new would run that discovery itself, and
/// then opens from the list it left.
std::string gigeAddressOf(const std::string& name) {
  const auto find = [&]() -> std::string {
    for (unsigned i = 0; i < arv_get_n_devices(); ++i) {
      const char* protocol = arv_get_device_protocol(i);
      const char* address = arv_get_device_address(i);
      if (protocol == nullptr || address == nullptr || std::string(protocol) != "GigEVision") {
        if (name.empty()) return "";  // the first camera is not a GigE one
        continue;
      }
      for (const char* id :
           {arv_get_device_id(i), arv_get_device_physical_id(i), address, arv_get_device_serial_nbr(i)})
        if (name.empty() || (id != nullptr && name == id)) return GvcpClient::isIpv4(address) ? address : "";
    }
    return "";
  };
  if (std::string found = find(); !found.empty()) return found;
  arv_update_device_list();
  return find();
}

/// What runWatched() saw.
enum class Watch { Finished, Silent };

/// Runs `work` on a thread of its own while this thread asks the GigE camera at `address` for its
/// control register every 250 ms over a GVCP socket of its own (GvcpClient). Aravis does not notice a
/// camera that stops answering in the middle of a call that sends many requests (building the
/// device, creating the stream): each request waits out 5 x 500 ms of retries and the next is sent
/// all the same, 12-18 s in all (#17 item 5). The probe asks once before `work` begins. Finished
/// once `work` has returned and the camera answers the probe (or was never heard from). Silent once
/// the camera has answered and then left 2.5 s of requests unanswered, also when `work` returned in
/// that silence (on Aravis's retries): `abandoned` then runs on a thread of its own, after `work`,
/// to release what it built. Both functions own what they capture, since the caller is gone by
/// then. A camera not known to answer (one being opened) that never answers the probe is left to
/// Aravis, whose own error says more; a camera that `answered` just before (an opened one, being
/// started) has answered, so its silence counts from the call's start.
Result<Watch> runWatched(const std::string& address, bool answered, std::function<void()> work,
                         std::function<void()> abandoned) {
  auto probe = GvcpClient::open(address, 500);
  if (!probe) return fail(probe.error());
  using Clock = std::chrono::steady_clock;
  std::optional<Clock::time_point> lastAnswer;
  if (answered) lastAnswer = Clock::now();
  // Asked before the call begins, so that a camera that stops in the call's first requests (CI: at
  // the moment it is taken control of) has answered before: asked alongside, the stop could land
  // before the probe's first answer, and the call was left to Aravis's retries (7.5-18 s).
  if (probe->read(GvcpClient::kControlChannelPrivilege); probe->answered()) lastAnswer = Clock::now();
  struct Shared {
    std::mutex mutex;
    std::condition_variable done;
    bool finished = false, gaveUp = false;
    std::function<void()> abandoned;
  };
  auto shared = std::make_shared<Shared>();
  shared->abandoned = std::move(abandoned);
  std::thread([shared, work = std::move(work)] {
    work();
    std::unique_lock lock(shared->mutex);
    shared->finished = true;
    if (shared->gaveUp) {
      lock.unlock();
      shared->abandoned();
      return;
    }
    shared->done.notify_all();
  }).detach();
  constexpr auto kSilence = std::chrono::milliseconds(2500);
  bool silent = false;  // the probe's last request went unanswered
  for (;;) {
    bool finished = false;
    {
      std::unique_lock lock(shared->mutex);
      finished =
          shared->done.wait_for(lock, std::chrono::milliseconds(silent ? 0 : 250), [&] { return shared->finished; });
    }
    // A call that ends while the camera is silent ended on Aravis's retries (arv_camera_new returns
    // a camera whose reads timed out; CI: the next request then cost another 2.5 s): the probe asks
    // on until the camera answers (the call's result stands) or 2.5 s of silence are reached.
    if (finished && !silent) return Watch::Finished;
    (void)probe->read(GvcpClient::kControlChannelPrivilege);
    silent = !probe->answered();
    if (!silent) {
      lastAnswer = Clock::now();
      if (finished) return Watch::Finished;
    } else if (lastAnswer && Clock::now() - *lastAnswer >= kSilence) {
      std::unique_lock lock(shared->mutex);
      shared->gaveUp = true;
      if (shared->finished) {
        // What the call built is released as a silent call's is, on a thread of its own (releasing
        // a GigE device waits out a request's retries).
        lock.unlock();
        std::thread([shared] { shared->abandoned(); }).detach();
      }
      return Watch::Silent;
    } else if (finished && !lastAnswer) {
      return Watch::Finished;  // a camera never heard from: left to Aravis, whose own error says more
    }
  }
}

/// True when the GigE camera at `address` answers a GVCP request within 500 ms.
bool answersGvcp(const std::string& address) {
  auto probe = GvcpClient::open(address, 500);
  if (!probe) return false;
  (void)probe->read(GvcpClient::kControlChannelPrivilege);
  return probe->answered();
}

std::string silentWhile(const std::string& uri, const char* doing) {
  return uri + ": the camera stopped answering (no reply to a GVCP request for 2.5 s, while " + doing +
         "); check that it is powered and connected";
}

/// What arv_camera_new gave: a camera, or its error, and the GigE address it was watched on.
struct NewCamera {
  ArvCamera* camera = nullptr;
  GError* error = nullptr;
  std::string address;
};

/// arv_camera_new(name), watched by runWatched() for a GigE camera, named by its address or found
/// by gigeAddressOf(). A USB3 Vision camera is opened directly.
Result<NewCamera> openWatched(const std::string& name, const std::string& uri) {
  const std::string address = GvcpClient::isIpv4(name) ? name : gigeAddressOf(name);
  const char* id = name.empty() ? nullptr : name.c_str();  // nullptr: the first camera
  if (address.empty()) {
    NewCamera n;
    n.camera = arv_camera_new(id, &n.error);
    return n;
  }
  auto made = std::make_shared<NewCamera>();
  auto watched = runWatched(
      address, false,
      [made, name] { made->camera = arv_camera_new(name.empty() ? nullptr : name.c_str(), &made->error); },
      [made] {
        if (made->camera != nullptr) g_object_unref(made->camera);
        g_clear_error(&made->error);
      });
  if (!watched) return fail(uri + ": " + watched.error());
  if (*watched == Watch::Silent) return fail(silentWhile(uri, "Aravis was opening it"));
  made->address = address;
  return *made;
}

}  // namespace

AravisSource::AravisSource() : impl_(std::make_shared<Impl>()) {}

AravisSource::~AravisSource() {
  stop();
  impl_.reset();  // the camera connection goes before the demo camera it talks to
}

Result<std::unique_ptr<AravisSource>> AravisSource::open(std::string_view id, const SourceOptions& options,
                                                         const AravisOptions& aravis) {
  std::string uri = aravis.uri.empty() ? "aravis:" + std::string(id) : aravis.uri;
  if (Status s = aravis.check(); !s) return fail(uri + ": " + s.error());
  if (options.poolSize < 2) return fail(uri + ": the frame pool needs at least 2 buffers");
  std::unique_ptr<AravisSource> source(new AravisSource());
  Impl& d = *source->impl_;
  d.options = options;
  d.aravis = aravis;
  d.uri = uri;

  GError* err = nullptr;
  std::string name(id);
  auto opened = openWatched(name, uri);
  if (!opened) return fail(opened.error());
  d.camera = opened->camera;
  err = opened->error;
  d.watchAddress = opened->address;
  if (d.camera == nullptr && !name.empty()) {
    // Aravis 0.8 finds a camera by its id (VENDOR-[MODEL-]SERIAL), user id, MAC or address, not by
    // its serial number alone, which is what a label on the camera says: look the serial up.
    arv_update_device_list();
    for (unsigned i = 0; i < arv_get_n_devices(); ++i) {
      const char* serial = arv_get_device_serial_nbr(i);
      const char* deviceId = arv_get_device_id(i);
      if (serial == nullptr || deviceId == nullptr || name != serial) continue;
      g_clear_error(&err);
      d.camera = arv_camera_new(deviceId, &err);
      break;
    }
  }
  if (d.camera == nullptr) {
    std::string why = err != nullptr ? takeMessage(err) : "no such camera";
    return fail(uri + ": cannot open the camera (" + why + "); `flamectl devices` lists the cameras found");
  }
  d.device = arv_camera_get_device(d.camera);
  d.gv = arv_camera_is_gv_device(d.camera);

  bool silent = false;
  auto feature = [&](std::initializer_list<const char*> names) {
    return silent ? std::string() : stringFeature(d.device, names, &silent);
  };
  std::string vendor = feature({"DeviceVendorName"});
  std::string model = feature({"DeviceModelName"});
  std::string serial = feature({"DeviceSerialNumber", "DeviceID"});
  std::string deviceId = feature({"DeviceID"});
  if (silent) {
    d.unanswered = "reading the camera's name";
    return d.stoppedAnswering();
  }
  {
    std::lock_guard lock(d.infoMutex);
    d.info.uri = uri;
    d.info.backend = aravis.backend;
    d.info.deviceId = !deviceId.empty() ? deviceId : name;
    d.info.model = vendor + (!vendor.empty() && !model.empty() ? " " : "") + model;
    d.info.serial = serial;
  }
  d.label = uri + " (" + d.info.model + (d.info.serial.empty() ? "" : " " + d.info.serial) + ")";
  // Before anything is written to it: a camera that is not the one asked for is left as it was.
  FLAME_TRY(d.checkIdentity(name, serial, deviceId));
  // #17 item 16: a camera another controller holds ignores our writes (each waits out 2.5 s of
  // retries) and never streams: every run said "camera lost". Say who holds it, and ask again.
  // (After the identity check, which reads only: another demo camera is refused as that.)
  if (d.gv && !arv_gv_device_is_controller(ARV_GV_DEVICE(d.device))) FLAME_TRY(d.waitForControl());

  if (d.gv) {
    ArvGvDevice* gvDevice = ARV_GV_DEVICE(d.device);
    GSocketAddress* address = arv_gv_device_get_device_address(gvDevice);
    bool loopback = address != nullptr && G_IS_INET_SOCKET_ADDRESS(address) &&
                    g_inet_address_get_is_loopback(g_inet_socket_address_get_address(G_INET_SOCKET_ADDRESS(address)));
    if (loopback) arv_camera_gv_set_stream_options(d.camera, ARV_GV_STREAM_OPTION_PACKET_SOCKET_DISABLED);
    guint packet = arv_camera_gv_auto_packet_size(d.camera, &err);
    if (isTimeout(err)) {
      d.answered(err, "automatic packet size");
      return d.stoppedAnswering();
    }
    if (err != nullptr) {
      std::cerr << "flame: " << uri << ": automatic packet size failed (" << takeMessage(err) << "), keeping "
                << arv_camera_gv_get_packet_size(d.camera, nullptr) << " bytes\n";
    }
    (void)packet;
    if (loopback) d.useLargestLoopbackPacket();
    if (!d.unanswered.empty()) return d.stoppedAnswering();
    d.controlLostHandler = g_signal_connect(d.device, "control-lost", G_CALLBACK(Impl::onControlLost), &d);
  }
  // Free-run unless told otherwise: a camera left in trigger mode by another program would
  // otherwise look lost.
  bool silentTrigger = false;
  const bool hasTrigger = featureAvailable(d.camera, "TriggerMode", &silentTrigger);
  if (silentTrigger) {
    d.unanswered = "reading the trigger mode: no answer";
    return d.stoppedAnswering();
  }
  if (hasTrigger) {
    arv_camera_clear_triggers(d.camera, &err);
    if (!d.answered(err, "clearing the triggers")) return d.stoppedAnswering();
  }
  d.refreshInfo();
  if (!d.unanswered.empty()) return d.stoppedAnswering();
  // No pixel format asked for yet: the deepest the camera offers that we unpack, the packed one
  // among equals (it carries the same bits in fewer bytes). A camera keeps the format it was last
  // set to, often Mono8; recording that silently would lose bits. --pixel-format overrides this.
  {
    guint n = 0;
    const char** names = arv_camera_dup_available_pixel_formats_as_strings(d.camera, &n, &err);
    if (!d.answered(err, "listing the pixel formats")) {
      g_free(names);
      return d.stoppedAnswering();
    }
    const PixelFormat* best = nullptr;
    auto depth = [&](const PixelFormat* f) {
      return d.aravis.dataBitDepth != 0 && f->bitDepth == 16 ? d.aravis.dataBitDepth : f->bitDepth;
    };
    for (guint i = 0; names != nullptr && i < n; ++i) {
      if (!isOurFormat(names[i])) continue;
      const PixelFormat* f = findPixelFormat(names[i]);
      // Equal depth and size: PFNC's Mono12p over GigE Vision's legacy Mono12Packed.
      const bool better =
          best == nullptr || depth(f) > depth(best) ||
          (depth(f) == depth(best) &&
           (f->frameBytes(64, 64) < best->frameBytes(64, 64) ||
            (f->frameBytes(64, 64) == best->frameBytes(64, 64) && f->packing == PixelPacking::Mono12p)));
      if (better) best = f;
    }
    g_free(names);
    if (best == nullptr) {
      std::string current = d.info.pixelFormat;
      return fail(uri + ": the camera offers no pixel format Flame Studio can unpack (current: " + current + ")");
    }
    if (best->name != d.info.pixelFormat) {
      arv_camera_set_pixel_format_from_string(d.camera, std::string(best->name).c_str(), &err);
      if (isTimeout(err)) {
        d.answered(err, "setting the pixel format");
        return d.stoppedAnswering();
      }
      if (err != nullptr)
        return fail(uri + ": cannot set pixel format " + std::string(best->name) + ": " + takeMessage(err));
      d.refreshInfo();
      if (!d.unanswered.empty()) return d.stoppedAnswering();
    }
  }
  return source;
}

std::vector<DeviceDescription> AravisSource::list(std::vector<std::string>* notes) {
  std::vector<DeviceDescription> found;
  arv_update_device_list();
  unsigned n = arv_get_n_devices();
  for (unsigned i = 0; i < n; ++i) {
    const char* id = arv_get_device_id(i);
    if (id == nullptr) continue;
    DeviceDescription d;
    d.uri = std::string("aravis:") + id;
    d.backend = "aravis";
    const char* vendor = arv_get_device_vendor(i);
    const char* model = arv_get_device_model(i);
    const char* serial = arv_get_device_serial_nbr(i);
    const char* protocol = arv_get_device_protocol(i);
    const char* address = arv_get_device_address(i);
    d.model = std::string(vendor != nullptr ? vendor : "") + " " + (model != nullptr ? model : "");
    d.serial = serial != nullptr ? serial : "";
    d.description = std::string(protocol != nullptr ? protocol : "Aravis") +
                    (address != nullptr && *address != '\0' ? std::string(" at ") + address : "");
    found.push_back(std::move(d));
  }
  if (found.empty() && notes != nullptr) notes->push_back("aravis: no GigE Vision or USB3 Vision cameras found");
  return found;
}

SourceInfo AravisSource::info() const {
  std::lock_guard lock(impl_->infoMutex);
  return impl_->info;
}

SourceCapabilities AravisSource::capabilities() const {
  Impl& d = *impl_;
  SourceCapabilities caps;
  // A camera that stopped answering: each read below would wait out 2.5 s of Aravis's retries (CI:
  // recording's two calls after a stop at the open's end took 13-18 s before the start said so).
  // The first unanswered read ends the list there; open(), the setters and start() then fail at once.
  if (!d.unanswered.empty() || d.abandoned.load()) return caps;
  GError* err = nullptr;
  const auto answering = [&] { return d.answered(err, "reading the camera's capabilities"); };
  guint n = 0;
  const char** names = arv_camera_dup_available_pixel_formats_as_strings(d.camera, &n, &err);
  if (!answering()) {
    g_free(names);
    return caps;
  }
  for (guint i = 0; names != nullptr && i < n; ++i) {
    if (!isOurFormat(names[i])) continue;
    const PixelFormat* f = findPixelFormat(names[i]);
    caps.pixelFormats.emplace_back(f->name);
    int depth = d.aravis.dataBitDepth != 0 && f->bitDepth == 16 ? d.aravis.dataBitDepth : f->bitDepth;
    if (std::find(caps.bitDepths.begin(), caps.bitDepths.end(), depth) == caps.bitDepths.end())
      caps.bitDepths.push_back(depth);
  }
  g_free(names);
  std::sort(caps.bitDepths.begin(), caps.bitDepths.end());
  gint minW = 0, maxW = 0, minH = 0, maxH = 0;
  arv_camera_get_width_bounds(d.camera, &minW, &maxW, &err);
  if (!answering()) return caps;
  arv_camera_get_height_bounds(d.camera, &minH, &maxH, &err);
  if (!answering()) return caps;
  gint sw = 0, sh = 0;
  arv_camera_get_sensor_size(d.camera, &sw, &sh, &err);
  if (!answering()) return caps;
  caps.maxWidth = sw > 0 ? sw : maxW;
  caps.maxHeight = sh > 0 ? sh : maxH;
  caps.roiSupported = true;
  caps.roiStepX = std::max(1, arv_camera_get_width_increment(d.camera, &err));
  if (!answering()) return caps;
  caps.roiStepY = std::max(1, arv_camera_get_height_increment(d.camera, &err));
  if (!answering()) return caps;
  const bool hasExposure = arv_camera_is_exposure_time_available(d.camera, &err);
  if (!answering()) return caps;
  if (hasExposure) {
    arv_camera_get_exposure_time_bounds(d.camera, &caps.exposureUs.min, &caps.exposureUs.max, &err);
    if (!answering()) return caps;
  }
  const bool hasGain = arv_camera_is_gain_available(d.camera, &err);
  if (!answering()) return caps;
  if (hasGain) {
    arv_camera_get_gain_bounds(d.camera, &caps.gainDb.min, &caps.gainDb.max, &err);
    if (!answering()) return caps;
  }
  const bool hasRate = arv_camera_is_frame_rate_available(d.camera, &err);
  if (!answering()) return caps;
  if (hasRate) {
    arv_camera_get_frame_rate_bounds(d.camera, &caps.frameRate.min, &caps.frameRate.max, &err);
    if (!answering()) return caps;
  }
  caps.triggerModes.push_back(TriggerMode::FreeRun);
  const bool software = arv_camera_is_software_trigger_supported(d.camera, &err);
  if (!answering()) return caps;
  if (software) caps.triggerModes.push_back(TriggerMode::Software);
  bool silent = false;
  const auto stopped = [&] {
    if (silent && d.unanswered.empty()) d.unanswered = "reading the camera's capabilities: no answer";
    return silent;
  };
  for (const std::string& source : enumEntries(d.camera, "TriggerSource", &silent))
    if (source != "Software") caps.triggerLines.push_back(source);
  if (stopped()) return caps;
  if (!caps.triggerLines.empty()) {
    caps.triggerModes.push_back(TriggerMode::External);
    caps.triggerActivations = enumEntries(d.camera, "TriggerActivation", &silent);
    if (stopped()) return caps;
  }
  caps.binningH = integerRange(d.camera, "BinningHorizontal", &silent);
  if (stopped()) return caps;
  caps.binningV = integerRange(d.camera, "BinningVertical", &silent);
  if (stopped()) return caps;
  caps.decimationH = integerRange(d.camera, "DecimationHorizontal", &silent);
  if (stopped()) return caps;
  caps.decimationV = integerRange(d.camera, "DecimationVertical", &silent);
  return caps;
}

Status AravisSource::setExposureUs(double us) {
  Impl& d = *impl_;
  if (!d.unanswered.empty()) return d.stoppedAnswering();
  auto hasExposure = d.has(arv_camera_is_exposure_time_available, "asking for the exposure control");
  if (!hasExposure) return std::move(hasExposure).takeError();
  if (!*hasExposure) return d.error("this camera has no exposure control");
  Range r;
  GError* err = nullptr;
  arv_camera_get_exposure_time_bounds(d.camera, &r.min, &r.max, &err);
  if (err != nullptr) return d.failed(err, "cannot read the exposure range");
  FLAME_TRY(checkInRange(d.uri, "exposure", us, r, "µs"));
  arv_camera_set_exposure_time(d.camera, us, &err);
  if (err != nullptr) return d.failed(err, "cannot set exposure " + formatNumber(us) + " µs");
  d.refreshInfo();  // a read-back the camera leaves unanswered is reported, not passed off as applied
  if (!d.unanswered.empty()) return d.stoppedAnswering();
  return {};
}

Status AravisSource::setGainDb(double db) {
  Impl& d = *impl_;
  if (!d.unanswered.empty()) return d.stoppedAnswering();
  auto hasGain = d.has(arv_camera_is_gain_available, "asking for the gain control");
  if (!hasGain) return std::move(hasGain).takeError();
  if (!*hasGain) return d.error("this camera has no gain control");
  Range r;
  GError* err = nullptr;
  arv_camera_get_gain_bounds(d.camera, &r.min, &r.max, &err);
  if (err != nullptr) return d.failed(err, "cannot read the gain range");
  FLAME_TRY(checkInRange(d.uri, "gain", db, r, "dB"));
  arv_camera_set_gain(d.camera, db, &err);
  if (err != nullptr) return d.failed(err, "cannot set gain " + formatNumber(db) + " dB");
  d.refreshInfo();  // a read-back the camera leaves unanswered is reported, not passed off as applied
  if (!d.unanswered.empty()) return d.stoppedAnswering();
  return {};
}

Result<std::vector<Feature>> AravisSource::features() const { return readGenicamFeatures(impl_->device, impl_->uri); }

Result<Feature> AravisSource::setFeature(std::string_view name, std::string_view value) {
  Impl& d = *impl_;
  if (!d.unanswered.empty()) return d.stoppedAnswering();
  auto f = writeGenicamFeature(d.device, name, value, d.uri);
  if (f) d.refreshInfo();
  if (f && !d.unanswered.empty()) return d.stoppedAnswering();
  if (f && name.starts_with("Trigger")) {  // TriggerMode=On from the feature browser: info() follows
    auto read = d.readBackTrigger();
    if (!read) return std::move(read).takeError();
  }
  return f;
}

Status AravisSource::setFrameRate(double fps) {
  Impl& d = *impl_;
  if (!d.unanswered.empty()) return d.stoppedAnswering();
  auto hasRate = d.has(arv_camera_is_frame_rate_available, "asking for the frame-rate control");
  if (!hasRate) return std::move(hasRate).takeError();
  if (!*hasRate) return d.error("this camera has no frame-rate control");
  Range r;
  GError* err = nullptr;
  arv_camera_get_frame_rate_bounds(d.camera, &r.min, &r.max, &err);
  if (err != nullptr) return d.failed(err, "cannot read the frame-rate range");
  FLAME_TRY(checkInRange(d.uri, "frame rate", fps, r, "fps"));
  arv_camera_set_frame_rate(d.camera, fps, &err);
  if (err != nullptr) return d.failed(err, "cannot set frame rate " + formatNumber(fps) + " fps");
  d.refreshInfo();  // a read-back the camera leaves unanswered is reported, not passed off as applied
  if (!d.unanswered.empty()) return d.stoppedAnswering();
  return {};
}

Status AravisSource::setRoi(const Roi& roi) {
  Impl& d = *impl_;
  if (!d.unanswered.empty()) return d.stoppedAnswering();
  FLAME_TRY(d.refuseWhileRunning("the ROI"));
  GError* err = nullptr;
  gint sw = 0, sh = 0, minW = 0, maxW = 0, minH = 0, maxH = 0;
  // A read the camera leaves unanswered ends here (each one more would cost 2.5 s); another error
  // leaves its value 0, and the bounds below stand in for it.
  arv_camera_get_sensor_size(d.camera, &sw, &sh, &err);
  if (!d.answered(err, "reading the sensor size")) return d.stoppedAnswering();
  arv_camera_get_width_bounds(d.camera, &minW, &maxW, &err);
  if (!d.answered(err, "reading the width bounds")) return d.stoppedAnswering();
  arv_camera_get_height_bounds(d.camera, &minH, &maxH, &err);
  if (!d.answered(err, "reading the height bounds")) return d.stoppedAnswering();
  int fullW = sw > 0 ? sw : maxW, fullH = sh > 0 ? sh : maxH;
  {
    // ROI coordinates are in the pixels delivered, after binning and decimation.
    const PixelFactor b = readFactor(d.camera, "BinningHorizontal", "BinningVertical");
    const PixelFactor m = readFactor(d.camera, "DecimationHorizontal", "DecimationVertical");
    fullW = std::min(maxW > 0 ? maxW : fullW, fullW / std::max(1, b.h * m.h));
    fullH = std::min(maxH > 0 ? maxH : fullH, fullH / std::max(1, b.v * m.v));
  }
  Roi want = roi.empty() ? Roi{0, 0, fullW, fullH} : roi;
  int stepX = std::max(1, arv_camera_get_width_increment(d.camera, nullptr));
  int stepY = std::max(1, arv_camera_get_height_increment(d.camera, nullptr));
  if (want.width < minW || want.height < minH || want.x < 0 || want.y < 0 || want.x + want.width > fullW ||
      want.y + want.height > fullH)
    return fail(d.uri + ": --roi " + want.toString() + " does not fit the sensor " + std::to_string(fullW) + "x" +
                std::to_string(fullH) + " (width " + std::to_string(minW) + ".." + std::to_string(maxW) + ", height " +
                std::to_string(minH) + ".." + std::to_string(maxH) + ")");
  if (want.width % stepX != 0 || want.height % stepY != 0)
    return fail(d.uri + ": --roi " + want.toString() + ": width must be a multiple of " + std::to_string(stepX) +
                " and height of " + std::to_string(stepY));
  auto hasOffset = d.has(arv_camera_is_region_offset_available, "asking for the region offset");
  if (!hasOffset) return std::move(hasOffset).takeError();
  if (*hasOffset) {
    arv_camera_set_region(d.camera, want.x, want.y, want.width, want.height, &err);
  } else if (want.x != 0 || want.y != 0) {
    return fail(d.uri + ": --roi " + want.toString() + ": this camera has no region offset (use x = y = 0)");
  } else {
    arv_camera_set_integer(d.camera, "Width", want.width, &err);
    if (err == nullptr) arv_camera_set_integer(d.camera, "Height", want.height, &err);
  }
  if (err != nullptr) return d.failed(err, "cannot set --roi " + want.toString());
  d.refreshInfo();  // a read-back the camera leaves unanswered is reported, not passed off as applied
  if (!d.unanswered.empty()) return d.stoppedAnswering();
  return {};
}

Status AravisSource::setPixelFormat(std::string_view name) {
  Impl& d = *impl_;
  if (!d.unanswered.empty()) return d.stoppedAnswering();
  FLAME_TRY(d.refuseWhileRunning("the pixel format"));
  GError* err = nullptr;
  guint n = 0;
  const char** names = arv_camera_dup_available_pixel_formats_as_strings(d.camera, &n, &err);
  g_clear_error(&err);
  std::string allowed;
  bool offered = false;
  for (guint i = 0; names != nullptr && i < n; ++i) {
    if (!isOurFormat(names[i])) continue;
    allowed += (allowed.empty() ? "" : ", ") + std::string(names[i]);
    if (name == names[i]) offered = true;
  }
  g_free(names);
  if (!offered)
    return fail(d.uri + ": --pixel-format " + std::string(name) +
                " is not offered (allowed: " + (allowed.empty() ? "none" : allowed) + ")");
  arv_camera_set_pixel_format_from_string(d.camera, std::string(name).c_str(), &err);
  if (err != nullptr) return d.failed(err, "cannot set --pixel-format " + std::string(name));
  d.refreshInfo();  // a read-back the camera leaves unanswered is reported, not passed off as applied
  if (!d.unanswered.empty()) return d.stoppedAnswering();
  return {};
}

Status AravisSource::setTrigger(const TriggerSettings& want) {
  Impl& d = *impl_;
  if (!d.unanswered.empty()) return d.stoppedAnswering();
  FLAME_TRY(d.refuseWhileRunning("the trigger"));
  // Everything is checked before anything is written: a refused setting leaves the camera as it was.
  const std::vector<std::string> sources = enumEntries(d.camera, "TriggerSource");
  const bool software = arv_camera_is_software_trigger_supported(d.camera, nullptr) &&
                        std::find(sources.begin(), sources.end(), "Software") != sources.end();
  std::vector<std::string> lines;
  for (const std::string& s : sources)
    if (s != "Software") lines.push_back(s);
  std::string allowed = "free-run";
  if (software) allowed += ", software";
  for (const std::string& l : lines) allowed += ", " + l;
  TriggerSettings t = want;
  if (!t.activation.empty() && t.mode != TriggerMode::External)
    return d.error("--trigger-activation " + t.activation + ": applies to a trigger line, not to --trigger " +
                   std::string(toString(t.mode)));
  if (t.mode == TriggerMode::Software && !software)
    return d.error("--trigger software: the camera has no software trigger (allowed: " + allowed + ")");
  if (t.mode == TriggerMode::External) {
    if (lines.empty())
      return d.error("--trigger " + t.describe() + ": the camera has no trigger line (allowed: " + allowed + ")");
    if (t.line.empty()) {
      t.line = lines.front();
    } else {
      const std::string* match = findNoCase(lines, t.line);
      if (match == nullptr)
        return d.error("--trigger " + t.line + ": not one of the camera's trigger sources (allowed: " + allowed + ")");
      t.line = *match;
    }
    if (!t.activation.empty()) {
      const std::vector<std::string> activations = enumEntries(d.camera, "TriggerActivation");
      if (activations.empty())
        return d.error("--trigger-activation " + t.activation + ": the camera has no TriggerActivation feature");
      const std::string* match = findNoCase(activations, t.activation);
      if (match == nullptr)
        return d.error("--trigger-activation " + t.activation + ": not offered (allowed: " + joined(activations) + ")");
      t.activation = *match;
    }
  }
  GError* err = nullptr;
  switch (t.mode) {
    case TriggerMode::FreeRun:
      if (arv_camera_is_feature_available(d.camera, "TriggerMode", nullptr)) arv_camera_clear_triggers(d.camera, &err);
      break;
    case TriggerMode::Software:
      arv_camera_set_trigger(d.camera, "Software", &err);
      break;
    case TriggerMode::External:
      arv_camera_set_trigger(d.camera, t.line.c_str(), &err);
      if (err == nullptr && !t.activation.empty())
        arv_camera_set_string(d.camera, "TriggerActivation", t.activation.c_str(), &err);
      break;
  }
  if (err != nullptr) {
    const bool silent = isTimeout(err);
    const std::string why = err->message != nullptr ? err->message : "unknown error";
    if (silent) {
      d.answered(err, "setting the trigger");
      return d.stoppedAnswering();
    }
    g_clear_error(&err);
    return d.error("cannot set --trigger " + t.describe() + ": " + why);
  }
  auto read = d.readBackTrigger();
  if (!read) return std::move(read).takeError();
  const TriggerSettings& got = *read;
  const bool same = got.mode == t.mode && (t.mode != TriggerMode::External || got.line == t.line) &&
                    (t.activation.empty() || got.activation == t.activation);
  if (!same)
    return d.error("--trigger " + t.describe() + ": the camera reads back " + got.describe() +
                   " (TriggerMode, TriggerSource, TriggerActivation)");
  d.refreshInfo();  // a read-back the camera leaves unanswered is reported, not passed off as applied
  if (!d.unanswered.empty()) return d.stoppedAnswering();
  return {};
}

Status AravisSource::Impl::setFactor(const char* option, const char* hName, const char* vName, const PixelFactor& f) {
  if (!unanswered.empty()) return stoppedAnswering();
  FLAME_TRY(refuseWhileRunning(option + 2));
  const std::string asked = std::string(option) + " " + f.toString();
  // Everything is checked before anything is written: a refused factor leaves the camera as it was.
  const std::pair<const char*, int> axes[2] = {{hName, f.h}, {vName, f.v}};
  for (const auto& [name, value] : axes) {
    if (!arv_camera_is_feature_available(camera, name, nullptr)) {
      if (value == 1) continue;  // off along an axis the camera cannot change
      return error(std::string(option) + ": the camera has no " + name + " feature");
    }
    const Range r = integerRange(camera, name);
    if (!r.contains(value))
      return error(asked + ": " + name + " " + std::to_string(value) + " is out of the camera's range " +
                   formatNumber(r.min) + ".." + formatNumber(r.max));
  }
  GError* err = nullptr;
  gint x = 0, y = 0, w = 0, h = 0;
  arv_camera_get_region(camera, &x, &y, &w, &h, &err);
  if (!answered(err, "reading the region")) return stoppedAnswering();
  const PixelFactor before = readFactor(camera, hName, vName);
  for (const auto& [name, value] : axes) {
    if (!arv_camera_is_feature_available(camera, name, nullptr)) continue;
    arv_camera_set_integer(camera, name, value, &err);
    if (err != nullptr) {
      const bool silent = isTimeout(err);
      const std::string why = takeMessage(err);
      if (silent) {
        unanswered = std::string("setting ") + name + ": " + why;
        return stoppedAnswering();
      }
      refreshInfo();
      return error("cannot set " + asked + " (" + name + "): " + why);
    }
  }
  const PixelFactor got = readFactor(camera, hName, vName);
  if (!(got == f)) {
    refreshInfo();
    return error(asked + ": the camera reads back " + got.toString() + " (" + hName + ", " + vName + ")");
  }
  // The same place on the sensor in the new pixels, where the camera did not move the region
  // itself (many do; Aravis's fake leaves Width and Height alone).
  if (!(before == got)) {
    gint nx = 0, ny = 0, nw = 0, nh = 0;
    arv_camera_get_region(camera, &nx, &ny, &nw, &nh, &err);
    if (!answered(err, "reading the region")) return stoppedAnswering();
    auto scale = [](gint v, int from, int to) { return static_cast<gint>(static_cast<int64_t>(v) * from / to); };
    gint tw = scale(w, before.h, got.h), th = scale(h, before.v, got.v);
    gint tx = scale(x, before.h, got.h), ty = scale(y, before.v, got.v);
    const int stepX = std::max(1, arv_camera_get_width_increment(camera, nullptr));
    const int stepY = std::max(1, arv_camera_get_height_increment(camera, nullptr));
    tw -= tw % stepX;
    th -= th % stepY;
    gint minW = 0, maxW = 0, minH = 0, maxH = 0;
    arv_camera_get_width_bounds(camera, &minW, &maxW, nullptr);
    arv_camera_get_height_bounds(camera, &minH, &maxH, nullptr);
    tw = std::clamp(tw, std::max(1, minW), std::max(1, maxW));
    th = std::clamp(th, std::max(1, minH), std::max(1, maxH));
    if (nw != tw || nh != th || nx != tx || ny != ty) {
      if (arv_camera_is_region_offset_available(camera, nullptr)) {
        arv_camera_set_region(camera, 0, 0, tw, th, &err);  // smaller first: the offsets then fit
        if (err == nullptr) arv_camera_set_region(camera, tx, ty, tw, th, &err);
      } else {
        arv_camera_set_integer(camera, "Width", tw, &err);
        if (err == nullptr) arv_camera_set_integer(camera, "Height", th, &err);
      }
      if (err != nullptr) {
        const std::string why = takeMessage(err);
        refreshInfo();
        return error(asked + ": set, but the region " + std::to_string(tw) + "x" + std::to_string(th) +
                     " that keeps the field of view was refused: " + why);
      }
    }
  }
  refreshInfo();
  return {};
}

Status AravisSource::setBinning(const PixelFactor& b) {
  return impl_->setFactor("--binning", "BinningHorizontal", "BinningVertical", b);
}

Status AravisSource::setDecimation(const PixelFactor& m) {
  return impl_->setFactor("--decimation", "DecimationHorizontal", "DecimationVertical", m);
}

Status AravisSource::softwareTrigger() {
  Impl& d = *impl_;
  if (triggerMode() != TriggerMode::Software) return d.error("a software trigger needs trigger mode software");
  GError* err = nullptr;
  arv_camera_software_trigger(d.camera, &err);
  if (err != nullptr) return d.failed(err, "software trigger failed");
  return {};
}

TriggerMode AravisSource::triggerMode() const {
  std::lock_guard lock(impl_->infoMutex);
  return impl_->trigger;
}

Status AravisSource::start(FrameHandler onFrame, EndHandler onEnd) {
  Impl& d = *impl_;
  if (d.abandoned.load()) return fail(silentWhile(d.uri, "starting the acquisition"));
  if (!d.unanswered.empty()) return d.stoppedAnswering();
  if (d.running.load() || d.thread.joinable()) return d.error("already started");
  Status begun;
  if (d.watchAddress.empty()) {
    begun = d.beginStream(std::move(onFrame), std::move(onEnd));
  } else {
    // Creating the stream and starting the acquisition send a dozen requests, watched like the
    // open (runWatched), the camera known to answer: it did throughout the open, and a stop between
    // the open's last request and the probe's first (CI once landed there: Aravis's 13.4 s) counts
    // from here. When the camera goes silent, the call keeps this state alive until Aravis
    // returns, and it is abandoned, not released: the source fails at once and is never started.
    auto self = impl_;
    auto result = std::make_shared<Status>();
    auto watched = runWatched(
        d.watchAddress, true,
        [self, result, f = std::move(onFrame), e = std::move(onEnd)]() mutable {
          *result = self->beginStream(std::move(f), std::move(e));
        },
        [self] { self->abandonStream(); });
    if (!watched) return d.error(watched.error());
    if (*watched == Watch::Silent) {
      d.abandoned = true;
      d.lost = true;
      return fail(silentWhile(d.uri, "starting the acquisition"));
    }
    begun = *result;
    // A request that timed out inside Aravis may come back as another error ("No stream channel
    // found"): a camera that no longer answers is named as that.
    if (!begun && !answersGvcp(d.watchAddress)) {
      d.lost = true;
      return fail(silentWhile(d.uri, "starting the acquisition"));
    }
  }
  if (!begun) return begun;
  d.running = true;
  d.thread = std::thread([&d] { d.run(); });
  return {};
}

Status AravisSource::Impl::beginStream(FrameHandler handler, EndHandler ender) {
  refreshInfo();
  if (!unanswered.empty()) return stoppedAnswering();
  if (format == nullptr) return error("pixel format " + info.pixelFormat + " cannot be unpacked");
  int w = 0, h = 0;
  {
    std::lock_guard lock(infoMutex);
    w = info.width;
    h = info.height;
  }
  if (w <= 0 || h <= 0)
    return error("the camera reports an empty image " + std::to_string(w) + "x" + std::to_string(h));
  if (!pool || pool->width() != w || pool->height() != h) {
    if (pool) retiredPools.push_back(std::move(pool));
    pool = std::make_unique<FramePool>(options.poolSize, w, h);
  }
  received = 0;
  incomplete = 0;
  droppedTransport = 0;
  droppedPipeline = 0;
  idGapFrames = 0;
  failedDropped = 0;
  failedSeen = 0;
  draining = false;
  controlLost = false;
  lost = false;
  stopRequested = false;
  onFrame = std::move(handler);
  onEnd = std::move(ender);

  GError* err = nullptr;
  ArvStream* created = arv_camera_create_stream(camera, Impl::streamCallback, this, &err);
  if (created == nullptr)
    return error("cannot create the stream: " + (err != nullptr ? takeMessage(err) : std::string("unknown error")));
  if (ARV_IS_GV_STREAM(created)) {
    g_object_set(created, "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_AUTO, "packet-resend",
                 ARV_GV_STREAM_PACKET_RESEND_ALWAYS, nullptr);
  }
  guint payload = arv_camera_get_payload(camera, &err);
  if (err != nullptr || payload == 0) {
    g_object_unref(created);
    return error("cannot read the payload size: " + (err != nullptr ? takeMessage(err) : std::string("0 bytes")));
  }
  // Every buffer starts out holding the pattern that tells, in an incomplete frame, the bytes
  // that never arrived (ArrivedBytes); deliver() restores it before pushing a buffer back.
  payloadBytes = payload;
  const std::vector<uint8_t>& pattern = arrived.pattern(payload);
  for (std::size_t i = 0; i < aravis.streamBuffers; ++i) {
    ArvBuffer* buffer = arv_buffer_new_allocate(payload);
    std::size_t size = 0;
    if (auto* bytes = static_cast<uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, &size))); bytes != nullptr)
      std::memcpy(bytes, pattern.data(), payload);
    arv_stream_push_buffer(created, buffer);
  }
  {
    std::lock_guard lock(streamMutex);
    stream = created;
  }
  arv_camera_set_acquisition_mode(camera, ARV_ACQUISITION_MODE_CONTINUOUS, &err);
  g_clear_error(&err);
  arv_camera_start_acquisition(camera, &err);
  if (err != nullptr) {
    std::string why = takeMessage(err);
    std::lock_guard lock(streamMutex);
    g_clear_object(&stream);
    return error("cannot start acquisition: " + why);
  }
  return {};
}

void AravisSource::Impl::abandonStream() {
  lost = true;  // the connection is abandoned with the camera (~Impl)
  std::lock_guard lock(streamMutex);
  if (stream != nullptr) {
    arv_stream_stop_thread(stream, TRUE);  // finalising it would write to the silent camera
    stream = nullptr;
  }
}

void AravisSource::Impl::run() {
  using Clock = std::chrono::steady_clock;
  FrameIdUnwrapper ids(gv ? 16 : 64);
  auto lastFrame = Clock::now();
  bool first = true;
  TriggerMode mode;
  double fps = 0.0;
  {
    std::lock_guard lock(infoMutex);
    mode = trigger;
    fps = info.fps;
  }
  // Silence that means the camera is gone: lostAfterS, or ten frame periods for a slow camera.
  const double lostAfter = std::max(aravis.lostAfterS, fps > 0.0 ? 10.0 / fps : 0.0);
  Status why;
  auto quietSince = Clock::now();
  Clock::time_point drainStart{};
  while (!stopRequested.load()) {
    ArvBuffer* buffer = arv_stream_timeout_pop_buffer(stream, 100000);
    if (buffer == nullptr) {
      if (draining.load()) {
        if (drainStart == Clock::time_point{}) drainStart = Clock::now();
        if (std::chrono::duration<double>(Clock::now() - drainStart).count() > 2.0) break;
        // The camera has been stopped: a partial frame is failed by Aravis once its
        // frame-retention time (100 ms by default) passes; wait a little longer than that.
        if (std::chrono::duration<double>(Clock::now() - quietSince).count() > 0.35) break;
        continue;
      }
      double quiet = std::chrono::duration<double>(Clock::now() - lastFrame).count();
      // The first frame may take longer: the camera has just been told to start.
      double limit = lostAfter + (first ? 1.0 : 0.0);
      if (controlLost.load()) {
        why = fail(label + ": camera lost (the control channel stopped answering)");
        break;
      }
      if (mode == TriggerMode::FreeRun && quiet > limit) {
        why = fail(label + ": camera lost (no frame for " + formatNumber(std::round(quiet * 10) / 10) + " s)");
        break;
      }
      continue;
    }
    lastFrame = quietSince = Clock::now();
    first = false;
    if (draining.load()) {
      if (drainStart == Clock::time_point{}) drainStart = lastFrame;
      if (std::chrono::duration<double>(lastFrame - drainStart).count() > 2.0) {
        recycle(buffer);
        break;
      }
    }
    Status s = deliver(buffer, ids);
    (void)s;
  }
  // End notification before `running` drops: a caller polling running() must not see a lost
  // camera as a stream that simply ended.
  if (!why.ok()) lost = true;  // before onEnd: the caller's stop() must not talk to a dead camera
  if (!why.ok() && !stopRequested.load() && !draining.load() && onEnd) onEnd(why);
  running = false;
}

Status AravisSource::Impl::deliver(ArvBuffer* buffer, FrameIdUnwrapper& ids) {
  FrameStatus frameStatus = FrameStatus::Complete;
  ArvBufferStatus status = arv_buffer_get_status(buffer);
  BufferFate fate = fateOf(status, frameStatus);
  const uint64_t rawId = arv_buffer_get_frame_id(buffer);
  FrameIdUnwrapper::Step step;
  if (fate == BufferFate::Bad) {
    failedSeen += 1;
    if (!ids.started() && rawId == 0) {
      // A failed buffer on its first use whose leader was lost carries no id: nothing to place it by.
      failedDropped += 1;
      droppedTransport += 1;
      recycle(buffer);
      return {};
    }
    // Aravis stamps the id when the leader arrives; a failed buffer whose leader was lost keeps
    // the stale id of its last use. Such a frame takes the next slot instead.
    // Id 0 is what a never-stamped buffer holds (and no valid GigE Vision block id).
    step = rawId != 0 && (!ids.started() || ids.plausibleNext(rawId)) ? ids.next(rawId) : ids.assumeNext();
  } else {
    step = ids.next(rawId);
  }
  droppedTransport += step.gap;
  idGapFrames += step.gap;
  if (fate == BufferFate::Bad && !aravis.keepIncomplete) {
    failedDropped += 1;
    droppedTransport += 1;
    recycle(buffer);
    return {};
  }
  FrameRef frame = pool->acquire();
  if (!frame) {
    droppedPipeline += 1;
    recycle(buffer);
    return {};
  }
  const int w = pool->width(), h = pool->height();
  const PixelFormat* bufferFormat = format;
  frame->info.missingLines = 0;
  frame->info.missingRows = MissingRows{};
  if (fate == BufferFate::Deliver) {
    // Aravis answers geometry questions only for buffers that arrived whole (it asserts
    // arv_buffer_part_is_image, which requires status SUCCESS).
    ArvBufferPayloadType payload = arv_buffer_get_payload_type(buffer);
    bool hasImage =
        arv_buffer_get_n_parts(buffer) > 0 &&
        arv_buffer_get_part_data_type(buffer, 0) == ARV_BUFFER_PART_DATA_TYPE_2D_IMAGE &&
        (payload == ARV_BUFFER_PAYLOAD_TYPE_IMAGE || payload == ARV_BUFFER_PAYLOAD_TYPE_EXTENDED_CHUNK_DATA ||
         payload == ARV_BUFFER_PAYLOAD_TYPE_MULTIPART);
    size_t size = 0;
    const uint8_t* data = nullptr;
    int bw = 0, bh = 0;
    if (hasImage) {
      data = static_cast<const uint8_t*>(arv_buffer_get_image_data(buffer, &size));
      bw = arv_buffer_get_image_width(buffer);
      bh = arv_buffer_get_image_height(buffer);
      if (const PixelFormat* f =
              findPixelFormatByPfnc(static_cast<uint32_t>(arv_buffer_get_image_pixel_format(buffer))))
        bufferFormat = f;
    }
    if (data == nullptr || bw != w || bh != h) {
      // A geometry change mid-stream cannot fit the pool: the bytes cannot be placed.
      frame->image.setTo(0);
      frameStatus = FrameStatus::Corrupt;
      bufferFormat = format;
    } else {
      gint xPad = 0, yPad = 0;
      arv_buffer_get_image_padding(buffer, &xPad, &yPad);
      std::size_t stride = xPad > 0 && !bufferFormat->continuousRows() ? bufferFormat->minRowBytes(w) + xPad : 0;
      auto unpacked = unpackFrame(*bufferFormat, data, size, w, h, stride, frame->image);
      if (!unpacked.ok()) {
        frame->image.setTo(0);
        frameStatus = FrameStatus::Corrupt;
      } else if (!unpacked->complete) {
        frameStatus = FrameStatus::Incomplete;
        frame->info.missingLines = static_cast<uint32_t>(h - unpacked->rows);
        for (int y = unpacked->rows; y < h; ++y) frame->info.missingRows.add(y);
      }
    }
  } else {
    // Missing packets (or a lost leader, which leaves no geometry at all): the frame is what was
    // configured when the stream started, and every packet that did arrive is in its place in the
    // buffer. The bytes still holding the pre-fill pattern are the ones lost.
    const auto* data = static_cast<const uint8_t*>(arv_buffer_get_data(buffer, nullptr));
    auto unpacked = data != nullptr ? unpackFrame(*bufferFormat, data, payloadBytes, w, h, 0, frame->image)
                                    : Result<UnpackResult>(fail("no data"));
    if (!unpacked.ok()) {
      frame->image.setTo(0);
      frame->info.missingLines = static_cast<uint32_t>(h);
      for (int y = 0; y < h; ++y) frame->info.missingRows.add(y);
    } else {
      ArrivedBytes::applyMissing(arrived.missing(data, payloadBytes), *bufferFormat, frame->image, frame->info);
    }
  }
  FrameInfo& fi = frame->info;
  fi.frameId = step.id;
  fi.deviceTimestampNs = static_cast<int64_t>(arv_buffer_get_timestamp(buffer));
  guint64 system = arv_buffer_get_system_timestamp(buffer);
  fi.hostTimestampNs = system != 0 ? static_cast<int64_t>(system) : hostTimeNs();
  fi.exposureUs = exposureUs.load();
  fi.gainDb = gainDb.load();
  fi.bitDepth = aravis.dataBitDepth != 0 && bufferFormat->bitDepth == 16 ? aravis.dataBitDepth : bufferFormat->bitDepth;
  fi.status = frameStatus;
  recycle(buffer);
  received += 1;
  if (frameStatus != FrameStatus::Complete) incomplete += 1;
  if (onFrame) onFrame(std::move(frame));
  return {};
}

void AravisSource::stop() {
  if (!impl_) return;
  Impl& d = *impl_;
  if (d.abandoned.load()) return;  // its start is still Aravis's, and the camera is not asked again
  if (!d.thread.joinable() && d.stream == nullptr) return;
  GError* err = nullptr;
  // The thread ended by itself, or is ending because the camera was lost.
  const bool lost = d.lost.load() || !d.running.load();
  if (!lost) {
    d.draining = true;
    arv_camera_stop_acquisition(d.camera, &err);
    g_clear_error(&err);
  }
  if (d.thread.joinable()) d.thread.join();
  d.stopRequested = true;
  // A lost camera is not told to stop: every command would wait out the GVCP timeouts.
  {
    std::lock_guard lock(d.streamMutex);
    if (d.stream != nullptr) {
      d.lastTransport = d.readTransport();
      if (d.lost.load()) {
        // Finalising a GigE stream closes its channel on the camera (a register write that a
        // camera that is gone answers only after 5 × 500 ms of GVCP retries). Stop its receive
        // thread and abandon the object with the camera's connection instead.
        arv_stream_stop_thread(d.stream, TRUE);
        d.stream = nullptr;
      } else {
        g_clear_object(&d.stream);
      }
    }
  }
  d.running = false;
  d.onFrame = nullptr;
  d.onEnd = nullptr;
}

bool AravisSource::running() const { return impl_->running.load(); }

SourceStats AravisSource::stats() const {
  const Impl& d = *impl_;
  SourceStats s;
  s.received = d.received.load();
  s.incomplete = d.incomplete.load();
  s.droppedTransport = d.droppedTransport.load();
  s.droppedPipeline = d.droppedPipeline.load();
  AravisTransportStats t = transportStats();
  s.underruns = t.underruns;
  s.resentPackets = t.resentPackets;
  return s;
}

AravisTransportStats AravisSource::transportStats() const {
  AravisTransportStats t;
  {
    std::lock_guard lock(impl_->streamMutex);
    t = impl_->readTransport();
  }
  t.idGapFrames = impl_->idGapFrames.load();
  t.failedBuffersDropped = impl_->failedDropped.load();
  t.failedBuffersSeen = impl_->failedSeen.load();
  return t;
}

unsigned AravisSource::packetSize() const {
  if (!impl_->gv || impl_->camera == nullptr) return 0;
  return arv_camera_gv_get_packet_size(impl_->camera, nullptr);
}

std::string AravisSource::priorityNote() const {
  std::lock_guard lock(impl_->infoMutex);
  return impl_->priorityNote;
}

}  // namespace flame::capture
