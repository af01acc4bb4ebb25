// AravisFeatures: a GenICam node map read into capture::Feature, and one feature written by name.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "capture/Features.h"

typedef struct _ArvDevice ArvDevice;
typedef struct _GError GError;

namespace flame::capture {

/// Every implemented feature under the GenICam "Root" category, depth first (each category before
/// its features; a category reached twice is listed once). `origin` prefixes errors.
Result<std::vector<Feature>> readGenicamFeatures(ArvDevice* device, const std::string& origin);

/// One feature as readGenicamFeatures() lists it (category ""), or an Error naming it.
Result<Feature> readGenicamFeature(ArvDevice* device, std::string_view name, const std::string& origin);

/// The message of an Aravis error ("unknown error" for none), and the error cleared: the one way the
/// Aravis backend turns a GError into our text.
std::string takeMessage(GError*& error);

/// Checks `value` against the feature (checkFeatureValue), writes it through its typed setter
/// (a command executes), and returns the feature read back.
Result<Feature> writeGenicamFeature(ArvDevice* device, std::string_view name, std::string_view value,
                                    const std::string& origin);

}  // namespace flame::capture
