#include "waveforms/samples.h"

#include <catch2/catch.hpp>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

using namespace upsim::waveforms;

namespace {

std::string WriteFile(const std::string& name, const std::string& text) {
  const std::string path = std::string(UPSIM_BINARY_DIR) + "/waveforms_samples_test_" + name;
  std::ofstream(path) << text;
  return path;
}

}  // namespace

TEST_CASE("ReadSamplesText reads one sample per line with comments and blanks", "[samples]") {
  const std::string path =
      WriteFile("good.txt", "# my design\n0.5\n  -1.25e-3  \n\n1 # trailing comment\r\n\t2E+1\n-0\n");
  std::vector<double> x{99.0};
  std::string error;
  REQUIRE(ReadSamplesText(path, &x, &error));
  REQUIRE(x.size() == 5u);
  CHECK(x[0] == 0.5);
  CHECK(x[1] == -1.25e-3);
  CHECK(x[2] == 1.0);
  CHECK(x[3] == 20.0);
  CHECK(x[4] == 0.0);
  std::remove(path.c_str());
}

TEST_CASE("ReadSamplesText names the line of a bad value", "[samples]") {
  struct Case {
    const char* name;
    const char* text;
    const char* expect;  // substring of the error
  };
  const Case cases[] = {
      {"word.txt", "0.1\n0.2\nabc\n", ":3: 'abc' is not a number"},
      {"two.txt", "# c\n0.1 0.2\n", ":2: '0.1 0.2' is not a number"},
      {"trail.txt", "1\n2\n3x\n", ":3: '3x' is not a number"},
      {"nan.txt", "1\nnan\n", ":2: 'nan' is not a finite number"},
      {"inf.txt", "1\n-inf\n", ":2: '-inf' is not a finite number"},
      {"huge.txt", "1e999\n", ":1: '1e999' is not a finite number"},
      {"empty.txt", "# nothing\n\n", "no samples"},
  };
  for (const Case& c : cases) {
    const std::string path = WriteFile(c.name, c.text);
    std::vector<double> x{1.0};
    std::string error;
    INFO(c.name);
    CHECK_FALSE(ReadSamplesText(path, &x, &error));
    CHECK(x.empty());
    CHECK(error.find(c.expect) != std::string::npos);
    CHECK(error.find(path) == 0);
    std::remove(path.c_str());
  }
  std::vector<double> x;
  std::string error;
  CHECK_FALSE(ReadSamplesText("/nonexistent/dir/wave.txt", &x, &error));
  CHECK(error.find("cannot open") != std::string::npos);
  CHECK_FALSE(ReadSamplesText("/nonexistent/dir/wave.txt", &x, nullptr));  // null error is allowed
}
