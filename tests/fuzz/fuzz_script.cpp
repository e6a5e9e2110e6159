// libFuzzer target: editor scripts (`cagewarp MESH --script FILE`) through the parser that validates the
// whole script before the editor runs it (app/script.cpp).
#include "app/script.h"
#include "tests/fuzz/fuzz_harness.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return cw::fuzz::expect_result_or_error([&] {
    cw::app::parse_script_text(std::string(reinterpret_cast<const char*>(data), size), "fuzz.script");
  });
}
