#include "maskslam/io/text_records.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <system_error>

#include "maskslam/error.hpp"
#include "maskslam/io/trajectory_io.hpp"

namespace maskslam::detail {
namespace {

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

std::string_view trim(std::string_view text) {
  while (!text.empty() && is_blank(text.front())) text.remove_prefix(1);
  while (!text.empty() && is_blank(text.back())) text.remove_suffix(1);
  return text;
}

// Field text for a message: binary garbage would make the message itself unreadable.
std::string printable(std::string_view field) {
  constexpr std::size_t kMaxShown = 40;
  std::string shown;
  for (char c : field.substr(0, kMaxShown)) {
    const auto u = static_cast<unsigned char>(c);
    shown += (u >= 0x20 && u < 0x7f) ? c : '?';
  }
  if (field.size() > kMaxShown) shown += "...";
  return shown;
}

[[noreturn]] void fail_number(std::string_view field, const std::string& source, int line, const char* what,
                              const char* problem) {
  throw InputError(std::string(what) + " '" + printable(field) + "' " + problem, source, line);
}

}  // namespace

std::vector<TextRecord> read_records(std::istream& in, const std::string& source, FieldSeparator separator) {
  std::vector<TextRecord> records;
  std::string text;
  int line = 0;
  while (std::getline(in, text)) {
    ++line;
    const std::string_view content = trim(text);
    if (content.empty() || content.front() == '#') continue;
    TextRecord record;
    record.line = line;
    if (separator == FieldSeparator::kComma) {
      std::size_t start = 0;
      while (true) {
        const std::size_t comma = content.find(',', start);
        record.fields.emplace_back(trim(content.substr(start, comma - start)));
        if (comma == std::string_view::npos) break;
        start = comma + 1;
      }
    } else {
      std::size_t i = 0;
      while (i < content.size()) {
        while (i < content.size() && is_blank(content[i])) ++i;
        const std::size_t start = i;
        while (i < content.size() && !is_blank(content[i])) ++i;
        if (i > start) record.fields.emplace_back(content.substr(start, i - start));
      }
    }
    records.push_back(std::move(record));
  }
  if (in.bad()) throw InputError("read error", source);
  return records;
}

void require_field_count(const TextRecord& record, std::size_t count, const std::string& source,
                         const char* what, bool at_least) {
  const std::size_t n = record.fields.size();
  if (n == count || (at_least && n > count)) return;
  throw InputError(std::string(what) + ": expected " + (at_least ? "at least " : "") + std::to_string(count) +
                       " fields, found " + std::to_string(n),
                   source, record.line);
}

double parse_double(std::string_view field, const std::string& source, int line, const char* what) {
  std::string_view digits = field;
  // from_chars rejects a leading '+', which some writers emit.
  if (!digits.empty() && digits.front() == '+') digits.remove_prefix(1);
  double value = 0.0;
  const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
  if (error == std::errc::result_out_of_range) fail_number(field, source, line, what, "is out of range");
  if (error != std::errc() || end != digits.data() + digits.size() || digits.empty()) {
    fail_number(field, source, line, what, "is not a number");
  }
  if (!std::isfinite(value)) fail_number(field, source, line, what, "is not finite");
  return value;
}

std::int64_t parse_int64(std::string_view field, const std::string& source, int line, const char* what) {
  std::int64_t value = 0;
  const auto [end, error] = std::from_chars(field.data(), field.data() + field.size(), value);
  if (error == std::errc::result_out_of_range) fail_number(field, source, line, what, "is out of range");
  if (error != std::errc() || end != field.data() + field.size() || field.empty()) {
    fail_number(field, source, line, what, "is not an integer");
  }
  return value;
}

void require_increasing(double previous, double current, const std::string& source, int line) {
  if (current > previous) return;
  throw InputError("timestamp " + exact_decimal(current) + " does not increase (previous " +
                       exact_decimal(previous) + ")",
                   source, line);
}

Eigen::Quaterniond checked_unit_quaternion(double w, double x, double y, double z, const std::string& source,
                                           int line) {
  const Eigen::Quaterniond q(w, x, y, z);
  const double norm = q.norm();
  if (!(std::abs(norm - 1.0) <= kUnitTolerance)) {
    throw InputError("quaternion norm " + exact_decimal(norm) + " is not 1", source, line);
  }
  return q.normalized();
}

Eigen::Matrix3d checked_rotation(const Eigen::Matrix3d& R, const std::string& source, int line) {
  const double orthonormality = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!(orthonormality <= kUnitTolerance) || !(R.determinant() > 0)) {
    throw InputError("rotation block is not a rotation (|R^T R - I| = " + exact_decimal(orthonormality) +
                         ", det = " + exact_decimal(R.determinant()) + ")",
                     source, line);
  }
  return R;
}

std::string exact_decimal(double value) {
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

std::ifstream open_input(const std::string& path) {
  std::error_code ignored;
  // A directory opens as an ifstream on Linux and only fails at the first read.
  if (std::filesystem::is_directory(path, ignored)) throw InputError("is a directory, expected a file", path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot open for reading", path);
  return in;
}

std::ofstream open_output(const std::string& path) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw InputError("cannot open for writing", path);
  return out;
}

void finish_output(std::ostream& out, const std::string& path) {
  out.flush();
  if (!out) throw InputError("write failed", path);
}

}  // namespace maskslam::detail
