// test_point: the environment-driven pause of formats/test_point.hpp.
#include "formats/test_point.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

namespace jamlines {
namespace {

struct Config {
  std::string prefix, file;
  long pause_us = 0;
  bool active = false;
  Config() {
    const char* p = std::getenv("JAMLINES_TEST_PAUSE");
    const char* f = std::getenv("JAMLINES_TEST_POINT_FILE");
    if (f != nullptr) file = f;
    if (p != nullptr) {
      const std::string s = p;
      const std::size_t colon = s.rfind(':');
      prefix = s.substr(0, colon);
      if (colon != std::string::npos) pause_us = std::strtol(s.c_str() + colon + 1, nullptr, 10);
    }
    active = p != nullptr || f != nullptr;
  }
};

/// The note in place of the previous one, padded to one fixed size: one pwrite, so that a
/// kill leaves the one or the other whole.
void note(const std::string& file, const std::string& text) {
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT, 0644);
  if (fd < 0) return;
  std::string line = text;
  line.resize(96, ' ');
  if (::pwrite(fd, line.data(), line.size(), 0) < 0) {
  }  // a test aid: a failed note only makes the test's table vaguer
  ::close(fd);
}

}  // namespace

void test_point(const char* name) {
  static const Config c;
  if (!c.active) return;
  const bool pause = c.pause_us > 0 && std::strncmp(name, c.prefix.c_str(), c.prefix.size()) == 0;
  if (!c.file.empty() && (pause || c.prefix.empty())) note(c.file, std::string("in ") + name + "\n");
  if (pause) std::this_thread::sleep_for(std::chrono::microseconds(c.pause_us));
  if (!c.file.empty() && pause) note(c.file, std::string("after ") + name + "\n");
}

}  // namespace jamlines
