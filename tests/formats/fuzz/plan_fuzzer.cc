// libFuzzer entry point of the plan.json reader: any bytes give a plan or a
// PlanFileError (capsule::InputError), never a crash, a hang or a sanitizer report. A
// plan that reads is written back and read again to the same text.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "capsule/formats/plan.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const capsule::formats::Plan plan = capsule::formats::PlanFromJsonText(text, "fuzz");
    const std::string written = capsule::formats::PlanToJsonText(plan);
    const std::string again = capsule::formats::PlanToJsonText(capsule::formats::PlanFromJsonText(written, "fuzz"));
    if (again != written) std::abort();  // a plan must survive its own round trip
  } catch (const capsule::formats::PlanFileError&) {
  }
  return 0;
}
