// Durable file writes shared by every writer: whole-file atomic replace, fsync of files and folders.
#pragma once

#include <cstddef>
#include <string>

#include "capture/Result.h"

namespace flame::capture {

/// "disk full (…)", "file too large (…)" or strerror(err): the wording every writer uses.
std::string errnoText(int err);

/// Writes `content` to `path + ".tmp"`, fsyncs it, renames it over `path` and fsyncs the folder:
/// a reader, or whoever looks after a kill -9 or a power cut, sees the old file or the new one,
/// never half of one. A failure removes the temporary and names the file.
Status writeFileAtomic(const std::string& path, const std::string& content);

/// Writes all `size` bytes to `fd` (retrying EINTR and short writes). A failure — ENOSPC, EFBIG
/// under a file-size limit, EIO, or a write that makes no progress — names `path`:
/// "P: write failed: disk full (no space left on device)".
Status writeAll(int fd, const void* data, std::size_t size, const std::string& path);

/// Creates `path` (which must not exist) holding exactly `size` bytes, or fails naming it and
/// leaves no file: every write and the close are checked, so a full disk never leaves a short or
/// empty file behind a success. Not fsynced: commitDurably() does that for the folder it lies in.
Status writeNewFile(const std::string& path, const void* data, std::size_t size);

/// fsync of a file or a folder that is already written (a folder: its entries are durable).
Status syncPath(const std::string& path);

/// Makes everything in `tmp` (a file, or a folder and the files directly in it) durable, then
/// renames it to `target` and fsyncs the parent folder. `target` must not exist.
Status commitDurably(const std::string& tmp, const std::string& target);

/// commitDurably() over an existing `target` of the same kind (a file or a folder): the old one is
/// moved aside and removed only once `tmp` is durable under its name; on a failure it is put back,
/// so a failed export never costs the user the previous one.
Status replaceDurably(const std::string& tmp, const std::string& target);

/// Reads a whole regular file of at most `maxBytes` bytes: a folder, a FIFO, a device (/dev/zero)
/// or a socket is refused without being read (it is opened non-blocking, so a FIFO never hangs),
/// and a larger file is refused before it is read, naming the file, its size and the limit. Every
/// text reader (JSON, CSV, LUT) and the PNG reader go through this, so none reads forever or without bound.
Result<std::string> readBoundedFile(const std::string& path, std::size_t maxBytes);

/// A path written inside `file` under `key` (model.json's source.dark, …), as the path to open: a
/// relative one is resolved against the folder holding `file`, never against the current folder.
/// A path that leads outside that folder — absolute, through "..", or through a symbolic link — is
/// refused with one line naming the file and the key ("M.flmodel/model.json: source.dark:
/// /etc/x lies outside M.flmodel; pass --dark to use it"), `option` naming how the user can give
/// the path themselves. An empty value stays empty (nothing named).
Result<std::string> pathInFile(const std::string& file, const std::string& key, const std::string& value,
                               const std::string& option);

}  // namespace flame::capture
