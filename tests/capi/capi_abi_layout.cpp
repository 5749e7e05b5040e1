// The C API's layout (ABI): every field of the C structs with its offset and
// size, generated from the field lists (kneectl.h, kneectl_fields.hpp) and
// held to tests/data/capi_abi_layout.txt. A field moved, resized or inserted
// mid-struct changes a line: that is an ABI change (append fields only, bump
// KNEECTL_API_VERSION, then regenerate the file with --print). kneectl_c.cpp
// asserts each struct's size at compile time, for the firmware's compiler too.
//
//   capi_abi_layout EXPECTED.txt   exit 0 when equal, else 1 naming the first difference
//   capi_abi_layout --print        the layout, to regenerate EXPECTED.txt
#include <cstddef>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "kneectl/kneectl.h"
#include "kneectl/kneectl_fields.hpp"

namespace {

void line(std::ostringstream& out, const char* name, std::size_t offset, std::size_t size) {
  out << name << ' ' << offset << ' ' << size << '\n';
}

std::string layout() {
  std::ostringstream out;
#define KNEECTL_PARAM(c, cpp) line(out, "kneectl_params." #c, offsetof(kneectl_params, c), sizeof(kneectl_params{}.c));
#define KNEECTL_SAFETY(type, name) \
  line(out, "kneectl_params.safety." #name, offsetof(kneectl_params, safety.name), sizeof(type));
#define KNEECTL_OPTION(c, cpp) \
  line(out, "kneectl_options." #c, offsetof(kneectl_options, c), sizeof(kneectl_options{}.c));
#define KNEECTL_OPTION_X KNEECTL_OPTION
#define KNEECTL_SAMPLE(name) \
  line(out, "kneectl_sample." #name, offsetof(kneectl_sample, name), sizeof(kneectl_sample{}.name));
#define KNEECTL_COMMAND(name) \
  line(out, "kneectl_command." #name, offsetof(kneectl_command, name), sizeof(kneectl_command{}.name));
  line(out, "kneectl_params", 0, sizeof(kneectl_params));
  KNEECTL_PARAM(struct_size, struct_size)
  KNEECTL_PARAMS_FIELDS(KNEECTL_PARAM)
  KNEECTL_SAFETY_PARAMS_FIELDS(KNEECTL_SAFETY)
  line(out, "kneectl_options", 0, sizeof(kneectl_options));
  KNEECTL_OPTION(struct_size, struct_size)
  KNEECTL_OPTIONS_FIELDS(KNEECTL_OPTION)
  line(out, "kneectl_sample", 0, sizeof(kneectl_sample));
  KNEECTL_SAMPLE_FIELDS(KNEECTL_SAMPLE)
  line(out, "kneectl_command", 0, sizeof(kneectl_command));
  KNEECTL_COMMAND_FIELDS(KNEECTL_COMMAND)
  line(out, "kneectl_controller", 0, sizeof(kneectl_controller));
  line(out, "kneectl_controller.storage", offsetof(kneectl_controller, storage), sizeof(kneectl_controller{}.storage));
  line(out, "kneectl_controller.initialized", offsetof(kneectl_controller, initialized),
       sizeof(kneectl_controller{}.initialized));
#undef KNEECTL_PARAM
#undef KNEECTL_SAFETY
#undef KNEECTL_OPTION
#undef KNEECTL_OPTION_X
#undef KNEECTL_SAMPLE
#undef KNEECTL_COMMAND
  return out.str();
}

}  // namespace

int main(int argc, char** argv) {
  const std::string actual = layout();
  if (argc == 2 && std::string(argv[1]) == "--print") {
    std::fputs(actual.c_str(), stdout);
    return 0;
  }
  if (argc != 2) {
    std::fputs("usage: capi_abi_layout EXPECTED.txt | --print\n", stderr);
    return 2;
  }
  std::ifstream file(argv[1]);
  std::stringstream expected;
  expected << file.rdbuf();
  if (!file) {
    std::fprintf(stderr, "capi_abi_layout: cannot read %s\n", argv[1]);
    return 1;
  }
  std::istringstream a(actual), e(expected.str());
  std::string al, el;
  for (int n = 1;; ++n) {
    const bool more_a = static_cast<bool>(std::getline(a, al));
    const bool more_e = static_cast<bool>(std::getline(e, el));
    if (!more_a && !more_e) break;
    if (more_a != more_e || al != el) {
      std::fprintf(stderr, "%s:%d: expected \"%s\", the build has \"%s\" (an ABI change: see the file's header)\n",
                   argv[1], n, more_e ? el.c_str() : "(end)", more_a ? al.c_str() : "(end)");
      return 1;
    }
  }
  std::printf("%s: every offset and size as recorded\n", argv[1]);
  return 0;
}
