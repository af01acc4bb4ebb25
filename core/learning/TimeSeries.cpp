// TimeSeries: strict CSV parsing (file:line errors) and round-trip-exact CSV writing.
#include "core/learning/TimeSeries.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "capture/FileIo.h"
#include "capture/OutputPolicy.h"

namespace flame::learning {

namespace {

std::vector<std::string> splitLine(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  for (char c : line) {
    if (c == ',') {
      cells.push_back(cell);
      cell.clear();
    } else {
      cell.push_back(c);
    }
  }
  cells.push_back(cell);
  for (auto& s : cells) {
    const auto b = s.find_first_not_of(" \t");
    const auto e = s.find_last_not_of(" \t");
    s = b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
  }
  return cells;
}

bool parseNumber(const std::string& s, double& v) {
  if (s.empty()) return false;
  const char* begin = s.data();
  if (*begin == '+') ++begin;
  const auto r = std::from_chars(begin, s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

}  // namespace

Result<TimeSeries> TimeSeries::parseCsv(const std::string& text, const std::string& origin,
                                        const std::vector<std::string>& skip) {
  std::istringstream in(text);
  std::string line;
  int lineNo = 0;
  std::vector<std::string> header;
  std::vector<int> keep;
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    ++lineNo;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) {
      if (header.empty()) continue;
      // A blank line is only tolerated at the end of the file.
      std::string rest, l2;
      while (std::getline(in, l2)) rest += l2;
      if (rest.find_first_not_of(" \t\r") != std::string::npos)
        return fail(origin + ":" + std::to_string(lineNo) + ": empty line inside the data");
      break;
    }
    auto cells = splitLine(line);
    if (header.empty()) {
      std::set<std::string> seen;
      for (size_t i = 0; i < cells.size(); ++i) {
        if (cells[i].empty())
          return fail(origin + ":" + std::to_string(lineNo) + ": header column " + std::to_string(i + 1) +
                      " has no name");
        double dummy;
        if (parseNumber(cells[i], dummy))
          return fail(origin + ":" + std::to_string(lineNo) +
                      ": the first line must be a header of column names, found the number '" + cells[i] + "'");
        if (!seen.insert(cells[i]).second)
          return fail(origin + ":" + std::to_string(lineNo) + ": duplicate column name '" + cells[i] + "'");
        if (std::find(skip.begin(), skip.end(), cells[i]) == skip.end()) keep.push_back(static_cast<int>(i));
      }
      header = std::move(cells);
      if (keep.empty()) return fail(origin + ":" + std::to_string(lineNo) + ": no data columns");
      continue;
    }
    if (cells.size() != header.size())
      return fail(origin + ":" + std::to_string(lineNo) + ": " + std::to_string(cells.size()) +
                  " fields, the header has " + std::to_string(header.size()));
    std::vector<double> row;
    row.reserve(keep.size());
    for (int c : keep) {
      double v = 0.0;
      const std::string& cell = cells[static_cast<size_t>(c)];
      if (!parseNumber(cell, v))
        return fail(origin + ":" + std::to_string(lineNo) + ": column '" + header[static_cast<size_t>(c)] + "': '" +
                    cell + "' is not a number");
      if (!std::isfinite(v))
        return fail(origin + ":" + std::to_string(lineNo) + ": column '" + header[static_cast<size_t>(c)] +
                    "' is not finite");
      row.push_back(v);
    }
    rows.push_back(std::move(row));
  }
  if (header.empty()) return fail(origin + ": empty file (expected a header row and data rows)");
  if (rows.size() < 2)
    return fail(origin + ": " + std::to_string(rows.size()) + " data row" + (rows.size() == 1 ? "" : "s") +
                ", a time series needs at least 2");
  TimeSeries ts;
  for (int c : keep) ts.columns.push_back(header[static_cast<size_t>(c)]);
  ts.values.resize(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(keep.size()));
  for (size_t r = 0; r < rows.size(); ++r)
    for (size_t c = 0; c < keep.size(); ++c)
      ts.values(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = rows[r][c];
  return ts;
}

Result<TimeSeries> TimeSeries::readCsv(const std::string& path, const std::vector<std::string>& skip) {
  auto text = capture::readBoundedFile(path, kMaxFileBytes);
  if (!text) return std::move(text).takeError();
  return parseCsv(*text, path, skip);
}

Status TimeSeries::writeCsv(const std::string& path) const {
  if (static_cast<Eigen::Index>(columns.size()) != values.cols())
    return fail(path + ": " + std::to_string(columns.size()) + " column names for " + std::to_string(values.cols()) +
                " columns");
  std::ostringstream out;
  for (size_t c = 0; c < columns.size(); ++c) out << (c ? "," : "") << columns[c];
  out << "\n";
  char buf[32];
  for (Eigen::Index r = 0; r < values.rows(); ++r) {
    for (Eigen::Index c = 0; c < values.cols(); ++c) {
      if (c) out << ",";
      const double v = values(r, c);
      if (std::isfinite(v)) {
        // %.17g round-trips every double.
        std::snprintf(buf, sizeof buf, "%.17g", v);
        out << buf;
      }
    }
    out << "\n";
  }
  FLAME_TRY(capture::checkReplaceable(path, capture::OutputKind::CsvFile));  // replaces only a CSV file
  return capture::writeFileAtomic(path, out.str());
}

TimeSeries TimeSeries::rows(int begin, int count) const {
  TimeSeries out;
  out.columns = columns;
  out.values = values.middleRows(begin, count);
  return out;
}

}  // namespace flame::learning
