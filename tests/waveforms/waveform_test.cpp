#include "waveforms/waveform.h"

#include <catch2/catch.hpp>

using namespace upsim;
using namespace upsim::waveforms;

TEST_CASE("TypeName names every waveform type") {
  CHECK(TypeName(ChirpSpec{}) == "chirp");
  CHECK(TypeName(SamplesSpec{}) == "samples");
}
