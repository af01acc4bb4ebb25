// What a writer may replace: an output of its own kind that is not one of its inputs, never anything else.
#pragma once

#include <string>
#include <vector>

#include "capture/Result.h"

namespace flame::capture {

/// The kinds of thing Flame Studio writes. Each has a marker that says a thing on disk is one.
enum class OutputKind {
  Recording,    ///< a .flrec folder: recording.json (with format_version) and frames.* files only (and a
                ///< fixture's fixture.json and truth.jsonl)
  Model,        ///< a .flmodel folder: model.json with "format": "flame-model", and .json/.tif/.csv files
  Dark,         ///< a .fldark file: a TIFF (or BigTIFF) file
  Video,        ///< an MP4/MOV file: an "ftyp" box at byte 4
  ImageFolder,  ///< a folder of exported frames: frame_*.png files (and the display.json beside them) only
  JsonFile,     ///< a selection, a learned process, a report: a regular file holding one JSON value (over
                ///< 16 MiB: one that opens with '{' or '[' and holds no NUL)
  CsvFile,      ///< parameters or predictions: a regular text file whose first line has a comma
  PlotFolder,   ///< evaluate's plots: a folder of *.png files only
};

/// "a recording", "a model folder", …: the words for a kind in messages.
const char* outputKindName(OutputKind kind);

/// What is at `path`, in words, for a message: "nothing", "an empty folder", "a recording",
/// "a folder holding notes.txt and 2 more", "a file of 12 bytes", …
std::string describePath(const std::string& path);

/// True when `path` is a thing of `kind` (its marker checks out); an empty folder and an empty
/// regular file count as any kind, since replacing them loses nothing.
bool isOutputOfKind(const std::string& path, OutputKind kind);

/// True when `path` does not exist (a dangling symbolic link counts as existing).
bool outputIsFresh(const std::string& path);

/// The checks every writer makes before it writes `out`, whatever overwriting was asked for:
///  - `out` is not one of `inputs`, does not lie inside one, and holds none of them;
///  - when `out` exists, it is a thing of `kind` (so replacing it can only lose an output of the
///    same kind, which the caller's overwrite permission covers).
/// The error names `out` and what was found there ("OUT: is a folder holding notes.txt and 1 more,
/// not a recording; it was not replaced"). Existence without permission to overwrite is the
/// caller's check (outputIsFresh), since the words for that permission belong to the front end.
Status checkReplaceable(const std::string& out, OutputKind kind, const std::vector<std::string>& inputs = {});

}  // namespace flame::capture
