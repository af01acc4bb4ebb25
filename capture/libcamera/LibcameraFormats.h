// LibcameraFormats: pure conversions between libcamera's pixel formats and controls and Flame Studio's.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "capture/formats/PixelFormat.h"

namespace flame::capture {

/// The unpacker layout of a libcamera format, by its toString() name ("R12", "R10_CSI2P",
/// "SRGGB12_CSI2P", …): R8/Sxxxx8 → GREY, R10/Sxxxx10 → Y10 (16-bit LE), R12/Sxxxx12 → Y12,
/// Sxxxx16 → Y16, *10_CSI2P → Y10P (MIPI RAW10), *12_CSI2P → Y12P (MIPI RAW12). Bayer data is kept
/// as the mosaic it is. nullptr for anything else (YUV, RGB, IPU3 packing).
const PixelFormat* libcameraLayout(std::string_view name);

/// True for the Sxxxx Bayer formats.
bool isBayerFormat(std::string_view name);

/// The format to ask for among those a camera offers: 12 bits first (then 16, 10, 8), monochrome
/// before Bayer, unpacked before packed. Empty when none has a layout.
std::string preferredLibcameraFormat(const std::vector<std::string>& offered);

/// libcamera's AnalogueGain is a linear factor (1.0 = unity); the studio speaks dB.
double linearGainToDb(double linear);
double dbToLinearGain(double db);

}  // namespace flame::capture
