#include "maskslam/io/yaml_text.hpp"

#include <sstream>
#include <string_view>

#include "maskslam/error.hpp"
#include "maskslam/io/text_records.hpp"

namespace maskslam::detail {
namespace {

// OpenCV 4.6's YAML parser loops forever on some text after a document marker with trailing content
// ("----,\nx  -\n "), found by fuzz/fuzz_text_parsers.cpp. Settings files never need either construct,
// nor the control characters YAML forbids (OpenCV also stops reading at a NUL), so they are refused here.
void screen_yaml(const std::string& yaml, const std::string& source) {
  int line = 1;
  std::size_t line_start = 0;
  for (std::size_t i = 0; i <= yaml.size(); ++i) {
    if (i == yaml.size() || yaml[i] == '\n') {
      std::string_view text(yaml.data() + line_start, i - line_start);
      if (text.rfind("---", 0) == 0 || text.rfind("...", 0) == 0) {
        const auto rest = text.substr(3).find_first_not_of(" \t\r");
        if (rest != std::string_view::npos) throw InputError("document marker followed by text", source, line);
      }
      ++line;
      line_start = i + 1;
      continue;
    }
    const auto c = static_cast<unsigned char>(yaml[i]);
    if ((c < 0x20 && c != '\t' && c != '\r') || c == 0x7f) {
      throw InputError("control character " + std::to_string(c) + " in YAML", source, line);
    }
  }
}

}  // namespace

cv::FileStorage open_yaml(const std::string& yaml, const std::string& source) {
  screen_yaml(yaml, source);
  const bool has_directive = yaml.rfind("%YAML", 0) == 0;
  cv::FileStorage storage;
  try {
    storage.open(has_directive ? yaml : "%YAML:1.0\n" + yaml,
                 cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  } catch (const cv::Exception& e) {
    throw InputError("not readable YAML: " + e.err, source);
  }
  if (!storage.isOpened()) throw InputError("not readable YAML", source);
  if (!storage.root().isMap()) throw InputError("YAML top level is not a map of keys", source);
  return storage;
}

std::optional<double> yaml_number(const cv::FileNode& node) {
  if (node.isInt()) return static_cast<double>(static_cast<int>(node));
  if (node.isReal()) return static_cast<double>(node);
  return std::nullopt;
}

std::string read_text_file(const std::string& path) {
  auto in = open_input(path);
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw InputError("read error", path);
  return text.str();
}

}  // namespace maskslam::detail
