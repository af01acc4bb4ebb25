// TimeSeries: a named multivariate series (T × n) with a validating CSV reader and a writer.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "capture/Result.h"

namespace flame::learning {

/// One row per time step, one column per dimension; the CSV form has a header row of column names.
/// Empty cells are read as NaN only where allowed (predictions' first K rows); the reader rejects
/// them otherwise.
struct TimeSeries {
  std::vector<std::string> columns;
  Eigen::MatrixXd values;  ///< T × n

  /// Reads a CSV file (comma-separated, header row, ≥ 2 data rows). Columns named in `skip` (e.g.
  /// "frame_id") are dropped. Errors name the file and the line: ragged rows, non-numbers,
  /// non-finite values, empty files, a header without rows, duplicate column names.
  /// The file is read through capture::readBoundedFile: a device, a FIFO or a folder is refused,
  /// and so is a file above kMaxFileBytes (a million rows of 27 columns take about 450 MB).
  static Result<TimeSeries> readCsv(const std::string& path, const std::vector<std::string>& skip = {});
  static constexpr std::size_t kMaxFileBytes = std::size_t{1} << 30;
  /// The same from CSV text; `origin` names it in errors (fuzzable).
  static Result<TimeSeries> parseCsv(const std::string& text, const std::string& origin,
                                     const std::vector<std::string>& skip = {});
  /// Writes header + rows; NaN cells are written empty (a row of NaN becomes a row of empty cells).
  /// An existing `path` is replaced only when it is a CSV file.
  Status writeCsv(const std::string& path) const;

  /// Rows [begin, begin + count).
  TimeSeries rows(int begin, int count) const;
};

}  // namespace flame::learning
